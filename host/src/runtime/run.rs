//! A whole run: every baseline of an experiment on the same episodes, across cores,
//! with records written as they finish and an interrupted run resumable.
//!
//! Episodes are independent tasks (baseline × episode) on a rayon pool of `--jobs`
//! threads, each worker taking the next task from a shared [`Schedule`] (episode
//! order, the slowest baselines first within two episodes' reach). Each worker
//! keeps its own components per baseline and rebuilds them after an error. Every
//! record is a pure function of (scene, episode, baseline, seed), so the set of
//! records does not depend on the number of jobs or the order in which tasks
//! finish; only the order of lines in `episodes.jsonl` does.

use std::collections::{BTreeMap, BTreeSet, HashMap, HashSet};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use anyhow::{bail, Context, Result};

use super::baseline::{DetectorSpec, ExperimentSpec};
use super::episode::{self, Components, EpisodeInputs, SceneContext};
use super::schedule::Schedule;
use super::shard::Shard;
use super::stages::StageTimes;
use crate::episodes::{EpisodeSet, EpisodeSpec};
use crate::eval::EpisodeRecord;
use crate::plugins::{registry, Registry};
use crate::scene::{ClassId, Group};
use crate::script::GoalPolicy;
use crate::sim::agent::AgentConfig;
use crate::sim::camera::CameraConfig;
use crate::sim::detector::{Detector, DetectorConfig};
use crate::sim::render::Renderer;
use crate::world::SceneLibrary;

#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Episodes per goal group (big, small); all when `None`.
    pub episodes_per_group: Option<usize>,
    pub jobs: usize,
    /// Overrides the experiment's seed.
    pub seed: Option<u64>,
    pub plugin_dirs: Vec<PathBuf>,
    pub camera: CameraConfig,
    pub agent: AgentConfig,
    /// Run only this shard's pairs (see [`super::shard`]); all when `None`.
    pub shard: Option<Shard>,
    /// `--scripts` folders, searched first for goal policies
    /// ([`super::policy_path`]).
    pub script_dirs: Vec<PathBuf>,
}

/// The whole episode set on one worker with the experiment's seed, the
/// shipped plugins only, and the default camera and agent.
impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            episodes_per_group: None,
            jobs: 1,
            seed: None,
            plugin_dirs: vec![],
            camera: CameraConfig::default(),
            agent: AgentConfig::default(),
            shard: None,
            script_dirs: vec![],
        }
    }
}

impl RunOptions {
    /// Refuses the settings no run can use, naming the flag that sets each.
    pub fn validate(&self) -> Result<()> {
        if self.episodes_per_group == Some(0) {
            bail!(
                "--episodes 0: a run needs at least 1 episode per goal group \
                 (omit --episodes for the whole set)"
            );
        }
        if self.jobs == 0 {
            bail!("--jobs 0: a run needs at least 1 worker thread (omit --jobs for one per core)");
        }
        Ok(())
    }
}

/// Most worker threads per core. Episodes are CPU-bound: threads beyond the cores
/// only add memory (each worker keeps its own components) and contention; a
/// little headroom covers the time a worker spends writing its record.
pub const MAX_JOBS_PER_CORE: usize = 2;

/// How many worker threads a run starts, and why it is fewer than asked for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Workers {
    pub threads: usize,
    /// Set when `threads` is below the request: what bounded it, for the CLI.
    pub clamped: Option<String>,
}

/// The worker threads for `pending` tasks when `requested` were asked for on a
/// machine with `cores` cores: never more than the tasks, never more than
/// [`MAX_JOBS_PER_CORE`] per core, at least one.
pub fn worker_count(requested: usize, pending: usize, cores: usize) -> Workers {
    let cores = cores.max(1);
    let by_cores = cores.saturating_mul(MAX_JOBS_PER_CORE);
    let by_work = pending.max(1);
    let threads = requested.min(by_cores).min(by_work).max(1);
    let clamped = (threads < requested).then(|| {
        let why = if threads == by_work && by_work <= by_cores {
            format!(
                "{pending} (baseline, episode) task{} to run",
                if pending == 1 { "" } else { "s" }
            )
        } else {
            format!(
                "{MAX_JOBS_PER_CORE} per core on {cores} core{}",
                if cores == 1 { "" } else { "s" }
            )
        };
        format!(
            "--jobs {requested}: using {threads} worker thread{} ({why})",
            if threads == 1 { "" } else { "s" }
        )
    });
    Workers { threads, clamped }
}

/// The machine's cores as the standard library sees them (cgroup and affinity
/// limits included), 1 when unknown.
pub fn available_cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Everything a run needs, loaded and checked before any episode starts.
pub struct Prepared {
    pub lib: SceneLibrary,
    pub exp: ExperimentSpec,
    pub episodes: Vec<EpisodeSpec>,
    pub registry: Registry,
    pub policies: Vec<GoalPolicy>,
    pub contexts: BTreeMap<String, SceneContext>,
    /// The episode set's file and every house it uses (not only the selected
    /// episodes'), for the run's identity.
    pub episode_set_path: PathBuf,
    pub episode_set_scenes: BTreeSet<String>,
    /// Per baseline, in experiment order: its detector and where it came from.
    pub detectors: Vec<(Detector, String)>,
    pub class_names: Arc<Vec<String>>,
    pub seed: u64,
    pub opts: RunOptions,
}

/// The seed of one episode: the same for every baseline, so comparisons are paired.
pub fn episode_seed(run_seed: u64, episode_id: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in episode_id.bytes() {
        h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
    }
    crate::sim::detector::step_seed(run_seed ^ h, 0x5EED)
}

/// `n` episodes of each group, taken round-robin over the houses in file order so
/// that a short run still covers every house.
pub fn select(set: &[EpisodeSpec], n: Option<usize>) -> Vec<EpisodeSpec> {
    let Some(n) = n else { return set.to_vec() };
    let mut out = Vec::new();
    for group in [Group::Big, Group::Small] {
        let mut by_scene: BTreeMap<&str, std::collections::VecDeque<&EpisodeSpec>> =
            BTreeMap::new();
        for e in set.iter().filter(|e| e.group == group) {
            by_scene.entry(&e.scene).or_default().push_back(e);
        }
        let mut taken = 0;
        while taken < n && by_scene.values().any(|q| !q.is_empty()) {
            for q in by_scene.values_mut() {
                if taken < n {
                    if let Some(e) = q.pop_front() {
                        out.push(e.clone());
                        taken += 1;
                    }
                }
            }
        }
    }
    out
}

/// Loads the experiment, its episodes, plugins and scripts; every problem found is
/// reported together.
pub fn prepare(scenes_root: &Path, experiment: &Path, opts: RunOptions) -> Result<Prepared> {
    let scripts_root = experiment
        .parent()
        .and_then(|p| p.parent())
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("scripts"));
    opts.validate()?;
    let exp = ExperimentSpec::load_with(experiment, &scripts_root, &opts.script_dirs)?;
    let lib = SceneLibrary::open(scenes_root)?;
    let set_path = scenes_root
        .join("episodes")
        .join(format!("{}.toml", exp.episodes));
    if !set_path.is_file() {
        bail!(
            "{}: episodes = \"{}\": no episode set {}",
            experiment.display(),
            exp.episodes,
            set_path.display()
        );
    }
    let (set, mut loaded) = EpisodeSet::load_with_scenes(&set_path, &lib)?;
    let episodes = select(&set.episodes, opts.episodes_per_group);
    opts.camera.validate()?;
    opts.agent.validate().map_err(anyhow::Error::msg)?;

    let registry = Registry::discover(&registry::search_dirs(&opts.plugin_dirs));
    let mut problems = Vec::new();
    for b in &exp.baselines {
        if let Err(e) = Components::build(&registry, b) {
            problems.push(e);
        }
    }
    let mut detectors = Vec::new();
    for (i, b) in exp.baselines.iter().enumerate() {
        match resolve_detector(&lib, &b.detector, &format!("baselines[{i}].detector")) {
            Ok(d) => detectors.push(d),
            Err(e) => problems.push(format!("baseline `{}`: {e}", b.name)),
        }
    }
    let mut policies = Vec::new();
    for b in &exp.baselines {
        match GoalPolicy::load(&b.goal_policy) {
            Ok(p) => policies.push(p),
            Err(e) => problems.push(format!("baseline `{}`: {e}", b.name)),
        }
    }
    if !problems.is_empty() {
        let mut msg = format!(
            "{} cannot run:\n  - {}",
            experiment.display(),
            problems.join("\n  - ")
        );
        // Often the reason a component is unknown: its folder was misspelt, or its
        // library did not load.
        let warnings = registry.warnings();
        if !warnings.is_empty() {
            msg.push_str("\nplugin problems:");
            for w in &warnings {
                msg.push_str(&format!("\n  - {w}"));
            }
        }
        bail!(msg);
    }
    let mut contexts = BTreeMap::new();
    for e in &episodes {
        if !contexts.contains_key(&e.scene) {
            let scene = match loaded.remove(&e.scene) {
                Some(s) => s,
                None => lib.load(&e.scene)?,
            };
            let renderer = Renderer::new(&scene.solids, &lib.classes, opts.camera)?;
            contexts.insert(e.scene.clone(), SceneContext { scene, renderer });
        }
    }
    let class_names = Arc::new(lib.classes.classes.iter().map(|c| c.name.clone()).collect());
    let seed = opts.seed.unwrap_or(exp.seed);
    Ok(Prepared {
        lib,
        exp,
        episodes,
        registry,
        policies,
        contexts,
        episode_set_path: set_path,
        episode_set_scenes: set.episodes.iter().map(|e| e.scene.clone()).collect(),
        detectors,
        class_names,
        seed,
        opts,
    })
}

/// A baseline's detector and its source (for `run.toml`): the scenes'
/// `detector.toml`, a named file of `scenes/detectors/`, a file, or overrides.
pub fn resolve_detector(
    lib: &SceneLibrary,
    spec: &DetectorSpec,
    what: &str,
) -> Result<(Detector, String), String> {
    let (config, source) = match spec {
        DetectorSpec::Default => (lib.detector.clone(), "detector.toml".to_string()),
        DetectorSpec::File(name) => {
            let path = if name.ends_with(".toml") {
                PathBuf::from(name)
            } else {
                let dir = lib.root.join("detectors");
                let path = dir.join(format!("{name}.toml"));
                if !path.is_file() {
                    let mut known: Vec<String> = std::fs::read_dir(&dir)
                        .into_iter()
                        .flatten()
                        .flatten()
                        .filter_map(|e| {
                            let p = e.path();
                            (p.extension()? == "toml")
                                .then(|| p.file_stem().map(|s| s.to_string_lossy().to_string()))?
                        })
                        .collect();
                    known.sort();
                    return Err(format!(
                        "{what} = \"{name}\": no detector {}; the shipped ones: {} (or a path ending in .toml, or a map of rates)",
                        path.display(),
                        if known.is_empty() { "none".to_string() } else { known.join(", ") }
                    ));
                }
                path
            };
            let config = DetectorConfig::load(&path).map_err(|e| format!("{what}: {e}"))?;
            (config, path.display().to_string())
        }
        DetectorSpec::Overrides(toml) => (
            lib.detector.with_overrides(toml, what)?,
            format!("detector.toml with {}", toml.trim().replace('\n', "; ")),
        ),
    };
    let detector = Detector::new(config, &lib.classes).map_err(|e| format!("{what}: {e}"))?;
    Ok((detector, source))
}

impl Prepared {
    pub fn goal_class(&self, e: &EpisodeSpec) -> ClassId {
        e.goal_class(&self.lib)
            .expect("episode sets are checked at load")
    }

    /// Runs one (baseline, episode) task with fresh components.
    pub fn run_one(
        &self,
        baseline: usize,
        e: &EpisodeSpec,
        trace: Option<&mut episode::Trace>,
    ) -> EpisodeRecord {
        let mut comps = Components::build(&self.registry, &self.exp.baselines[baseline]).ok();
        self.run_with(baseline, e, comps.as_mut(), trace, None).0
    }

    /// One episode as a worker of [`Prepared::run_all`] runs it — with the
    /// components kept in `comps` from the worker's last episode of this baseline
    /// (built when `None`, rebuilt after an error) — adding the time of each stage
    /// to `stages` (the whole-episode bench's split of a step).
    pub fn run_one_timed(
        &self,
        baseline: usize,
        e: &EpisodeSpec,
        comps: &mut Option<Components>,
        stages: &mut StageTimes,
    ) -> EpisodeRecord {
        let build = || Components::build(&self.registry, &self.exp.baselines[baseline]).ok();
        if comps.is_none() {
            *comps = build();
        }
        let (rec, errored) = self.run_with(baseline, e, comps.as_mut(), None, Some(stages));
        if errored {
            *comps = build();
        }
        rec
    }

    fn run_with(
        &self,
        baseline: usize,
        e: &EpisodeSpec,
        comps: Option<&mut Components>,
        trace: Option<&mut episode::Trace>,
        stages: Option<&mut StageTimes>,
    ) -> (EpisodeRecord, bool) {
        let inputs = EpisodeInputs {
            ctx: &self.contexts[&e.scene],
            classes: &self.lib.classes,
            class_names: &self.class_names,
            detector: &self.detectors[baseline].0,
            agent: &self.opts.agent,
            spec: e,
            goal: self.goal_class(e),
            baseline: &self.exp.baselines[baseline],
            policy: &self.policies[baseline],
            seed: episode_seed(self.seed, &e.id),
        };
        episode::run(&inputs, comps, trace, stages)
    }

    /// The (baseline index, episode) tasks of this run (of its shard, when
    /// sharded), in episode order: a run cut short has every baseline on the same
    /// episodes (give or take the two the [`Schedule`] chooses within).
    pub fn tasks(&self) -> Vec<(usize, &EpisodeSpec)> {
        let n = self.episodes.len();
        self.episodes
            .iter()
            .enumerate()
            .flat_map(|(i, e)| (0..self.exp.baselines.len()).map(move |b| (b, i, e)))
            // Numbered baseline-major: see `shard` for why.
            .filter(|&(b, i, _)| self.opts.shard.is_none_or(|s| s.owns(b * n + i)))
            .map(|(b, _, e)| (b, e))
            .collect()
    }

    /// [`tasks`](Self::tasks) without a record in `done`.
    pub fn pending(&self, done: &HashSet<(String, String)>) -> Vec<(usize, &EpisodeSpec)> {
        self.tasks()
            .into_iter()
            .filter(|(b, e)| !done.contains(&(self.exp.baselines[*b].name.clone(), e.id.clone())))
            .collect()
    }

    /// The worker threads [`run_all`](Self::run_all) starts for `pending` tasks.
    pub fn workers(&self, pending: usize) -> Workers {
        worker_count(self.opts.jobs, pending, available_cores())
    }

    /// Runs every task not in `done` on [`workers`](Self::workers) threads, calling
    /// `sink` with each record as it finishes (from worker threads, one at a time).
    /// After the sink's first error no task starts (the ones running finish
    /// unrecorded), and that error is returned with how many tasks were not run.
    pub fn run_all(
        &self,
        done: &HashSet<(String, String)>,
        sink: impl FnMut(&EpisodeRecord) -> Result<()> + Send,
    ) -> Result<usize> {
        let tasks = self.pending(done);
        let total = tasks.len();
        let workers = self.workers(total);
        let names: Vec<String> = self.exp.baselines.iter().map(|b| b.name.clone()).collect();
        let progress = Progress::new(total, &names);
        let sink = Mutex::new((sink, None::<anyhow::Error>));
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(workers.threads)
            .build()
            .context("cannot start the worker threads")?;
        // Two episodes' worth of tasks: see `schedule`.
        let window = 2 * self.exp.baselines.len();
        let schedule = Mutex::new(Schedule::new(
            tasks.iter().map(|&(b, _)| b).collect(),
            self.exp.baselines.len(),
            window,
        ));
        pool.scope(|scope| {
            for _ in 0..workers.threads {
                scope.spawn(|_| {
                    let mut comps = HashMap::<usize, Option<Components>>::new();
                    loop {
                        let next = schedule.lock().expect("schedule lock").take();
                        let Some(t) = next else { break };
                        let (b, e) = tasks[t];
                        let slot = comps.entry(b).or_insert_with(|| {
                            Components::build(&self.registry, &self.exp.baselines[b]).ok()
                        });
                        // The episode's time, not the components' start-up.
                        let started = Instant::now();
                        let (rec, errored) = self.run_with(b, e, slot.as_mut(), None, None);
                        let seconds = started.elapsed().as_secs_f64();
                        if errored {
                            // A failed component may be in any state: start afresh.
                            *slot = Components::build(&self.registry, &self.exp.baselines[b]).ok();
                        }
                        schedule.lock().expect("schedule lock").finished(t, seconds);
                        let mut guard = sink.lock().expect("sink lock");
                        if guard.1.is_none() {
                            if let Err(err) = (guard.0)(&rec) {
                                guard.1 = Some(err);
                                // The record could not be kept, nor could the
                                // next ones: stop instead of running them all
                                // for nothing (the tasks running now finish).
                                schedule.lock().expect("schedule lock").cancel();
                            }
                        }
                        progress.tick(&rec);
                    }
                });
            }
        });
        progress.finish();
        let (_, err) = sink.into_inner().expect("sink lock");
        match err {
            Some(e) => {
                let left = schedule.into_inner().expect("schedule lock").cancelled();
                Err(e.context(format!("{left} of {total} tasks were not run")))
            }
            None => Ok(total),
        }
    }
}

/// A progress bar on a terminal, plain lines otherwise; both with the running
/// success of each baseline.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    total: usize,
    start: Instant,
    tally: Mutex<Tally>,
}

/// Episodes finished and successes so far, per baseline (in the experiment's
/// order).
#[derive(Debug, Clone, Default, PartialEq)]
struct Tally {
    done: usize,
    baselines: Vec<(String, usize, usize)>,
}

/// Longest baseline name shown in the progress message.
const SHORT_NAME: usize = 16;

impl Tally {
    fn new(names: &[String]) -> Self {
        Tally {
            done: 0,
            baselines: names.iter().map(|n| (n.clone(), 0, 0)).collect(),
        }
    }

    fn add(&mut self, rec: &EpisodeRecord) {
        self.done += 1;
        let k = match self.baselines.iter().position(|b| b.0 == rec.baseline) {
            Some(k) => k,
            None => {
                self.baselines.push((rec.baseline.clone(), 0, 0));
                self.baselines.len() - 1
            }
        };
        self.baselines[k].1 += rec.success as usize;
        self.baselines[k].2 += 1;
    }

    /// `NSLAM+FBE 12/20 0.60 · Contextual 14/20 0.70`: successes / finished and
    /// their ratio per baseline with at least one finished episode, long names
    /// shortened.
    fn message(&self) -> String {
        self.baselines
            .iter()
            .filter(|b| b.2 > 0)
            .map(|(name, ok, n)| {
                format!(
                    "{} {ok}/{n} {:.2}",
                    short_name(name, SHORT_NAME),
                    *ok as f64 / *n as f64
                )
            })
            .collect::<Vec<_>>()
            .join(" \u{b7} ")
    }
}

/// `name` in at most `max` characters: cut, with `~` for what was cut.
fn short_name(name: &str, max: usize) -> String {
    if name.chars().count() <= max {
        name.to_string()
    } else {
        let head: String = name.chars().take(max.saturating_sub(1)).collect();
        format!("{}~", head.trim_end())
    }
}

impl Progress {
    fn new(total: usize, baselines: &[String]) -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = indicatif::ProgressBar::new(total as u64);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{bar:40} {pos}/{len} episodes  {elapsed} (eta {eta})  {msg}",
                )
                .expect("static template"),
            );
            b
        });
        Progress {
            bar,
            total,
            start: Instant::now(),
            tally: Mutex::new(Tally::new(baselines)),
        }
    }

    fn tick(&self, rec: &EpisodeRecord) {
        let (k, msg) = {
            let mut t = self.tally.lock().expect("progress lock");
            t.add(rec);
            (t.done, t.message())
        };
        match &self.bar {
            Some(b) => {
                b.inc(1);
                b.set_message(msg);
            }
            None => {
                let every = (self.total / 20).max(1);
                if k.is_multiple_of(every) || k == self.total || rec.error.is_some() {
                    eprintln!(
                        "[{k}/{}] {:.0}s  {} {}: success {} spl {:.2}{}  ({msg})",
                        self.total,
                        self.start.elapsed().as_secs_f64(),
                        rec.baseline,
                        rec.episode,
                        rec.success as u8,
                        rec.spl,
                        rec.error
                            .as_ref()
                            .map(|e| format!("  ERROR {e}"))
                            .unwrap_or_default()
                    );
                }
            }
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_progress_message_shows_each_baseline_s_running_success() {
        let names = [
            "NSLAM+FBE".to_string(),
            "Contextual semantic search".to_string(),
        ];
        let mut t = Tally::new(&names);
        assert_eq!(t.message(), "");
        let rec = |baseline: &str, success: bool| EpisodeRecord {
            baseline: baseline.into(),
            episode: "e".into(),
            scene: "s".into(),
            goal: "mug".into(),
            group: crate::scene::Group::Small,
            success,
            spl: 0.0,
            dts: None,
            steps: 1,
            path_length: 0.0,
            collisions: 0,
            error: None,
            seed: 0,
            outcome: crate::eval::Outcome::Timeout,
            stop_cause: None,
            first_in_view: None,
            first_detected: None,
            first_mapped: None,
            rejected_stops: 0,
            goal_steps: None,
        };
        // Only a finished baseline is shown.
        t.add(&rec("Contextual semantic search", true));
        assert_eq!(t.message(), "Contextual sema~ 1/1 1.00");
        for s in [true, false, true, false, false] {
            t.add(&rec("NSLAM+FBE", s));
        }
        t.add(&rec("Contextual semantic search", false));
        assert_eq!(
            t.message(),
            "NSLAM+FBE 2/5 0.40 \u{b7} Contextual sema~ 1/2 0.50"
        );
        assert_eq!(t.done, 7);
        assert_eq!(short_name("Neural SLAM + FBE", 16), "Neural SLAM + F~");
    }

    #[test]
    fn jobs_are_bounded_by_the_work_and_the_cores() {
        // The issue's case: 100000 asked for on a small machine.
        let w = worker_count(100_000, 40, 2);
        assert_eq!(w.threads, 2 * MAX_JOBS_PER_CORE);
        let why = w.clamped.unwrap();
        assert!(
            why.contains("--jobs 100000") && why.contains("per core on 2 cores"),
            "{why}"
        );
        // Fewer tasks than cores: one thread per task.
        let w = worker_count(100_000, 3, 64);
        assert_eq!(w.threads, 3);
        assert!(w.clamped.unwrap().contains("3 (baseline, episode) tasks"));
        // Within bounds: as asked, and nothing to say.
        assert_eq!(
            worker_count(4, 10, 2),
            Workers {
                threads: 4,
                clamped: None
            }
        );
        // Nothing left to run (a finished resume) still gets one thread.
        assert_eq!(worker_count(1, 0, 2).threads, 1);
        assert_eq!(worker_count(8, 0, 2).threads, 1);
    }

    #[test]
    fn zero_jobs_or_episodes_are_refused_naming_the_flag() {
        let opts = RunOptions {
            episodes_per_group: Some(1),
            ..RunOptions::default()
        };
        opts.validate().unwrap();
        let e = RunOptions {
            jobs: 0,
            ..opts.clone()
        }
        .validate()
        .unwrap_err();
        assert!(
            e.to_string()
                .contains("--jobs 0: a run needs at least 1 worker"),
            "{e}"
        );
        let e = RunOptions {
            episodes_per_group: Some(0),
            ..opts
        }
        .validate()
        .unwrap_err();
        assert!(
            e.to_string()
                .contains("--episodes 0: a run needs at least 1 episode"),
            "{e}"
        );
    }
}

#[cfg(test)]
mod detector_tests {
    use super::*;

    fn lib() -> SceneLibrary {
        SceneLibrary::open(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes")).unwrap()
    }

    fn spec(text: &str) -> Result<DetectorSpec, String> {
        let exp = format!(
            r#"#{{ episodes: "train", baselines: [#{{ name: "a", mapper: "m", exploration: "e", planner: "p", goal_policy: "detected_or_frontier", {text} }}] }}"#
        );
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scripts");
        ExperimentSpec::parse(&root.join("experiments/x.rhai"), &exp, &root)
            .map(|e| e.baselines[0].detector.clone())
            .map_err(|e| e.to_string())
    }

    #[test]
    fn a_baseline_chooses_its_detector_by_name_file_or_overrides() {
        let lib = lib();
        let what = "baselines[0].detector";
        let (d, source) = resolve_detector(&lib, &spec("").unwrap(), what).unwrap();
        assert_eq!(
            (d.config.clone(), source.as_str()),
            (lib.detector.clone(), "detector.toml")
        );
        let (d, source) =
            resolve_detector(&lib, &spec(r#"detector: "perfect""#).unwrap(), what).unwrap();
        assert!(source.ends_with("detectors/perfect.toml"), "{source}");
        assert_eq!(
            (
                d.config.p_max,
                d.config.area_50,
                d.config.false_positives.per_frame
            ),
            (1.0, 0.0, 0.0)
        );
        let s = spec("detector: #{ false_positives: #{ per_frame: 0 }, p_max: 0.9 }").unwrap();
        let (d, source) = resolve_detector(&lib, &s, what).unwrap();
        assert_eq!(
            (d.config.p_max, d.config.false_positives.per_frame),
            (0.9, 0.0)
        );
        assert_eq!(d.config.confusion, lib.detector.confusion);
        assert!(source.starts_with("detector.toml with "), "{source}");
    }

    #[test]
    fn bad_detector_choices_name_the_field() {
        let lib = lib();
        let what = "baselines[0].detector";
        let err =
            resolve_detector(&lib, &spec(r#"detector: "perfekt""#).unwrap(), what).unwrap_err();
        assert!(
            err.starts_with("baselines[0].detector = \"perfekt\": no detector")
                && err.contains("perfect"),
            "{err}"
        );
        let err = resolve_detector(
            &lib,
            &spec("detector: #{ confusion: #{ rate: 2.0 } }").unwrap(),
            what,
        )
        .unwrap_err();
        assert!(
            err.contains("baselines[0].detector")
                && err.contains("confusion.rate")
                && err.contains("[0, 1]"),
            "{err}"
        );
        let err =
            resolve_detector(&lib, &spec("detector: #{ recall: 1.0 }").unwrap(), what).unwrap_err();
        assert!(
            err.starts_with("baselines[0].detector.recall: unknown key `recall`"),
            "{err}"
        );
        let err = resolve_detector(&lib, &spec(r#"detector: "/nowhere/d.toml""#).unwrap(), what)
            .unwrap_err();
        assert!(err.contains("/nowhere/d.toml"), "{err}");
        let err = spec("detector: 3").unwrap_err();
        assert!(err.contains("baselines[0].detector must be"), "{err}");
    }
}
