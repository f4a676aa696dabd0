//! The world episodes run in. It composes `scene` (the house model), `truth`
//! (ground truth) and `sim` (renderer, detector, agent), so it sits above all
//! three, and none of them depends on it.
//!
//! * [`library`] — [`SceneLibrary`], a `scenes/` folder (class list, affinity
//!   table, detector rates, houses), and [`LoadedScene`], a house with its solids,
//!   traversability grid and goal distances, built once.
//! * [`episode`] — [`SimEpisode`]: one running episode, observe / act / result
//!   (measured against the ground truth).

pub mod episode;
pub mod library;

pub use episode::{EpisodeResult, EpisodeStart, Observation, SimEpisode};
pub use library::{LoadedScene, SceneLibrary};
