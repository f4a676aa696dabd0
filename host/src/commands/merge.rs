//! `navlab merge DIR... --out DIR`: the shard folders of one run joined into what
//! a single `navlab run` of it writes — `episodes.jsonl` in the canonical order
//! and `summary.csv` byte for byte, `summary.md` (its header names the shards),
//! `identity.toml` and `run.toml`, plus `merged.toml` listing the shards.
//!
//! Nothing is merged unless the shards provably belong together: every shard
//! folder has a `shard.toml` and an `identity.toml`; the identities are equal
//! (the first difference is named, shard by shard); the shard count and
//! `--episodes` agree; every shard `0..N` is there exactly once; no pair is
//! recorded twice; every shard recorded every pair it owns (the missing ones are
//! listed by shard) and nothing else; no log ends in a truncated line (a shard
//! interrupted while writing: resume it first).

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

use crate::eval::lock::OutDirLock;
use crate::eval::stats::DEFAULT_RESAMPLES;
use crate::eval::{
    read_records, render_table, write_records_sorted, write_summary_csv, write_summary_md,
    EpisodeRecord, Report, RECORDS_FILE,
};
use crate::runtime::identity::{RunIdentity, IDENTITY_FILE};
use crate::runtime::shard::{ShardManifest, SHARD_FILE};

/// File name of the list of merged shards in the merge's output folder.
pub const MERGED_FILE: &str = "merged.toml";

#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// The shard folders (the --out of each `navlab run --shard I/N`).
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
    /// Output folder for the merged run.
    #[arg(long)]
    pub out: PathBuf,
    /// Bootstrap resamples for the intervals (as `navlab run`'s default, to
    /// reproduce its summaries).
    #[arg(long, default_value_t = DEFAULT_RESAMPLES)]
    pub bootstrap: usize,
}

/// What `merged.toml` holds.
#[derive(serde::Serialize)]
struct MergedFrom {
    shard: Vec<MergedShard>,
}

#[derive(serde::Serialize)]
struct MergedShard {
    shard: String,
    dir: String,
    records: usize,
}

/// One shard folder, read and checked on its own.
struct ShardDir {
    dir: PathBuf,
    manifest: ShardManifest,
    identity: RunIdentity,
    records: Vec<EpisodeRecord>,
    run_toml: Option<String>,
}

/// The command that finishes the shard in `dir`: the same shard, `--episodes`
/// and seed, so that the resume is accepted.
fn resume_hint(dir: &Path, m: &ShardManifest, id: &RunIdentity) -> String {
    format!(
        "navlab run {} --shard {}{} --seed {} --resume --out {}",
        id.experiment.path,
        m.shard,
        m.episodes_per_group
            .map(|n| format!(" --episodes {n}"))
            .unwrap_or_default(),
        id.seed,
        dir.display()
    )
}

fn read_shard(dir: &Path) -> Result<ShardDir> {
    let manifest = ShardManifest::load(dir)?.with_context(|| {
        format!(
            "{}: no {SHARD_FILE}, so not the folder of a `navlab run --shard I/N` \
             (was it started, and is this its --out?)",
            dir.display()
        )
    })?;
    let identity = RunIdentity::load(dir)?.with_context(|| {
        format!(
            "{}: no {IDENTITY_FILE}, so nothing says which run its records belong to",
            dir.display()
        )
    })?;
    let path = dir.join(RECORDS_FILE);
    let (records, recovery) = if path.is_file() {
        read_records(&path)?
    } else {
        Default::default()
    };
    if let Some(line) = recovery.dropped_last_line {
        bail!(
            "{}:{line}: the last line is truncated (shard {} was interrupted while writing \
             it); resume the shard with `{}`, then merge again",
            path.display(),
            manifest.shard,
            resume_hint(dir, &manifest, &identity)
        );
    }
    if let Some(d) = recovery.duplicates.first() {
        bail!(
            "{}:{}: repeats baseline `{}`, episode `{}` of line {}; a shard's log holds each \
             pair once — remove one of the lines, then merge again",
            path.display(),
            d.line,
            d.baseline,
            d.episode,
            d.first_line
        );
    }
    let run_toml = std::fs::read_to_string(dir.join("run.toml")).ok();
    Ok(ShardDir {
        dir: dir.to_path_buf(),
        manifest,
        identity,
        records,
        run_toml,
    })
}

/// Checks that `shards` are the complete, consistent shards of one run and
/// returns their records.
fn check_shards(shards: &[ShardDir]) -> Result<Vec<EpisodeRecord>> {
    let first = &shards[0];
    let count = first.manifest.shard.count;
    for s in &shards[1..] {
        let differences = first.identity.diff(&s.identity);
        if !differences.is_empty() {
            bail!(
                "{} and {} are shards of different runs ({} difference(s), first vs second):\n  - {}",
                first.dir.display(),
                s.dir.display(),
                differences.len(),
                differences
                    .iter()
                    .map(ToString::to_string)
                    .collect::<Vec<_>>()
                    .join("\n  - ")
            );
        }
        if s.manifest.shard.count != count {
            bail!(
                "{} is shard {} but {} is shard {}: a run is split into one number of shards",
                first.dir.display(),
                first.manifest.shard,
                s.dir.display(),
                s.manifest.shard
            );
        }
        if s.manifest.episodes_per_group != first.manifest.episodes_per_group {
            let show = |n: Option<usize>| n.map_or("(all)".to_string(), |n| n.to_string());
            bail!(
                "{} ran with --episodes {} but {} with --episodes {}: different selections \
                 of the episode set",
                first.dir.display(),
                show(first.manifest.episodes_per_group),
                s.dir.display(),
                show(s.manifest.episodes_per_group)
            );
        }
    }
    let mut by_index: BTreeMap<usize, &ShardDir> = BTreeMap::new();
    for s in shards {
        if let Some(other) = by_index.insert(s.manifest.shard.index, s) {
            bail!(
                "{} and {} are both shard {}: give each shard's folder once",
                other.dir.display(),
                s.dir.display(),
                s.manifest.shard
            );
        }
    }
    let missing: Vec<String> = (0..count)
        .filter(|i| !by_index.contains_key(i))
        .map(|i| format!("{i}/{count}"))
        .collect();
    if !missing.is_empty() {
        bail!(
            "{} of {count} shard folder(s) given; missing shard(s) {}",
            shards.len(),
            missing.join(", ")
        );
    }
    let total: usize = shards.iter().map(|s| s.manifest.pairs.len()).sum();
    let expected = first.identity.baselines.len() * first.manifest.episodes;
    if total != expected {
        bail!(
            "the shards own {total} pairs between them, but the run has {expected} ({} \
             baselines x {} episodes): their manifests do not partition one run",
            first.identity.baselines.len(),
            first.manifest.episodes
        );
    }
    // Pairs: each recorded once, by its owner, and every owned pair recorded.
    let mut owner: HashMap<(String, String), usize> = HashMap::new();
    for s in shards {
        for p in &s.manifest.pairs {
            if let Some(i) = owner.insert(
                (p.baseline.clone(), p.episode.clone()),
                s.manifest.shard.index,
            ) {
                bail!(
                    "baseline `{}`, episode `{}` is owned by shard {i}/{count} and by shard {} \
                     ({}): the shards' manifests do not partition one run",
                    p.baseline,
                    p.episode,
                    s.manifest.shard,
                    s.dir.display()
                );
            }
        }
    }
    let mut seen: HashMap<(String, String), &Path> = HashMap::new();
    let mut gaps = Vec::new();
    for s in shards {
        for r in &s.records {
            let key = r.key();
            if let Some(dir) = seen.insert(key.clone(), &s.dir) {
                bail!(
                    "baseline `{}`, episode `{}` is recorded in {} and in {}: refusing to \
                     merge a pair twice",
                    key.0,
                    key.1,
                    dir.display(),
                    s.dir.display()
                );
            }
            if owner.get(&key) != Some(&s.manifest.shard.index) {
                bail!(
                    "{}: baseline `{}`, episode `{}` is not one of shard {}'s pairs (a record \
                     of another run?)",
                    s.dir.join(RECORDS_FILE).display(),
                    key.0,
                    key.1,
                    s.manifest.shard
                );
            }
        }
        let absent: Vec<String> = s
            .manifest
            .pairs
            .iter()
            .filter(|p| !seen.contains_key(&(p.baseline.clone(), p.episode.clone())))
            .map(|p| format!("{} {}", p.baseline, p.episode))
            .collect();
        if !absent.is_empty() {
            let shown = absent
                .iter()
                .take(5)
                .cloned()
                .collect::<Vec<_>>()
                .join(", ");
            gaps.push(format!(
                "shard {} ({}): {} of {} pair(s) missing: {shown}{}; finish it with `{}`",
                s.manifest.shard,
                s.dir.display(),
                absent.len(),
                s.manifest.pairs.len(),
                if absent.len() > 5 { ", …" } else { "" },
                resume_hint(&s.dir, &s.manifest, &s.identity)
            ));
        }
    }
    if !gaps.is_empty() {
        bail!(
            "the run is incomplete; finish these shards, then merge again:\n  - {}",
            gaps.join("\n  - ")
        );
    }
    Ok(shards.iter().flat_map(|s| s.records.clone()).collect())
}

pub fn merge(a: &MergeArgs) -> Result<()> {
    let shards = a
        .shards
        .iter()
        .map(|d| read_shard(d))
        .collect::<Result<Vec<_>>>()?;
    let records = check_shards(&shards)?;
    let first = &shards[0];
    let _lock = OutDirLock::acquire(&a.out, &format!("navlab merge --out {}", a.out.display()))?;
    // A merge again (a requeued merge job) may replace an earlier merge of the
    // same run; anything else in --out is someone's results.
    let merged_before = a.out.join(MERGED_FILE).is_file();
    if let Some(existing) = RunIdentity::load(&a.out)? {
        let differences = existing.diff(&first.identity);
        if !differences.is_empty() || !merged_before {
            bail!(
                "{} already holds {}; merge into another --out",
                a.out.display(),
                if differences.is_empty() {
                    "the results of a run (not of a merge)".to_string()
                } else {
                    format!("another run ({})", differences[0])
                }
            );
        }
    } else if a.out.join(RECORDS_FILE).is_file() && !merged_before {
        bail!(
            "{} already holds {RECORDS_FILE} without an {IDENTITY_FILE}; merge into another --out",
            a.out.display()
        );
    }
    // The merge's mark goes first: a merge interrupted after it can be run again
    // into the same folder (the check above), one interrupted before it left
    // nothing behind.
    let mut by_index: Vec<&ShardDir> = shards.iter().collect();
    by_index.sort_by_key(|s| s.manifest.shard.index);
    let list = MergedFrom {
        shard: by_index
            .iter()
            .map(|s| MergedShard {
                shard: s.manifest.shard.to_string(),
                dir: crate::runtime::identity::absolute(&s.dir)
                    .display()
                    .to_string(),
                records: s.records.len(),
            })
            .collect(),
    };
    let text = format!(
        "# The shard folders this run was merged from.\n{}",
        toml::to_string(&list)?
    );
    std::fs::write(a.out.join(MERGED_FILE), text)
        .with_context(|| format!("cannot write {}", a.out.join(MERGED_FILE).display()))?;
    write_records_sorted(&a.out, &records)?;
    first.identity.save(&a.out)?;
    if let Some(t) = &first.run_toml {
        std::fs::write(a.out.join("run.toml"), t)
            .with_context(|| format!("cannot write {}", a.out.join("run.toml").display()))?;
    }
    let mut sorted = records;
    sorted.sort_by_key(|r| r.key());
    let names: Vec<String> = first
        .identity
        .baselines
        .iter()
        .map(|b| b.name.clone())
        .collect();
    let report = Report::build(&sorted, &names, a.bootstrap, first.identity.seed);
    print!("{}", render_table(&report));
    let m = &first.manifest;
    let header = format!(
        "Experiment `{}` on episode set `{}` ({} episodes per baseline), seed {}.\n\nMerged \
         from {} shards by `navlab merge`.\nDetector and agent settings: `run.toml`.",
        m.experiment, first.identity.episode_set, m.episodes, first.identity.seed, m.shard.count
    );
    write_summary_csv(&a.out.join("summary.csv"), &report)?;
    write_summary_md(&a.out.join("summary.md"), &report, &header)?;
    eprintln!(
        "merged {} shards ({} records) into {}/episodes.jsonl, summary.csv, summary.md, run.toml, \
         {IDENTITY_FILE}, {MERGED_FILE}",
        shards.len(),
        sorted.len(),
        a.out.display()
    );
    Ok(())
}
