//! Ground truth for evaluation: where the agent can stand and how far every goal is.
//!
//! * [`Traversability`] — the 5 cm grid of cells where the agent's disc fits; it is
//!   house geometry and lives in [`crate::scene::traversability`], re-exported here.
//! * [`goals`] — per goal class, the geodesic distance `d` to the nearest instance,
//!   the success region `d ≤ 1 m` and the shortest path `l` into it.
//! * [`metrics`] — Success, SPL and DTS from an episode's outcome.

pub mod goals;
pub mod metrics;

pub use crate::scene::traversability::{Traversability, AGENT_HEIGHT, AGENT_RADIUS, GRID_RES};
pub use goals::{ClassGoal, GoalDistances, InstanceGoal, REACH_DISTANCE, SUCCESS_DISTANCE};
pub use metrics::{measure, measure_with, EpisodeOutcome, Measures, MetricsError};
