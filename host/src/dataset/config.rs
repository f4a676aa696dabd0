//! The generator's settings and the egocentric frame shared by the target map and
//! the context crop.
//!
//! **Egocentric frame.** A square of `size × size` cells of `res` metres, row-major,
//! row 0 at the top. The agent looks "up" (towards row 0); column index grows to the
//! agent's right. Cell (row r, col c) has its centre at, in the agent frame
//! (forward f, right s):
//!
//! * [`Anchor::BottomCentre`] (the target map): the agent stands at the middle of
//!   the bottom edge, `f = (size − r − 0.5)·res`, `s = (c + 0.5 − size/2)·res`; so
//!   the map covers `size·res` metres ahead and `size·res / 2` to each side (64 ×
//!   5 cm: 3.2 m ahead, ±1.6 m).
//! * [`Anchor::Centre`] (the context crop): the agent stands at the centre,
//!   `f = (size/2 − r − 0.5)·res`, same `s`.
//!
//! World point = agent position + f·forward + s·right, with forward = (cos yaw,
//! sin yaw) and right = (sin yaw, −cos yaw) ([`crate::sim::pose::Pose`]).
//!
//! The frames are [`nav_common::egocentric`]'s (shared with the `contextual_mapper`
//! plugin); the functions here take the simulator's [`Pose`].

use serde::{Deserialize, Serialize};

use crate::sim::pose::Pose;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum SamplingMode {
    /// p ∝ L_BCE(x, y, θ) · γ^N(x, y, θ).
    Priority,
    /// Every configuration equally likely.
    Uniform,
}

impl SamplingMode {
    pub fn name(self) -> &'static str {
        match self {
            SamplingMode::Priority => "priority",
            SamplingMode::Uniform => "uniform",
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct DatasetConfig {
    /// Context input side, cells (centred on the agent, heading up).
    pub crop_size: usize,
    /// Context crop resolution, metres per cell (the semantic map's).
    pub crop_res: f64,
    /// Output (target) map side M, cells (agent at the bottom centre).
    pub map_size: usize,
    /// Output map resolution, metres per cell.
    pub map_res: f64,
    pub samples_per_house: usize,
    pub seed: u64,
    pub sampling: SamplingMode,
    /// Visit decay γ of priority sampling, in (0, 1].
    pub gamma: f64,
    /// Configuration-space grid step, metres.
    pub config_step: f64,
    /// Configuration-space heading step, degrees.
    pub config_turn_deg: f64,
    /// Frames of the rollout the context map is built from (the last is at the
    /// sample pose).
    pub rollout_frames: usize,
    /// Probability that a rollout step is a forward move (else a turn).
    pub rollout_forward_p: f64,
    /// Samples per shard file.
    pub shard_size: usize,
}

impl Default for DatasetConfig {
    fn default() -> Self {
        DatasetConfig {
            crop_size: 128,
            crop_res: 0.05,
            map_size: 64,
            map_res: 0.05,
            samples_per_house: 200,
            seed: 0,
            sampling: SamplingMode::Priority,
            gamma: 0.9,
            config_step: 0.25,
            config_turn_deg: 30.0,
            rollout_frames: 16,
            rollout_forward_p: 0.6,
            shard_size: 256,
        }
    }
}

impl DatasetConfig {
    pub fn validate(&self) -> Result<(), String> {
        let pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!("{name} must be a positive number, got {v}"))
            }
        };
        pos("crop_res", self.crop_res)?;
        pos("map_res", self.map_res)?;
        pos("config_step", self.config_step)?;
        pos("config_turn_deg", self.config_turn_deg)?;
        if !(8..=1024).contains(&self.crop_size) || !(8..=1024).contains(&self.map_size) {
            return Err(format!(
                "crop_size and map_size must be in 8..=1024, got {} and {}",
                self.crop_size, self.map_size
            ));
        }
        if !(self.gamma > 0.0 && self.gamma <= 1.0) {
            return Err(format!("gamma must be in (0, 1], got {}", self.gamma));
        }
        if !(0.0..=1.0).contains(&self.rollout_forward_p) {
            return Err("rollout_forward_p must be in [0, 1]".into());
        }
        if self.rollout_frames == 0 || self.shard_size == 0 {
            return Err("rollout_frames and shard_size must be at least 1".into());
        }
        Ok(())
    }
}

pub use nav_common::egocentric::{ego_cell_offset, Anchor};

/// The world point of cell (row, col)'s centre for an agent at `pose`
/// ([`nav_common::egocentric::ego_cell_to_world`]).
pub fn ego_cell_to_world(
    pose: &Pose,
    row: usize,
    col: usize,
    size: usize,
    res: f64,
    anchor: Anchor,
) -> [f64; 2] {
    nav_common::egocentric::ego_cell_to_world(ego_pose(pose), row, col, size, res, anchor)
}

/// The inverse: the (row, col) cell a world point falls in, if inside the square
/// ([`nav_common::egocentric::world_to_ego_cell`]).
pub fn world_to_ego_cell(
    pose: &Pose,
    p: [f64; 2],
    size: usize,
    res: f64,
    anchor: Anchor,
) -> Option<(usize, usize)> {
    nav_common::egocentric::world_to_ego_cell(ego_pose(pose), p, size, res, anchor)
}

/// A pose as nav_common's egocentric functions take it.
pub fn ego_pose(pose: &Pose) -> [f64; 3] {
    [pose.x, pose.y, pose.yaw]
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn bottom_centre_frame_puts_the_agent_on_the_bottom_edge_looking_up() {
        // Facing north (+y) from (1, 2): row 0 is 3.2 m ahead, the left column is west.
        let pose = Pose::new(1.0, 2.0, FRAC_PI_2);
        let top_left = ego_cell_to_world(&pose, 0, 0, 64, 0.05, Anchor::BottomCentre);
        assert!((top_left[0] - (1.0 - 1.575)).abs() < 1e-9);
        assert!((top_left[1] - (2.0 + 3.175)).abs() < 1e-9);
        let bottom_mid = ego_cell_to_world(&pose, 63, 32, 64, 0.05, Anchor::BottomCentre);
        assert!((bottom_mid[0] - 1.025).abs() < 1e-9 && (bottom_mid[1] - 2.025).abs() < 1e-9);
        // A point just ahead of the agent lands in the bottom rows' middle.
        let (r, c) = world_to_ego_cell(&pose, [1.01, 2.1], 64, 0.05, Anchor::BottomCentre).unwrap();
        assert_eq!((r, c), (62, 32));
        // Behind the agent is outside.
        assert!(world_to_ego_cell(&pose, [1.0, 1.9], 64, 0.05, Anchor::BottomCentre).is_none());
    }

    #[test]
    fn the_transform_round_trips_for_both_anchors() {
        let pose = Pose::new(-0.3, 4.2, 0.7);
        for anchor in [Anchor::BottomCentre, Anchor::Centre] {
            for (r, c) in [(0, 0), (5, 17), (63, 63), (31, 32)] {
                let p = ego_cell_to_world(&pose, r, c, 64, 0.05, anchor);
                assert_eq!(world_to_ego_cell(&pose, p, 64, 0.05, anchor), Some((r, c)));
            }
        }
        // Centre anchor: the agent's own position is the central cell.
        let c = world_to_ego_cell(&pose, [pose.x, pose.y], 128, 0.05, Anchor::Centre);
        assert_eq!(c, Some((64, 64)));
    }

    #[test]
    fn defaults_are_the_papers_and_valid() {
        let d = DatasetConfig::default();
        d.validate().unwrap();
        assert_eq!((d.crop_size, d.map_size), (128, 64));
        assert!(toml::from_str::<DatasetConfig>("bogus = 1").is_err());
        let bad = DatasetConfig { gamma: 1.5, ..d };
        assert!(bad.validate().unwrap_err().contains("gamma"));
    }
}
