//! The runtime: baselines and experiments, one episode of one baseline, and whole
//! runs across cores.
//!
//! * [`baseline`] — [`baseline::ExperimentSpec`] from `scripts/experiments/*.rhai`.
//! * [`contract`] — the map contract of `Mapper::map`, checked in one place.
//! * [`ffi_bridge`] — simulator data as plugin-API values (borrowed, no copy).
//! * [`episode`] — one episode: simulator + components + goal script.
//! * [`identity`] — [`identity::RunIdentity`], what makes two runs the same run.
//! * [`policy_path`] — where a baseline's goal policy is found (`--scripts`, …).
//! * [`run`] — a whole run across cores, resumable.
//! * [`trace`] — what a traced episode keeps for pictures and replays.
//! * [`stop_rule`] — what a planner's STOP does: the paper's rule or a verified one.
//! * [`shard`] — a run's pairs split over processes or machines, `shard.toml`.
//! * [`stages`] — where an episode's time goes, stage by stage (for the bench).

pub mod baseline;
pub mod contract;
pub mod episode;
pub mod ffi_bridge;
pub mod identity;
pub mod policy_path;
pub mod run;
pub mod schedule;
pub mod shard;
pub mod stages;
pub mod stop_rule;
pub mod trace;
