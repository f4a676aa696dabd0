//! Evaluation: per-episode records, their JSON-lines file, statistics and reports.
//!
//! * [`measures`] — [`MEASURES`], the one list of measures that statistics and
//!   reports iterate over.
//! * [`record`] — [`EpisodeRecord`], one finished (or errored) episode of one baseline.
//! * [`jsonl`] — [`RecordLog`], the run's `episodes.jsonl`: append-and-flush per
//!   episode, resume after an interruption; [`EvalError`].
//! * [`lock`] — [`lock::OutDirLock`], one process at a time in an output folder.
//! * [`stats`] — per (baseline, group) means with percentile-bootstrap intervals and
//!   paired differences against the first baseline.
//! * [`failures`] — [`Failures`]: outcomes, wrong-stop causes and how far the goal
//!   got through perception, per (baseline, group): the failure table.
//! * [`goal_steps`] — [`GoalSteps`]: where an episode's steps went, by the kind of
//!   goal they served; [`StepSplit`], its table per (baseline, group).
//! * [`report`] — [`Report`] and its terminal table, CSV and Markdown renderings.

pub mod failures;
pub mod goal_steps;
pub mod jsonl;
pub mod lock;
pub mod measures;
pub mod record;
pub mod report;
pub mod stats;

pub use failures::{Failures, Reach};
pub use goal_steps::{GoalKind, GoalSteps, StepSplit};
pub use jsonl::{read_records, write_records_sorted, EvalError, RecordLog, Recovery, RECORDS_FILE};
pub use measures::{Measure, PerMeasure, MEASURES};
pub use record::{EpisodeError, EpisodeRecord, ErrorKind, Outcome, StopCause};
pub use report::{render_table, write_summary_csv, write_summary_md, Report};
pub use stats::{BootstrapConfig, Estimate, GroupSel, Interval, PairedDiff, Summary};
