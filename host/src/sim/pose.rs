//! The agent's pose on the floor plane.
//!
//! World frame: x east, y north, z up, metres. `yaw` is in radians, counter-clockwise
//! from +x (0 looks east, π/2 looks north); the camera looks along the yaw direction.

use std::f64::consts::{PI, TAU};

/// Position of the agent (and of its camera, which sits `CameraConfig::height_m`
/// above this point) and its heading.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Pose {
    pub x: f64,
    pub y: f64,
    /// Radians, counter-clockwise from +x. Any finite value; see [`wrap_angle`].
    pub yaw: f64,
}

impl Pose {
    pub fn new(x: f64, y: f64, yaw: f64) -> Self {
        Pose { x, y, yaw }
    }

    /// Unit vector of the viewing direction in the floor plane.
    pub fn forward(&self) -> [f64; 2] {
        [self.yaw.cos(), self.yaw.sin()]
    }

    /// Unit vector pointing to the camera's right (image +u) in the floor plane:
    /// forward rotated by −90°.
    pub fn right(&self) -> [f64; 2] {
        [self.yaw.sin(), -self.yaw.cos()]
    }

    pub fn position(&self) -> [f64; 2] {
        [self.x, self.y]
    }

    /// Every component finite (the renderer draws an empty frame otherwise).
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.yaw.is_finite()
    }

    /// The same pose with its yaw wrapped into (−π, π].
    pub fn wrapped(&self) -> Self {
        Pose {
            yaw: wrap_angle(self.yaw),
            ..*self
        }
    }
}

/// Wraps an angle (radians) into (−π, π]. Non-finite input is returned unchanged.
pub fn wrap_angle(a: f64) -> f64 {
    if !a.is_finite() {
        return a;
    }
    // rem_euclid gives [0, 2π); shift so that the result lands in (−π, π].
    let r = (a + PI).rem_euclid(TAU) - PI;
    if r <= -PI {
        r + TAU
    } else {
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_range() {
        for &(a, w) in &[
            (0.0, 0.0),
            (PI, PI),
            (-PI, PI),
            (3.0 * PI, PI),
            (TAU + 0.5, 0.5),
            (-TAU - 0.5, -0.5),
            (1.5 * PI, -0.5 * PI),
        ] {
            assert!(
                (wrap_angle(a) - w).abs() < 1e-12,
                "wrap({a}) = {}",
                wrap_angle(a)
            );
        }
        assert!(wrap_angle(f64::NAN).is_nan());
    }

    #[test]
    fn forward_and_right() {
        let p = Pose::new(0.0, 0.0, PI / 2.0);
        let [fx, fy] = p.forward();
        let [rx, ry] = p.right();
        assert!(fx.abs() < 1e-12 && (fy - 1.0).abs() < 1e-12);
        // Looking north, the right hand points east.
        assert!((rx - 1.0).abs() < 1e-12 && ry.abs() < 1e-12);
    }
}
