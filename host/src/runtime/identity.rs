//! A run's identity: everything besides the code that decides its records, as
//! hashes and values, so that two runs (a run and its `--resume`, or later the
//! shards of one run on several machines) can be checked to be the same run.
//!
//! Files are identified by the SHA-256 of their bytes; their paths are kept for
//! messages only and never compared, so a run moved to another folder or machine
//! is still the same run. What is *not* part of the identity, on purpose:
//!
//! * the episodes selected by `--episodes`: a resume may extend a run to more
//!   episodes of the same set (every record is a pure function of scene, episode,
//!   baseline and seed, so old and new records belong to one run);
//! * `--jobs`, which changes only the order of lines in `episodes.jsonl`;
//! * the host binary itself (its version is compared, not its bytes).
//!
//! The identity is written to `DIR/identity.toml` ([`IDENTITY_FILE`]) when a run
//! starts; [`RunIdentity::diff`] compares two field by field.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use navlab_plugin_api::Role;

use super::baseline::{to_toml, ComponentSpec};
use super::run::Prepared;
use super::stop_rule::StopRule;
use crate::sim::agent::AgentConfig;
use crate::sim::camera::CameraConfig;

/// File name of the identity inside a run's output directory.
pub const IDENTITY_FILE: &str = "identity.toml";

/// A file, identified by its content.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FileHash {
    /// Where it was read from; for messages only, never compared.
    pub path: String,
    /// SHA-256 of the file's bytes, lowercase hex.
    pub sha256: String,
}

impl FileHash {
    /// Reads and hashes a file; the path kept is absolute, so that the shards of
    /// a run on several machines say which file each node read.
    pub fn of(path: &Path) -> Result<FileHash, IdentityError> {
        let bytes = std::fs::read(path).map_err(|source| IdentityError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(FileHash {
            path: absolute(path).display().to_string(),
            sha256: sha256_hex(&bytes),
        })
    }

    fn same_content(&self, other: &FileHash) -> bool {
        self.sha256 == other.sha256
    }
}

impl fmt::Display for FileHash {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // 12 hex digits tell two versions apart in a message; the file has all 64.
        let short: String = self.sha256.chars().take(12).collect();
        write!(f, "{} (sha256 {short}…)", self.path)
    }
}

/// `path` with symbolic links and `..` resolved, or as given when that fails.
pub fn absolute(path: &Path) -> PathBuf {
    std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
}

/// SHA-256 of `bytes` as lowercase hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// One plugin component of a baseline: its resolved parameters and the library
/// that provides it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ComponentIdentity {
    pub name: String,
    /// The parameters as TOML, exactly as the component receives them.
    pub params: String,
    /// The library's manifest name and version.
    pub library: String,
    pub version: String,
    pub file: FileHash,
}

/// One baseline with everything that decides its behaviour.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BaselineIdentity {
    pub name: String,
    pub mapper: ComponentIdentity,
    pub exploration: ComponentIdentity,
    pub planner: ComponentIdentity,
    pub goal_policy: FileHash,
    /// `goal_params` as TOML.
    pub goal_params: String,
    pub decide_every: u32,
    /// The rates of the baseline's detector, as TOML (`detector.toml` or the
    /// baseline's own choice); empty in identities written before it existed.
    #[serde(default)]
    pub detector: String,
    /// `go_to`'s approach radius, metres; 0 in identities written before it
    /// existed.
    #[serde(default)]
    pub approach_radius: f32,
    /// The stop rule: empty for the paper's (so identities written before the
    /// rule existed stay the same), else its name (`runtime::stop_rule`).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub stop_rule: String,
}

/// Everything besides the code that decides a run's records.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunIdentity {
    pub navlab_version: String,
    /// The experiment script; its text decides the baselines.
    pub experiment: FileHash,
    /// The run seed (the experiment's, or `--seed`).
    #[serde(with = "seed_repr")]
    pub seed: u64,
    /// Name of the episode set (`scenes/episodes/<name>.toml`) and its file.
    pub episode_set: String,
    pub episode_set_file: FileHash,
    /// SHA-256 of every house file the episode set uses, by house name.
    pub scenes: BTreeMap<String, String>,
    pub classes: FileHash,
    pub affinity: FileHash,
    pub detector: FileHash,
    pub camera: CameraConfig,
    pub agent: AgentConfig,
    pub baselines: Vec<BaselineIdentity>,
}

/// One part in which two identities differ, with both values as text.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Difference {
    /// Which part, e.g. `seed` or ``baseline `a` mapper params``.
    pub part: String,
    /// The value in the identity `diff` was called on (the recorded run).
    pub expected: String,
    /// The value in the other identity (the run being started).
    pub found: String,
}

impl fmt::Display for Difference {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: {} vs {}",
            self.part,
            quote(&self.expected),
            quote(&self.found)
        )
    }
}

/// Values are quoted unless they are already self-delimiting; multi-line TOML
/// (parameters) is folded onto one line.
fn quote(v: &str) -> String {
    let one_line = v.split('\n').map(str::trim).filter(|l| !l.is_empty());
    let joined = one_line.collect::<Vec<_>>().join("; ");
    if joined.is_empty() {
        "(none)".into()
    } else {
        format!("`{joined}`")
    }
}

#[derive(Debug, thiserror::Error)]
pub enum IdentityError {
    #[error("{}: cannot read (to hash it for the run's identity): {source}", path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: cannot write the run's identity: {source}", path.display())]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: not a run identity: {message}", path.display())]
    Parse { path: PathBuf, message: String },
    #[error("cannot encode the run's identity as TOML: {0}")]
    Encode(String),
}

impl RunIdentity {
    /// The identity of a prepared run: hashes every file it reads (experiment,
    /// episode set, houses, scene tables, goal scripts, plugin libraries).
    pub fn of(prep: &Prepared) -> Result<RunIdentity, IdentityError> {
        let lib = &prep.lib;
        let mut scenes = BTreeMap::new();
        for name in &prep.episode_set_scenes {
            // The set was loaded against this library, so every name resolves.
            if let Ok(path) = lib.path_of(name) {
                scenes.insert(name.clone(), FileHash::of(path)?.sha256);
            }
        }
        // A library provides several components: hash each file once.
        let mut library_hashes: BTreeMap<PathBuf, FileHash> = BTreeMap::new();
        let mut component = |role: Role, c: &ComponentSpec| -> Result<_, IdentityError> {
            let (library, version, file) = match prep.registry.find(role, &c.name) {
                Ok(entry) => {
                    let l = &prep.registry.libraries[entry.library];
                    if !library_hashes.contains_key(&l.path) {
                        library_hashes.insert(l.path.clone(), FileHash::of(&l.path)?);
                    }
                    let file = library_hashes[&l.path].clone();
                    (
                        l.manifest.name.to_string(),
                        l.manifest.version.to_string(),
                        file,
                    )
                }
                // `prepare` built every component, so this is not reached; an
                // identity that says so is still better than a panic.
                Err(e) => (
                    format!("(not found: {e})"),
                    String::new(),
                    FileHash {
                        path: String::new(),
                        sha256: String::new(),
                    },
                ),
            };
            Ok(ComponentIdentity {
                name: c.name.clone(),
                params: c.params.clone(),
                library,
                version,
                file,
            })
        };
        let mut baselines = Vec::new();
        for (b, (det, _)) in prep.exp.baselines.iter().zip(&prep.detectors) {
            baselines.push(BaselineIdentity {
                name: b.name.clone(),
                mapper: component(Role::Mapper, &b.mapper)?,
                exploration: component(Role::Exploration, &b.exploration)?,
                planner: component(Role::Planner, &b.planner)?,
                goal_policy: FileHash::of(&b.goal_policy)?,
                // A value TOML cannot hold (a function pointer) still has a stable
                // Debug rendering: the map is ordered.
                goal_params: to_toml(&b.goal_params)
                    .unwrap_or_else(|_| format!("{:?}", b.goal_params)),
                decide_every: b.decide_every,
                detector: toml::to_string(&det.config)
                    .map_err(|e| IdentityError::Encode(e.to_string()))?,
                approach_radius: b.approach_radius,
                stop_rule: match b.stop_rule {
                    StopRule::Paper => String::new(),
                    r => r.name().into(),
                },
            });
        }
        Ok(RunIdentity {
            navlab_version: env!("CARGO_PKG_VERSION").into(),
            experiment: FileHash::of(&prep.exp.path)?,
            seed: prep.seed,
            episode_set: prep.exp.episodes.clone(),
            episode_set_file: FileHash::of(&prep.episode_set_path)?,
            scenes,
            classes: FileHash::of(&lib.root.join("classes.toml"))?,
            affinity: FileHash::of(&lib.root.join("affinity.toml"))?,
            detector: FileHash::of(&lib.root.join("detector.toml"))?,
            camera: prep.opts.camera,
            agent: prep.opts.agent.clone(),
            baselines,
        })
    }

    /// Every part in which `other` differs from `self`, in the order of the
    /// struct's fields; empty when they are the same run.
    pub fn diff(&self, other: &RunIdentity) -> Vec<Difference> {
        let mut out = Vec::new();
        let mut push = |part: String, expected: String, found: String| {
            out.push(Difference {
                part,
                expected,
                found,
            })
        };
        if self.navlab_version != other.navlab_version {
            push(
                "navlab version".into(),
                self.navlab_version.clone(),
                other.navlab_version.clone(),
            );
        }
        let mut file = |part: &str, a: &FileHash, b: &FileHash| {
            if !a.same_content(b) {
                push(part.into(), a.to_string(), b.to_string());
            }
        };
        file("experiment script", &self.experiment, &other.experiment);
        if self.seed != other.seed {
            push("seed".into(), self.seed.to_string(), other.seed.to_string());
        }
        if self.episode_set != other.episode_set {
            push(
                "episode set".into(),
                self.episode_set.clone(),
                other.episode_set.clone(),
            );
        }
        let mut file = |part: &str, a: &FileHash, b: &FileHash| {
            if !a.same_content(b) {
                push(part.into(), a.to_string(), b.to_string());
            }
        };
        file(
            "episode set file",
            &self.episode_set_file,
            &other.episode_set_file,
        );
        file("classes.toml", &self.classes, &other.classes);
        file("affinity.toml", &self.affinity, &other.affinity);
        file("detector.toml", &self.detector, &other.detector);
        map_diff(&mut out, "house", &self.scenes, &other.scenes);
        if self.camera != other.camera {
            out.push(Difference {
                part: "camera".into(),
                expected: one_line_toml(&self.camera),
                found: one_line_toml(&other.camera),
            });
        }
        if self.agent != other.agent {
            out.push(Difference {
                part: "agent".into(),
                expected: one_line_toml(&self.agent),
                found: one_line_toml(&other.agent),
            });
        }
        baselines_diff(&mut out, &self.baselines, &other.baselines);
        out
    }

    /// Writes `dir/identity.toml`, replacing it atomically (a kill never leaves a
    /// half-written identity that would refuse every resume).
    pub fn save(&self, dir: &Path) -> Result<(), IdentityError> {
        let path = dir.join(IDENTITY_FILE);
        let text = toml::to_string(self).map_err(|e| IdentityError::Encode(e.to_string()))?;
        let tmp = dir.join(format!(".{IDENTITY_FILE}.tmp"));
        std::fs::write(&tmp, text).map_err(|source| IdentityError::Write {
            path: tmp.clone(),
            source,
        })?;
        std::fs::rename(&tmp, &path).map_err(|source| IdentityError::Write {
            path: path.clone(),
            source,
        })
    }

    /// Reads `dir/identity.toml`; `Ok(None)` when there is none.
    pub fn load(dir: &Path) -> Result<Option<RunIdentity>, IdentityError> {
        let path = dir.join(IDENTITY_FILE);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(source) => return Err(IdentityError::Read { path, source }),
        };
        toml::from_str(&text)
            .map(Some)
            .map_err(|e| IdentityError::Parse {
                path,
                message: e.to_string().trim_end().to_string(),
            })
    }
}

fn map_diff(
    out: &mut Vec<Difference>,
    what: &str,
    a: &BTreeMap<String, String>,
    b: &BTreeMap<String, String>,
) {
    let short = |h: &String| format!("sha256 {}…", h.chars().take(12).collect::<String>());
    for (name, ha) in a {
        match b.get(name) {
            None => out.push(Difference {
                part: format!("{what} `{name}`"),
                expected: short(ha),
                found: "not used".into(),
            }),
            Some(hb) if hb != ha => out.push(Difference {
                part: format!("{what} `{name}`"),
                expected: short(ha),
                found: short(hb),
            }),
            Some(_) => {}
        }
    }
    for (name, hb) in b {
        if !a.contains_key(name) {
            out.push(Difference {
                part: format!("{what} `{name}`"),
                expected: "not used".into(),
                found: short(hb),
            });
        }
    }
}

fn baselines_diff(out: &mut Vec<Difference>, a: &[BaselineIdentity], b: &[BaselineIdentity]) {
    let names = |v: &[BaselineIdentity]| v.iter().map(|x| x.name.clone()).collect::<Vec<_>>();
    if names(a) != names(b) {
        out.push(Difference {
            part: "baselines".into(),
            expected: names(a).join(", "),
            found: names(b).join(", "),
        });
    }
    for x in a {
        let Some(y) = b.iter().find(|y| y.name == x.name) else {
            continue;
        };
        let mut push = |field: &str, e: String, f: String| {
            if e != f {
                out.push(Difference {
                    part: format!("baseline `{}` {field}", x.name),
                    expected: e,
                    found: f,
                });
            }
        };
        for (role, cx, cy) in [
            ("mapper", &x.mapper, &y.mapper),
            ("exploration", &x.exploration, &y.exploration),
            ("planner", &x.planner, &y.planner),
        ] {
            push(role, cx.name.clone(), cy.name.clone());
            push(
                &format!("{role} params"),
                cx.params.clone(),
                cy.params.clone(),
            );
            push(
                &format!("{role} library"),
                format!("{} {}", cx.library, cx.version),
                format!("{} {}", cy.library, cy.version),
            );
            if !cx.file.same_content(&cy.file) {
                push(
                    &format!("{role} library file"),
                    cx.file.to_string(),
                    cy.file.to_string(),
                );
            }
        }
        if !x.goal_policy.same_content(&y.goal_policy) {
            push(
                "goal policy script",
                x.goal_policy.to_string(),
                y.goal_policy.to_string(),
            );
        }
        push("goal_params", x.goal_params.clone(), y.goal_params.clone());
        push(
            "decide_every",
            x.decide_every.to_string(),
            y.decide_every.to_string(),
        );
        push(
            "detector rates",
            x.detector.trim_end().replace('\n', "; "),
            y.detector.trim_end().replace('\n', "; "),
        );
        push(
            "approach_radius",
            x.approach_radius.to_string(),
            y.approach_radius.to_string(),
        );
        let rule = |r: &str| {
            if r.is_empty() {
                "paper".to_string()
            } else {
                r.to_string()
            }
        };
        push("stop_rule", rule(&x.stop_rule), rule(&y.stop_rule));
    }
}

/// Camera and agent settings as one-line TOML, for a difference's values.
fn one_line_toml<T: Serialize>(v: &T) -> String {
    toml::to_string(v)
        .unwrap_or_else(|e| format!("(cannot encode: {e})"))
        .lines()
        .collect::<Vec<_>>()
        .join(", ")
}

/// TOML integers are signed 64-bit; a `--seed` above `i64::MAX` is written as a
/// string instead of failing (or wrapping, which would compare equal to a
/// different seed).
mod seed_repr {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(seed: &u64, s: S) -> Result<S::Ok, S::Error> {
        match i64::try_from(*seed) {
            Ok(v) => v.serialize(s),
            Err(_) => seed.to_string().serialize(s),
        }
    }

    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Repr {
        Int(i64),
        Text(String),
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<u64, D::Error> {
        match Repr::deserialize(d)? {
            Repr::Int(v) => u64::try_from(v)
                .map_err(|_| serde::de::Error::custom(format!("seed {v} is negative"))),
            Repr::Text(t) => t
                .parse()
                .map_err(|_| serde::de::Error::custom(format!("seed `{t}` is not a u64"))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(path: &str, content: &str) -> FileHash {
        FileHash {
            path: path.into(),
            sha256: sha256_hex(content.as_bytes()),
        }
    }

    fn component(name: &str, params: &str) -> ComponentIdentity {
        ComponentIdentity {
            name: name.into(),
            params: params.into(),
            library: name.into(),
            version: "0.1.0".into(),
            file: file(&format!("target/debug/lib{name}.so"), name),
        }
    }

    fn identity() -> RunIdentity {
        RunIdentity {
            navlab_version: "0.1.0".into(),
            experiment: file("scripts/experiments/a.rhai", "#{ episodes: \"train\" }"),
            seed: 3,
            episode_set: "train".into(),
            episode_set_file: file("scenes/episodes/train.toml", "episodes"),
            scenes: [("train_00".to_string(), sha256_hex(b"house 0"))].into(),
            classes: file("scenes/classes.toml", "classes"),
            affinity: file("scenes/affinity.toml", "affinity"),
            detector: file("scenes/detector.toml", "detector"),
            camera: CameraConfig::default(),
            agent: AgentConfig::default(),
            baselines: vec![BaselineIdentity {
                name: "nslam".into(),
                mapper: component("semantic_mapper", ""),
                exploration: component("frontier", ""),
                planner: component("fmm_planner", "obstacle_dilation = 2\n"),
                goal_policy: file("scripts/goal_policies/g.rhai", "fn decide(state) {}"),
                goal_params: String::new(),
                decide_every: 25,
                detector: "p_max = 0.97\n".into(),
                approach_radius: 1.0,
                stop_rule: String::new(),
            }],
        }
    }

    #[test]
    fn identity_diff_names_each_differing_part_with_both_values() {
        let a = identity();
        assert!(a.diff(&a.clone()).is_empty());
        let mut b = a.clone();
        b.seed = 5;
        b.baselines[0].planner.params = "obstacle_dilation = 3\n".into();
        b.scenes
            .insert("train_00".into(), sha256_hex(b"house 0, edited"));
        b.detector = file("elsewhere/detector.toml", "detector, edited");
        let d = a.diff(&b);
        let parts: Vec<&str> = d.iter().map(|d| d.part.as_str()).collect();
        assert_eq!(
            parts,
            [
                "seed",
                "detector.toml",
                "house `train_00`",
                "baseline `nslam` planner params"
            ],
            "{d:?}"
        );
        assert_eq!((d[0].expected.as_str(), d[0].found.as_str()), ("3", "5"));
        let text = d[3].to_string();
        assert!(
            text.contains("`obstacle_dilation = 2` vs `obstacle_dilation = 3`"),
            "{text}"
        );
        assert!(
            d[1].found.starts_with("elsewhere/detector.toml (sha256 "),
            "{d:?}"
        );
    }

    #[test]
    fn identity_ignores_paths_and_compares_content() {
        let a = identity();
        let mut b = a.clone();
        // The same files seen from another folder or machine.
        b.experiment.path = "/cluster/node7/a.rhai".into();
        b.baselines[0].mapper.file.path = "/opt/plugins/libsemantic_mapper.so".into();
        assert!(a.diff(&b).is_empty(), "{:?}", a.diff(&b));
        b.baselines[0].mapper.file.sha256 = sha256_hex(b"rebuilt");
        let d = a.diff(&b);
        assert_eq!(d.len(), 1, "{d:?}");
        assert_eq!(d[0].part, "baseline `nslam` mapper library file");
    }

    #[test]
    fn identity_baselines_added_or_removed_are_named() {
        let a = identity();
        let mut b = a.clone();
        b.baselines[0].name = "renamed".into();
        let d = a.diff(&b);
        assert_eq!(d.len(), 1, "{d:?}");
        assert_eq!(
            (
                d[0].part.as_str(),
                d[0].expected.as_str(),
                d[0].found.as_str()
            ),
            ("baselines", "nslam", "renamed")
        );
    }

    #[test]
    fn identity_round_trips_through_its_file_with_any_seed() {
        let dir = std::env::temp_dir().join(format!("navlab-identity-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        assert!(RunIdentity::load(&dir).unwrap().is_none());
        for seed in [0, 42, u64::MAX] {
            let mut a = identity();
            a.seed = seed;
            a.save(&dir).unwrap();
            let b = RunIdentity::load(&dir).unwrap().unwrap();
            assert_eq!(a, b);
        }
        std::fs::write(dir.join(IDENTITY_FILE), "seed = \"x\"\n").unwrap();
        let e = RunIdentity::load(&dir).unwrap_err().to_string();
        assert!(
            e.contains(IDENTITY_FILE) && e.contains("not a run identity"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn sha256_matches_the_standard_test_vector() {
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }
}
