//! Grid geometry shared by host and plugins: grid geometry and fast marching.
pub mod fmm;
pub mod grid;
pub use fmm::{distance_field, Fmm, FmmError, Order};
pub use grid::GridGeom;
