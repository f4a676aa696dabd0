//! The agent: discrete actions, collision, and the GPS + compass sensor.
//!
//! Actions follow habitat's ObjectNav task as SemExp uses it: move forward 0.25 m,
//! turn left / right 30°, stop. The agent is a disc of radius 0.18 m. A forward step
//! that would bring the disc into contact with a solid below the agent's height (or
//! out of the house) is *blocked*: the agent stays where it was (no sliding along
//! the obstacle) and the step counts as a collision. An episode lasts at most 500
//! steps.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use super::pose::{wrap_angle, Pose};
use crate::scene::traversability::{Traversability, AGENT_HEIGHT};
use crate::scene::Solids;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Action {
    Stop,
    MoveForward,
    TurnLeft,
    TurnRight,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct AgentConfig {
    pub forward_step: f64,
    pub turn_deg: f64,
    pub radius: f64,
    pub max_steps: u32,
    /// Standard deviation of the GPS position noise per reading, metres (0 = exact).
    pub gps_noise_std: f64,
    /// Standard deviation of the compass noise per reading, degrees (0 = exact).
    pub compass_noise_std_deg: f64,
}

impl Default for AgentConfig {
    fn default() -> Self {
        AgentConfig {
            forward_step: 0.25,
            turn_deg: 30.0,
            radius: crate::scene::traversability::AGENT_RADIUS,
            max_steps: 500,
            gps_noise_std: 0.0,
            compass_noise_std_deg: 0.0,
        }
    }
}

impl AgentConfig {
    pub fn validate(&self) -> Result<(), String> {
        let check = |name: &str, v: f64, lo: f64, hi: f64| {
            if v.is_finite() && v >= lo && v <= hi {
                Ok(())
            } else {
                Err(format!(
                    "agent.{name} = {v} is out of range; valid: {lo} to {hi}"
                ))
            }
        };
        check("forward_step", self.forward_step, 0.01, 1.0)?;
        check("turn_deg", self.turn_deg, 1.0, 180.0)?;
        check("radius", self.radius, 0.05, 0.5)?;
        check("gps_noise_std", self.gps_noise_std, 0.0, 1.0)?;
        check(
            "compass_noise_std_deg",
            self.compass_noise_std_deg,
            0.0,
            45.0,
        )?;
        if self.max_steps == 0 || self.max_steps > 100_000 {
            return Err(format!(
                "agent.max_steps = {} is out of range; valid: 1 to 100000",
                self.max_steps
            ));
        }
        Ok(())
    }
}

/// Whether the agent's disc fits at `p`: inside the house (by the traversability
/// grid's room mask) and clear of every solid that reaches below the agent's height.
pub fn disc_fits(p: [f64; 2], radius: f64, solids: &Solids, trav: &Traversability) -> bool {
    let inside = trav
        .geom
        .cell(p)
        .is_some_and(|(i, j)| trav.inside[trav.geom.index(i, j)]);
    inside
        && solids
            .solids
            .iter()
            .all(|s| s.z0 >= AGENT_HEIGHT || s.footprint_distance(p) > radius)
}

/// Result of applying one action.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    pub pose: Pose,
    pub collided: bool,
    /// Distance actually travelled, metres.
    pub moved: f64,
}

/// Applies `action` to `pose`. Forward steps are checked along the way (every
/// 2.5 cm), so a thin obstacle cannot be tunnelled through.
pub fn apply(
    action: Action,
    pose: Pose,
    cfg: &AgentConfig,
    solids: &Solids,
    trav: &Traversability,
) -> Motion {
    let turn = cfg.turn_deg.to_radians();
    let mut m = Motion {
        pose,
        collided: false,
        moved: 0.0,
    };
    match action {
        Action::Stop => {}
        Action::TurnLeft => m.pose.yaw = wrap_angle(pose.yaw + turn),
        Action::TurnRight => m.pose.yaw = wrap_angle(pose.yaw - turn),
        Action::MoveForward => {
            let (c, s) = (pose.yaw.cos(), pose.yaw.sin());
            let n = (cfg.forward_step / 0.025).ceil().max(1.0) as usize;
            let clear = (1..=n).all(|k| {
                let d = cfg.forward_step * k as f64 / n as f64;
                disc_fits([pose.x + c * d, pose.y + s * d], cfg.radius, solids, trav)
            });
            if clear {
                m.pose.x += c * cfg.forward_step;
                m.pose.y += s * cfg.forward_step;
                m.moved = cfg.forward_step;
            } else {
                m.collided = true;
            }
        }
    }
    m
}

/// GPS + compass relative to the episode start (habitat's `EpisodicGPSSensor` /
/// `EpisodicCompassSensor`): the position in the start frame (x forward, y left)
/// and the heading relative to the start heading, radians in (-π, π].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GpsCompass {
    pub gps: [f64; 2],
    pub compass: f64,
}

/// The noise-free reading; `noisy` adds the configured Gaussian noise from a
/// generator seeded by `seed`.
pub fn gps_compass(start: &Pose, pose: &Pose) -> GpsCompass {
    let (dx, dy) = (pose.x - start.x, pose.y - start.y);
    let (c, s) = (start.yaw.cos(), start.yaw.sin());
    GpsCompass {
        gps: [c * dx + s * dy, -s * dx + c * dy],
        compass: wrap_angle(pose.yaw - start.yaw),
    }
}

pub fn noisy(reading: GpsCompass, cfg: &AgentConfig, seed: u64) -> GpsCompass {
    if cfg.gps_noise_std <= 0.0 && cfg.compass_noise_std_deg <= 0.0 {
        return reading;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let g = Normal::new(0.0, cfg.gps_noise_std.max(1e-12)).expect("checked");
    let c = Normal::new(0.0, cfg.compass_noise_std_deg.to_radians().max(1e-12)).expect("checked");
    let gx = g.sample(&mut rng);
    let gy = g.sample(&mut rng);
    let gc = c.sample(&mut rng);
    GpsCompass {
        gps: [
            reading.gps[0] + if cfg.gps_noise_std > 0.0 { gx } else { 0.0 },
            reading.gps[1] + if cfg.gps_noise_std > 0.0 { gy } else { 0.0 },
        ],
        compass: wrap_angle(
            reading.compass
                + if cfg.compass_noise_std_deg > 0.0 {
                    gc
                } else {
                    0.0
                },
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{ClassTable, House};
    use std::path::Path;

    fn two_rooms() -> (Solids, Traversability) {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let classes = ClassTable::load(&root.join("scenes/classes.toml")).unwrap();
        let house = House::load(&root.join("tests/fixtures/two_rooms.toml"), &classes).unwrap();
        let solids = Solids::build(&house, &classes);
        let trav = Traversability::build(&house, &solids);
        (solids, trav)
    }

    #[test]
    fn forward_into_a_wall_does_not_move_and_counts_a_collision() {
        let (solids, trav) = two_rooms();
        let cfg = AgentConfig::default();
        // 0.35 m from the wall face at x = 3.95; a 0.25 m step would leave 0.10 m < 0.18 m.
        let start = Pose {
            x: 3.6,
            y: 1.5,
            yaw: 0.0,
        };
        let m = apply(Action::MoveForward, start, &cfg, &solids, &trav);
        assert!(m.collided);
        assert_eq!(m.pose, start);
        assert_eq!(m.moved, 0.0);
        // Through the doorway (centred at y = 3.0) the same step is free.
        let door = Pose {
            x: 3.6,
            y: 3.0,
            yaw: 0.0,
        };
        let m = apply(Action::MoveForward, door, &cfg, &solids, &trav);
        assert!(!m.collided);
        assert!((m.pose.x - 3.85).abs() < 1e-12 && m.pose.y == 3.0);
    }

    #[test]
    fn turns_are_thirty_degrees_and_wrap() {
        let (solids, trav) = two_rooms();
        let cfg = AgentConfig::default();
        let mut p = Pose {
            x: 1.0,
            y: 3.0,
            yaw: 0.0,
        };
        for _ in 0..12 {
            p = apply(Action::TurnLeft, p, &cfg, &solids, &trav).pose;
        }
        assert!(p.yaw.abs() < 1e-9, "{}", p.yaw);
        let r = apply(Action::TurnRight, p, &cfg, &solids, &trav).pose;
        assert!((r.yaw + 30f64.to_radians()).abs() < 1e-12);
    }

    #[test]
    fn gps_compass_is_relative_to_the_start() {
        let start = Pose {
            x: 2.0,
            y: 1.0,
            yaw: std::f64::consts::FRAC_PI_2,
        };
        // One metre "north" of a start facing north is one metre forward.
        let r = gps_compass(
            &start,
            &Pose {
                x: 2.0,
                y: 2.0,
                yaw: std::f64::consts::PI,
            },
        );
        assert!((r.gps[0] - 1.0).abs() < 1e-12 && r.gps[1].abs() < 1e-12);
        assert!((r.compass - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        let cfg = AgentConfig {
            gps_noise_std: 0.1,
            ..AgentConfig::default()
        };
        let a = noisy(r, &cfg, 3);
        assert_eq!(a, noisy(r, &cfg, 3));
        assert_ne!(a.gps, r.gps);
        assert_eq!(noisy(r, &AgentConfig::default(), 3), r);
    }

    #[test]
    fn out_of_range_settings_say_the_range() {
        let cfg = AgentConfig {
            turn_deg: 0.0,
            ..AgentConfig::default()
        };
        let e = cfg.validate().unwrap_err();
        assert!(e.contains("turn_deg") && e.contains("1 to 180"), "{e}");
    }
}
