//! One finished episode of one baseline: what `DIR/episodes.jsonl` holds, one JSON
//! object per line.

use serde::{Deserialize, Serialize};

use crate::scene::Group;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpisodeRecord {
    pub baseline: String,
    pub episode: String,
    pub scene: String,
    pub goal: String,
    pub group: Group,
    pub success: bool,
    pub spl: f64,
    /// Distance to success at the end, metres (None: no goal reachable from there).
    pub dts: Option<f64>,
    pub steps: u32,
    pub path_length: f64,
    pub collisions: u32,
    /// The error that ended the episode early, if any. An errored episode counts as
    /// a failure with the measures at the moment it ended.
    pub error: Option<EpisodeError>,
    /// The episode's seed (detector, sensor noise, random components).
    pub seed: u64,
}

/// Which part of the system ended an episode early.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ErrorKind {
    /// A plugin call returned an error or panicked (or a component could not be
    /// built from its parameters).
    Plugin,
    /// The goal script failed: a rhai error, a sandbox limit, a bad decision.
    Script,
    /// A component returned something the plugin API's contract forbids (a map of
    /// the wrong shape or with non-finite values, a frontier outside the map).
    Contract,
    /// The simulator or the ground truth could not measure the episode.
    Simulator,
}

impl ErrorKind {
    pub fn name(self) -> &'static str {
        match self {
            ErrorKind::Plugin => "plugin",
            ErrorKind::Script => "script",
            ErrorKind::Contract => "contract",
            ErrorKind::Simulator => "simulator",
        }
    }
}

/// The error that ended an episode: its kind and the full message.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpisodeError {
    pub kind: ErrorKind,
    pub message: String,
}

impl EpisodeError {
    pub fn new(kind: ErrorKind, message: impl Into<String>) -> Self {
        EpisodeError {
            kind,
            message: message.into(),
        }
    }
}

impl std::fmt::Display for EpisodeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} error: {}", self.kind.name(), self.message)
    }
}

impl std::error::Error for EpisodeError {}

impl EpisodeRecord {
    /// The key that identifies a record within a run.
    pub fn key(&self) -> (String, String) {
        (self.baseline.clone(), self.episode.clone())
    }
}
