//! Grid geometry shared by host and plugins.
pub mod grid;
pub use grid::GridGeom;
