//! Ground truth for evaluation: where the agent can stand and how far every goal is.
//!
//! * [`traversability`] — the 5 cm grid of cells where the agent's disc fits.

pub mod traversability;

pub use traversability::{Traversability, AGENT_HEIGHT, AGENT_RADIUS, GRID_RES};
