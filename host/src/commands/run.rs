//! `navlab run`: every baseline of an experiment on the same episodes; the table on
//! stdout and `episodes.jsonl`, `summary.csv`, `summary.md`, `run.toml`,
//! `identity.toml` and (unless `--no-report`) `report.html` in `--out`.
//!
//! The output folder is locked for the whole run (`navlab.lock`); `--resume`
//! continues only the run whose identity is recorded there; a run with errored
//! episodes writes everything, then exits non-zero unless `--allow-errors`.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use navlab_plugin_api::Role;

use crate::eval::lock::OutDirLock;
use crate::eval::stats::DEFAULT_RESAMPLES;
use crate::eval::write_records_sorted;
use crate::eval::{
    read_records, render_table, write_summary_csv, write_summary_md, RecordLog, Report,
    RECORDS_FILE,
};
use crate::runtime::identity::{absolute, Difference, RunIdentity, IDENTITY_FILE};
use crate::runtime::run::{available_cores, prepare, Prepared, RunOptions};
use crate::runtime::shard::{Pair, Shard, ShardError, ShardManifest};

#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// The experiment script (scripts/experiments/*.rhai).
    pub experiment: PathBuf,
    /// Episodes per goal group (big, small), at least 1; default: the whole set.
    #[arg(long)]
    pub episodes: Option<usize>,
    /// Output folder.
    #[arg(long, default_value = "out/run")]
    pub out: PathBuf,
    /// Worker threads, at least 1 (default: one per core). Bounded by the episodes
    /// left to run and by 2 per core.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Run seed (overrides the experiment's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Continue an interrupted run in --out without redoing finished episodes. It
    /// must be the same run (experiment, seed, episode set, parameters, plugins,
    /// scripts, houses; see identity.toml); --episodes may grow.
    #[arg(long)]
    pub resume: bool,
    /// Exit 0 even when some episodes errored (by default a run with errored
    /// episodes exits with status 3, after writing its results).
    #[arg(long)]
    pub allow_errors: bool,
    /// Bootstrap resamples for the intervals.
    #[arg(long, default_value_t = DEFAULT_RESAMPLES)]
    pub bootstrap: usize,
    /// Run only shard I of N (0 <= I < N): every N-th (baseline, episode) pair,
    /// dealt round-robin. Each shard writes its own --out; `navlab merge` joins
    /// them into what one run would have written.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<Shard>,
    /// Do not write report.html (and re-run no episode for its pictures; the
    /// report adds about as long as its 8 episodes take). A shard never writes
    /// one: `navlab report` the merged folder.
    #[arg(long)]
    pub no_report: bool,
}

/// A run that finished and wrote its results, but in which some episodes ended
/// with an error. `main` exits with [`ErroredEpisodes::EXIT_CODE`] for it, so that
/// scripts can tell it from a run that could not run.
#[derive(Debug, thiserror::Error)]
#[error(
    "{} episode(s) errored: {}; the results in {} include them as failures; \
     see the `error` field in episodes.jsonl (pass --allow-errors to exit 0 anyway)",
    errored.iter().map(|e| e.1).sum::<usize>(),
    errored.iter().map(|(b, n, of)| format!("`{b}` {n} of {of}")).collect::<Vec<_>>().join(", "),
    out.display()
)]
pub struct ErroredEpisodes {
    pub out: PathBuf,
    /// (baseline, errored episodes, episodes), for every baseline with errors.
    pub errored: Vec<(String, usize, usize)>,
}

impl ErroredEpisodes {
    pub const EXIT_CODE: u8 = 3;
}

/// Refuses `--resume` into a folder that holds another run.
#[derive(Debug, thiserror::Error)]
pub enum ResumeError {
    #[error(
        "cannot resume in {}: it holds a different run ({} difference(s), recorded vs this \
         command):\n  - {}\nundo the change, or start the changed run in another --out",
        dir.display(),
        differences.len(),
        differences.iter().map(ToString::to_string).collect::<Vec<_>>().join("\n  - ")
    )]
    Different {
        dir: PathBuf,
        differences: Vec<Difference>,
    },
    #[error(
        "cannot resume in {}: it has {records} episode record(s) but no {IDENTITY_FILE}, so \
         nothing says which run they belong to (a run of an older navlab?); start the run \
         in another --out",
        dir.display()
    )]
    NoIdentity { dir: PathBuf, records: usize },
}

pub fn run(
    root: &Path,
    a: &RunArgs,
    plugin_dirs: &[PathBuf],
    script_dirs: &[PathBuf],
) -> Result<()> {
    let opts = RunOptions {
        episodes_per_group: a.episodes,
        jobs: a.jobs.unwrap_or_else(available_cores),
        seed: a.seed,
        plugin_dirs: plugin_dirs.to_vec(),
        shard: a.shard,
        script_dirs: script_dirs.to_vec(),
        ..RunOptions::default()
    };
    run_with(root, a, opts)
}

/// [`run`] with the run options given (tests shorten the episodes through
/// `opts.agent`); the episodes, jobs and seed are read from `opts`, not from `a`
/// (`a.episodes` only shows in the summary's command line, and `a.jobs` only
/// decides whether a bounded job count is worth a note).
pub fn run_with(root: &Path, a: &RunArgs, opts: RunOptions) -> Result<()> {
    let started = Instant::now();
    // Refused before anything is created or loaded.
    opts.validate()?;
    // Before reading anything in --out: a second run on the folder stops here.
    let _lock = OutDirLock::acquire(&a.out, &command_line(a))?;
    let prep = prepare(root, &a.experiment, opts)?;
    for w in prep.registry.warnings() {
        eprintln!("warning: {w}");
    }
    let identity = RunIdentity::of(&prep)?;
    if a.resume {
        check_same_run(&a.out, &identity)?;
    }
    let manifest = shard_manifest(&prep);
    check_same_partition(&a.out, manifest.as_ref())?;
    let (mut log, previous) = RecordLog::open(&a.out, a.resume)?;
    if !log.recovery().is_clean() {
        eprint!("warning: {}", log.recovery());
    }
    identity.save(&a.out)?;
    if let Some(m) = &manifest {
        m.save(&a.out)?;
    }
    let done: HashSet<(String, String)> = previous.iter().map(|r| r.key()).collect();
    std::fs::write(a.out.join("run.toml"), run_toml(&prep, a)?)
        .with_context(|| format!("cannot write {}", a.out.join("run.toml").display()))?;
    let pending = prep.pending(&done).len();
    let workers = prep.workers(pending);
    // Only a --jobs the user gave is worth a note; the default (one per core)
    // meeting a short run is not news.
    if let (Some(why), Some(_)) = (&workers.clamped, a.jobs) {
        eprintln!("note: {why}");
    }
    eprintln!(
        "{}: {} baselines x {} episodes{} ({} already done), {} jobs",
        prep.exp.name,
        prep.exp.baselines.len(),
        prep.episodes.len(),
        a.shard
            .map(|s| format!(", shard {s}: {} pairs", prep.tasks().len()))
            .unwrap_or_default(),
        done.len(),
        workers.threads
    );
    let mut fresh = Vec::new();
    prep.run_all(&done, |rec| {
        log.append(rec)?;
        fresh.push(rec.clone());
        Ok(())
    })?;
    drop(log);
    // Every record in the log, also those of episodes this run did not select
    // (a resume with a smaller --episodes): the canonical order loses nothing.
    let all: Vec<_> = previous.into_iter().chain(fresh).collect();
    write_records_sorted(&a.out, &all)?;
    if let Some(mut m) = manifest {
        let recorded: HashSet<(String, String)> = all.iter().map(|r| r.key()).collect();
        m.finished = m
            .pairs
            .iter()
            .all(|p| recorded.contains(&(p.baseline.clone(), p.episode.clone())));
        m.errored = all.iter().filter(|r| r.error.is_some()).count();
        m.save(&a.out)?;
    }
    let wanted: HashSet<String> = prep.episodes.iter().map(|e| e.id.clone()).collect();
    let mut records: Vec<_> = all
        .into_iter()
        .filter(|r| wanted.contains(&r.episode))
        .collect();
    records.sort_by_key(|r| r.key());
    let names: Vec<String> = prep.exp.baselines.iter().map(|b| b.name.clone()).collect();
    let report = Report::build(&records, &names, a.bootstrap, prep.seed);
    let errored = report.errored();
    let mut table = render_table(&report);
    let errored_note = errored_note(&errored);
    table.push_str(&errored_note);
    print!("{table}");
    let secs = started.elapsed().as_secs_f64();
    let header = format!(
        "Experiment `{}` on episode set `{}` ({} episodes per baseline{}), seed {}.\n\nCommand: `navlab run {}{}{}` — {:.0} s on {} jobs.\nDetector and agent settings: `run.toml`.{}",
        prep.exp.name,
        prep.exp.episodes,
        prep.episodes.len(),
        a.shard
            .map(|s| format!("; shard {s} of the pairs"))
            .unwrap_or_default(),
        prep.seed,
        a.experiment.display(),
        a.episodes.map(|n| format!(" --episodes {n}")).unwrap_or_default(),
        a.shard.map(|s| format!(" --shard {s}")).unwrap_or_default(),
        secs,
        workers.threads,
        if errored_note.is_empty() {
            String::new()
        } else {
            format!("\n\n{}", errored_note.trim_end())
        }
    );
    write_summary_csv(&a.out.join("summary.csv"), &report)?;
    write_summary_md(&a.out.join("summary.md"), &report, &header)?;
    eprintln!(
        "wrote {}/episodes.jsonl, summary.csv, summary.md, run.toml, {IDENTITY_FILE} ({secs:.0} s)",
        a.out.display()
    );
    // The page is a view of the results just written: failing to make it loses
    // nothing, so it is a warning. A shard holds a part of the pairs only, and
    // its pictures would cost every array task: the merged folder gets the page.
    if a.shard.is_some() {
        if !a.no_report {
            eprintln!(
                "note: a shard writes no report.html; after `navlab merge`, run \
                 `navlab report` on the merged folder"
            );
        }
    } else if !a.no_report {
        match super::report::after_run(&a.out, &records, &report, &prep) {
            Ok(written) => super::report::say(&written),
            Err(e) => eprintln!("warning: could not write the report: {e:#}"),
        }
    }
    if !errored.is_empty() && !a.allow_errors {
        return Err(ErroredEpisodes {
            out: a.out.clone(),
            errored,
        }
        .into());
    }
    Ok(())
}

/// Refuses to resume in `dir` unless the run recorded there is `now`'s. A folder
/// with neither an identity nor records is a fresh start.
pub fn check_same_run(dir: &Path, now: &RunIdentity) -> Result<()> {
    match RunIdentity::load(dir)? {
        Some(recorded) => {
            let differences = recorded.diff(now);
            if !differences.is_empty() {
                return Err(ResumeError::Different {
                    dir: dir.to_path_buf(),
                    differences,
                }
                .into());
            }
        }
        None => {
            let path = dir.join(RECORDS_FILE);
            if path.is_file() {
                let (records, _) = read_records(&path)?;
                if !records.is_empty() {
                    return Err(ResumeError::NoIdentity {
                        dir: dir.to_path_buf(),
                        records: records.len(),
                    }
                    .into());
                }
            }
        }
    }
    Ok(())
}

/// The manifest of a sharded run: its shard, the pairs it owns, not finished.
fn shard_manifest(prep: &Prepared) -> Option<ShardManifest> {
    let shard = prep.opts.shard?;
    Some(ShardManifest {
        shard,
        experiment: prep.exp.name.clone(),
        episodes: prep.episodes.len(),
        episodes_per_group: prep.opts.episodes_per_group,
        finished: false,
        errored: 0,
        pairs: prep
            .tasks()
            .into_iter()
            .map(|(b, e)| Pair {
                baseline: prep.exp.baselines[b].name.clone(),
                episode: e.id.clone(),
            })
            .collect(),
    })
}

/// Refuses to mix two partitions in one folder: a shard resuming another shard's
/// folder (or one of other `--episodes`), a shard resuming an unsharded run's
/// records, or an unsharded run resuming a shard's.
fn check_same_partition(dir: &Path, now: Option<&ShardManifest>) -> Result<()> {
    let recorded = ShardManifest::load(dir)?;
    let has_records = || -> Result<bool> {
        let path = dir.join(RECORDS_FILE);
        Ok(path.is_file() && !read_records(&path)?.0.is_empty())
    };
    match (now, recorded) {
        (Some(now), Some(recorded)) => now.check_resumes(dir, &recorded)?,
        (Some(_), None) if has_records()? => {
            return Err(ShardError::Unsharded {
                dir: dir.to_path_buf(),
            }
            .into())
        }
        (None, Some(recorded)) => anyhow::bail!(
            "{} holds shard {} of a run; continue it with --shard {} (or start the unsharded \
             run in another --out)",
            dir.display(),
            recorded.shard,
            recorded.shard
        ),
        _ => {}
    }
    Ok(())
}

/// The line under the table that names the baselines with errored episodes.
fn errored_note(errored: &[(String, usize, usize)]) -> String {
    if errored.is_empty() {
        return String::new();
    }
    format!(
        "\nErrored episodes (counted as failures; see `error` in episodes.jsonl): {}\n",
        errored
            .iter()
            .map(|(b, n, of)| format!("{b} {n} of {of}"))
            .collect::<Vec<_>>()
            .join(", ")
    )
}

/// The command as the lock file records it, for a second run to say who holds
/// the folder.
fn command_line(a: &RunArgs) -> String {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().is_some_and(|c| c == "run") {
        format!("navlab {}", args.join(" "))
    } else {
        // Called as a library (tests): rebuild the essentials.
        format!(
            "navlab run {} --out {}",
            a.experiment.display(),
            a.out.display()
        )
    }
}

/// Everything that determines the numbers besides the code: seed, episodes,
/// baselines with their parameters, detector rates, camera and agent.
fn run_toml(prep: &crate::runtime::run::Prepared, a: &RunArgs) -> Result<String> {
    use toml::Value;
    let mut t = toml::map::Map::new();
    t.insert(
        "experiment".into(),
        Value::String(absolute(&a.experiment).display().to_string()),
    );
    t.insert(
        "episode_set".into(),
        Value::String(prep.exp.episodes.clone()),
    );
    t.insert(
        "episodes".into(),
        Value::Integer(prep.episodes.len() as i64),
    );
    t.insert("seed".into(), Value::Integer(prep.seed as i64));
    t.insert(
        "navlab_version".into(),
        Value::String(env!("CARGO_PKG_VERSION").into()),
    );
    let mut bl = Vec::new();
    for b in &prep.exp.baselines {
        let mut m = toml::map::Map::new();
        m.insert("name".into(), Value::String(b.name.clone()));
        for (role, c) in [
            (Role::Mapper, &b.mapper),
            (Role::Exploration, &b.exploration),
            (Role::Planner, &b.planner),
        ] {
            let name = role.name();
            m.insert(name.into(), Value::String(c.name.clone()));
            m.insert(format!("{name}_params"), Value::String(c.params.clone()));
            if let Ok(e) = prep.registry.find(role, &c.name) {
                let lib = &prep.registry.libraries[e.library];
                m.insert(
                    format!("{name}_library"),
                    Value::String(format!(
                        "{} {} ({})",
                        lib.manifest.name,
                        lib.manifest.version,
                        absolute(&lib.path).display()
                    )),
                );
            }
        }
        m.insert(
            "goal_policy".into(),
            Value::String(absolute(&b.goal_policy).display().to_string()),
        );
        // Which file exactly: an edited copy of a policy leaves a trace.
        if let Ok(bytes) = std::fs::read(&b.goal_policy) {
            m.insert(
                "goal_policy_sha256".into(),
                Value::String(crate::runtime::identity::sha256_hex(&bytes)),
            );
        }
        m.insert("decide_every".into(), Value::Integer(b.decide_every as i64));
        // Which detector this baseline perceived with, and its rates in full.
        if let Some((det, source)) = prep.detectors.get(bl.len()) {
            m.insert("detector".into(), Value::String(source.clone()));
            m.insert("detector_rates".into(), Value::try_from(&det.config)?);
        }
        m.insert(
            "approach_radius".into(),
            Value::Float(b.approach_radius as f64),
        );
        bl.push(Value::Table(m));
    }
    t.insert("baseline".into(), Value::Array(bl));
    t.insert("detector".into(), Value::try_from(&prep.lib.detector)?);
    t.insert("agent".into(), Value::try_from(&prep.opts.agent)?);
    let cam = &prep.opts.camera;
    let mut c = toml::map::Map::new();
    c.insert("width".into(), Value::Integer(cam.width as i64));
    c.insert("height".into(), Value::Integer(cam.height as i64));
    c.insert("hfov_deg".into(), Value::Float(cam.hfov_deg));
    c.insert("height_m".into(), Value::Float(cam.height_m));
    c.insert("min_depth".into(), Value::Float(cam.min_depth));
    c.insert("max_depth".into(), Value::Float(cam.max_depth));
    t.insert("camera".into(), Value::Table(c));
    Ok(toml::to_string(&Value::Table(t))?)
}
