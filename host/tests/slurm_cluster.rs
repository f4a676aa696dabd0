//! `navlab slurm` on a real Slurm: a single-node cluster on 127.0.0.1 started by
//! `scripts/slurm/local_cluster.sh`, a 4-shard array of a small experiment and its
//! merge job submitted with `--submit`, and the merged output compared byte for
//! byte with a local run of the same experiment.
//!
//! With `CI=true` a cluster that cannot be started fails the test; elsewhere (no
//! root, no Slurm packages) the test says why and passes without running.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

mod common;
use common::{plugins, root};

fn navlab() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_navlab"));
    c.arg("--scenes").arg(root().join("scenes"));
    // Written into the sbatch scripts too, as an absolute path.
    c.arg("--plugin-dir").arg(plugins());
    c
}

fn run_ok(c: &mut Command) -> String {
    let o = c.output().expect("start the command");
    assert!(
        o.status.success(),
        "{c:?} failed ({}):\n{}\n{}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Stops the cluster however the test ends.
struct Cluster {
    dir: PathBuf,
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new("bash")
            .arg(root().join("scripts/slurm/local_cluster.sh"))
            .arg("stop")
            .arg(&self.dir)
            .status();
    }
}

/// The job's state from `scontrol` (finished jobs stay listed for MinJobAge,
/// an hour in the local cluster's configuration).
fn job_state(conf: &Path, id: &str) -> String {
    let o = Command::new("scontrol")
        .env("SLURM_CONF", conf)
        .args(["show", "job", id])
        .output()
        .expect("scontrol");
    let text = String::from_utf8_lossy(&o.stdout);
    text.split_whitespace()
        .find_map(|w| w.strip_prefix("JobState="))
        .unwrap_or("UNKNOWN")
        .to_string()
}

#[test]
fn a_four_shard_array_and_its_merge_equal_a_local_run() {
    let tmp = std::env::temp_dir().join(format!("navlab_slurm_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).unwrap();
    let cluster_dir = tmp.join("cluster");
    let start = Command::new("bash")
        .arg(root().join("scripts/slurm/local_cluster.sh"))
        .arg("start")
        .arg(&cluster_dir)
        .output()
        .expect("run local_cluster.sh");
    let _cluster = Cluster {
        dir: cluster_dir.clone(),
    };
    if !start.status.success() {
        let why = format!(
            "the local Slurm cluster did not start:\n{}{}",
            String::from_utf8_lossy(&start.stdout),
            String::from_utf8_lossy(&start.stderr)
        );
        if std::env::var("CI").is_ok_and(|v| v == "true") {
            panic!("{why}");
        }
        eprintln!("skipped (not in CI): {why}");
        return;
    }
    let conf = cluster_dir.join("slurm.conf");
    let exp = root().join("tests/fixtures/scripts/experiments/small.rhai");
    let out = tmp.join("sharded");
    let printed = run_ok(
        navlab()
            .env("SLURM_CONF", &conf)
            .arg("slurm")
            .arg(&exp)
            .args(["--shards", "4", "--episodes", "2", "--submit", "--out"])
            .arg(&out),
    );
    // "array job <id>, merge job <id>"
    let ids: Vec<&str> = printed
        .split(|c: char| !c.is_ascii_digit())
        .filter(|s| !s.is_empty())
        .collect();
    assert_eq!(ids.len(), 2, "job ids in {printed:?}");
    let merge_id = ids[1];
    let deadline = Instant::now() + Duration::from_secs(600);
    let mut unknown = 0;
    loop {
        let state = job_state(&conf, merge_id);
        match state.as_str() {
            "COMPLETED" => break,
            "PENDING" | "RUNNING" | "CONFIGURING" | "COMPLETING" => {}
            // A moment when scontrol cannot answer is not an ending.
            "UNKNOWN" if unknown < 10 => unknown += 1,
            other => panic!(
                "merge job {merge_id} ended {other}; logs in {}",
                out.join("slurm").display()
            ),
        }
        assert!(
            Instant::now() < deadline,
            "merge job still {state} after 10 min"
        );
        std::thread::sleep(Duration::from_millis(500));
    }

    let local = tmp.join("local");
    run_ok(
        navlab()
            .arg("run")
            .arg(&exp)
            .args(["--episodes", "2", "--jobs", "2", "--out"])
            .arg(&local),
    );
    for f in ["episodes.jsonl", "summary.csv", "run.toml"] {
        let (a, b) = (
            std::fs::read(local.join(f)).unwrap(),
            std::fs::read(out.join(f)).unwrap(),
        );
        assert!(!a.is_empty(), "{f} is empty");
        assert!(
            a == b,
            "{f} of the merged Slurm run differs from the local run's"
        );
    }
    let status = run_ok(navlab().args(["slurm", "status"]).arg(&out));
    assert!(
        status.contains("4 done, 0 running, 0 stopped, 0 not started; merged"),
        "{status}"
    );
    drop(_cluster);
    let _ = std::fs::remove_dir_all(&tmp);
}
