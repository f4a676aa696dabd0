//! Evaluation: per-episode records, their JSON-lines file, statistics and reports.
//!
//! * [`record`] — [`EpisodeRecord`], one finished (or errored) episode of one baseline.

pub mod record;

pub use record::EpisodeRecord;
