//! `report.html`: one self-contained page per run folder (`navlab run`'s or
//! `navlab merge`'s `--out`) with the summary and paired tables, per-class success
//! bars, success-within-t-steps curves, the failure table and a strip of episode
//! pictures.
//!
//! The numbers come from [`crate::eval::report::Report`], the same cells the
//! terminal table prints; this module only lays them out. The page has no
//! external reference of any kind (styles inline, charts inline SVG, pictures
//! `data:` URIs), so it opens the same from an archive, a mail or a cluster's
//! scratch folder.
//!
//! * [`figures`] — the charts' numbers (per-class success, success within t).
//! * [`svg`] — the charts drawn as inline SVG.
//! * [`thumbnails`] — which episodes to picture, their re-runs and PNGs.
//! * [`rerun`] — the run's setup rebuilt from its folder, for `navlab report DIR`.
//! * [`html`] — escaping and the page itself.

pub mod figures;
pub mod html;
pub mod rerun;
pub mod svg;
pub mod thumbnails;

use std::path::{Path, PathBuf};
use std::time::SystemTime;

use anyhow::{bail, Context, Result};

use crate::eval::report::summary_csv;
use crate::eval::{read_records, EpisodeRecord, Report, RECORDS_FILE};
use crate::runtime::identity::{absolute, RunIdentity, IDENTITY_FILE};
use crate::runtime::run::Prepared;
use crate::runtime::shard::ShardManifest;

/// The page's file name inside the run folder.
pub const REPORT_FILE: &str = "report.html";

/// What a run folder holds, read once.
pub struct RunFolder {
    pub dir: PathBuf,
    /// Every record of `episodes.jsonl`, sorted by key (the order `navlab run`
    /// and `navlab merge` build their summaries from).
    pub records: Vec<EpisodeRecord>,
    pub identity: Option<RunIdentity>,
    pub run_toml: Option<toml::Table>,
    /// `navlab merge`'s `merged.toml`: how many shards.
    pub merged_shards: Option<usize>,
    /// A shard folder's shard, `I/N`.
    pub shard: Option<String>,
}

impl RunFolder {
    /// Reads `dir`; refuses a folder that is not a run's output, naming what is
    /// missing.
    pub fn open(dir: &Path) -> Result<RunFolder> {
        if !dir.is_dir() {
            bail!(
                "{} is not a folder: give the --out folder of a `navlab run` or `navlab merge`",
                dir.display()
            );
        }
        let path = dir.join(RECORDS_FILE);
        if !path.is_file() {
            bail!(
                "{} has no {RECORDS_FILE}: is it a navlab run output folder?",
                dir.display()
            );
        }
        let (mut records, _) = read_records(&path)?;
        if records.is_empty() {
            bail!(
                "{} holds no episode records: nothing to report (did the run finish any episode?)",
                path.display()
            );
        }
        records.sort_by_key(|r| r.key());
        let identity = RunIdentity::load(dir)?;
        let run_toml = match std::fs::read_to_string(dir.join("run.toml")) {
            Ok(text) => Some(text.parse::<toml::Table>().with_context(|| {
                format!(
                    "{}: not the run.toml of a navlab run",
                    dir.join("run.toml").display()
                )
            })?),
            Err(_) => None,
        };
        let merged_shards = std::fs::read_to_string(dir.join(crate::commands::merge::MERGED_FILE))
            .ok()
            .and_then(|t| t.parse::<toml::Table>().ok())
            .and_then(|t| t.get("shard")?.as_array().map(Vec::len));
        let shard = ShardManifest::load(dir)
            .ok()
            .flatten()
            .map(|m| m.shard.to_string());
        Ok(RunFolder {
            dir: dir.to_path_buf(),
            records,
            identity,
            run_toml,
            merged_shards,
            shard,
        })
    }

    /// The baselines in the experiment's order (the first is the reference of
    /// the paired block); without an identity, in order of first record.
    pub fn baselines(&self) -> Vec<String> {
        if let Some(id) = &self.identity {
            return id.baselines.iter().map(|b| b.name.clone()).collect();
        }
        let mut out: Vec<String> = Vec::new();
        for r in &self.records {
            if !out.contains(&r.baseline) {
                out.push(r.baseline.clone());
            }
        }
        out
    }

    /// The run seed (also the bootstrap's, as in `navlab run`).
    pub fn seed(&self) -> u64 {
        self.identity
            .as_ref()
            .map(|i| i.seed)
            .or_else(|| {
                self.run_toml
                    .as_ref()
                    .and_then(|t| t.get("seed")?.as_integer())
                    .map(|s| s as u64)
            })
            .unwrap_or(0)
    }

    fn run_toml_str(&self, key: &str) -> Option<String> {
        self.run_toml
            .as_ref()
            .and_then(|t| t.get(key)?.as_str().map(String::from))
    }

    /// The experiment script's path as the run recorded it.
    pub fn experiment(&self) -> Option<String> {
        self.run_toml_str("experiment")
            .or_else(|| self.identity.as_ref().map(|i| i.experiment.path.clone()))
    }
}

/// Where the thumbnails come from.
pub enum Rerun<'a> {
    /// The run's own prepared setup (`navlab run`, right after its episodes).
    Prepared(&'a Prepared),
    /// No setup to re-run with, and why (shown on the page instead of the strip).
    Unavailable(String),
}

/// What [`write`] wrote.
#[derive(Debug)]
pub struct Written {
    pub html: PathBuf,
    /// Pictures on the page (and in `DIR/report/`).
    pub pictures: usize,
    /// Why some or all episodes have no picture, or their re-run differed.
    pub problems: Vec<String>,
}

/// Writes `DIR/report.html` for `folder`, with `report` built from
/// `folder.records` the way the run built its table, and thumbnails from
/// `rerun`. `notes` are shown under the header.
pub fn write(
    folder: &RunFolder,
    report: &Report,
    rerun: Rerun,
    mut notes: Vec<String>,
) -> Result<Written> {
    // The numbers on the page are the summary's; if they are not the ones in
    // summary.csv (another --bootstrap, records added since), say so.
    if let Ok(csv) = std::fs::read_to_string(folder.dir.join("summary.csv")) {
        if csv != summary_csv(report) {
            notes.push(format!(
                "These numbers differ from summary.csv: the run was summarised with another \
                 --bootstrap ({} resamples here) or from other records.",
                report.bootstrap.resamples
            ));
        }
    }
    let records = &folder.records;
    let baselines = &report.baselines;
    let max_steps = folder
        .identity
        .as_ref()
        .map(|i| i.agent.max_steps)
        .unwrap_or(0)
        .max(records.iter().map(|r| r.steps).max().unwrap_or(0));
    let class_bars = svg::class_bars(&figures::ClassSuccess::of(records, baselines));
    let success_lines = svg::success_lines(&figures::success_curves(records, baselines, max_steps));

    let mut problems = Vec::new();
    let thumbnails = match rerun {
        Rerun::Unavailable(why) => {
            problems.push(why.clone());
            Err(why)
        }
        Rerun::Prepared(prep) => {
            let mine: Vec<EpisodeRecord> = records
                .iter()
                .filter(|r| baselines.contains(&r.baseline))
                .cloned()
                .collect();
            let chosen = thumbnails::choose(&mine, folder.seed());
            let thumbs = thumbnails::render(&folder.dir, prep, chosen)?;
            for t in &thumbs {
                let who = format!("{} / {}", t.logged.baseline, t.logged.episode);
                match &t.result {
                    Err(why) => problems.push(format!("{who}: {why}")),
                    Ok(d) if !d.differs.is_empty() => problems.push(format!(
                        "{who}: the re-run differs from the logged record: {}",
                        d.differs.join("; ")
                    )),
                    Ok(_) => {}
                }
            }
            Ok(thumbs)
        }
    };
    let pictures = thumbnails
        .as_ref()
        .map_or(0, |t| t.iter().filter(|t| t.result.is_ok()).count());

    let page = html::Page {
        title: title(folder),
        facts: facts(folder, report),
        notes,
        report,
        class_bars,
        success_lines,
        thumbnails,
    };
    let path = folder.dir.join(REPORT_FILE);
    std::fs::write(&path, html::render(&page))
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(Written {
        html: path,
        pictures,
        problems,
    })
}

fn title(folder: &RunFolder) -> String {
    let name = folder
        .experiment()
        .and_then(|e| {
            Path::new(&e)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
        })
        .unwrap_or_else(|| "run".into());
    format!("navlab report: {name}")
}

/// The header's (label, value) pairs.
fn facts(folder: &RunFolder, report: &Report) -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = Vec::new();
    let mut add = |k: &str, v: String| out.push((k.to_string(), v));
    add(
        "experiment",
        folder
            .experiment()
            .unwrap_or_else(|| "(not recorded)".into()),
    );
    let episodes = {
        let mut ids: Vec<&str> = folder.records.iter().map(|r| r.episode.as_str()).collect();
        ids.sort_unstable();
        ids.dedup();
        ids.len()
    };
    let set = folder
        .identity
        .as_ref()
        .map(|i| i.episode_set.clone())
        .or_else(|| folder.run_toml_str("episode_set"));
    add(
        "episodes",
        format!(
            "{episodes} per baseline{}, {} records",
            set.map(|s| format!(" from the set `{s}`"))
                .unwrap_or_default(),
            folder.records.len()
        ),
    );
    add("baselines", report.baselines.join(", "));
    add("seed", folder.seed().to_string());
    if let Some(n) = folder.merged_shards {
        add("merged", format!("from {n} shards by `navlab merge`"));
    }
    if let Some(s) = &folder.shard {
        add(
            "shard",
            format!("{s} (this folder holds one shard's pairs only)"),
        );
    }
    let run_date = std::fs::metadata(folder.dir.join(RECORDS_FILE))
        .and_then(|m| m.modified())
        .map(utc_minutes)
        .unwrap_or_else(|_| "(unknown)".into());
    add("run finished", run_date);
    add("report written", utc_minutes(SystemTime::now()));
    let run_version = folder
        .run_toml_str("navlab_version")
        .or_else(|| folder.identity.as_ref().map(|i| i.navlab_version.clone()))
        .unwrap_or_else(|| "(not recorded)".into());
    add(
        "navlab version",
        format!(
            "{run_version} (run), {} (report)",
            env!("CARGO_PKG_VERSION")
        ),
    );
    add("folder", absolute(&folder.dir).display().to_string());
    if folder.identity.is_none() {
        add("identity", format!("no {IDENTITY_FILE} in the folder"));
    }
    out
}

/// `YYYY-MM-DD HH:MM UTC`: [`crate::eval::lock::utc_time`] without the seconds; a
/// clock before 1970 shows as the epoch.
pub fn utc_minutes(t: SystemTime) -> String {
    let secs = t
        .duration_since(SystemTime::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let full = crate::eval::lock::utc_time(secs); // "YYYY-MM-DD hh:mm:ss UTC"
    format!("{} UTC", &full[..16])
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn dates_are_utc_calendar_dates() {
        let at = |s: u64| utc_minutes(SystemTime::UNIX_EPOCH + Duration::from_secs(s));
        assert_eq!(at(0), "1970-01-01 00:00 UTC");
        // 2000-02-29 (a leap day of a century year) 12:34.
        assert_eq!(at(951_827_640), "2000-02-29 12:34 UTC");
        // 2026-12-16 23:59.
        assert_eq!(at(1_797_465_540), "2026-12-16 23:59 UTC");
    }
}
