//! Where `goal_policy` names are found: `--scripts` folders, then
//! `$NAVLAB_SCRIPTS_PATH`, then the experiment's `goal_policies/`, then the shipped
//! policies; a path is relative to the experiment. One test in its own binary,
//! since it sets an environment variable.

use std::path::{Path, PathBuf};

use navlab::runtime::run::{prepare, RunOptions};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn shipped(name: &str) -> PathBuf {
    root()
        .join("scripts/goal_policies")
        .join(format!("{name}.rhai"))
        .canonicalize()
        .unwrap()
}

#[test]
fn names_resolve_along_the_search_path_and_paths_beside_the_experiment() {
    let tmp = std::env::temp_dir().join(format!("navlab_policy_search_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    let (exps, flag, env, pols) = (
        tmp.join("elsewhere/experiments"),
        tmp.join("flag"),
        tmp.join("env"),
        tmp.join("elsewhere/pols"),
    );
    for d in [&exps, &flag, &env, &pols] {
        std::fs::create_dir_all(d).unwrap();
    }
    let copy = std::fs::read_to_string(shipped("detected_or_frontier")).unwrap();
    std::fs::write(flag.join("mine.rhai"), &copy).unwrap();
    std::fs::write(env.join("mine.rhai"), format!("// env copy\n{copy}")).unwrap();
    std::fs::write(env.join("theirs.rhai"), &copy).unwrap();
    std::fs::write(pols.join("by_path.rhai"), &copy).unwrap();
    let exp = exps.join("x.rhai");
    let b = |name: &str, policy: &str| {
        format!(
            "#{{ name: \"{name}\", mapper: \"semantic_mapper\", exploration: \"frontier\", \
             planner: \"fmm_planner\", goal_policy: \"{policy}\" }}"
        )
    };
    std::fs::write(
        &exp,
        format!(
            "#{{ episodes: \"train\", baselines: [{}, {}, {}, {}] }}",
            b("shipped", "belief_search"),
            b("flag", "mine"),
            b("env", "theirs"),
            b("path", "../pols/by_path.rhai")
        ),
    )
    .unwrap();
    std::env::set_var("NAVLAB_SCRIPTS_PATH", &env);
    let resolve = |script_dirs: Vec<PathBuf>| -> Vec<PathBuf> {
        let opts = RunOptions {
            episodes_per_group: Some(1),
            script_dirs,
            ..RunOptions::default()
        };
        let prep = prepare(&root().join("scenes"), &exp, opts).unwrap();
        prep.exp
            .baselines
            .iter()
            .map(|b| b.goal_policy.canonicalize().unwrap())
            .collect()
    };
    let canon = |p: PathBuf| p.canonicalize().unwrap();
    // --scripts before the environment variable.
    assert_eq!(
        resolve(vec![flag.clone()]),
        vec![
            shipped("belief_search"),
            canon(flag.join("mine.rhai")),
            canon(env.join("theirs.rhai")),
            canon(pols.join("by_path.rhai")),
        ]
    );
    // Without --scripts, the environment's copy of `mine`.
    assert_eq!(resolve(vec![])[1], canon(env.join("mine.rhai")));

    // `navlab policies` shows the order and the shadowed copy.
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_navlab"))
        .args(["policies", "--scripts"])
        .arg(&flag)
        .arg("--experiment")
        .arg(&exp)
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{out}");
    assert!(
        out.contains("--scripts") && out.contains("NAVLAB_SCRIPTS_PATH"),
        "{out}"
    );
    assert!(
        out.contains("shadowed by") && out.contains("belief_search"),
        "{out}"
    );
    std::env::remove_var("NAVLAB_SCRIPTS_PATH");
    let _ = std::fs::remove_dir_all(&tmp);
}
