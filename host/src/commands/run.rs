//! `navlab run`: every baseline of an experiment on the same episodes; the table on
//! stdout and `episodes.jsonl`, `summary.csv`, `summary.md`, `run.toml` in `--out`.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use navlab_plugin_api::Role;

use crate::eval::stats::DEFAULT_RESAMPLES;
use crate::eval::{render_table, write_summary_csv, write_summary_md, RecordLog, Report};
use crate::runtime::run::{prepare, RunOptions};
use crate::sim::agent::AgentConfig;
use crate::sim::camera::CameraConfig;

#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// The experiment script (scripts/experiments/*.rhai).
    pub experiment: PathBuf,
    /// Episodes per goal group (big, small); default: the whole set.
    #[arg(long)]
    pub episodes: Option<usize>,
    /// Output folder.
    #[arg(long, default_value = "out/run")]
    pub out: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Run seed (overrides the experiment's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Continue an interrupted run in --out without redoing finished episodes.
    #[arg(long)]
    pub resume: bool,
    /// Bootstrap resamples for the intervals.
    #[arg(long, default_value_t = DEFAULT_RESAMPLES)]
    pub bootstrap: usize,
}

pub fn run(root: &Path, a: &RunArgs, plugin_dirs: &[PathBuf]) -> Result<()> {
    let started = Instant::now();
    let opts = RunOptions {
        episodes_per_group: a.episodes,
        jobs: a
            .jobs
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
        seed: a.seed,
        plugin_dirs: plugin_dirs.to_vec(),
        camera: CameraConfig::default(),
        agent: AgentConfig::default(),
    };
    let prep = prepare(root, &a.experiment, opts)?;
    let (mut log, previous) = RecordLog::open(&a.out, a.resume)?;
    if !log.recovery().is_clean() {
        eprintln!("warning: {}", log.recovery());
    }
    let done: HashSet<(String, String)> = previous.iter().map(|r| r.key()).collect();
    std::fs::write(a.out.join("run.toml"), run_toml(&prep, a)?)
        .with_context(|| format!("cannot write {}", a.out.join("run.toml").display()))?;
    eprintln!(
        "{}: {} baselines x {} episodes ({} already done), {} jobs",
        prep.exp.name,
        prep.exp.baselines.len(),
        prep.episodes.len(),
        done.len(),
        prep.opts.jobs
    );
    let mut fresh = Vec::new();
    prep.run_all(&done, |rec| {
        log.append(rec)?;
        fresh.push(rec.clone());
        Ok(())
    })?;
    let wanted: HashSet<String> = prep.episodes.iter().map(|e| e.id.clone()).collect();
    let mut records: Vec<_> = previous
        .into_iter()
        .chain(fresh)
        .filter(|r| wanted.contains(&r.episode))
        .collect();
    records.sort_by_key(|r| r.key());
    let names: Vec<String> = prep.exp.baselines.iter().map(|b| b.name.clone()).collect();
    let report = Report::build(&records, &names, a.bootstrap, prep.seed);
    let table = render_table(&report);
    print!("{table}");
    let secs = started.elapsed().as_secs_f64();
    let header = format!(
        "Experiment `{}` on episode set `{}` ({} episodes per baseline), seed {}.\n\nCommand: `navlab run {}{}` — {:.0} s on {} jobs.\nDetector and agent settings: `run.toml`.",
        prep.exp.name,
        prep.exp.episodes,
        prep.episodes.len(),
        prep.seed,
        a.experiment.display(),
        a.episodes.map(|n| format!(" --episodes {n}")).unwrap_or_default(),
        secs,
        prep.opts.jobs
    );
    write_summary_csv(&a.out.join("summary.csv"), &report)?;
    write_summary_md(&a.out.join("summary.md"), &report, &header)?;
    eprintln!(
        "wrote {}/episodes.jsonl, summary.csv, summary.md, run.toml ({secs:.0} s)",
        a.out.display()
    );
    Ok(())
}

/// Everything that determines the numbers besides the code: seed, episodes,
/// baselines with their parameters, detector rates, camera and agent.
fn run_toml(prep: &crate::runtime::run::Prepared, a: &RunArgs) -> Result<String> {
    use toml::Value;
    let mut t = toml::map::Map::new();
    t.insert(
        "experiment".into(),
        Value::String(a.experiment.display().to_string()),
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
                        lib.path.display()
                    )),
                );
            }
        }
        m.insert(
            "goal_policy".into(),
            Value::String(b.goal_policy.display().to_string()),
        );
        m.insert("decide_every".into(), Value::Integer(b.decide_every as i64));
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
