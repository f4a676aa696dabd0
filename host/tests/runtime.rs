//! End-to-end tests of the runtime: real plugins (loaded from the build folder),
//! real houses and episode sets, real scripts.
//!
//! * determinism — records do not depend on `--jobs` (issue 3, item 13);
//! * resume — an interrupted run continues without redoing or losing episodes;
//! * bad experiments — every failure a clear message naming the file and field;
//! * script failures — end their episode as errored, and the run goes on;
//! * run command — `navlab run`'s own path: the output folder's lock, the run's
//!   identity on `--resume`, damaged record files, errored episodes, bad counts;
//! * episode command — `navlab episode` on an errored episode.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use navlab::eval::{EpisodeRecord, ErrorKind, RecordLog};
use navlab::runtime::run::{prepare, Prepared, RunOptions};
use navlab::sim::agent::AgentConfig;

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
        agent: AgentConfig {
            max_steps,
            ..AgentConfig::default()
        },
        ..RunOptions::default()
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
        // Far more jobs than tasks or cores: bounded, and the records do not change.
        let many = prepare(&scenes, &fixture("small.rhai"), opts(1, 100_000, 80)).unwrap();
        assert_eq!(
            many.workers(4).threads,
            4.min(2 * navlab::runtime::run::available_cores())
        );
        let a = run(&one, &HashSet::new());
        let b = run(&two, &HashSet::new());
        assert_eq!(a.len(), 2 * 2, "2 baselines x (1 big + 1 small)");
        assert!(a.iter().all(|r| r.error.is_none()), "{a:?}");
        assert_eq!(a, b);
        assert_eq!(a, run(&many, &HashSet::new()));
        // And it is a real run: the agent moved.
        assert!(a.iter().any(|r| r.path_length > 1.0), "{a:?}");
    }
}

mod colour {
    use super::*;
    use navlab::runtime::stages::StageTimes;

    /// The semantic mapper reads no colour image, so its episodes render none;
    /// rendering it anyway changes no record (the same episodes, the same
    /// components told that their mapper reads colour).
    #[test]
    fn episodes_without_the_colour_image_are_the_episodes_with_it() {
        let scenes = root().join("scenes");
        let prep = prepare(&scenes, &fixture("small.rhai"), opts(1, 1, 80)).unwrap();
        let mut stages = StageTimes::default();
        let mut runs = 0;
        for b in 0..prep.exp.baselines.len() {
            let mut comps = None;
            for e in &prep.episodes {
                let without = prep.run_one_timed(b, e, &mut comps, &mut stages);
                let c = comps.as_mut().expect("the components are built");
                assert!(!c.reads_rgb, "the semantic mapper reads no colour");
                c.reads_rgb = true;
                let with = prep.run_one_timed(b, e, &mut comps, &mut stages);
                comps.as_mut().unwrap().reads_rgb = false;
                assert!(without.error.is_none(), "{without:?}");
                assert_eq!(without, with);
                runs += 1;
            }
        }
        assert_eq!(runs, 4, "2 baselines x (1 big + 1 small)");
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

mod sink_errors {
    use super::*;

    /// A record log that fails (a full disk, say) ends the run with its error
    /// instead of running every remaining episode for nothing.
    #[test]
    fn a_record_that_cannot_be_kept_stops_the_run() {
        let scenes = root().join("scenes");
        let prep = prepare(&scenes, &fixture("small.rhai"), opts(2, 1, 40)).unwrap();
        assert_eq!(prep.tasks().len(), 8);
        let mut calls = 0;
        let err = prep
            .run_all(&HashSet::new(), |_| {
                calls += 1;
                anyhow::bail!("disk full")
            })
            .unwrap_err();
        // One worker: the first task's record failed, the other seven never ran.
        assert_eq!(format!("{err:#}"), "7 of 8 tasks were not run: disk full");
        assert_eq!(calls, 1);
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

/// `navlab run` and `navlab episode` through their own code (and binary): the lock,
/// the identity check, the record file's damage rules, the exit status.
mod run_command {
    use super::*;
    use std::process::Command;
    use std::sync::OnceLock;

    use navlab::commands::run::{run_with, ErroredEpisodes, RunArgs};
    use navlab::eval::lock::OutDirLock;

    fn scratch(name: &str) -> PathBuf {
        let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
            .join("runtime")
            .join(name);
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn args(experiment: &Path, out: &Path, resume: bool) -> RunArgs {
        RunArgs {
            experiment: experiment.to_path_buf(),
            episodes: None,
            out: out.to_path_buf(),
            jobs: None,
            seed: None,
            resume,
            allow_errors: false,
            bootstrap: 200,
            shard: None,
            no_report: true,
        }
    }

    fn short(episodes: usize, seed: Option<u64>) -> RunOptions {
        RunOptions {
            seed,
            ..opts(episodes, 2, 30)
        }
    }

    /// A copy of the shipped `small.rhai` fixture in a scripts folder of its own,
    /// so that a test can edit it.
    fn own_scripts(name: &str) -> PathBuf {
        let d = scratch(name);
        std::fs::create_dir_all(d.join("experiments")).unwrap();
        std::fs::create_dir_all(d.join("goal_policies")).unwrap();
        std::fs::copy(
            root().join("tests/fixtures/scripts/goal_policies/detected_or_frontier.rhai"),
            d.join("goal_policies/detected_or_frontier.rhai"),
        )
        .unwrap();
        let exp = d.join("experiments/small.rhai");
        std::fs::copy(fixture("small.rhai"), &exp).unwrap();
        exp
    }

    /// One finished `small.rhai` run (1 episode per group), made once; each test
    /// works on its own copy of the folder.
    fn finished_run(name: &str) -> (PathBuf, PathBuf) {
        static DONE: OnceLock<(PathBuf, PathBuf)> = OnceLock::new();
        let (exp, out) = DONE.get_or_init(|| {
            let exp = own_scripts("finished_scripts");
            let out = scratch("finished_out");
            run_with(
                &root().join("scenes"),
                &args(&exp, &out, false),
                short(1, None),
            )
            .unwrap();
            (exp, out)
        });
        let copy = scratch(name);
        for f in ["episodes.jsonl", "identity.toml", "run.toml"] {
            std::fs::copy(out.join(f), copy.join(f)).unwrap();
        }
        (exp.clone(), copy)
    }

    fn snapshot(out: &Path) -> (Vec<u8>, Vec<u8>) {
        (
            std::fs::read(out.join("episodes.jsonl")).unwrap(),
            std::fs::read(out.join("identity.toml")).unwrap(),
        )
    }

    fn err_text(r: anyhow::Result<()>) -> String {
        match r {
            Ok(()) => panic!("accepted"),
            Err(e) => format!("{e:#}"),
        }
    }

    #[test]
    fn resume_refuses_a_different_seed_naming_both_values() {
        let (exp, out) = finished_run("other_seed");
        let before = snapshot(&out);
        let e = err_text(run_with(
            &root().join("scenes"),
            &args(&exp, &out, true),
            short(1, Some(5)),
        ));
        assert!(
            e.contains("cannot resume in") && e.contains("different run"),
            "{e}"
        );
        assert!(e.contains("seed: `3` vs `5`"), "{e}");
        // Nothing mixed in, nothing overwritten.
        assert_eq!(snapshot(&out), before);
    }

    #[test]
    fn resume_refuses_a_changed_parameter_naming_the_baseline_and_field() {
        let (exp, out) = finished_run("changed_param");
        let before = snapshot(&out);
        let original = std::fs::read_to_string(&exp).unwrap();
        // A copy with one parameter changed, beside the original.
        let changed = exp.with_file_name("small_changed.rhai");
        let text = original.replace(
            r#"nslam + #{ name: "nslam" }"#,
            r#"nslam + #{ name: "nslam", decide_every: 10 }"#,
        );
        assert_ne!(text, original);
        std::fs::write(&changed, text).unwrap();
        let e = err_text(run_with(
            &root().join("scenes"),
            &args(&changed, &out, true),
            short(1, None),
        ));
        assert!(e.contains("experiment script"), "{e}");
        assert!(
            e.contains("baseline `nslam` decide_every: `25` vs `10`"),
            "{e}"
        );
        assert_eq!(snapshot(&out), before);
    }

    #[test]
    fn resume_refuses_a_different_experiment_in_the_same_out() {
        let (_, out) = finished_run("other_experiment");
        let before = snapshot(&out);
        let e = err_text(run_with(
            &root().join("scenes"),
            &args(&fixture("faulty_scripts.rhai"), &out, true),
            short(1, None),
        ));
        assert!(e.contains("experiment script"), "{e}");
        assert!(
            e.contains("baselines: `nslam, random` vs `good, endless, bad class`"),
            "{e}"
        );
        assert_eq!(snapshot(&out), before);
    }

    #[test]
    fn resume_of_the_same_run_may_extend_it_to_more_episodes() {
        let (exp, out) = finished_run("more_episodes");
        let (_, identity) = snapshot(&out);
        run_with(
            &root().join("scenes"),
            &args(&exp, &out, true),
            short(2, None),
        )
        .unwrap();
        let (all, recovery) = navlab::eval::read_records(&out.join("episodes.jsonl")).unwrap();
        assert!(recovery.is_clean(), "{recovery}");
        assert_eq!(all.len(), 2 * 4);
        assert_eq!(snapshot(&out).1, identity);
    }

    #[test]
    fn resume_refuses_records_without_an_identity() {
        let (exp, out) = finished_run("no_identity");
        std::fs::remove_file(out.join("identity.toml")).unwrap();
        let records = std::fs::read(out.join("episodes.jsonl")).unwrap();
        let e = err_text(run_with(
            &root().join("scenes"),
            &args(&exp, &out, true),
            short(1, None),
        ));
        assert!(
            e.contains("4 episode record(s) but no identity.toml"),
            "{e}"
        );
        assert_eq!(std::fs::read(out.join("episodes.jsonl")).unwrap(), records);
    }

    #[test]
    fn a_complete_garbage_line_stops_the_resume_until_it_is_removed() {
        let (exp, out) = finished_run("garbage_line");
        let path = out.join("episodes.jsonl");
        let good = std::fs::read_to_string(&path).unwrap();
        std::fs::write(&path, format!("{good}not a record\n")).unwrap();
        let e = err_text(run_with(
            &root().join("scenes"),
            &args(&exp, &out, true),
            short(1, None),
        ));
        assert!(e.contains("episodes.jsonl:5:"), "{e}");
        assert!(e.contains("fix or delete that line"), "{e}");
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            format!("{good}not a record\n")
        );
        // Removed by the user: the run resumes, with nothing left to do.
        std::fs::write(&path, &good).unwrap();
        run_with(
            &root().join("scenes"),
            &args(&exp, &out, true),
            short(1, None),
        )
        .unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), good);
    }

    #[test]
    fn a_run_with_errored_episodes_exits_non_zero_after_writing_everything() {
        let out = scratch("errored");
        let exp = fixture("faulty_scripts.rhai");
        let e = run_with(
            &root().join("scenes"),
            &args(&exp, &out, false),
            short(1, None),
        )
        .expect_err("errored episodes must fail the run");
        let errored = e
            .downcast_ref::<ErroredEpisodes>()
            .expect("an ErroredEpisodes");
        assert_eq!(
            errored.errored,
            [
                ("endless".to_string(), 2, 2),
                ("bad class".to_string(), 2, 2)
            ]
        );
        let msg = e.to_string();
        assert!(
            msg.contains("4 episode(s) errored: `endless` 2 of 2, `bad class` 2 of 2")
                && msg.contains("--allow-errors"),
            "{msg}"
        );
        // Every finished result was written before the failure.
        let (recs, _) = navlab::eval::read_records(&out.join("episodes.jsonl")).unwrap();
        assert_eq!(recs.len(), 6);
        let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
        assert!(
            md.contains("Errored episodes") && md.contains("endless 2 of 2"),
            "{md}"
        );
        assert!(out.join("summary.csv").is_file());
        // --allow-errors: the same run is a success.
        let mut a = args(&exp, &out, true);
        a.allow_errors = true;
        run_with(&root().join("scenes"), &a, short(1, None)).unwrap();
    }

    /// The real plugins, copied from `target/<profile>/deps` (where `cargo test`
    /// builds them) into a folder of their own: the binary's own folder holds
    /// them only after a `cargo build`, which a fresh clone's `cargo test` never ran.
    fn plugin_folder() -> &'static Path {
        static DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
        DIR.get_or_init(|| {
            let exe = std::env::current_exe().unwrap();
            let deps = exe.parent().unwrap();
            let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("runtime_plugins");
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir_all(&dir).unwrap();
            for name in ["semantic_mapper", "frontier", "fmm_planner", "random_walk"] {
                let file = format!(
                    "{}{name}{}",
                    std::env::consts::DLL_PREFIX,
                    std::env::consts::DLL_SUFFIX
                );
                std::fs::copy(deps.join(&file), dir.join(&file))
                    .unwrap_or_else(|e| panic!("{file} in {}: {e}", deps.display()));
            }
            dir
        })
    }

    fn navlab() -> Command {
        let mut c = Command::new(env!("CARGO_BIN_EXE_navlab"));
        c.current_dir(root())
            .env("NAVLAB_PLUGIN_PATH", plugin_folder());
        c
    }

    #[test]
    fn a_second_run_on_one_out_folder_is_refused_naming_the_holder() {
        let out = scratch("locked");
        let _held = OutDirLock::acquire(&out, "navlab run first.rhai").unwrap();
        let o = navlab()
            .args([
                "run",
                "tests/fixtures/scripts/experiments/small.rhai",
                "--episodes",
                "1",
            ])
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{stderr}");
        assert!(
            stderr.contains("is in use by another navlab process")
                && stderr.contains(&format!("pid {}", std::process::id()))
                && stderr.contains("navlab run first.rhai"),
            "{stderr}"
        );
        // It wrote nothing.
        assert!(!out.join("episodes.jsonl").exists());
        assert!(!out.join("identity.toml").exists());
    }

    #[test]
    fn zero_jobs_or_episodes_are_refused_before_anything_is_written() {
        for (flag, needle) in [
            ("--jobs", "--jobs 0: a run needs"),
            ("--episodes", "--episodes 0: a run needs"),
        ] {
            let out = scratch(&format!("zero{flag}"));
            let o = navlab()
                .args([
                    "run",
                    "tests/fixtures/scripts/experiments/small.rhai",
                    flag,
                    "0",
                ])
                .arg("--out")
                .arg(out.join("run"))
                .output()
                .unwrap();
            let stderr = String::from_utf8_lossy(&o.stderr);
            assert!(!o.status.success(), "{stderr}");
            assert!(stderr.contains(needle), "{stderr}");
            assert!(
                !out.join("run").exists(),
                "{flag} 0 created the output folder"
            );
        }
    }

    #[test]
    fn navlab_episode_warns_about_plugins_and_writes_no_map_png_for_an_errored_episode() {
        let out = scratch("episode_errored");
        let missing = out.join("no_such_plugins");
        // A picture from an earlier call must not pass for this episode's.
        std::fs::write(out.join("map.png"), "stale").unwrap();
        let o = navlab()
            .arg("--plugin-dir")
            .arg(&missing)
            .args([
                "episode",
                "tests/fixtures/scripts/experiments/faulty_scripts.rhai",
                "--baseline",
                "bad class",
                "--episode",
                "train_00_big_000",
            ])
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&o.stdout);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{stderr}");
        assert!(
            stderr.contains(&format!("warning: plugin folder {}", missing.display()))
                && stderr.contains("does not exist"),
            "{stderr}"
        );
        assert!(stdout.contains("unknown class `unicorn`"), "{stdout}");
        assert!(
            stdout.contains("wrote record.json, decisions.txt to") && stdout.contains("no map.png"),
            "{stdout}"
        );
        assert!(!stdout.contains("wrote map.png"), "{stdout}");
        assert!(!out.join("map.png").exists());
        assert!(out.join("record.json").is_file());
    }

    #[test]
    fn navlab_episode_writes_the_map_the_decisions_in_words_and_a_gif_replay() {
        use image::AnimationDecoder;
        let out = scratch("episode_gif");
        let o = navlab()
            .args([
                "episode",
                "tests/fixtures/scripts/experiments/small.rhai",
                "--baseline",
                "nslam",
                "--episode",
                "train_00_small_000",
                "--gif",
            ])
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&o.stdout);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{stderr}");
        assert!(
            stdout.contains("wrote map.png, record.json, decisions.txt, episode.gif to"),
            "{stdout}"
        );
        let rec: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("record.json")).unwrap())
                .unwrap();
        // decisions.txt: one line a decision in words, the outcome last.
        let log = std::fs::read_to_string(out.join("decisions.txt")).unwrap();
        let lines: Vec<&str> = log.lines().collect();
        assert!(lines.len() >= 2, "{log}");
        assert!(lines.iter().all(|l| l.starts_with("step ")), "{log}");
        assert!(!log.contains("Some(") && !log.contains('['), "{log}");
        assert!(
            log.contains("explore the frontier at (") && log.contains(" m away"),
            "{log}"
        );
        let last = lines.last().unwrap();
        let outcome = rec["outcome"].as_str().unwrap();
        let steps = rec["steps"].as_u64().unwrap();
        assert!(
            last.starts_with(&format!(
                "step {steps:>3}: end: {}",
                outcome.replace('_', " ")
            )),
            "{last} for {outcome}"
        );
        // map.png: the picture with its legend to the right.
        let map = image::open(out.join("map.png")).unwrap().to_rgb8();
        assert!(map.width() > 236 && map.height() > 100);
        // episode.gif: evenly spaced frames of one size, a few MB at most.
        let bytes = std::fs::metadata(out.join("episode.gif")).unwrap().len();
        assert!(bytes < 5_000_000, "{bytes} bytes");
        let f = std::fs::File::open(out.join("episode.gif")).unwrap();
        let frames = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(f))
            .unwrap()
            .into_frames()
            .collect_frames()
            .unwrap();
        assert!(frames.len() >= 10 && frames.len() <= 61, "{}", frames.len());
        let size = frames[0].buffer().dimensions();
        assert!(frames.iter().all(|f| f.buffer().dimensions() == size));
        // The agent's view, 2× the 160×120 camera, left of the map.
        assert!(size.0 > 320 && size.1 >= 240, "{size:?}");
    }
}
