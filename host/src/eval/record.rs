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
    /// How the episode ended.
    pub outcome: Outcome,
    /// For a wrong stop: what lay at the stopping point.
    pub stop_cause: Option<StopCause>,
    /// The first step at which an instance of the goal class was in view (at least
    /// the detector's `min_pixels`), was detected with its class, and was in the
    /// mapper's goal channel (a value ≥ 0.5 on its footprint). Ground truth the
    /// host never shows to plugins.
    pub first_in_view: Option<u32>,
    pub first_detected: Option<u32>,
    pub first_mapped: Option<u32>,
    /// STOPs the verified stop rule refused (looked, goal not seen again); 0 under
    /// the paper's rule, and not written then (records stay as they were).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub rejected_stops: u32,
    /// Where the steps went, by the kind of goal they served
    /// ([`GoalSteps`](super::goal_steps::GoalSteps)); absent in records written
    /// before it existed, and for episodes that never reached their first step.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal_steps: Option<super::goal_steps::GoalSteps>,
}

fn is_zero(n: &u32) -> bool {
    *n == 0
}

/// How an episode ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    Success,
    /// The planner's STOP — on arrival at a goal the policy chose
    /// (`go_to(cells, true)`), or a random walk's — not within the success distance.
    WrongStop,
    /// The step limit came first.
    Timeout,
    /// The policy called STOP itself (`stop()`: nothing left to explore).
    GaveUp,
    /// An error ended the episode (see `error`).
    Errored,
}

impl Outcome {
    pub const ALL: [Outcome; 5] = [
        Outcome::Success,
        Outcome::WrongStop,
        Outcome::Timeout,
        Outcome::GaveUp,
        Outcome::Errored,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Outcome::Success => "success",
            Outcome::WrongStop => "wrong_stop",
            Outcome::Timeout => "timeout",
            Outcome::GaveUp => "gave_up",
            Outcome::Errored => "errored",
        }
    }
}

/// What lay at the point of a wrong stop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopCause {
    /// A goal instance within 2 m (but not the 1 m of success).
    NearGoal,
    /// A false positive of the goal class nearby (the detector labelled nothing).
    FalsePositive,
    /// An instance of another class the detector labelled as the goal class.
    ConfusedLabel,
    /// No goal instance and no wrong label nearby (a mapping or policy error).
    Nothing,
}

impl StopCause {
    pub const ALL: [StopCause; 4] = [
        StopCause::NearGoal,
        StopCause::FalsePositive,
        StopCause::ConfusedLabel,
        StopCause::Nothing,
    ];

    pub fn name(self) -> &'static str {
        match self {
            StopCause::NearGoal => "near_goal",
            StopCause::FalsePositive => "false_positive",
            StopCause::ConfusedLabel => "confused_label",
            StopCause::Nothing => "nothing",
        }
    }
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
