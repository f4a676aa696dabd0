//! `navlab new` and `docs/plugins.md`: each generated plugin crate builds out of
//! tree against `plugin_api` alone, passes its own tests, passes `navlab plugins
//! check`, shows its parameters in `plugins show`, and runs in the guide's
//! experiment next to a shipped baseline with a generated goal policy; every
//! Rust and rhai snippet of the guide is the generated code or that experiment,
//! so the guide's snippets are compiled and run here.
//!
//! The generated crates build into one target folder under Cargo's test scratch
//! space (`target/tmp/`), kept between runs, so only the first run compiles
//! abi_stable and serde for them.

use std::path::Path;
use std::process::{Command, Output};

mod common;
use common::{plugins, root};

fn navlab(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_navlab"))
        .arg("--scenes")
        .arg(root().join("scenes"))
        .args(args)
        .output()
        .expect("start navlab")
}

fn ok(out: Output, what: &str) -> String {
    assert!(
        out.status.success(),
        "{what} failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `cargo ARGS` in a generated crate, into the shared scratch target folder.
fn cargo(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO"))
        .args(args)
        .current_dir(dir)
        .env(
            "CARGO_TARGET_DIR",
            Path::new(env!("CARGO_TARGET_TMPDIR")).join("new-templates"),
        )
        .output()
        .expect("start cargo")
}

const GUIDE: &str = include_str!("../../docs/plugins.md");

/// The guide's fenced blocks of one language.
fn guide_blocks(lang: &str) -> Vec<&'static str> {
    GUIDE
        .split(&format!("```{lang}\n"))
        .skip(1)
        .map(|b| b.split("```").next().unwrap())
        .collect()
}

#[test]
fn generated_plugins_build_pass_the_check_and_run_in_an_experiment() {
    let work = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("new-templates-src-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&work);
    std::fs::create_dir_all(&work).unwrap();
    let lock = std::fs::read(root().join("Cargo.lock")).unwrap();
    let target = Path::new(env!("CARGO_TARGET_TMPDIR")).join("new-templates/debug");
    let mut generated = String::new();
    for (kind, name) in [
        ("mapper", "my_mapper"),
        ("exploration", "my_explorer"),
        ("planner", "my_planner"),
    ] {
        let dir = work.join(name);
        ok(
            navlab(&["new", kind, name, "--dir", s(&dir)]),
            &format!("navlab new {kind}"),
        );
        let toml = std::fs::read_to_string(dir.join("Cargo.toml")).unwrap();
        assert!(
            toml.contains("crate-type = [\"cdylib\", \"rlib\"]"),
            "{toml}"
        );
        generated += &toml;
        for f in ["src/lib.rs", "tests/component.rs"] {
            generated += &std::fs::read_to_string(dir.join(f)).unwrap();
        }
        let deps: Vec<&str> = toml
            .split("[dependencies]")
            .nth(1)
            .unwrap()
            .lines()
            .filter(|l| l.contains('=') && !l.starts_with('#') && !l.starts_with('['))
            .take_while(|l| !l.starts_with('['))
            .collect();
        assert_eq!(deps.len(), 1, "plugin_api is the only dependency: {deps:?}");
        // The workspace's versions of abi_stable & co. (no resolution, no network).
        std::fs::write(dir.join("Cargo.lock"), &lock).unwrap();
        ok(
            cargo(&dir, &["test", "--offline", "--quiet"]),
            &format!("cargo test in the generated {kind}"),
        );
        ok(
            cargo(&dir, &["build", "--offline", "--quiet"]),
            &format!("cargo build of the generated {kind}"),
        );
        let lib = target.join(format!("lib{name}.so"));
        assert!(lib.is_file(), "{} was not built", lib.display());
        let report = ok(
            navlab(&["plugins", "check", s(&lib)]),
            &format!("plugins check of {name}"),
        );
        assert!(report.contains(name), "{report}");
        let show = ok(
            navlab(&["--plugin-dir", s(&target), "plugins", "show", name]),
            &format!("plugins show {name}"),
        );
        assert!(show.contains("default"), "{show}");
    }
    // A generated policy, and an experiment comparing the generated plugins with
    // Neural SLAM + FBE on one training episode.
    let policies = work.join("policies");
    ok(
        navlab(&["new", "policy", "my_policy", "--dir", s(&policies)]),
        "navlab new policy",
    );
    for block in guide_blocks("rust").into_iter().chain(guide_blocks("toml")) {
        assert!(
            generated.contains(block),
            "a snippet of docs/plugins.md is not the generated code:\n{block}"
        );
    }
    let experiment = guide_blocks("rhai");
    assert_eq!(experiment.len(), 1, "the guide has one experiment");
    let exp = work.join("compare.rhai");
    std::fs::write(&exp, experiment[0]).unwrap();
    let out = work.join("out");
    let printed = ok(
        navlab(&[
            "--plugin-dir",
            s(&target),
            "--plugin-dir",
            s(&plugins()),
            "--scripts",
            s(&policies),
            "run",
            s(&exp),
            "--episodes",
            "1",
            "--no-report",
            "--out",
            s(&out),
        ]),
        "navlab run of the comparison",
    );
    assert!(
        printed.contains("mine") && printed.contains("Neural SLAM + FBE"),
        "{printed}"
    );
    let records = std::fs::read_to_string(out.join("episodes.jsonl")).unwrap();
    // `--episodes 1`: one episode per goal group, the same for both baselines.
    let of = |b: &str| {
        records
            .lines()
            .filter(|l| l.contains(&format!("\"baseline\":\"{b}\"")))
            .count()
    };
    assert!(
        of("mine") >= 1 && of("mine") == of("Neural SLAM + FBE"),
        "{records}"
    );
    assert_eq!(records.lines().count(), 2 * of("mine"), "{records}");
    assert!(
        !records.contains("\"outcome\":\"errored\""),
        "no episode errored: {records}"
    );
    std::fs::remove_dir_all(&work).unwrap();
}
