//! `navlab slurm EXPERIMENT --shards N --out DIR`: a run as a Slurm job array —
//! one shard per array task, each `navlab run --shard I/N --resume` into
//! `DIR/shards/I`, and a merge job into `DIR` that runs after the whole array
//! succeeded. `--submit` calls `sbatch`; `navlab slurm status DIR` reads the
//! shard folders (Slurm forgets finished jobs; the folders do not).
//!
//! Written into `DIR/slurm/`: `array.sbatch`, `merge.sbatch`, `submit.sh` (the
//! two `sbatch` calls, for submitting by hand), `slurm.toml` (what `status`
//! reads) and, after `--submit`, `jobs.toml` with the job ids. Every path in
//! the scripts is absolute: the tasks start in Slurm's working directory, on
//! whichever node they land.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};

use crate::eval::lock::OutDirLock;
use crate::eval::{read_records, RECORDS_FILE};
use crate::runtime::identity::absolute;
use crate::runtime::shard::{Shard, ShardManifest};

use super::merge::MERGED_FILE;

/// File name, inside `DIR/slurm/`, of what `status` reads.
pub const SLURM_FILE: &str = "slurm.toml";

#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SlurmArgs {
    #[command(subcommand)]
    pub command: Option<SlurmCommand>,
    #[command(flatten)]
    pub write: WriteArgs,
}

#[derive(clap::Subcommand, Debug)]
pub enum SlurmCommand {
    /// Which shards of a `navlab slurm` run are done, running, stopped or not
    /// started, and whether it is merged — read from the folders.
    Status {
        /// The --out of `navlab slurm`.
        dir: PathBuf,
    },
}

#[derive(clap::Args, Debug)]
pub struct WriteArgs {
    /// The experiment script.
    #[arg(required = true)]
    pub experiment: Option<PathBuf>,
    /// Number of shards (array tasks), at least 1.
    #[arg(long, required = true)]
    pub shards: Option<usize>,
    /// Output folder: shards in DIR/shards/I, scripts and logs in DIR/slurm, the
    /// merged run in DIR. Must be on a file system every node sees.
    #[arg(long, required = true)]
    pub out: Option<PathBuf>,
    /// Slurm partition (sbatch --partition).
    #[arg(long)]
    pub partition: Option<String>,
    /// Time limit per task (sbatch --time), e.g. 2:00:00.
    #[arg(long)]
    pub time: Option<String>,
    /// Cores per task; each shard runs that many --jobs.
    #[arg(long, default_value_t = 1)]
    pub cpus_per_task: usize,
    /// Episodes per goal group, as `navlab run --episodes`.
    #[arg(long)]
    pub episodes: Option<usize>,
    /// Run seed, as `navlab run --seed`.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Let shards with errored episodes count as succeeded (their records are
    /// merged; errored episodes count as failures).
    #[arg(long)]
    pub allow_errors: bool,
    /// The navlab binary the tasks run (default: this one).
    #[arg(long)]
    pub navlab: Option<PathBuf>,
    /// Submit with sbatch and print the job ids.
    #[arg(long)]
    pub submit: bool,
}

/// What `DIR/slurm/slurm.toml` holds.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlurmRun {
    pub experiment: String,
    pub shards: usize,
    /// `DIR/shards/I` for I in 0..shards.
    pub shard_dirs: Vec<String>,
    pub out: String,
}

pub fn slurm(
    root: &dyn Fn() -> Result<PathBuf>,
    a: &SlurmArgs,
    plugin_dirs: &[PathBuf],
    script_dirs: &[PathBuf],
) -> Result<()> {
    match &a.command {
        Some(SlurmCommand::Status { dir }) => status(dir),
        None => write(&root()?, &a.write, plugin_dirs, script_dirs),
    }
}

/// `s` quoted for a POSIX shell.
fn sh(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "/._-+=:,@%".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

fn path_arg(p: &Path) -> String {
    sh(&p.display().to_string())
}

fn write(
    scenes: &Path,
    a: &WriteArgs,
    plugin_dirs: &[PathBuf],
    script_dirs: &[PathBuf],
) -> Result<()> {
    let (experiment, shards, out) = match (&a.experiment, a.shards, &a.out) {
        (Some(e), Some(n), Some(o)) => (e, n, o),
        _ => bail!("navlab slurm needs EXPERIMENT, --shards N and --out DIR"),
    };
    if shards == 0 {
        bail!("--shards 0: a run has at least 1 shard");
    }
    if a.cpus_per_task == 0 {
        bail!("--cpus-per-task 0: a task needs at least 1 core");
    }
    if a.episodes == Some(0) {
        bail!("--episodes 0: a run needs at least 1 episode per goal group");
    }
    if !experiment.is_file() {
        bail!("{}: no such experiment script", experiment.display());
    }
    // Slurm expands `%` in --output paths and reads `\\` as an escape in
    // directives: such a folder would log somewhere else.
    if let Some(c) = out
        .display()
        .to_string()
        .chars()
        .find(|c| "%\\\n".contains(*c))
    {
        bail!(
            "--out {}: Slurm would misread a {c:?} in its log paths; choose a folder without it",
            out.display()
        );
    }
    if let Ok(text) = std::fs::read_to_string(out.join("slurm").join(SLURM_FILE)) {
        if let Ok(before) = toml::from_str::<SlurmRun>(&text) {
            if before.shards != shards {
                bail!(
                    "{} holds a navlab slurm run of {} shards; its shard folders cannot be \
                     resumed as {shards} shards: choose another --out (or --shards {})",
                    out.display(),
                    before.shards,
                    before.shards
                );
            }
        }
    }
    std::fs::create_dir_all(out.join("slurm"))
        .with_context(|| format!("cannot create {}", out.join("slurm").display()))?;
    let out = absolute(out);
    let experiment = absolute(experiment);
    let scenes = absolute(scenes);
    let navlab = match &a.navlab {
        Some(p) => absolute(p),
        None => std::env::current_exe().context("cannot find this navlab binary's path")?,
    };
    // A job name Slurm's directive parser takes whole.
    let name: String = experiment
        .file_stem()
        .map_or("run".into(), |s| s.to_string_lossy().to_string())
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    let slurm_dir = out.join("slurm");
    let shard_dir = |i: &str| out.join("shards").join(i);

    let mut global = format!("{} --scenes {}", path_arg(&navlab), path_arg(&scenes));
    for d in plugin_dirs {
        global.push_str(&format!(" --plugin-dir {}", path_arg(&absolute(d))));
    }
    for d in script_dirs {
        global.push_str(&format!(" --scripts {}", path_arg(&absolute(d))));
    }
    let mut run_flags = String::new();
    if let Some(n) = a.episodes {
        run_flags.push_str(&format!(" --episodes {n}"));
    }
    if let Some(s) = a.seed {
        run_flags.push_str(&format!(" --seed {s}"));
    }
    if a.allow_errors {
        run_flags.push_str(" --allow-errors");
    }
    let mut sbatch_opts = String::new();
    if let Some(p) = &a.partition {
        sbatch_opts.push_str(&format!("#SBATCH --partition={}\n", sh(p)));
    }
    if let Some(t) = &a.time {
        sbatch_opts.push_str(&format!("#SBATCH --time={}\n", sh(t)));
    }
    let array = format!(
        "#!/bin/bash\n\
         # One shard of `{name}` per array task, written by `navlab slurm`.\n\
         # A requeued or preempted task resumes its shard where it stopped (--resume).\n\
         #SBATCH --job-name=navlab-{name}\n\
         #SBATCH --array=0-{last}\n\
         #SBATCH --cpus-per-task={cpus}\n\
         #SBATCH --output={log}\n\
         #SBATCH --open-mode=append\n\
         #SBATCH --requeue\n\
         {sbatch_opts}\
         set -euo pipefail\n\
         i=\"$SLURM_ARRAY_TASK_ID\"\n\
         exec {global} run {exp} --shard \"$i/{shards}\" --out {shards_dir}/\"$i\" \
         --jobs \"${{SLURM_CPUS_PER_TASK:-1}}\" --resume{run_flags}\n",
        last = shards - 1,
        cpus = a.cpus_per_task,
        log = path_arg(&slurm_dir.join("shard-%a.out")),
        exp = path_arg(&experiment),
        shards_dir = path_arg(&out.join("shards")),
    );
    let dirs: Vec<PathBuf> = (0..shards).map(|i| shard_dir(&i.to_string())).collect();
    let merge = format!(
        "#!/bin/bash\n\
         # Merges the shards of `{name}` into {out}; submitted with\n\
         # --dependency=afterok:<array job> by submit.sh or `navlab slurm --submit`.\n\
         #SBATCH --job-name=navlab-{name}-merge\n\
         #SBATCH --cpus-per-task=1\n\
         #SBATCH --output={log}\n\
         #SBATCH --open-mode=append\n\
         {sbatch_opts}\
         set -euo pipefail\n\
         exec {global} merge {dirs} --out {out}\n",
        log = path_arg(&slurm_dir.join("merge.out")),
        dirs = dirs
            .iter()
            .map(|d| path_arg(d))
            .collect::<Vec<_>>()
            .join(" "),
        out = path_arg(&out),
    );
    let submit = format!(
        "#!/bin/bash\n\
         # Submits the shard array, then the merge after it succeeds. A failed shard\n\
         # cancels the merge (--kill-on-invalid-dep) instead of leaving it pending.\n\
         set -euo pipefail\n\
         array=$(sbatch --parsable {array})\n\
         array=${{array%%;*}}\n\
         merge=$(sbatch --parsable --dependency=afterok:\"$array\" --kill-on-invalid-dep=yes {merge})\n\
         merge=${{merge%%;*}}\n\
         echo \"array job $array, merge job $merge\"\n",
        array = path_arg(&slurm_dir.join("array.sbatch")),
        merge = path_arg(&slurm_dir.join("merge.sbatch")),
    );
    let files = [
        ("array.sbatch", array),
        ("merge.sbatch", merge),
        ("submit.sh", submit),
        (
            SLURM_FILE,
            toml::to_string(&SlurmRun {
                experiment: experiment.display().to_string(),
                shards,
                shard_dirs: dirs.iter().map(|d| d.display().to_string()).collect(),
                out: out.display().to_string(),
            })?,
        ),
    ];
    for (f, text) in &files {
        let p = slurm_dir.join(f);
        std::fs::write(&p, text).with_context(|| format!("cannot write {}", p.display()))?;
    }
    eprintln!(
        "wrote {}/array.sbatch ({shards} tasks), merge.sbatch, submit.sh, {SLURM_FILE}",
        slurm_dir.display()
    );
    if !a.submit {
        eprintln!(
            "submit with `bash {}` (or run again with --submit)",
            slurm_dir.join("submit.sh").display()
        );
        return Ok(());
    }
    let sbatch = |args: &[&str]| -> Result<String> {
        let o = Command::new("sbatch").args(args).output();
        let o = match o {
            Ok(o) => o,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => bail!(
                "--submit: `sbatch` is not on PATH (is this a Slurm login node?); the scripts \
                 are written: on a machine with Slurm, submit them with `bash {}`, or by hand: \
                 `sbatch --parsable {}`, then `sbatch --dependency=afterok:<array job id> \
                 --kill-on-invalid-dep=yes {}`",
                slurm_dir.join("submit.sh").display(),
                slurm_dir.join("array.sbatch").display(),
                slurm_dir.join("merge.sbatch").display()
            ),
            Err(e) => return Err(e).context("cannot start sbatch"),
        };
        if !o.status.success() {
            bail!(
                "sbatch {} failed ({}): {}",
                args.join(" "),
                o.status,
                String::from_utf8_lossy(&o.stderr).trim()
            );
        }
        let id = String::from_utf8_lossy(&o.stdout).trim().to_string();
        // `--parsable` prints `id` or `id;cluster`.
        Ok(id.split(';').next().unwrap_or_default().to_string())
    };
    let array_p = slurm_dir.join("array.sbatch").display().to_string();
    let merge_p = slurm_dir.join("merge.sbatch").display().to_string();
    let array_id = sbatch(&["--parsable", &array_p])?;
    let dependency = format!("--dependency=afterok:{array_id}");
    let merge_id = sbatch(&[
        "--parsable",
        &dependency,
        "--kill-on-invalid-dep=yes",
        &merge_p,
    ])
    .with_context(|| {
        format!(
            "the shard array is queued as job {array_id}, but its merge job is not; submit \
                 it with `sbatch {dependency} --kill-on-invalid-dep=yes {merge_p}`"
        )
    })?;
    std::fs::write(
        slurm_dir.join("jobs.toml"),
        format!("array = \"{array_id}\"\nmerge = \"{merge_id}\"\n"),
    )
    .with_context(|| format!("cannot write {}", slurm_dir.join("jobs.toml").display()))?;
    println!("array job {array_id}, merge job {merge_id}");
    Ok(())
}

/// How far one shard got.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ShardState {
    /// No folder or no `shard.toml` yet (pending in the queue, or never submitted).
    NotStarted,
    /// A process holds the folder's lock.
    Running {
        done: usize,
        of: usize,
        holder: String,
    },
    /// Every pair recorded and the run ended; `errored` of them errored.
    Done { of: usize, errored: usize },
    /// The task wrote its log but no `shard.toml`: it failed before its first
    /// episode (a plugin, model or scene missing on the node, say).
    FailedAtStart,
    /// The folder holds another shard (of an earlier run with other --shards).
    Other { holds: String },
    /// Not running and not finished: failed, cancelled, preempted or out of time.
    Stopped { done: usize, of: usize },
}

/// The state of shard `expected` in `dir`, whose Slurm task logs to `log`.
pub fn shard_state(dir: &Path, expected: Shard, log: &Path) -> Result<ShardState> {
    let Some(m) = ShardManifest::load(dir)? else {
        let logged = std::fs::metadata(log).is_ok_and(|m| m.len() > 0);
        return Ok(if logged && OutDirLock::holder(dir)?.is_none() {
            ShardState::FailedAtStart
        } else {
            ShardState::NotStarted
        });
    };
    if m.shard != expected {
        return Ok(ShardState::Other {
            holds: m.shard.to_string(),
        });
    }
    let of = m.pairs.len();
    let records = dir.join(RECORDS_FILE);
    let done = if records.is_file() {
        read_records(&records)?.0.len()
    } else {
        0
    };
    Ok(match OutDirLock::holder(dir)? {
        Some(holder) => ShardState::Running { done, of, holder },
        None if m.finished => ShardState::Done {
            of,
            errored: m.errored,
        },
        None => ShardState::Stopped { done, of },
    })
}

fn status(dir: &Path) -> Result<()> {
    let path = dir.join("slurm").join(SLURM_FILE);
    let text = std::fs::read_to_string(&path).with_context(|| {
        format!(
            "{}: cannot read it; is {} the --out of a `navlab slurm` run?",
            path.display(),
            dir.display()
        )
    })?;
    let run: SlurmRun = toml::from_str(&text)
        .map_err(|e| anyhow::anyhow!("{}: not a navlab slurm run: {e}", path.display()))?;
    let mut counts = [0usize; 4];
    let last_line = |log: &Path| {
        std::fs::read_to_string(log)
            .ok()
            .and_then(|t| {
                t.lines()
                    .rev()
                    .find(|l| !l.trim().is_empty())
                    .map(str::to_string)
            })
            .map(|l| format!("; last line of {}: {l}", log.display()))
            .unwrap_or_default()
    };
    for (i, d) in run.shard_dirs.iter().enumerate() {
        let log = dir.join("slurm").join(format!("shard-{i}.out"));
        let expected = Shard {
            index: i,
            count: run.shards,
        };
        let state = shard_state(Path::new(d), expected, &log)?;
        let line = match &state {
            ShardState::NotStarted => {
                counts[0] += 1;
                "not started".to_string()
            }
            ShardState::Running { done, of, holder } => {
                counts[1] += 1;
                format!("running, {done} of {of} pairs ({holder})")
            }
            ShardState::Done { of, errored: 0 } => {
                counts[2] += 1;
                format!("done, {of} pairs")
            }
            ShardState::Done { of, errored } => {
                counts[2] += 1;
                format!(
                    "done, {of} pairs, {errored} errored (without --allow-errors the task \
                     failed and the merge job was cancelled; `navlab merge` by hand counts them \
                     as failures)"
                )
            }
            ShardState::Stopped { done, of } => {
                counts[3] += 1;
                format!(
                    "stopped (failed, cancelled or preempted), {done} of {of} pairs{}",
                    last_line(&log)
                )
            }
            ShardState::FailedAtStart => {
                counts[3] += 1;
                format!("failed before its first episode{}", last_line(&log))
            }
            ShardState::Other { holds } => {
                counts[3] += 1;
                format!(
                    "{d} holds shard {holds}, not this run's shard (an earlier run with other \
                     --shards?)"
                )
            }
        };
        println!("shard {i}/{}: {line}", run.shards);
    }
    let merged = dir.join(MERGED_FILE).is_file();
    println!(
        "{} done, {} running, {} stopped, {} not started; {}",
        counts[2],
        counts[1],
        counts[3],
        counts[0],
        if merged {
            format!("merged into {}", dir.display())
        } else {
            "not merged".to_string()
        }
    );
    Ok(())
}
