//! Training data for the contextual probabilistic mapper (the `contextual_mapper`
//! plugin; the model's inputs are specified in `plugins/contextual_mapper/CARD.md`):
//! per sample, the RGB-D frame at a pose, the context input
//! (a crop of the semantic map the agent would have built on a short rollout ending
//! there), and the ground-truth egocentric semantic map ahead of the agent. Poses
//! are drawn by priority sampling (p ∝ L_BCE · γ^N) or uniformly.
//!
//! * [`config`] — [`DatasetConfig`] and the egocentric frame ([`config::ego_cell_to_world`]).
//! * [`egocentric`] — the ground-truth C×M×M map.
//! * [`context`] — the C×S×S context crop from a detector rollout.
//! * [`sampling`] — the configuration space and the priority replay buffer.
//! * [`writer`] — shards + manifest, and the checking reader.
//! * [`generate`] — the whole generator behind `navlab dataset`, and
//!   [`HouseStream`], one house's samples drawn one at a time (for a trainer).

pub mod config;
pub mod context;
pub mod egocentric;
pub mod generate;
pub mod sampling;
pub mod writer;

pub use config::{Anchor, DatasetConfig, SamplingMode};
pub use generate::HouseStream;
