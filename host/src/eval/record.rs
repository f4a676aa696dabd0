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
    /// The plugin, script or runner error that ended the episode early, if any. An
    /// errored episode counts as a failure with the measures at the moment it ended.
    pub error: Option<String>,
    /// The episode's seed (detector, sensor noise, random components).
    pub seed: u64,
}

impl EpisodeRecord {
    /// The key that identifies a record within a run.
    pub fn key(&self) -> (String, String) {
        (self.baseline.clone(), self.episode.clone())
    }
}
