//! End-to-end tests of the runtime: real plugins (loaded from the build folder),
//! real houses and episode sets, real scripts.
//!
//! * determinism — records do not depend on `--jobs` (issue 3, item 13);
//! * resume — an interrupted run continues without redoing or losing episodes;
//! * bad experiments — every failure a clear message naming the file and field;
//! * script failures — end their episode as errored, and the run goes on.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use navlab::eval::{EpisodeRecord, ErrorKind, RecordLog};
use navlab::runtime::run::{prepare, Prepared, RunOptions};
use navlab::sim::agent::AgentConfig;
use navlab::sim::camera::CameraConfig;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn fixture(name: &str) -> PathBuf {
    root().join("tests/fixtures/scripts/experiments").join(name)
}

fn opts(episodes: usize, jobs: usize, max_steps: u32) -> RunOptions {
    RunOptions {
        episodes_per_group: Some(episodes),
        jobs,
        seed: None,
        plugin_dirs: vec![],
        camera: CameraConfig::default(),
        agent: AgentConfig {
            max_steps,
            ..AgentConfig::default()
        },
    }
}

fn run(prep: &Prepared, done: &HashSet<(String, String)>) -> Vec<EpisodeRecord> {
    let mut out = Vec::new();
    prep.run_all(done, |r| {
        out.push(r.clone());
        Ok(())
    })
    .unwrap();
    out.sort_by_key(|r| r.key());
    out
}

mod determinism {
    use super::*;

    #[test]
    fn records_are_identical_whatever_the_number_of_jobs() {
        let scenes = root().join("scenes");
        let one = prepare(&scenes, &fixture("small.rhai"), opts(1, 1, 80)).unwrap();
        let two = prepare(&scenes, &fixture("small.rhai"), opts(1, 2, 80)).unwrap();
        let a = run(&one, &HashSet::new());
        let b = run(&two, &HashSet::new());
        assert_eq!(a.len(), 2 * 2, "2 baselines x (1 big + 1 small)");
        assert!(a.iter().all(|r| r.error.is_none()), "{a:?}");
        assert_eq!(a, b);
        // And it is a real run: the agent moved.
        assert!(a.iter().any(|r| r.path_length > 1.0), "{a:?}");
    }
}

mod resume {
    use super::*;

    #[test]
    fn an_interrupted_run_continues_without_redoing_or_losing_episodes() {
        let scenes = root().join("scenes");
        let dir = std::env::temp_dir().join(format!("navlab-resume-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        // First run: 1 episode per group, written through the log.
        let prep1 = prepare(&scenes, &fixture("small.rhai"), opts(1, 2, 60)).unwrap();
        let (mut log, prev) = RecordLog::open(&dir, false).unwrap();
        assert!(prev.is_empty());
        prep1
            .run_all(&HashSet::new(), |r| Ok(log.append(r)?))
            .unwrap();
        drop(log);
        // Simulate a kill in the middle of writing a line.
        let path = dir.join("episodes.jsonl");
        let mut text = std::fs::read_to_string(&path).unwrap();
        text.push_str("{\"baseline\":\"nslam\",\"epis");
        std::fs::write(&path, text).unwrap();
        // Without --resume the finished results are protected.
        assert!(RecordLog::open(&dir, false).is_err());
        // Resume with 2 per group: only the new episodes run.
        let prep2 = prepare(&scenes, &fixture("small.rhai"), opts(2, 2, 60)).unwrap();
        let (mut log, prev) = RecordLog::open(&dir, true).unwrap();
        assert_eq!(prev.len(), 4);
        let done: HashSet<_> = prev.iter().map(|r| r.key()).collect();
        let mut fresh = 0;
        prep2
            .run_all(&done, |r| {
                assert!(!done.contains(&r.key()), "redid {:?}", r.key());
                fresh += 1;
                Ok(log.append(r)?)
            })
            .unwrap();
        assert_eq!(fresh, 4);
        drop(log);
        let (_, all) = RecordLog::open(&dir, true).unwrap();
        let keys: HashSet<_> = all.iter().map(|r| r.key()).collect();
        assert_eq!((all.len(), keys.len()), (8, 8));
        // The resumed records equal those of an uninterrupted run.
        let mut all = all;
        all.sort_by_key(|r| r.key());
        assert_eq!(all, run(&prep2, &HashSet::new()));
        let _ = std::fs::remove_dir_all(&dir);
    }
}

mod bad_experiments {
    use super::*;

    fn error_of(name: &str) -> String {
        match prepare(&root().join("scenes"), &fixture(name), opts(1, 1, 10)) {
            Ok(_) => panic!("{name} was accepted"),
            Err(e) => format!("{e:#}"),
        }
    }

    #[test]
    fn unknown_plugin_and_wrong_parameter_type_are_reported_together() {
        let e = error_of("missing_plugin.rhai");
        assert!(e.contains("missing_plugin.rhai"), "{e}");
        assert!(
            e.contains("no mapper named `semantic_maper`") && e.contains("semantic_mapper"),
            "{e}"
        );
        assert!(
            e.contains("obstacle_dilation") && e.contains("integer"),
            "{e}"
        );
    }

    #[test]
    fn missing_goal_script_names_the_field_and_the_known_ones() {
        let e = error_of("missing_script.rhai");
        assert!(
            e.contains("baselines[0].goal_policy") && e.contains("does_not_exist.rhai"),
            "{e}"
        );
        assert!(e.contains("detected_or_frontier"), "{e}");
    }

    #[test]
    fn a_goal_script_without_decide_is_rejected() {
        let e = error_of("no_decide.rhai");
        assert!(
            e.contains("no_decide.rhai") && e.contains("fn decide(state)"),
            "{e}"
        );
    }

    #[test]
    fn an_unknown_field_is_named() {
        let e = error_of("bad_field.rhai");
        assert!(
            e.contains("bad_field.rhai") && e.contains("unknown field `baselines[0].decide_evry`"),
            "{e}"
        );
    }
}

mod script_failures {
    use super::*;

    #[test]
    fn a_runaway_or_failing_script_ends_only_its_episode() {
        let prep = prepare(
            &root().join("scenes"),
            &fixture("faulty_scripts.rhai"),
            opts(1, 2, 40),
        )
        .unwrap();
        let recs = run(&prep, &HashSet::new());
        assert_eq!(recs.len(), 3 * 2);
        for r in &recs {
            match r.baseline.as_str() {
                "good" => assert!(r.error.is_none(), "{r:?}"),
                "endless" => {
                    let err = r.error.as_ref().unwrap();
                    assert_eq!(err.kind, ErrorKind::Script);
                    let e = &err.message;
                    assert!(
                        e.contains("endless.rhai") && e.contains("too many operations"),
                        "{e}"
                    );
                    assert!(!r.success);
                }
                "bad class" => {
                    let err = r.error.as_ref().unwrap();
                    assert_eq!(err.kind, ErrorKind::Script);
                    let e = &err.message;
                    assert!(e.contains("bad_class.rhai:4:"), "{e}");
                    assert!(e.contains("unknown class `unicorn`"), "{e}");
                }
                other => panic!("unexpected baseline {other}"),
            }
        }
    }
}

mod shipped_policies {
    use super::*;

    /// On a detector-only map (0/1 channels, no beliefs) the contextual policy has
    /// no region between its threshold and "seen", so it must drive exactly like
    /// detected_or_frontier: same records, episode by episode.
    #[test]
    fn contextual_policy_equals_detected_or_frontier_on_a_binary_map() {
        let dir = std::env::temp_dir().join(format!("navlab_pol_{}", std::process::id()));
        std::fs::create_dir_all(dir.join("goal_policies")).unwrap();
        std::fs::create_dir_all(dir.join("experiments")).unwrap();
        for p in ["contextual", "detected_or_frontier"] {
            std::fs::copy(
                root().join(format!("scripts/goal_policies/{p}.rhai")),
                dir.join(format!("goal_policies/{p}.rhai")),
            )
            .unwrap();
        }
        let exp = dir.join("experiments/cmp.rhai");
        std::fs::write(
            &exp,
            r#"let m = #{ mapper: "semantic_mapper", exploration: "frontier", planner: "fmm_planner" };
               #{ episodes: "train", seed: 5, baselines: [
                   m + #{ name: "a", goal_policy: "detected_or_frontier" },
                   m + #{ name: "b", goal_policy: "contextual" } ] }"#,
        )
        .unwrap();
        let prep = prepare(&root().join("scenes"), &exp, opts(2, 2, 150)).unwrap();
        let recs = run(&prep, &HashSet::new());
        std::fs::remove_dir_all(&dir).ok();
        let (a, b): (Vec<_>, Vec<_>) = recs.into_iter().partition(|r| r.baseline == "a");
        assert_eq!(a.len(), 4);
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x.episode, y.episode);
            assert_eq!(
                (x.success, x.steps, x.path_length, x.error.as_ref()),
                (y.success, y.steps, y.path_length, y.error.as_ref()),
                "{}",
                x.episode
            );
        }
    }
}
