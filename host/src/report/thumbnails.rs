//! The report's thumbnail strip: a few episodes — the best, the worst and a seeded
//! random sample — re-run with a trace and drawn as `navlab episode` draws them
//! ([`episode_map::picture`]).
//!
//! The log keeps no trajectories, so a picture needs the episode again; episodes
//! are pure functions of (scene, episode, baseline, seed), so the re-run must
//! reproduce the logged record, and a re-run that does not is reported on the
//! page rather than hidden. Only [`MAX_THUMBNAILS`] episodes are re-run, so the
//! report costs a small, bounded fraction of the run.

use std::io::Cursor;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rayon::prelude::*;

use crate::eval::{EpisodeRecord, Outcome};
use crate::imaging::episode_map;
use crate::runtime::episode::Trace;
use crate::runtime::run::Prepared;

/// How many of each kind are picked, at most.
pub const BEST: usize = 2;
pub const WORST: usize = 2;
pub const RANDOM: usize = 4;
pub const MAX_THUMBNAILS: usize = BEST + WORST + RANDOM;

/// The folder beside `report.html` that keeps the thumbnails as PNG files.
pub const THUMBNAIL_DIR: &str = "report";

/// Why an episode is in the strip.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Best,
    Worst,
    Random,
}

impl Kind {
    pub fn name(self) -> &'static str {
        match self {
            Kind::Best => "best",
            Kind::Worst => "worst",
            Kind::Random => "random",
        }
    }
}

/// One episode of the strip and what its re-run gave.
#[derive(Debug, Clone)]
pub struct Thumbnail {
    pub kind: Kind,
    pub logged: EpisodeRecord,
    pub result: Result<Drawn, String>,
}

#[derive(Debug, Clone)]
pub struct Drawn {
    /// The picture, PNG-encoded.
    pub png: Vec<u8>,
    /// The file it was saved as, relative to the run folder.
    pub file: String,
    /// The fields in which the re-run's record differs from the logged one
    /// (`field: logged vs re-run`); empty when they are equal.
    pub differs: Vec<String>,
}

/// Ranks records from best to worst: successes first, then by SPL (higher
/// better), then by the distance to success at the end (nearer better; none,
/// no goal reachable, is worst), then by fewer steps; ties by key, so the
/// order never depends on the order of the log.
fn rank(a: &EpisodeRecord, b: &EpisodeRecord) -> std::cmp::Ordering {
    let dts = |r: &EpisodeRecord| r.dts.unwrap_or(f64::INFINITY);
    b.success
        .cmp(&a.success)
        .then(b.spl.total_cmp(&a.spl))
        .then(dts(a).total_cmp(&dts(b)))
        .then(a.steps.cmp(&b.steps))
        .then_with(|| a.key().cmp(&b.key()))
}

/// The episodes of the strip, in strip order: up to [`BEST`] best, [`WORST`]
/// worst and [`RANDOM`] others drawn with `seed`, each record at most once.
pub fn choose(records: &[EpisodeRecord], seed: u64) -> Vec<(Kind, EpisodeRecord)> {
    let mut sorted: Vec<&EpisodeRecord> = records.iter().collect();
    sorted.sort_by(|a, b| rank(a, b));
    let best = BEST.min(sorted.len());
    let worst = WORST.min(sorted.len() - best);
    let mut rest: Vec<&EpisodeRecord> = sorted[best..sorted.len() - worst].to_vec();
    // The rest is in rank order, a deterministic order to shuffle from.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x7448_554d_4253);
    rest.shuffle(&mut rng);
    rest.truncate(RANDOM);
    // Shown in rank order within the sample, which reads better than draw order.
    rest.sort_by(|a, b| rank(a, b));
    let mut out: Vec<(Kind, EpisodeRecord)> = Vec::new();
    out.extend(sorted[..best].iter().map(|r| (Kind::Best, (*r).clone())));
    out.extend(rest.into_iter().map(|r| (Kind::Random, r.clone())));
    let worst_first = sorted[sorted.len() - worst..].iter().rev();
    out.extend(worst_first.map(|r| (Kind::Worst, (*r).clone())));
    out
}

/// Re-runs `chosen` with `prep` (in parallel), draws each, saves the pictures
/// in `dir/report/` and returns them with their PNG bytes. An episode that cannot
/// be re-run or drawn gets its reason instead; only a folder that cannot be
/// written is an error.
pub fn render(
    dir: &Path,
    prep: &Prepared,
    chosen: Vec<(Kind, EpisodeRecord)>,
) -> Result<Vec<Thumbnail>> {
    let folder = dir.join(THUMBNAIL_DIR);
    std::fs::create_dir_all(&folder)
        .with_context(|| format!("cannot create {}", folder.display()))?;
    clear_old_pictures(&folder)?;
    let drawn: Vec<(Kind, EpisodeRecord, Rerun)> = chosen
        .into_par_iter()
        .map(|(kind, logged)| {
            let result = rerun(prep, &logged);
            (kind, logged, result)
        })
        .collect();
    let mut out = Vec::new();
    for (i, (kind, logged, result)) in drawn.into_iter().enumerate() {
        let result = match result {
            Ok((png, differs)) => {
                let name = format!(
                    "{}_{}_{}_{}.png",
                    i + 1,
                    kind.name(),
                    file_safe(&logged.baseline),
                    file_safe(&logged.episode)
                );
                let path = folder.join(&name);
                std::fs::write(&path, &png)
                    .with_context(|| format!("cannot write {}", path.display()))?;
                Ok(Drawn {
                    png,
                    file: format!("{THUMBNAIL_DIR}/{name}"),
                    differs,
                })
            }
            Err(why) => Err(why),
        };
        out.push(Thumbnail {
            kind,
            logged,
            result,
        });
    }
    Ok(out)
}

/// Pictures of an earlier report would sit beside this one's as if they were
/// its own; only PNG files are removed, the folder is the report's.
fn clear_old_pictures(folder: &Path) -> Result<()> {
    let entries =
        std::fs::read_dir(folder).with_context(|| format!("cannot list {}", folder.display()))?;
    for e in entries.flatten() {
        let p: PathBuf = e.path();
        if p.extension().is_some_and(|x| x == "png") && p.is_file() {
            std::fs::remove_file(&p)
                .with_context(|| format!("cannot remove the old {}", p.display()))?;
        }
    }
    Ok(())
}

/// A re-run's picture as PNG and the differences of its record from the logged
/// one, or why there is no picture.
type Rerun = Result<(Vec<u8>, Vec<String>), String>;

/// One episode again, traced: its picture as PNG and how its record differs
/// from the logged one.
fn rerun(prep: &Prepared, logged: &EpisodeRecord) -> Rerun {
    let b = prep
        .exp
        .baselines
        .iter()
        .position(|b| b.name == logged.baseline)
        .ok_or_else(|| {
            format!(
                "the experiment has no baseline `{}` any more",
                logged.baseline
            )
        })?;
    let e = prep
        .episodes
        .iter()
        .find(|e| e.id == logged.episode)
        .ok_or_else(|| {
            format!(
                "episode `{}` is not among the {} episodes selected from the set `{}`",
                logged.episode,
                prep.episodes.len(),
                prep.exp.episodes
            )
        })?;
    let mut trace = Trace::default();
    let rec = prep.run_one(b, e, Some(&mut trace));
    let img = episode_map::picture(&trace, &rec).ok_or_else(|| match &rec.error {
        Some(err) => format!("no picture: the re-run ended before the mapper's first map ({err})"),
        None => "no picture: the re-run ended before the mapper's first map".to_string(),
    })?;
    let mut png = Vec::new();
    img.write_to(&mut Cursor::new(&mut png), image::ImageFormat::Png)
        .map_err(|e| format!("cannot encode the picture as PNG: {e}"))?;
    Ok((png, differences(logged, &rec)))
}

/// `field: logged vs re-run` for every field of the two records that differs.
pub fn differences(logged: &EpisodeRecord, rerun: &EpisodeRecord) -> Vec<String> {
    if logged == rerun {
        return Vec::new();
    }
    let (Ok(serde_json::Value::Object(a)), Ok(serde_json::Value::Object(b))) =
        (serde_json::to_value(logged), serde_json::to_value(rerun))
    else {
        return vec!["the records differ".into()];
    };
    let mut out: Vec<String> = a
        .iter()
        .filter(|(k, v)| b.get(*k) != Some(v))
        .map(|(k, v)| {
            let other = b.get(k).map_or("(none)".to_string(), |w| w.to_string());
            format!("{k}: {v} vs {other}")
        })
        .collect();
    if out.is_empty() {
        // Equal as JSON but not as values: a float that prints alike.
        out.push("the records differ below JSON's precision".into());
    }
    out
}

/// Letters, digits, `-` and `_` kept; anything else (a path separator in a
/// baseline name) becomes `_`.
fn file_safe(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// A one-line description of a record for the captions.
pub fn describe(r: &EpisodeRecord) -> String {
    let outcome = if r.outcome == Outcome::Success {
        "success".to_string()
    } else {
        r.outcome.name().replace('_', " ")
    };
    format!(
        "{outcome}, SPL {:.2}, DTS {}, {} steps",
        r.spl,
        r.dts.map_or("-".into(), |d| format!("{d:.2} m")),
        r.steps
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Group;

    fn rec(episode: &str, success: bool, spl: f64, dts: Option<f64>) -> EpisodeRecord {
        EpisodeRecord {
            baseline: "a".into(),
            episode: episode.into(),
            scene: "house".into(),
            goal: "bed".into(),
            group: Group::Big,
            success,
            spl,
            dts,
            steps: 10,
            path_length: 1.0,
            collisions: 0,
            error: None,
            seed: 0,
            outcome: if success {
                Outcome::Success
            } else {
                Outcome::Timeout
            },
            stop_cause: None,
            first_in_view: None,
            first_detected: None,
            first_mapped: None,
            rejected_stops: 0,
            goal_steps: None,
        }
    }

    #[test]
    fn choice_is_best_sample_worst_deterministic_and_without_repeats() {
        let mut records: Vec<EpisodeRecord> = (0..20)
            .map(|i| {
                let success = i % 2 == 0;
                let spl = if success { i as f64 / 20.0 } else { 0.0 };
                rec(&format!("e{i:02}"), success, spl, Some(i as f64))
            })
            .collect();
        records.push(rec("unreachable", false, 0.0, None));
        let chosen = choose(&records, 7);
        assert_eq!(chosen.len(), MAX_THUMBNAILS);
        let ids: Vec<&str> = chosen.iter().map(|(_, r)| r.episode.as_str()).collect();
        // Best: the successes with the highest SPL; worst: no reachable goal,
        // then the failure farthest away.
        assert_eq!(&ids[..2], ["e18", "e16"]);
        assert_eq!(&ids[6..], ["unreachable", "e19"]);
        assert!(chosen[2..6].iter().all(|(k, _)| *k == Kind::Random));
        let mut unique = ids.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(unique.len(), ids.len());
        // The same seed, the same sample, whatever the log's order; another seed
        // (almost surely) another.
        let mut shuffled = records.clone();
        shuffled.reverse();
        let again: Vec<String> = choose(&shuffled, 7)
            .into_iter()
            .map(|(_, r)| r.episode)
            .collect();
        assert_eq!(again, ids);
        let other: Vec<String> = choose(&records, 8)
            .into_iter()
            .map(|(_, r)| r.episode)
            .collect();
        assert_ne!(other[2..6], ids[2..6]);
        // Fewer records than slots: each once.
        assert_eq!(choose(&records[..3], 7).len(), 3);
        assert!(choose(&[], 7).is_empty());
    }

    #[test]
    fn differences_name_the_fields() {
        let a = rec("e", true, 0.5, Some(0.0));
        assert!(differences(&a, &a.clone()).is_empty());
        let mut b = a.clone();
        b.steps = 11;
        assert_eq!(differences(&a, &b), ["steps: 10 vs 11"]);
        assert_eq!(file_safe("a/b c"), "a_b_c");
    }
}
