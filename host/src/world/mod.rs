//! The world episodes run in. It composes `scene` (the house model), `truth`
//! (ground truth) and `sim` (renderer, detector, agent), so it sits above all
//! three, and none of them depends on it.
//!
//! * [`library`] — [`SceneLibrary`], a `scenes/` folder (class list, affinity
//!   table, detector rates, houses), and [`LoadedScene`], a house with its solids,
//!   traversability grid and goal distances, built once.
//! * [`episode`] — [`SimEpisode`]: one running episode, observe / act / result
//!   (measured against the ground truth).
//! * [`sightings`] — [`Sightings`]: when the goal was first in view, detected and
//!   in the mapper's goal channel, and the detector's wrong goal labels: the
//!   evaluation's ground truth, never shown to plugins.

pub mod episode;
pub mod library;
pub mod sightings;

pub use episode::{EpisodeResult, EpisodeStart, Observation, SimEpisode};
pub use library::{LoadedScene, SceneLibrary};
pub use sightings::Sightings;
