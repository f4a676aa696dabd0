//! The embedded simulator: agent pose, camera, the RGB-D renderer, the simulated
//! detector and the agent's actions (a running episode, which also needs ground
//! truth, is `world::episode`, one layer up).
//!
//! * [`pose`] — [`Pose`]: position on the floor plane and yaw (radians, CCW from +x;
//!   the camera looks along it).
//! * [`camera`] — [`CameraConfig`]: image size, field of view, camera height and depth
//!   range, their valid ranges and the pinhole intrinsics.
//! * [`render`] — [`Renderer`] and [`Frame`]: RGB8, z-depth (clipped to the sensor
//!   range) and instance images of a house's [`crate::scene::Solids`].
//! * [`detector`] — [`detector::Detector`]: the Mask R-CNN stand-in over the instance
//!   image (rates in `scenes/detector.toml`).
//! * [`agent`] — actions, collision (no sliding) and GPS + compass.
//!
//! World frame: x east, y north, z up, metres; the floor is z = 0 and the ceiling is
//! at the house's wall height.

pub mod agent;
pub mod camera;
pub mod detector;
pub mod pose;
pub mod render;

pub use camera::{CameraConfig, CameraError};
pub use pose::{wrap_angle, Pose};
pub use render::{Frame, Renderer};
