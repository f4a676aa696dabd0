//! `cd scripts/experiments && navlab run ./baselines.rhai` finds the goal policies
//! (issue 8, hardening item 11): the experiment path `./x.rhai` has no grandparent
//! component, so the policies are looked for beside the experiment's canonical
//! path as well.
//!
//! The test changes the process's current directory, so it is the only test of
//! this file (each file under tests/ is its own process).

use std::path::{Path, PathBuf};

use navlab::runtime::baseline::ExperimentSpec;
use navlab::runtime::run::{prepare, RunOptions};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .canonicalize()
        .unwrap()
}

#[test]
fn a_relative_experiment_path_finds_the_policies_beside_it() {
    // A copy of the layout `scripts/{experiments,goal_policies}`.
    let tmp = std::env::temp_dir().join(format!("navlab_cwd_{}", std::process::id()));
    let (exps, pols) = (tmp.join("experiments"), tmp.join("goal_policies"));
    std::fs::create_dir_all(&exps).unwrap();
    std::fs::create_dir_all(&pols).unwrap();
    std::fs::copy(
        root().join("scripts/goal_policies/detected_or_frontier.rhai"),
        pols.join("detected_or_frontier.rhai"),
    )
    .unwrap();
    let baseline = |policy: &str| {
        format!(
            r#"#{{ episodes: "train", baselines: [#{{ name: "a", mapper: "semantic_mapper",
                 exploration: "frontier", planner: "fmm_planner", goal_policy: "{policy}" }}] }}"#
        )
    };
    std::fs::write(exps.join("ok.rhai"), baseline("detected_or_frontier")).unwrap();
    std::fs::write(exps.join("missing.rhai"), baseline("nowhere")).unwrap();

    std::env::set_current_dir(&exps).unwrap();
    // As `navlab run ./ok.rhai` does it.
    let opts = RunOptions {
        episodes_per_group: Some(1),
        ..RunOptions::default()
    };
    let prep = prepare(&root().join("scenes"), Path::new("./ok.rhai"), opts);
    let found = prep
        .as_ref()
        .map(|p| p.exp.baselines[0].goal_policy.canonicalize().unwrap());
    assert_eq!(
        found.as_ref().map_err(|e| format!("{e:#}")),
        Ok(&pols
            .join("detected_or_frontier.rhai")
            .canonicalize()
            .unwrap())
    );

    // A policy that is nowhere: the error names every folder searched.
    let e = ExperimentSpec::load(Path::new("./missing.rhai"), Path::new(""))
        .unwrap_err()
        .to_string();
    let beside = pols.canonicalize().unwrap();
    assert!(
        e.starts_with(
            "./missing.rhai: baselines[0].goal_policy: no script nowhere.rhai in goal_policies or "
        ) && e.contains(&beside.display().to_string())
            && e.contains("known goal policies: ")
            && e.contains("detected_or_frontier"),
        "{e}"
    );

    std::env::set_current_dir(root()).unwrap();
    std::fs::remove_dir_all(&tmp).ok();
}
