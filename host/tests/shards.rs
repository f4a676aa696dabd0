//! `navlab run --shard I/N` and `navlab merge`, through the binary: the shards of
//! a run partition its pairs, their merge is byte-identical to the single run,
//! and a merge of shards that do not belong together is refused naming why.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

mod common;
use common::{plugins, root};

fn small() -> PathBuf {
    root().join("tests/fixtures/scripts/experiments/small.rhai")
}

fn navlab(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_navlab"))
        .arg("--scenes")
        .arg(root().join("scenes"))
        .arg("--plugin-dir")
        .arg(plugins())
        .args(args)
        .output()
        .expect("start navlab")
}

fn ok(args: &[&str]) -> String {
    let o = navlab(args);
    assert!(
        o.status.success(),
        "navlab {args:?} failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn refused(args: &[&str]) -> String {
    let o = navlab(args);
    assert!(!o.status.success(), "navlab {args:?} was expected to fail");
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `navlab run small.rhai FLAGS --out OUT`, which must succeed. Without the
/// report: these tests copy run folders file by file, and re-running episodes
/// for its pictures would only slow them.
fn run_small(out: &Path, flags: &[&str]) -> String {
    let exp = small();
    let mut args = vec!["run", s(&exp), "--no-report"];
    args.extend_from_slice(flags);
    args.extend(["--out", s(out)]);
    ok(&args)
}

/// The same, which must be refused; its stderr.
fn refused_small(out: &Path, flags: &[&str]) -> String {
    let exp = small();
    let mut args = vec!["run", s(&exp)];
    args.extend_from_slice(flags);
    args.extend(["--out", s(out)]);
    refused(&args)
}

/// One single run and its three shards of `small.rhai --episodes 2` (2 baselines
/// × 4 episodes), run once for all tests of this file.
struct Runs {
    dir: PathBuf,
    single: PathBuf,
    shards: Vec<PathBuf>,
}

fn runs() -> &'static Runs {
    static RUNS: OnceLock<Runs> = OnceLock::new();
    RUNS.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("navlab_shards_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let single = dir.join("single");
        run_small(&single, &["--episodes", "2", "--jobs", "2"]);
        let shards: Vec<PathBuf> = (0..3).map(|i| dir.join(format!("shard{i}"))).collect();
        for (i, d) in shards.iter().enumerate() {
            let spec = format!("{i}/3");
            run_small(d, &["--episodes", "2", "--jobs", "1", "--shard", &spec]);
        }
        Runs {
            dir,
            single,
            shards,
        }
    })
}

fn keys(dir: &Path) -> Vec<(String, String)> {
    std::fs::read_to_string(dir.join("episodes.jsonl"))
        .unwrap()
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            (
                v["baseline"].as_str().unwrap().into(),
                v["episode"].as_str().unwrap().into(),
            )
        })
        .collect()
}

/// A copy of `from` in the test's folder, to damage.
fn copy(from: &Path, name: &str) -> PathBuf {
    let to = runs().dir.join(name);
    let _ = std::fs::remove_dir_all(&to);
    std::fs::create_dir_all(&to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
    }
    to
}

/// A copy of the shard `from` whose identity has the hash `sha256` replaced by 64
/// `digit`s: the same shard, as if a file it hashed had changed.
fn with_identity_edited(from: &Path, name: &str, sha256: &str, digit: &str) -> PathBuf {
    let to = copy(from, name);
    let identity = std::fs::read_to_string(to.join("identity.toml")).unwrap();
    assert!(identity.contains(sha256), "{sha256} not in the identity");
    std::fs::write(
        to.join("identity.toml"),
        identity.replace(sha256, &digit.repeat(64)),
    )
    .unwrap();
    to
}

fn merge(dirs: &[&Path], out: &str) -> Output {
    let out = runs().dir.join(out);
    let _ = std::fs::remove_dir_all(&out);
    let mut args = vec!["merge".to_string()];
    args.extend(dirs.iter().map(|d| s(d).to_string()));
    args.extend(["--out".into(), s(&out).into()]);
    navlab(&args.iter().map(String::as_str).collect::<Vec<_>>())
}

fn merge_refused(dirs: &[&Path]) -> String {
    let o = merge(dirs, "refused");
    assert!(!o.status.success(), "the merge was expected to be refused");
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn the_shards_partition_the_run_evenly_and_merge_to_its_bytes() {
    let r = runs();
    let whole: BTreeSet<_> = keys(&r.single).into_iter().collect();
    assert_eq!(whole.len(), 8);
    let mut union = BTreeSet::new();
    for d in &r.shards {
        let k = keys(d);
        // 8 pairs over 3 shards: 3, 3, 2, and each baseline in every shard.
        assert!(
            (2..=3).contains(&k.len()),
            "{} has {} pairs",
            d.display(),
            k.len()
        );
        let baselines: BTreeSet<_> = k.iter().map(|p| p.0.clone()).collect();
        assert_eq!(baselines.len(), 2, "{k:?}");
        for p in k {
            assert!(union.insert(p.clone()), "{p:?} in two shards");
        }
    }
    assert_eq!(union, whole);

    let dirs: Vec<&Path> = r.shards.iter().map(PathBuf::as_path).collect();
    // Any order of the folders gives the same merge.
    let reversed: Vec<&Path> = dirs.iter().rev().copied().collect();
    let o = merge(&reversed, "merged");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let merged = r.dir.join("merged");
    for f in ["episodes.jsonl", "summary.csv", "run.toml", "identity.toml"] {
        let a = std::fs::read(r.single.join(f)).unwrap();
        let b = std::fs::read(merged.join(f)).unwrap();
        assert!(a == b, "{f} of the merge differs from the single run's");
    }
    // summary.md differs only in its header (the command and time vs the shards).
    let body = |d: &Path| {
        let t = std::fs::read_to_string(d.join("summary.md")).unwrap();
        t[t.find("## Summary").unwrap()..].to_string()
    };
    assert_eq!(body(&r.single), body(&merged));
    // Merging again into the merge's folder (a requeued merge job) is allowed...
    let again = navlab(&[
        "merge",
        s(dirs[0]),
        s(dirs[1]),
        s(dirs[2]),
        "--out",
        s(&merged),
    ]);
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    // ...into a single run's folder it is not.
    let e = refused(&[
        "merge",
        s(dirs[0]),
        s(dirs[1]),
        s(dirs[2]),
        "--out",
        s(&r.single),
    ]);
    assert!(e.contains("already holds the results of a run"), "{e}");
}

#[test]
fn missing_and_repeated_shards_are_named() {
    let r = runs();
    let e = merge_refused(&[&r.shards[0], &r.shards[2]]);
    assert!(
        e.contains("2 of 3 shard folder(s) given; missing shard(s) 1/3"),
        "{e}"
    );
    let e = merge_refused(&[&r.shards[0], &r.shards[0], &r.shards[1], &r.shards[2]]);
    assert!(e.contains("are both shard 0/3"), "{e}");
    let e = merge_refused(&[&r.shards[0], &r.single]);
    assert!(e.contains("no shard.toml"), "{e}");
}

#[test]
fn shards_of_other_runs_are_refused_naming_the_part_that_differs() {
    let r = runs();
    // Another seed: a real run of shard 1/3.
    let seeded = r.dir.join("shard1_seed");
    run_small(
        &seeded,
        &["--episodes", "2", "--shard", "1/3", "--seed", "9"],
    );
    let e = merge_refused(&[&r.shards[0], &seeded, &r.shards[2]]);
    assert!(
        e.contains("shards of different runs") && e.contains("seed: `3` vs `9`"),
        "{e}"
    );

    // Another build of a plugin library, another experiment script: the hashes.
    let identity = std::fs::read_to_string(r.shards[1].join("identity.toml")).unwrap();
    let lib_hash = {
        let t: toml::Value = toml::from_str(&identity).unwrap();
        t["baselines"][0]["mapper"]["file"]["sha256"]
            .as_str()
            .unwrap()
            .to_string()
    };
    let rebuilt = with_identity_edited(&r.shards[1], "shard1_rebuilt", &lib_hash, "0");
    let e = merge_refused(&[&r.shards[0], &rebuilt, &r.shards[2]]);
    assert!(e.contains("baseline `nslam` mapper library file"), "{e}");
    // An edited experiment script (a real run of a copy with another baseline
    // name would differ in more parts; the hash alone is the point here).
    let exp_hash = {
        let t: toml::Value = toml::from_str(&identity).unwrap();
        t["experiment"]["sha256"].as_str().unwrap().to_string()
    };
    let edited = with_identity_edited(&r.shards[1], "shard1_edited", &exp_hash, "1");
    let e = merge_refused(&[&r.shards[0], &edited, &r.shards[2]]);
    assert!(
        e.contains("experiment script:") && e.contains("small.rhai"),
        "{e}"
    );

    // Another --episodes: a real run of shard 2/3 with 1 episode per group.
    let fewer = r.dir.join("shard2_fewer");
    run_small(&fewer, &["--episodes", "1", "--shard", "2/3"]);
    let e = merge_refused(&[&r.shards[0], &r.shards[1], &fewer]);
    assert!(
        e.contains("--episodes 2") && e.contains("--episodes 1"),
        "{e}"
    );

    // Another shard count.
    let halves = r.dir.join("half1");
    run_small(&halves, &["--episodes", "2", "--shard", "1/2"]);
    let e = merge_refused(&[&r.shards[0], &halves]);
    assert!(
        e.contains("is shard 0/3 but") && e.contains("is shard 1/2"),
        "{e}"
    );
    // As many shards as baselines: numbered episode-major, each shard would get one
    // baseline only; baseline-major deals both out.
    let baselines: BTreeSet<_> = keys(&halves).into_iter().map(|k| k.0).collect();
    assert_eq!(baselines.len(), 2, "{baselines:?}");
}

#[test]
fn damaged_or_incomplete_shard_logs_are_refused_and_nothing_is_written() {
    let r = runs();
    let log = |d: &Path| std::fs::read_to_string(d.join("episodes.jsonl")).unwrap();

    // An interrupted write: the last line cut in the middle.
    let cut = copy(&r.shards[2], "shard2_cut");
    let text = log(&cut);
    std::fs::write(cut.join("episodes.jsonl"), &text[..text.len() - 40]).unwrap();
    let e = merge_refused(&[&r.shards[0], &r.shards[1], &cut]);
    assert!(
        e.contains("the last line is truncated")
            && e.contains("--shard 2/3 --episodes 2 --seed 3 --resume"),
        "{e}"
    );
    assert!(!r.dir.join("refused/episodes.jsonl").exists());

    // A finished pair missing from its shard.
    let short = copy(&r.shards[2], "shard2_short");
    let lines: Vec<&str> = text.lines().collect();
    std::fs::write(
        short.join("episodes.jsonl"),
        format!("{}\n", lines[1..].join("\n")),
    )
    .unwrap();
    let e = merge_refused(&[&r.shards[0], &r.shards[1], &short]);
    assert!(
        e.contains("shard 2/3") && e.contains("1 of 2 pair(s) missing"),
        "{e}"
    );

    // A repeated line within one shard's log.
    let repeated = copy(&r.shards[2], "shard2_repeated");
    std::fs::write(
        repeated.join("episodes.jsonl"),
        format!("{text}{}\n", lines[0]),
    )
    .unwrap();
    let e = merge_refused(&[&r.shards[0], &r.shards[1], &repeated]);
    assert!(e.contains(":3: repeats baseline"), "{e}");

    // A record of a pair the shard does not own (another partition's).
    let foreign = copy(&r.shards[2], "shard2_foreign");
    let of_0 = log(&r.shards[0]);
    let other = of_0.lines().next().unwrap();
    std::fs::write(foreign.join("episodes.jsonl"), format!("{other}\n{text}")).unwrap();
    let e = merge_refused(&[&foreign, &r.shards[1], &r.shards[0]]);
    assert!(e.contains("is not one of shard 2/3's pairs"), "{e}");

    // A pair recorded by two shards.
    let twice = copy(&r.shards[1], "shard1_twice");
    let first_of_0 = log(&r.shards[0]).lines().next().unwrap().to_string();
    std::fs::write(
        twice.join("episodes.jsonl"),
        format!("{}{first_of_0}\n", log(&twice)),
    )
    .unwrap();
    let e = merge_refused(&[&r.shards[0], &twice, &r.shards[2]]);
    assert!(
        e.contains("is recorded in") && e.contains("refusing to merge a pair twice"),
        "{e}"
    );
}

#[test]
fn a_shard_folder_resumes_only_as_the_same_shard() {
    let r = runs();
    let d = copy(&r.shards[0], "shard0_resume");
    // Finished: resuming runs nothing and keeps the records.
    run_small(&d, &["--episodes", "2", "--shard", "0/3", "--resume"]);
    assert_eq!(keys(&d), keys(&r.shards[0]));
    let e = refused_small(&d, &["--episodes", "2", "--shard", "1/3", "--resume"]);
    assert!(
        e.contains("holds shard 0/3") && e.contains("this command is shard 1/3"),
        "{e}"
    );
    let e = refused_small(&d, &["--episodes", "2", "--resume"]);
    assert!(e.contains("holds shard 0/3 of a run"), "{e}");
    let e = refused_small(&d, &["--shard", "3/3"]);
    assert!(e.contains("shard 3 of 3 does not exist"), "{e}");
    let e = refused_small(&d, &["--shard", "0/0"]);
    assert!(e.contains("at least 1 shard"), "{e}");
    // A shard cannot continue an unsharded run's records.
    let whole = copy(&r.single, "single_resume");
    let e = refused_small(&whole, &["--episodes", "2", "--shard", "0/3", "--resume"]);
    assert!(e.contains("records of a run without --shard"), "{e}");
    // A resume that selects fewer episodes keeps the others' records through the
    // rewrite of the log at the end.
    run_small(&whole, &["--episodes", "1", "--resume"]);
    assert_eq!(keys(&whole), keys(&r.single));
}

#[test]
fn an_interrupted_merge_can_be_run_again_into_its_folder() {
    let r = runs();
    let out = r.dir.join("merge_interrupted");
    let _ = std::fs::remove_dir_all(&out);
    let dirs: Vec<&str> = r.shards.iter().map(|d| s(d)).collect();
    ok(&["merge", dirs[0], dirs[1], dirs[2], "--out", s(&out)]);
    // Killed after its mark and the log, before the identity and summaries.
    for f in ["identity.toml", "summary.csv", "summary.md", "run.toml"] {
        std::fs::remove_file(out.join(f)).unwrap();
    }
    ok(&["merge", dirs[0], dirs[1], dirs[2], "--out", s(&out)]);
    let a = std::fs::read(r.single.join("summary.csv")).unwrap();
    assert!(a == std::fs::read(out.join("summary.csv")).unwrap());
    let merged = std::fs::read_to_string(out.join("merged.toml")).unwrap();
    let t: toml::Value = toml::from_str(&merged).unwrap();
    assert_eq!(t["shard"].as_array().unwrap().len(), 3, "{merged}");
}

#[test]
fn slurm_writes_its_scripts_and_says_how_to_submit_without_sbatch() {
    let r = runs();
    let out = r.dir.join("slurm");
    let exp = small();
    let o = Command::new(env!("CARGO_BIN_EXE_navlab"))
        .arg("--scenes")
        .arg(root().join("scenes"))
        .args([
            "slurm",
            s(&exp),
            "--shards",
            "4",
            "--cpus-per-task",
            "2",
            "--time",
            "1:00:00",
        ])
        .args([
            "--partition",
            "cpu",
            "--episodes",
            "2",
            "--submit",
            "--out",
            s(&out),
        ])
        // No sbatch on this PATH.
        .env("PATH", "/nonexistent")
        .output()
        .unwrap();
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("`sbatch` is not on PATH") && e.contains("submit.sh"),
        "{e}"
    );
    let array = std::fs::read_to_string(out.join("slurm/array.sbatch")).unwrap();
    for want in [
        "#SBATCH --array=0-3",
        "#SBATCH --cpus-per-task=2",
        "#SBATCH --partition=cpu",
        "#SBATCH --time=1:00:00",
        "#SBATCH --requeue",
        "--shard \"$i/4\"",
        "--jobs \"${SLURM_CPUS_PER_TASK:-1}\" --resume --episodes 2",
    ] {
        assert!(array.contains(want), "no {want:?} in:\n{array}");
    }
    let merge = std::fs::read_to_string(out.join("slurm/merge.sbatch")).unwrap();
    assert!(
        merge.contains(" merge ") && merge.contains("shards/3"),
        "{merge}"
    );
    let submit = std::fs::read_to_string(out.join("slurm/submit.sh")).unwrap();
    assert!(
        submit.contains("--dependency=afterok:") && submit.contains("--kill-on-invalid-dep=yes")
    );
    // Nothing ran yet: status says so from the folders.
    let st = ok(&["slurm", "status", s(&out)]);
    assert!(
        st.contains("shard 3/4: not started") && st.contains("not merged"),
        "{st}"
    );
    // A folder of another partition is named as such.
    std::fs::create_dir_all(out.join("shards")).unwrap();
    let slot = out.join("shards/0");
    let _ = std::fs::remove_dir_all(&slot);
    std::fs::create_dir_all(&slot).unwrap();
    for e in std::fs::read_dir(&r.shards[0]).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), slot.join(e.file_name())).unwrap();
    }
    let st = ok(&["slurm", "status", s(&out)]);
    assert!(st.contains("holds shard 0/3, not this run's shard"), "{st}");
    // This run's shard 0/4, finished, reads as done; stopped half-way, as stopped.
    let _ = std::fs::remove_dir_all(&slot);
    run_small(&slot, &["--episodes", "2", "--shard", "0/4"]);
    let st = ok(&["slurm", "status", s(&out)]);
    assert!(st.contains("shard 0/4: done, 2 pairs"), "{st}");
    let partial = slot;
    let m = std::fs::read_to_string(partial.join("shard.toml")).unwrap();
    std::fs::write(
        partial.join("shard.toml"),
        m.replace("finished = true", "finished = false"),
    )
    .unwrap();
    let st = ok(&["slurm", "status", s(&out)]);
    assert!(st.contains("shard 0/4: stopped"), "{st}");
    // A task that logged an error and never wrote its manifest failed at start.
    std::fs::write(out.join("slurm/shard-1.out"), "error: no mapper named x\n").unwrap();
    let st = ok(&["slurm", "status", s(&out)]);
    assert!(
        st.contains("shard 1/4: failed before its first episode")
            && st.contains("no mapper named x"),
        "{st}"
    );
    // Asking the same folder for another number of shards is refused.
    let e = refused(&["slurm", s(&exp), "--shards", "3", "--out", s(&out)]);
    assert!(e.contains("holds a navlab slurm run of 4 shards"), "{e}");
}
