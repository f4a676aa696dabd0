//! The run's setup rebuilt from its folder, so that `navlab report DIR` can
//! re-run a few episodes for their pictures long after the run.
//!
//! `identity.toml` records every file the run read by absolute path (the
//! experiment, the scene tables, each component's library, each goal script) and
//! the seed, camera and agent; that is enough to prepare the same run again. The
//! folders are taken from those paths (a library's folder as a plugin folder, a
//! goal script's folder as a scripts folder) after the ones given on the command
//! line. The rebuilt setup's identity is compared with the recorded one, and any
//! difference is shown on the page: pictures of a changed setup may not be the
//! run's episodes.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use crate::eval::EpisodeRecord;
use crate::runtime::identity::{RunIdentity, IDENTITY_FILE};
use crate::runtime::run::{available_cores, prepare, Prepared, RunOptions};

/// Folders given on the command line, searched before the recorded ones.
#[derive(Debug, Clone, Default)]
pub struct Flags {
    pub scenes: Option<PathBuf>,
    pub plugin_dirs: Vec<PathBuf>,
    pub script_dirs: Vec<PathBuf>,
}

/// The prepared run and the differences of its identity from the recorded one
/// (as notes for the page); `Err` says why it cannot be prepared.
pub fn prepare_from(
    dir: &Path,
    identity: Option<&RunIdentity>,
    records: &[EpisodeRecord],
    flags: &Flags,
) -> Result<(Prepared, Vec<String>), String> {
    let id = identity.ok_or_else(|| {
        format!(
            "{} has no {IDENTITY_FILE}, so nothing says which experiment, seed and plugins to \
             re-run the episodes with",
            dir.display()
        )
    })?;
    let experiment = PathBuf::from(&id.experiment.path);
    if !experiment.is_file() {
        return Err(format!(
            "the experiment {} recorded in {IDENTITY_FILE} is not there any more (moved or \
             deleted?)",
            experiment.display()
        ));
    }
    let scenes = match &flags.scenes {
        Some(s) => s.clone(),
        None => Path::new(&id.classes.path)
            .parent()
            .filter(|p| p.join("classes.toml").is_file())
            .map(Path::to_path_buf)
            .ok_or_else(|| {
                format!(
                    "the scenes folder of {} recorded in {IDENTITY_FILE} is not there any more; \
                     pass --scenes DIR",
                    id.classes.path
                )
            })?,
    };
    let mut plugin_dirs = flags.plugin_dirs.clone();
    let mut script_dirs = flags.script_dirs.clone();
    for b in &id.baselines {
        for c in [&b.mapper, &b.exploration, &b.planner] {
            push_parent(&mut plugin_dirs, &c.file.path);
        }
        push_parent(&mut script_dirs, &b.goal_policy.path);
    }
    let opts = RunOptions {
        episodes_per_group: episodes_per_group(records),
        jobs: available_cores(),
        seed: Some(id.seed),
        plugin_dirs,
        camera: id.camera,
        agent: id.agent.clone(),
        shard: None,
        script_dirs,
    };
    let mut prep = prepare(&scenes, &experiment, opts.clone()).map_err(|e| format!("{e:#}"))?;
    // A shard's folder holds episodes from anywhere in the selection: when the
    // count per group did not reach them all, take the whole set.
    let selected: std::collections::HashSet<&str> =
        prep.episodes.iter().map(|e| e.id.as_str()).collect();
    if records
        .iter()
        .any(|r| !selected.contains(r.episode.as_str()))
    {
        let whole = RunOptions {
            episodes_per_group: None,
            ..opts
        };
        prep = prepare(&scenes, &experiment, whole).map_err(|e| format!("{e:#}"))?;
    }
    let notes = match RunIdentity::of(&prep) {
        Ok(now) => {
            let d = id.diff(&now);
            if d.is_empty() {
                Vec::new()
            } else {
                vec![format!(
                    "The setup the episodes were re-run with differs from the run's ({} \
                     difference(s), recorded vs now): {}. The pictures may not show the run's \
                     episodes.",
                    d.len(),
                    d.iter()
                        .map(ToString::to_string)
                        .collect::<Vec<_>>()
                        .join("; ")
                )]
            }
        }
        Err(e) => vec![format!(
            "Could not compare the re-run's setup with the run's: {e}"
        )],
    };
    Ok((prep, notes))
}

fn push_parent(dirs: &mut Vec<PathBuf>, file: &str) {
    if let Some(p) = Path::new(file).parent() {
        if p.is_dir() && !dirs.iter().any(|d| d == p) {
            dirs.push(p.to_path_buf());
        }
    }
}

/// The `--episodes` that selects the logged episodes again: the most episodes
/// of one goal group (selection takes that many of each group, in a fixed
/// order, so every logged episode is among them).
fn episodes_per_group(records: &[EpisodeRecord]) -> Option<usize> {
    let mut per_group: BTreeMap<&'static str, BTreeSet<&str>> = BTreeMap::new();
    for r in records {
        per_group
            .entry(r.group.name())
            .or_default()
            .insert(&r.episode);
    }
    per_group.values().map(|s| s.len()).max()
}
