//! The built library through the host's loader: `navlab plugins` lists it and
//! `navlab plugins check` passes on it, with a full-size fixture model for the
//! workspace's classes and camera (and with the shipped model, when it is there).
//!
//! `cargo test` builds the plugin's cdylib (a dev-dependency of the host) into
//! `target/<profile>/deps/`, next to this test's binary. The check builds the mapper with default parameters, so the
//! fixture is named through `NAVLAB_CONTEXTUAL_MODEL` (one test in this binary:
//! the variable is process-wide).

// The plugin's own test fixtures (an ONNX model of the contract's shapes).
#[path = "../../plugins/contextual_mapper/tests/common/mod.rs"]
mod common;

use std::path::{Path, PathBuf};

use common::*;
use contextual_mapper::{DEFAULT_MODEL, MODEL_ENV_VAR};
use navlab::conformance::{self, CheckOptions};
use navlab::plugins::listing;
use navlab::plugins::{loader, Registry};
use navlab::runtime::ffi_bridge;
use navlab::sim::agent::AgentConfig;
use navlab::sim::camera::CameraConfig;
use navlab::world::SceneLibrary;
use navlab_plugin_api::Role;

fn built_library() -> PathBuf {
    let exe = std::env::current_exe().expect("the test binary has a path");
    let deps = exe.parent().expect("the test binary is in a folder");
    let file = format!(
        "{}contextual_mapper{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    );
    let p = deps.join(&file);
    assert!(p.is_file(), "{} was not built", p.display());
    p
}

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The fixture's shapes for the workspace's classes and default camera.
fn full_spec() -> Spec {
    let lib = SceneLibrary::open(&workspace().join("scenes")).unwrap();
    let goal = lib.classes.goal_classes().next().unwrap();
    let ep = ffi_bridge::episode_info(
        &lib.classes,
        goal,
        &CameraConfig::default(),
        &AgentConfig::default(),
        0,
    );
    Spec {
        classes: ep
            .classes
            .iter()
            .map(|c| &*Box::leak(c.as_str().to_string().into_boxed_str()))
            .collect(),
        groups: ep.class_groups.to_vec(),
        height: ep.camera.height as usize,
        width: ep.camera.width as usize,
        out_size: 64,
        res: 0.05,
    }
}

#[test]
fn the_library_is_listed_and_passes_plugins_check() {
    let so = built_library();
    let lib = loader::load(&so).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(lib.manifest.name.as_str(), "contextual_mapper");

    // `navlab plugins` from a folder holding the library.
    let dir = scratch("host_loader");
    let copy = dir.join(so.file_name().unwrap());
    std::fs::copy(&so, &copy).unwrap();
    let reg = Registry::discover(std::slice::from_ref(&dir));
    assert!(reg.failures.is_empty(), "{:?}", reg.failures);
    assert_eq!(reg.names(Role::Mapper), ["contextual_mapper"]);
    // It reads the colour image (the network's RGB input): its episodes render it.
    assert!(reg.mapper_reads_rgb("contextual_mapper").unwrap());
    let text = listing(&reg);
    assert!(
        text.contains("contextual_mapper") && text.contains("Load failures (0)"),
        "{text}"
    );

    // `navlab plugins check` with a full-size fixture (contract shapes: 26 classes,
    // 160 × 120, 128 × 128 context, 12 × 64 × 64 logits).
    let spec = full_spec();
    assert_eq!(spec.context_size(), 128);
    let pattern = constant_pattern(&spec, &vec![0.5; spec.goals().len()]);
    let card = write_fixture(&dir, &spec, &pattern);
    std::env::set_var(MODEL_ENV_VAR, &card);
    let opts = CheckOptions::default();
    let report = conformance::check(&workspace().join("scenes"), &so, &opts).unwrap();
    assert!(report.passed(), "{report}");
    let r = report.component("contextual_mapper").unwrap();
    assert_eq!(r.steps_run, opts.steps);

    // The shipped model, once the trainer has written it.
    let shipped = workspace().join(DEFAULT_MODEL);
    std::env::remove_var(MODEL_ENV_VAR);
    if shipped.is_file() {
        let report = conformance::check(&workspace().join("scenes"), &so, &opts).unwrap();
        assert!(report.passed(), "{report}");
    } else {
        eprintln!(
            "note: {} is not there yet; checked the fixture only",
            shipped.display()
        );
    }
}
