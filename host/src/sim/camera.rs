//! The pinhole RGB-D camera: configuration, validation and intrinsics.
//!
//! Conventions (shared by every image the simulator produces):
//!
//! * Images are `width × height`, row-major, row 0 at the top, column 0 at the left.
//!   Pixel (u, v) (column u, row v) has its centre at (u + 0.5, v + 0.5).
//! * Intrinsics: `fx = (width / 2) / tan(hfov / 2)`, `fy = fx` (square pixels),
//!   `cx = width / 2`, `cy = height / 2`. The vertical field of view follows from
//!   them: `vfov = 2 · atan((height / 2) / fy)`.
//! * The camera sits `height_m` above the agent's floor position, level (no pitch, no
//!   roll), looking along the pose's yaw. A point at forward distance `z`, `r` metres
//!   to the right and `h` metres above the camera projects to
//!   `u = cx + fx · r / z`, `v = cy − fy · h / z`.
//! * Defaults follow SemExp / habitat ObjectNav: 160 × 120, 79° horizontal FOV,
//!   camera at 0.88 m, depth sensor range 0.5–5.0 m.

/// An out-of-range camera setting; the message states the valid range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CameraError {
    #[error("camera {field} = {value} is out of range; valid range: {range}")]
    OutOfRange {
        field: &'static str,
        value: f64,
        range: &'static str,
    },
    #[error(
        "camera depth range min_depth = {min} m, max_depth = {max} m is invalid; \
         valid range: 0 < min_depth < max_depth <= {MAX_DEPTH_LIMIT} m"
    )]
    DepthRange { min: f64, max: f64 },
    #[error(
        "camera height_m = {height} m must be below the house's wall (ceiling) height \
         {wall_height} m; valid range: 0.1 <= height_m < {wall_height} (and <= 2.0)"
    )]
    AboveCeiling { height: f64, wall_height: f64 },
}

/// Largest accepted `max_depth`, metres.
pub const MAX_DEPTH_LIMIT: f64 = 20.0;

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraConfig {
    /// Image width, pixels (16..=640).
    pub width: usize,
    /// Image height, pixels (12..=480).
    pub height: usize,
    /// Horizontal field of view, degrees (20..=150).
    pub hfov_deg: f64,
    /// Camera height above the floor, metres (0.1..=2.0, below the ceiling).
    pub height_m: f64,
    /// Depth sensor range, metres: depth is clipped to [min_depth, max_depth].
    pub min_depth: f64,
    pub max_depth: f64,
}

impl Default for CameraConfig {
    fn default() -> Self {
        CameraConfig {
            width: 160,
            height: 120,
            hfov_deg: 79.0,
            height_m: 0.88,
            min_depth: 0.5,
            max_depth: 5.0,
        }
    }
}

impl CameraConfig {
    /// Checks every setting against its valid range. The ceiling check needs the
    /// house and is done by `Renderer::new` (see [`CameraConfig::validate_for`]).
    pub fn validate(&self) -> Result<(), CameraError> {
        let out = |field, value: f64, range| {
            Err(CameraError::OutOfRange {
                field,
                value,
                range,
            })
        };
        if !(16..=640).contains(&self.width) {
            return out("width", self.width as f64, "16..=640 pixels");
        }
        if !(12..=480).contains(&self.height) {
            return out("height", self.height as f64, "12..=480 pixels");
        }
        // `contains` is false for NaN, so non-finite values are rejected too.
        if !(20.0..=150.0).contains(&self.hfov_deg) {
            return out("hfov_deg", self.hfov_deg, "20..=150 degrees");
        }
        if !(0.1..=2.0).contains(&self.height_m) {
            return out(
                "height_m",
                self.height_m,
                "0.1..=2.0 metres (and below the wall height)",
            );
        }
        let (lo, hi) = (self.min_depth, self.max_depth);
        if !(lo > 0.0 && lo < hi && hi <= MAX_DEPTH_LIMIT) {
            return Err(CameraError::DepthRange { min: lo, max: hi });
        }
        Ok(())
    }

    /// [`CameraConfig::validate`] plus: the camera must be below the ceiling.
    pub fn validate_for(&self, wall_height: f64) -> Result<(), CameraError> {
        self.validate()?;
        if self.height_m >= wall_height {
            return Err(CameraError::AboveCeiling {
                height: self.height_m,
                wall_height,
            });
        }
        Ok(())
    }

    /// Focal length in pixels, horizontal: `(width / 2) / tan(hfov / 2)`.
    pub fn fx(&self) -> f64 {
        (self.width as f64 / 2.0) / (self.hfov_deg.to_radians() / 2.0).tan()
    }

    /// Focal length in pixels, vertical; equal to [`CameraConfig::fx`] (square pixels).
    pub fn fy(&self) -> f64 {
        self.fx()
    }

    /// Principal point, pixels: the image centre.
    pub fn cx(&self) -> f64 {
        self.width as f64 / 2.0
    }

    pub fn cy(&self) -> f64 {
        self.height as f64 / 2.0
    }

    /// Vertical field of view, degrees (follows from the square pixels).
    pub fn vfov_deg(&self) -> f64 {
        2.0 * ((self.height as f64 / 2.0) / self.fy()).atan().to_degrees()
    }

    /// Horizontal ray slope of column `u`'s centre: metres to the right per metre
    /// forward.
    pub fn column_slope(&self, u: usize) -> f64 {
        (u as f64 + 0.5 - self.cx()) / self.fx()
    }

    /// Vertical ray slope of row `v`'s centre: metres up per metre forward.
    pub fn row_slope(&self, v: usize) -> f64 {
        (self.cy() - v as f64 - 0.5) / self.fy()
    }

    /// Number of pixels, `width * height`.
    pub fn pixels(&self) -> usize {
        self.width * self.height
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn message(c: CameraConfig) -> String {
        c.validate().unwrap_err().to_string()
    }

    #[test]
    fn default_is_valid() {
        let c = CameraConfig::default();
        c.validate().unwrap();
        c.validate_for(2.5).unwrap();
        // 160 px over 79°: fx = 80 / tan(39.5°).
        assert!((c.fx() - 80.0 / 39.5f64.to_radians().tan()).abs() < 1e-9);
        assert!(c.vfov_deg() > 60.0 && c.vfov_deg() < 79.0);
    }

    #[test]
    fn out_of_range_settings_state_the_valid_range() {
        let d = CameraConfig::default();
        let m = message(CameraConfig { width: 8, ..d });
        assert!(m.contains("width") && m.contains("16..=640"), "{m}");
        let m = message(CameraConfig { width: 1000, ..d });
        assert!(m.contains("16..=640"), "{m}");
        let m = message(CameraConfig { height: 4, ..d });
        assert!(m.contains("height") && m.contains("12..=480"), "{m}");
        let m = message(CameraConfig {
            hfov_deg: 170.0,
            ..d
        });
        assert!(m.contains("hfov_deg") && m.contains("20..=150"), "{m}");
        let m = message(CameraConfig {
            hfov_deg: f64::NAN,
            ..d
        });
        assert!(m.contains("20..=150"), "{m}");
        let m = message(CameraConfig { height_m: 0.0, ..d });
        assert!(m.contains("height_m") && m.contains("0.1..=2.0"), "{m}");
        for (lo, hi) in [(0.0, 5.0), (3.0, 2.0), (0.5, 25.0), (f64::NAN, 5.0)] {
            let m = message(CameraConfig {
                min_depth: lo,
                max_depth: hi,
                ..d
            });
            assert!(m.contains("0 < min_depth < max_depth <= 20"), "{m}");
        }
        let c = CameraConfig { height_m: 1.9, ..d };
        let m = c.validate_for(1.8).unwrap_err().to_string();
        assert!(m.contains("below") && m.contains("1.8"), "{m}");
    }
}
