//! The plugin contract is applied during a run, not only by `navlab plugins
//! check`: an exploration policy proposing a NaN distance or a target outside the
//! map, and a mapper returning NaN values, end their episodes as contract errors
//! (never recorded as normal episodes), while the other baselines run as usual.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use navlab::eval::{EpisodeRecord, ErrorKind};
use navlab::runtime::run::{prepare, RunOptions};
use navlab::sim::agent::AgentConfig;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A folder holding only the erroring fixture library (the registry never loads
/// `libnavlab_test_*` from the binary's own folder).
fn fixture_plugins() -> PathBuf {
    let file = format!(
        "{}navlab_test_erroring{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    );
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap();
    let src = [deps.join(&file), deps.parent().unwrap().join(&file)]
        .into_iter()
        .find(|p| p.is_file())
        .unwrap_or_else(|| panic!("{file} not built: run `cargo test --workspace`"));
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("run_contract");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(&src, dir.join(&file)).unwrap();
    dir
}

fn records() -> Vec<EpisodeRecord> {
    let opts = RunOptions {
        episodes_per_group: Some(1),
        jobs: 2,
        plugin_dirs: vec![fixture_plugins()],
        // Long enough for the sampled value check to reach the NaN.
        agent: AgentConfig {
            max_steps: 80,
            ..AgentConfig::default()
        },
        ..RunOptions::default()
    };
    let prep = prepare(
        &root().join("scenes"),
        &root().join("tests/fixtures/scripts/experiments/contract_breakers.rhai"),
        opts,
    )
    .unwrap();
    let mut out = Vec::new();
    prep.run_all(&HashSet::new(), |r| {
        out.push(r.clone());
        Ok(())
    })
    .unwrap();
    out
}

#[test]
fn nan_maps_and_bad_frontiers_are_contract_errors_during_a_run() {
    let recs = records();
    assert_eq!(recs.len(), 3 * 2, "{recs:?}");
    for r in &recs {
        match r.baseline.as_str() {
            "nslam" => assert!(r.error.is_none(), "{r:?}"),
            "nan map" => {
                let e = r.error.as_ref().expect("a NaN map is an error");
                assert_eq!(e.kind, ErrorKind::Contract, "{e}");
                assert!(e.message.contains("semantic[1000] is NaN"), "{e}");
                assert!(!r.success);
                // Found by the rotating row check: rows j with j % 128 == step;
                // index 1000 of a 32-wide map is in row 31.
                assert_eq!(r.steps, 31, "{r:?}");
            }
            "bad frontiers" => {
                let e = r.error.as_ref().expect("bad proposals are an error");
                assert_eq!(e.kind, ErrorKind::Contract, "{e}");
                assert!(
                    e.message.contains("distance NaN") && e.message.contains("outside the"),
                    "{e}"
                );
                assert!(!r.success && r.steps == 0, "{r:?}");
            }
            other => panic!("unexpected baseline {other}"),
        }
    }
}
