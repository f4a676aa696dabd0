//! Whole-episode throughput on one thread: steps per second per core of complete
//! episodes through the real runtime (`runtime::run::prepare` + `Prepared::run_one`:
//! components built from the plugin libraries, rendering, detector, mapper,
//! exploration, goal script, planner, metrics), one episode after another on the
//! calling thread.
//!
//! Cases:
//! * "nearest frontier" of `scripts/experiments/exploration.rhai` (Neural SLAM + FBE
//!   on the *training* houses);
//! * "Random" and "Neural SLAM + FBE" of `scripts/experiments/baselines.rhai` (test
//!   houses), for comparison;
//! * "Contextual + FBE" of `scripts/experiments/table1.rhai` (test houses; the
//!   shipped ONNX model through ONNX Runtime, one intra-op thread). Since `1bc54b2`
//!   that row uses the verified stop rule and `retry_after` 30; the figures in
//!   BENCHMARKS.md up to 2026-12-17 are of its earlier settings (the paper's rule,
//!   no retry).
//!
//! Each case runs [`PER_GROUP`] episodes per goal group (big, small), round-robin
//! over the houses; one warm-up episode, then [`ROUNDS`] timed passes over all of
//! them, the components kept from episode to episode as a run's worker keeps
//! them. Reported: total steps / wall time per pass, median and range over
//! passes; then the split of a step by stage over all passes (`runtime::stages`):
//! ms per step, share, and ms per call of each stage.
//!
//! Not a criterion bench (one sample is tens of seconds). Build the plugin libraries
//! first (`cargo build --release`), then `cargo bench -p navlab --bench episodes
//! --no-run` and run the printed executable with `--bench`. Without `--bench` (as
//! under `cargo test --benches`) it runs one short episode per case as a smoke test.

use std::path::{Path, PathBuf};
use std::time::Instant;

use navlab::runtime::run::{prepare, RunOptions};
use navlab::runtime::stages::{Stage, StageTimes};
use navlab::sim::agent::AgentConfig;

const PER_GROUP: usize = 12;
const ROUNDS: usize = 3;

fn main() {
    let full = std::env::args().any(|a| a == "--bench");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    // target/release/, where `cargo build --release` puts the plugin libraries; the
    // bench itself runs from target/release/deps/.
    let libs: PathBuf = std::env::current_exe()
        .ok()
        .and_then(|e| e.parent()?.parent().map(Path::to_path_buf))
        .expect("target folder");
    let cases = [
        ("exploration.rhai", "nearest frontier"),
        ("baselines.rhai", "Random"),
        ("baselines.rhai", "Neural SLAM + FBE"),
        ("table1.rhai", "Contextual + FBE"),
    ];
    // Optional filter: `episodes-<hash> --bench <substring>` runs only the cases
    // whose "script / baseline" contains one of the given substrings.
    let filters: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    for (script, baseline) in cases {
        let id = format!("{script} / {baseline}");
        if !filters.is_empty() && !filters.iter().any(|f| id.contains(f.as_str())) {
            continue;
        }
        let mut agent = AgentConfig::default();
        if !full {
            agent.max_steps = 20;
        }
        let opts = RunOptions {
            episodes_per_group: Some(if full { PER_GROUP } else { 1 }),
            plugin_dirs: vec![libs.clone()],
            agent,
            ..RunOptions::default()
        };
        let t = Instant::now();
        let prep = prepare(
            &root.join("scenes"),
            &root.join("scripts/experiments").join(script),
            opts,
        )
        .unwrap_or_else(|e| panic!("{script}: {e:#} (run `cargo build --release` first)"));
        let prepare_s = t.elapsed().as_secs_f64();
        let b = prep
            .exp
            .baselines
            .iter()
            .position(|b| b.name == baseline)
            .unwrap_or_else(|| panic!("{script}: no baseline `{baseline}`"));
        // Each pass also adds up where the time goes (`runtime::stages`: a clock
        // read between stages, ~20 ns each, against steps of milliseconds).
        // The components are kept from episode to episode, as a run's worker keeps
        // them (reset per episode), so map-sized buffers are not allocated anew.
        let mut split = StageTimes::default();
        let mut comps = None;
        let mut run_pass = || {
            let t = Instant::now();
            let (mut steps, mut errors, mut success) = (0u64, 0usize, 0usize);
            for e in &prep.episodes {
                let r = prep.run_one_timed(b, e, &mut comps, &mut split);
                steps += r.steps as u64;
                errors += r.error.is_some() as usize;
                success += r.success as usize;
            }
            (steps, t.elapsed().as_secs_f64(), errors, success)
        };
        if !full {
            let (steps, _, errors, _) = run_pass();
            assert_eq!(errors, 0, "{script} / {baseline}: episodes errored");
            println!("{script} / {baseline}: smoke test, {steps} steps, ok");
            continue;
        }
        // Warm-up: caches, page faults, the first library calls.
        let warm = prep.run_one(b, &prep.episodes[0], None);
        assert!(warm.error.is_none(), "warm-up errored: {:?}", warm.error);
        let mut rates = Vec::new();
        let mut last = (0, 0.0, 0, 0);
        for _ in 0..ROUNDS {
            last = run_pass();
            rates.push(last.0 as f64 / last.1);
        }
        let (steps, secs, errors, success) = last;
        rates.sort_by(f64::total_cmp);
        println!(
            "{script} / {baseline} ({} set): {} episodes, {steps} steps, {secs:.2} s per pass; \
             {:.0} steps/s per core (median of {ROUNDS} passes, range {:.0}..{:.0}); \
             {:.1} ms per step; {success} successes, {errors} errors; prepare {prepare_s:.1} s",
            prep.exp.episodes,
            prep.episodes.len(),
            rates[ROUNDS / 2],
            rates[0],
            rates[ROUNDS - 1],
            1e3 / rates[ROUNDS / 2],
        );
        // The split over all passes (the warm-up excluded), ms per step.
        let per_step = |s: f64| 1e3 * s / split.steps.max(1) as f64;
        let total = split.total();
        for st in Stage::ALL {
            let v = split.get(st);
            let per_call = if st == Stage::Host {
                String::new()
            } else {
                format!(
                    "  {:>7.3} ms per call ({} calls)",
                    split.ms_per_call(st),
                    split.calls[st as usize]
                )
            };
            println!(
                "    {:<30} {:>7.3} ms per step  {:>5.1} %{per_call}",
                st.name(),
                per_step(v),
                100.0 * v / total
            );
        }
        println!(
            "    {:<30} {:>7.3} ms per step  ({} episodes)",
            "sum",
            per_step(total),
            split.episodes
        );
    }
}
