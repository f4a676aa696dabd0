//! Geometry shared by navlab's host and plugins, written once: grids, depth
//! projection into top-down maps, frontier extraction, fast marching.
//!
//! * [`grid`] — [`GridGeom`], a grid over the floor plane (host ground truth).
//! * [`projection`] — depth → point cloud → height-binned obstacle / explored maps
//!   ([`projection::GeometricMap`]), as Neural SLAM and SemExp build them.
//! * [`frontier`] — frontier regions (Yamauchi 1997).

pub mod frontier;
pub mod grid;
pub mod projection;

pub use grid::GridGeom;
