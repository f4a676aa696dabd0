//! Loading plugin libraries, and every way it can fail.
//!
//! The libraries are the workspace's own: the four real plugins and the broken
//! fixtures of `plugins/testing/`. `cargo test --workspace` builds them into
//! `target/<profile>/deps/`, next to this test's binary; only `cargo build` also
//! copies them up to `target/<profile>/` (see [`lib`]). `cargo test -p navlab`
//! alone builds none of them, and these tests then say so.
//!
//! Tests that need a folder of chosen libraries copy them into their own folder
//! under cargo's `CARGO_TARGET_TMPDIR`.

use std::path::{Path, PathBuf};

use navlab::conformance::{self, CheckOptions, Stage};
use navlab::plugins::listing;
use navlab::plugins::loader::{self, LoadError};
use navlab::plugins::registry::{search_dirs, DirSource, SearchDir};
use navlab::plugins::{Registry, RegistryError};
use navlab_plugin_api::abi_stable::std_types::{RResult, RSlice, RString, RVec};
use navlab_plugin_api::{
    CameraInfo, EpisodeInfo, ErrorKind, Observation, PluginError, Pose2, Role, ABI_VERSION,
};

const REAL: [&str; 4] = ["semantic_mapper", "frontier", "fmm_planner", "random_walk"];

/// The folder of this test binary (`target/<profile>/deps`) and its parent.
fn build_dirs() -> [PathBuf; 2] {
    let exe = std::env::current_exe().expect("the test binary has a path");
    let deps = exe.parent().expect("the test binary is in a folder");
    [
        deps.to_path_buf(),
        deps.parent().unwrap_or(deps).to_path_buf(),
    ]
}

/// The library file of a workspace package (`lib<name>.so` on Linux). `deps/`
/// first: every cargo command writes the library there, while the copy in
/// `target/<profile>/` is only refreshed by `cargo build` and may be stale.
fn lib(name: &str) -> PathBuf {
    let file = format!(
        "{}{name}{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    );
    let candidates = build_dirs().map(|d| d.join(&file));
    candidates
        .iter()
        .find(|p| p.is_file())
        .cloned()
        .unwrap_or_else(|| {
            panic!(
                "{file} is not in {} or {}: build the plugins first (`cargo test --workspace` \
                 does, `cargo test -p navlab` alone does not)",
                candidates[0].display(),
                candidates[1].display()
            )
        })
}

/// A fresh, empty folder for one test.
fn scratch(test: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("plugin_loading")
        .join(test);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("can create a scratch folder");
    d
}

/// Copies the named libraries into `dir`, keeping their file names.
fn copy_into(dir: &Path, names: &[&str]) -> Vec<PathBuf> {
    names
        .iter()
        .map(|n| {
            let src = lib(n);
            let dst = dir.join(src.file_name().unwrap());
            std::fs::copy(&src, &dst).expect("can copy a plugin library");
            dst
        })
        .collect()
}

fn scenes_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes")
}

fn load_err(name: &str) -> LoadError {
    match loader::load(&lib(name)) {
        Ok(l) => panic!("{name} loaded, with manifest {:?}", l.manifest),
        Err(e) => e,
    }
}

fn construct_err<T>(r: Result<T, RegistryError>) -> PluginError {
    match r {
        Ok(_) => panic!("construction succeeded"),
        Err(RegistryError::Construct { error, .. }) => error,
        Err(e) => panic!("expected a construction error, got: {e}"),
    }
}

fn registry_of(names: &[&str]) -> Registry {
    let mut reg = Registry::default();
    for n in names {
        reg.add_file(&lib(n));
    }
    assert!(reg.failures.is_empty(), "{:?}", reg.failures);
    reg
}

// --- loading side by side ------------------------------------------------------

#[test]
fn the_four_real_plugins_load_side_by_side_from_one_folder() {
    let dir = scratch("side_by_side");
    let files = copy_into(&dir, &REAL);
    let reg = Registry::discover(std::slice::from_ref(&dir));
    assert!(reg.failures.is_empty(), "{:?}", reg.failures);
    assert!(reg.shadowed.is_empty(), "{:?}", reg.shadowed);
    assert_eq!(reg.libraries.len(), 4);
    // abi_stable's `load_from_file` would hand back the first library's module for
    // every later one; each component must come from its own file.
    for (name, file) in REAL.iter().zip(&files) {
        let entry = reg
            .components
            .values()
            .find(|e| e.info.name.as_str() == *name)
            .unwrap_or_else(|| panic!("{name} is not listed: {:?}", reg.components.keys()));
        assert_eq!(&reg.libraries[entry.library].path, file);
        assert_eq!(reg.libraries[entry.library].manifest.name.as_str(), *name);
    }
    assert_eq!(reg.names(Role::Mapper), ["semantic_mapper"]);
    assert_eq!(reg.names(Role::Exploration), ["frontier"]);
    assert_eq!(reg.names(Role::Planner), ["fmm_planner", "random_walk"]);
    // And each one is built by its own library's constructor.
    reg.mapper("semantic_mapper", "").unwrap();
    reg.exploration("frontier", "").unwrap();
    reg.planner("fmm_planner", "").unwrap();
    reg.planner("random_walk", "").unwrap();

    let text = listing(&reg);
    for (name, file) in REAL.iter().zip(&files) {
        let line = text
            .lines()
            .find(|l| l.trim_start().starts_with(&format!("{name} ")))
            .unwrap_or_else(|| panic!("no line for {name} in\n{text}"));
        assert!(line.contains(&file.display().to_string()), "{line}");
        assert!(line.contains("0.1.0"), "{line}");
    }
    assert!(text.contains("Load failures (0)"), "{text}");
}

/// A mapper says whether it reads the colour image through the library (the
/// root module's field added after the first interface): the semantic mapper
/// does not, so its episodes render none; asking about a mapper that is not
/// there is the registry's error.
#[test]
fn a_mapper_says_whether_it_reads_the_colour_image() {
    let reg = registry_of(&REAL);
    assert!(!reg.mapper_reads_rgb("semantic_mapper").unwrap());
    let err = reg.mapper_reads_rgb("frontier").err().unwrap().to_string();
    assert!(err.contains("frontier"), "{err}");
}

#[test]
fn unknown_component_lists_the_known_names() {
    let reg = registry_of(&REAL);
    match reg.planner("a_star", "") {
        Err(RegistryError::UnknownComponent { role, name, known }) => {
            assert_eq!((role, name.as_str()), ("planner", "a_star"));
            assert_eq!(known, "fmm_planner, random_walk");
        }
        Err(e) => panic!("wrong error: {e}"),
        Ok(_) => panic!("built a planner that does not exist"),
    }
    let msg = reg.mapper("frontier", "").err().unwrap().to_string();
    assert!(
        msg.contains("no mapper named `frontier`") && msg.contains("semantic_mapper"),
        "{msg}"
    );
}

#[test]
fn unknown_parameter_is_rejected_naming_it() {
    let reg = registry_of(&["random_walk"]);
    let e = construct_err(reg.planner("random_walk", "stop_probabilty = 0.1"));
    assert_eq!(e.kind, ErrorKind::BadParams);
    let m = e.message.as_str();
    assert!(m.contains("unknown field `stop_probabilty`"), "{m}");
    assert!(m.contains("`stop_probability`"), "{m}");
}

#[test]
fn parameter_of_the_wrong_type_names_the_field_and_the_expected_type() {
    let reg = registry_of(&["random_walk"]);
    let e = construct_err(reg.planner("random_walk", "stop_probability = \"often\""));
    assert_eq!(e.kind, ErrorKind::BadParams);
    let m = e.message.as_str();
    assert!(m.contains("`stop_probability`"), "{m}");
    assert!(
        m.contains("expected f64") && m.contains("is a float"),
        "{m}"
    );
    // And a value out of range is refused by the component's own check.
    let e = construct_err(reg.planner("random_walk", "stop_probability = 2.0"));
    assert_eq!(e.kind, ErrorKind::BadParams);
    assert!(e.message.contains("stop_probability must be in [0, 1]"));
}

// --- libraries that do not load ------------------------------------------------

#[test]
fn older_interface_version_is_a_version_mismatch_naming_both() {
    match load_err("navlab_test_old_api") {
        e @ LoadError::VersionMismatch { .. } => {
            let msg = e.to_string();
            let LoadError::VersionMismatch { host, library, .. } = e else {
                unreachable!()
            };
            assert_eq!(host, ABI_VERSION);
            assert_eq!(library, "0.0.7");
            assert!(msg.contains("0.1.0") && msg.contains("0.0.7"), "{msg}");
            assert!(msg.contains("libnavlab_test_old_api"), "{msg}");
        }
        e => panic!("expected a version mismatch, got: {e}"),
    }
}

#[test]
fn different_root_module_layout_is_an_abi_mismatch() {
    match load_err("navlab_test_bad_abi") {
        e @ LoadError::AbiMismatch { .. } => {
            let msg = e.to_string();
            let summary = e.summary();
            let LoadError::AbiMismatch {
                path,
                host,
                library,
                details,
            } = e
            else {
                unreachable!()
            };
            assert!(path.ends_with("libnavlab_test_bad_abi.so"), "{path:?}");
            assert_eq!(host, ABI_VERSION);
            // The fixture claims the host's version; its types differ.
            assert_eq!(library, ABI_VERSION);
            // One line first: which library, both versions, what to do.
            assert_eq!(msg.lines().next(), Some(summary.as_str()));
            assert!(
                summary.contains("libnavlab_test_bad_abi.so")
                    && summary.contains(ABI_VERSION)
                    && summary.contains("rebuild the plugin against this host's plugin_api"),
                "{summary}"
            );
            // Then which type differs and how, not a dump of both layouts.
            let detail = details.join("\n");
            assert!(detail.contains("PluginMod"), "{detail}");
            assert!(
                detail.contains("navlab_plugin_api") && detail.contains("navlab_test_bad_abi"),
                "{detail}"
            );
            assert!(details.len() <= loader::MAX_DETAIL_LINES + 1, "{detail}");
            assert!(msg.len() < 1000, "{msg}");
        }
        e => panic!("expected an ABI mismatch, got: {e}"),
    }
}

#[test]
fn text_file_is_not_a_library() {
    let dir = scratch("not_a_library");
    let p = dir.join("libnot_a_plugin.so");
    std::fs::write(&p, "this is not an ELF file\n").unwrap();
    match loader::load(&p) {
        Err(e @ LoadError::NotALibrary { .. }) => {
            let msg = e.to_string();
            assert!(msg.contains("libnot_a_plugin.so"), "{msg}");
            assert!(msg.contains("not a loadable shared library"), "{msg}");
        }
        Err(e) => panic!("expected NotALibrary, got: {e}"),
        Ok(_) => panic!("a text file loaded"),
    }
}

#[test]
fn missing_file_says_so() {
    let p = scratch("missing").join("libnavlab_missing.so");
    let msg = loader::load(&p).map(|_| ()).unwrap_err().to_string();
    assert!(
        msg.contains("libnavlab_missing.so") && msg.contains("no such file"),
        "{msg}"
    );
}

#[test]
fn library_without_the_header_is_not_a_plugin() {
    match load_err("navlab_test_no_header") {
        e @ LoadError::NotAPlugin { .. } => {
            let msg = e.to_string();
            assert!(msg.contains("libnavlab_test_no_header"), "{msg}");
            assert!(msg.contains("export_plugin!"), "{msg}");
        }
        e => panic!("expected NotAPlugin, got: {e}"),
    }
}

// --- panics come back as errors ------------------------------------------------

fn episode_info() -> EpisodeInfo {
    EpisodeInfo {
        classes: RVec::from(vec![RString::from("chair"), RString::from("mug")]),
        class_groups: RVec::from(vec![0u8, 1]),
        goal_class: 1,
        camera: CameraInfo {
            width: 4,
            height: 3,
            hfov_deg: 79.0,
            height_m: 0.88,
            min_depth: 0.5,
            max_depth: 5.0,
        },
        forward_step: 0.25,
        turn_deg: 30.0,
        agent_radius: 0.18,
        max_steps: 500,
        seed: 0,
    }
}

#[test]
fn panic_in_update_comes_back_as_panicked() {
    let reg = registry_of(&["navlab_test_panicking"]);
    let mut m = reg.mapper("panicking_mapper", "").unwrap();
    m.reset(&episode_info()).into_result().unwrap();
    let (rgb, depth, labels) = (vec![0u8; 36], vec![1.0f32; 12], vec![0u16; 12]);
    for step in 0..=3 {
        let obs = Observation {
            width: 4,
            height: 3,
            rgb: RSlice::from_slice(&rgb),
            depth: RSlice::from_slice(&depth),
            labels: RSlice::from_slice(&labels),
            detections: RSlice::from_slice(&[]),
            pose: Pose2::default(),
            goal_class: 1,
            step,
        };
        match (step, m.update(&obs)) {
            (0..=2, RResult::ROk(())) => {}
            (3, RResult::RErr(e)) => {
                assert_eq!(e.kind, ErrorKind::Panicked, "{e}");
                assert!(e.message.contains("deliberate panic at step 3"), "{e}");
            }
            (_, r) => panic!("step {step}: unexpected {r:?}"),
        }
    }
    // Still here: the panic did not cross the boundary. Other libraries still work.
    drop(m);
    let reg = registry_of(&["random_walk"]);
    reg.planner("random_walk", "").unwrap();
}

#[test]
fn panic_in_new_comes_back_as_panicked() {
    let reg = registry_of(&["navlab_test_panicking"]);
    let e = construct_err(reg.planner("panicking_planner", ""));
    assert_eq!(e.kind, ErrorKind::Panicked, "{e}");
    assert!(e.message.contains("deliberate panic in new"), "{e}");
    // Twice: the library is still usable after a caught panic.
    let e = construct_err(reg.planner("panicking_planner", ""));
    assert_eq!(e.kind, ErrorKind::Panicked);
}

// --- discovery -----------------------------------------------------------------

#[test]
fn discover_collects_every_failure_in_a_folder_and_loads_the_good_ones() {
    let dir = scratch("mixed_folder");
    copy_into(
        &dir,
        &[
            "random_walk",
            "frontier",
            "navlab_test_old_api",
            "navlab_test_bad_abi",
            "navlab_test_no_header",
        ],
    );
    std::fs::write(dir.join("libnot_a_plugin.so"), "plain text").unwrap();
    // Not a library by name: never even tried.
    std::fs::write(dir.join("README.txt"), "plugins go here").unwrap();

    let reg = Registry::discover(std::slice::from_ref(&dir));
    let mut loaded: Vec<&str> = reg
        .libraries
        .iter()
        .map(|l| l.manifest.name.as_str())
        .collect();
    loaded.sort();
    assert_eq!(loaded, ["frontier", "random_walk"]);
    assert_eq!(reg.names(Role::Planner), ["random_walk"]);
    assert_eq!(reg.names(Role::Exploration), ["frontier"]);

    let file_of = |e: &LoadError| -> String {
        let p = match e {
            LoadError::NotALibrary { path, .. }
            | LoadError::NotAPlugin { path }
            | LoadError::VersionMismatch { path, .. }
            | LoadError::AbiMismatch { path, .. }
            | LoadError::Manifest { path, .. }
            | LoadError::Other { path, .. } => path,
        };
        p.file_name().unwrap().to_string_lossy().into_owned()
    };
    let mut failures: Vec<(String, &LoadError)> =
        reg.failures.iter().map(|e| (file_of(e), e)).collect();
    failures.sort_by(|a, b| a.0.cmp(&b.0));
    let kinds: Vec<(&str, &str)> = failures
        .iter()
        .map(|(f, e)| {
            let kind = match e {
                LoadError::NotALibrary { .. } => "NotALibrary",
                LoadError::NotAPlugin { .. } => "NotAPlugin",
                LoadError::VersionMismatch { .. } => "VersionMismatch",
                LoadError::AbiMismatch { .. } => "AbiMismatch",
                LoadError::Manifest { .. } => "Manifest",
                LoadError::Other { .. } => "Other",
            };
            (f.as_str(), kind)
        })
        .collect();
    assert_eq!(
        kinds,
        [
            ("libnavlab_test_bad_abi.so", "AbiMismatch"),
            ("libnavlab_test_no_header.so", "NotAPlugin"),
            ("libnavlab_test_old_api.so", "VersionMismatch"),
            ("libnot_a_plugin.so", "NotALibrary"),
        ]
    );
    // The listing reports them all together, each with its reason.
    let text = listing(&reg);
    assert!(text.contains("Load failures (4)"), "{text}");
    for needle in [
        "ABI mismatch",
        "not a navlab plugin",
        "version mismatch",
        "not a loadable shared library",
    ] {
        assert!(text.contains(needle), "{needle} missing from\n{text}");
    }
}

#[test]
fn run_warnings_name_missing_plugin_folders_and_every_load_failure() {
    let dir = scratch("warnings");
    copy_into(
        &dir,
        &["random_walk", "navlab_test_bad_abi", "navlab_test_old_api"],
    );
    std::fs::write(dir.join("libbroken.so"), "not a library").unwrap();
    let missing = scratch("warnings_missing").join("no_such_folder");
    let reg = Registry::discover(&[missing.clone(), dir.clone()]);
    assert_eq!(reg.names(Role::Planner), ["random_walk"]);
    let w = reg.warnings();
    let text = w.join("\n");
    assert!(
        w[0].contains(&missing.display().to_string())
            && w[0].contains("--plugin-dir")
            && w[0].contains("does not exist"),
        "{text}"
    );
    for needle in [
        "libbroken.so: not a loadable shared library",
        "libnavlab_test_bad_abi.so: plugin ABI mismatch",
        "libnavlab_test_old_api.so: plugin interface version mismatch",
    ] {
        assert_eq!(
            w.iter().filter(|l| l.contains(needle)).count(),
            1,
            "{needle} in\n{text}"
        );
    }
    // One line per problem (the ABI details are for `navlab plugins`), plus the
    // pointer to it.
    assert_eq!(w.len(), 1 + 3 + 1, "{text}");
    assert!(w.iter().all(|l| !l.contains('\n')), "{text}");
    assert!(text.contains("`navlab plugins`"), "{text}");
    // Everything loaded: nothing to say.
    let clean = Registry::discover(std::slice::from_ref(&scratch("warnings_clean")));
    assert!(clean.warnings().is_empty(), "{:?}", clean.warnings());
}

#[test]
fn test_fixtures_are_skipped_in_the_binary_folder_only() {
    let fixture = lib("navlab_test_erroring");
    let fixture_dir = fixture.parent().unwrap().to_path_buf();
    let same = |a: &Path, b: &Path| a.canonicalize().ok() == b.canonicalize().ok();
    // The default search folders end with the binary's: `deps`, then its parent.
    let dirs = search_dirs(&[]);
    let binary: Vec<SearchDir> = dirs
        .iter()
        .filter(|d| d.source == DirSource::BinaryFolder)
        .cloned()
        .collect();
    let [deps, profile] = build_dirs();
    assert_eq!(binary.len(), 2, "{dirs:?}");
    assert!(same(&binary[0].path, &deps) && same(&binary[1].path, &profile));

    let from_binary = Registry::discover(&binary);
    let loaded_fixture = |r: &Registry| {
        r.libraries.iter().any(|l| {
            l.path
                .file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("libnavlab_test_"))
        })
    };
    assert!(!loaded_fixture(&from_binary));
    // Nothing there fails either: fixtures and cargo's hashed artefacts (proc
    // macros) are not opened, and the copy of a plugin in the profile folder is
    // not a second library.
    assert!(
        from_binary.failures.is_empty(),
        "{:?}",
        from_binary.failures
    );
    assert!(
        from_binary.shadowed.is_empty(),
        "{:?}",
        from_binary.shadowed
    );
    assert_eq!(
        from_binary.names(Role::Mapper),
        ["commonsense_mapper", "contextual_mapper", "semantic_mapper"]
    );
    assert_eq!(
        from_binary.names(Role::Planner),
        ["fmm_planner", "random_walk"]
    );

    // The same folder given explicitly (as --plugin-dir) loads them, and keeps its
    // explicit source even though it is also a binary folder.
    let explicit = search_dirs(std::slice::from_ref(&fixture_dir));
    assert_eq!(explicit[0].source, DirSource::Flag);
    assert!(!explicit[1..].iter().any(|d| same(&d.path, &fixture_dir)));
    let reg = Registry::discover(&explicit);
    assert!(loaded_fixture(&reg));
    assert!(reg.names(Role::Mapper).contains(&"erroring_mapper"));
    // A plain path is explicit too.
    let reg = Registry::discover(&[fixture_dir]);
    assert!(reg.names(Role::Planner).contains(&"erroring_planner"));
}

#[test]
fn a_component_found_twice_is_reported_as_shadowed() {
    let a = scratch("shadow_a");
    let b = scratch("shadow_b");
    let first = copy_into(&a, &["random_walk"]).remove(0);
    let second = copy_into(&b, &["random_walk", "frontier"]).remove(0);
    let reg = Registry::discover(&[a, b]);
    assert!(reg.failures.is_empty(), "{:?}", reg.failures);
    assert_eq!(reg.shadowed.len(), 1, "{:?}", reg.shadowed);
    let s = &reg.shadowed[0];
    assert_eq!((s.name.as_str(), s.role), ("random_walk", Role::Planner));
    assert_eq!((&s.path, &s.by), (&second, &first));
    // The first one found is the one used.
    let used = &reg.components[&(Role::Planner as u8, "random_walk".to_string())];
    assert_eq!(reg.libraries[used.library].path, first);
    let text = listing(&reg);
    assert!(text.contains("Shadowed components (1)"), "{text}");
    assert!(
        text.contains(&format!(
            "planner `random_walk` in {} is hidden by the one in {}",
            second.display(),
            first.display()
        )),
        "{text}"
    );
}

// --- plugins check -------------------------------------------------------------

#[test]
fn check_passes_on_the_real_plugins() {
    for name in REAL {
        let report = conformance::check(&scenes_root(), &lib(name), &CheckOptions::default())
            .unwrap_or_else(|e| panic!("{name}: {e:#}"));
        assert!(report.passed(), "{report}");
        assert_eq!(report.components.len(), 1, "{report}");
        let c = &report.components[0];
        assert_eq!(c.name, name);
        assert!(c.steps_run > 0, "{report}");
        assert!(report.to_string().contains("PASS"), "{report}");
    }
}

#[test]
fn check_fails_on_the_erroring_fixture_naming_component_and_step() {
    let report = conformance::check(
        &scenes_root(),
        &lib("navlab_test_erroring"),
        &CheckOptions::default(),
    )
    .unwrap();
    assert!(!report.passed());
    let failure = |name: &str| {
        let c = report
            .component(name)
            .unwrap_or_else(|| panic!("{name} not checked:\n{report}"));
        c.failure
            .clone()
            .unwrap_or_else(|| panic!("{name} passed:\n{report}"))
    };
    let f = failure("erroring_mapper");
    assert_eq!(f.stage, Stage::Step(2));
    assert!(f.problems[0].contains("update returned an error"), "{f:?}");
    let f = failure("erroring_planner");
    assert_eq!(f.stage, Stage::Step(2));
    assert!(f.problems[0].contains("plan returned an error"), "{f:?}");
    let f = failure("malformed_mapper");
    assert_eq!(f.stage, Stage::Step(0));
    let all = f.problems.join("\n");
    assert!(all.contains("obstacle has 1023 values"), "{all}");
    assert!(all.contains("explored[7] is NaN"), "{all}");
    assert!(all.contains("semantic has"), "{all}");
    let f = failure("nan_mapper");
    assert_eq!(f.stage, Stage::Step(0));
    assert!(f.problems[0].contains("semantic[1000] is NaN"), "{f:?}");
    let f = failure("lying_mapper");
    assert_eq!(f.stage, Stage::Step(0));
    assert!(
        f.problems[0].contains("explored[4] is 1 outside the bounds [0, 0, 4, 4)"),
        "{f:?}"
    );
    let f = failure("shifting_mapper");
    assert_eq!(f.stage, Stage::Step(5));
    assert!(f.problems[0].contains("shape changed"), "{f:?}");
    let f = failure("blind_mapper");
    assert_eq!(f.stage, Stage::Step(CheckOptions::default().steps - 1));
    assert!(
        f.problems[0].contains("the explored area did not grow")
            && f.problems[0].contains("0 explored cells after the first update"),
        "{f:?}"
    );
    let f = failure("offside_mapper");
    assert_eq!(f.stage, Stage::Step(0));
    assert!(
        f.problems[0].contains("the map does not cover the agent"),
        "{f:?}"
    );
    let f = failure("bad_frontiers");
    let all = f.problems.join("\n");
    assert!(
        all.contains("distance NaN") && all.contains("outside the"),
        "{all}"
    );

    let text = report.to_string();
    for line in text.lines().filter(|l| l.contains("erroring_")) {
        assert!(line.contains("FAIL") && line.contains("step 2"), "{line}");
    }
    assert!(text.contains("FAIL: 9 of 9 components failed"), "{text}");
}

#[test]
fn check_reports_panics_with_the_step() {
    let report = conformance::check(
        &scenes_root(),
        &lib("navlab_test_panicking"),
        &CheckOptions::default(),
    )
    .unwrap();
    let m = report.component("panicking_mapper").unwrap();
    let f = m.failure.as_ref().expect("the panic is a failure");
    assert_eq!(f.stage, Stage::Step(3));
    assert!(f.problems[0].contains("panicked"), "{f:?}");
    assert_eq!(m.steps_run, 3);
    let p = report.component("panicking_planner").unwrap();
    assert_eq!(p.failure.as_ref().unwrap().stage, Stage::New);
}

#[test]
fn check_refuses_a_library_that_does_not_load() {
    let e = conformance::check(
        &scenes_root(),
        &lib("navlab_test_old_api"),
        &CheckOptions::default(),
    )
    .expect_err("an old library cannot be checked");
    let msg = format!("{e:#}");
    assert!(
        msg.contains("version mismatch") && msg.contains("0.0.7"),
        "{msg}"
    );
}
