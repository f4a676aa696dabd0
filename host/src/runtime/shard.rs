//! Shards: one run's (baseline, episode) pairs split over several processes or
//! machines, and the `shard.toml` each shard leaves in its folder.
//!
//! The pairs are numbered in a fixed order — baseline-major, in experiment order,
//! then the selected episodes in set order — and shard `I/N` owns the pairs whose
//! number is `I` modulo `N`. Numbering baseline-major makes the round-robin deal
//! every baseline's episodes out evenly (the learned mappers are several times
//! slower per episode than the others, so dealing whole baselines would leave one
//! shard with most of the work). A record is a pure function of scene, episode,
//! baseline and seed, so it does not depend on the shard that ran it.
//!
//! `shard.toml` names the shard, the `--episodes` it was started with and every
//! pair it owns, so that `navlab merge` can list what is missing without loading
//! the experiment, and `navlab slurm status` can say how far a shard got.

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use serde::{Deserialize, Serialize};

/// File name of a shard's manifest inside its output folder.
pub const SHARD_FILE: &str = "shard.toml";

/// `I/N`: the `I`-th of `N` shards, `0 <= I < N`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// Whether the pair numbered `k` (see the module docs) belongs to this shard.
    pub fn owns(&self, k: usize) -> bool {
        k % self.count == self.index
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Shard, String> {
        let usage = "expected I/N with 0 <= I < N, e.g. 0/4 for the first of 4 shards";
        let (i, n) = s.split_once('/').ok_or_else(|| format!("`{s}`: {usage}"))?;
        let number = |part: &str, what: &str| {
            part.trim()
                .parse::<usize>()
                .map_err(|_| format!("`{s}`: the {what} `{part}` is not a whole number; {usage}"))
        };
        let (index, count) = (number(i, "index")?, number(n, "shard count")?);
        if count == 0 {
            return Err(format!("`{s}`: a run has at least 1 shard; {usage}"));
        }
        if index >= count {
            return Err(format!(
                "`{s}`: shards are numbered from 0, so shard {index} of {count} does not exist \
                 (the last is {}/{count})",
                count - 1
            ));
        }
        Ok(Shard { index, count })
    }
}

/// One (baseline, episode) pair.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct Pair {
    pub baseline: String,
    pub episode: String,
}

/// What `DIR/shard.toml` holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShardManifest {
    pub shard: Shard,
    /// The experiment's name and its episodes per baseline in the whole run.
    pub experiment: String,
    pub episodes: usize,
    /// `--episodes` (per goal group) the shard was started with; all when absent.
    pub episodes_per_group: Option<usize>,
    /// Set when the shard's run ended with every pair recorded.
    pub finished: bool,
    /// Of the recorded pairs, how many errored (a shard run without
    /// `--allow-errors` exits with status 3 when there are any).
    #[serde(default)]
    pub errored: usize,
    /// The pairs this shard owns, in the order it runs them.
    pub pairs: Vec<Pair>,
}

#[derive(Debug, thiserror::Error)]
pub enum ShardError {
    #[error("{}: cannot {action}: {source}", path.display())]
    Io {
        path: PathBuf,
        action: &'static str,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: not a shard manifest: {message}", path.display())]
    Parse { path: PathBuf, message: String },
    #[error(
        "{} holds shard {recorded} of a run with --episodes {}; this command is shard {now} \
         with --episodes {}: resume it with the same --shard and --episodes, or start it in \
         another --out",
        dir.display(),
        show(recorded_episodes),
        show(now_episodes)
    )]
    Mismatch {
        dir: PathBuf,
        recorded: Shard,
        now: Shard,
        recorded_episodes: Option<usize>,
        now_episodes: Option<usize>,
    },
    #[error(
        "{} holds the records of a run without --shard; a sharded run cannot resume it \
         (start the shard in another --out)",
        dir.display()
    )]
    Unsharded { dir: PathBuf },
}

fn show(n: &Option<usize>) -> String {
    n.map_or("(all)".into(), |n| n.to_string())
}

impl ShardManifest {
    /// Reads `dir/shard.toml`; `Ok(None)` when there is none.
    pub fn load(dir: &Path) -> Result<Option<ShardManifest>, ShardError> {
        let path = dir.join(SHARD_FILE);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(source) => {
                return Err(ShardError::Io {
                    path,
                    action: "read",
                    source,
                })
            }
        };
        let m: ShardManifest = toml::from_str(&text).map_err(|e| ShardError::Parse {
            path: path.clone(),
            message: e.to_string().trim_end().to_string(),
        })?;
        // The same rule as `--shard`, for a file edited by hand.
        let spec = format!("{}/{}", m.shard.index, m.shard.count);
        spec.parse::<Shard>().map_err(|message| ShardError::Parse {
            path,
            message: format!("[shard]: {message}"),
        })?;
        Ok(Some(m))
    }

    /// Writes `dir/shard.toml` atomically (temporary file, then rename).
    pub fn save(&self, dir: &Path) -> Result<(), ShardError> {
        let path = dir.join(SHARD_FILE);
        let text = toml::to_string(self).map_err(|e| ShardError::Parse {
            path: path.clone(),
            message: e.to_string(),
        })?;
        let tmp = dir.join(format!(".{SHARD_FILE}.tmp"));
        std::fs::write(&tmp, text).map_err(|source| ShardError::Io {
            path: tmp.clone(),
            action: "write",
            source,
        })?;
        std::fs::rename(&tmp, &path).map_err(|source| ShardError::Io {
            path,
            action: "replace",
            source,
        })
    }

    /// Refuses to continue `recorded` (the manifest in `dir`) as `self`: another
    /// shard, another shard count or other `--episodes` would mix two partitions
    /// in one folder.
    pub fn check_resumes(&self, dir: &Path, recorded: &ShardManifest) -> Result<(), ShardError> {
        if recorded.shard != self.shard || recorded.episodes_per_group != self.episodes_per_group {
            return Err(ShardError::Mismatch {
                dir: dir.to_path_buf(),
                recorded: recorded.shard,
                now: self.shard,
                recorded_episodes: recorded.episodes_per_group,
                now_episodes: self.episodes_per_group,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_specs_parse_and_bad_ones_say_what_is_expected() {
        assert_eq!("2/4".parse::<Shard>(), Ok(Shard { index: 2, count: 4 }));
        assert_eq!("0/1".parse::<Shard>(), Ok(Shard { index: 0, count: 1 }));
        let e = "5/4".parse::<Shard>().unwrap_err();
        assert!(
            e.contains("shard 5 of 4 does not exist") && e.contains("3/4"),
            "{e}"
        );
        let e = "4/4".parse::<Shard>().unwrap_err();
        assert!(e.contains("numbered from 0"), "{e}");
        let e = "0/0".parse::<Shard>().unwrap_err();
        assert!(e.contains("at least 1 shard"), "{e}");
        let e = "1".parse::<Shard>().unwrap_err();
        assert!(e.contains("expected I/N"), "{e}");
        let e = "a/4".parse::<Shard>().unwrap_err();
        assert!(e.contains("index `a` is not a whole number"), "{e}");
        let e = "-1/4".parse::<Shard>().unwrap_err();
        assert!(e.contains("not a whole number"), "{e}");
    }

    #[test]
    fn every_pair_number_has_exactly_one_shard() {
        for count in 1..7 {
            for k in 0..100 {
                let owners = (0..count)
                    .filter(|&index| Shard { index, count }.owns(k))
                    .count();
                assert_eq!(owners, 1, "pair {k} of {count} shards");
            }
        }
    }

    #[test]
    fn a_manifest_round_trips_and_resuming_another_shard_is_refused() {
        let dir = std::env::temp_dir().join(format!("navlab_shard_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let m = ShardManifest {
            shard: Shard { index: 1, count: 3 },
            experiment: "e".into(),
            episodes: 4,
            episodes_per_group: Some(2),
            finished: false,
            errored: 0,
            pairs: vec![Pair {
                baseline: "a".into(),
                episode: "x".into(),
            }],
        };
        m.save(&dir).unwrap();
        assert_eq!(ShardManifest::load(&dir).unwrap(), Some(m.clone()));
        m.check_resumes(&dir, &m).unwrap();
        let other = ShardManifest {
            shard: Shard { index: 2, count: 3 },
            ..m.clone()
        };
        let e = other.check_resumes(&dir, &m).unwrap_err().to_string();
        assert!(e.contains("shard 1/3") && e.contains("shard 2/3"), "{e}");
        let fewer = ShardManifest {
            episodes_per_group: None,
            ..m.clone()
        };
        let e = fewer.check_resumes(&dir, &m).unwrap_err().to_string();
        assert!(e.contains("--episodes 2") && e.contains("(all)"), "{e}");
        std::fs::write(dir.join(SHARD_FILE), "shard = 3").unwrap();
        let e = ShardManifest::load(&dir).unwrap_err().to_string();
        assert!(e.contains("shard.toml: not a shard manifest"), "{e}");
        let text = toml::to_string(&m)
            .unwrap()
            .replace("count = 3", "count = 1");
        std::fs::write(dir.join(SHARD_FILE), text).unwrap();
        let e = ShardManifest::load(&dir).unwrap_err().to_string();
        assert!(e.contains("[shard]") && e.contains("does not exist"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
