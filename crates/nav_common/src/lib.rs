//! Geometry shared by navlab's host and plugins, written once: grids, depth
//! projection into top-down maps, frontier extraction, fast marching.
//!
//! * [`approach`] — line of sight on a top-down map, and the cells from which a
//!   planner approaches goal cells standing on furniture.
//! * [`grid`] — [`GridGeom`], a grid over the floor plane (host ground truth).
//! * [`fmm`] — fast-marching geodesic distance fields ([`Fmm`]).
//! * [`component`] — the 4-connected components of passable cells
//!   ([`component::Flood`]): what a march can reach, without marching.
//! * [`projection`] — depth → point cloud → height-binned obstacle / explored maps
//!   ([`projection::GeometricMap`]), as Neural SLAM and SemExp build them.
//! * [`frontier`] — frontier regions (Yamauchi 1997), afresh or kept up to date
//!   from the cells that changed ([`frontier::FrontierSet`]).
//! * [`semantic`] — per-class voting of labelled points into semantic channels, and
//!   [`semantic::DetectorMap`], the detector-based semantic map of the mappers.
//! * [`belief`] — log-odds fusion into a global belief map ([`belief::BeliefMap`]),
//!   shared by the learned and the commonsense mappers.
//! * [`egocentric`] — the learned mapper's egocentric frames and context crop.
//! * [`prior`] — the commonsense object-on-receptacle prior file
//!   ([`prior::CommonsensePrior`]): `navlab prior fit` writes it, the
//!   `commonsense_mapper` reads it.
//! * [`morph`] — disc dilation, bounding boxes and windows on grids.
//! * [`dilation`] — obstacle dilation updated from the cells that changed
//!   ([`dilation::IncrementalDilation`]), for the planner and the frontier policy.
//! * [`reach`] — the geodesic path length from the agent to within view of goal
//!   cells ([`reach::Reach`]), for goal policies that weigh places by distance.

pub mod approach;
pub mod belief;
pub mod component;
pub mod dilation;
pub mod egocentric;
pub mod fmm;
pub mod frontier;
pub mod grid;
pub mod morph;
pub mod paths;
pub mod prior;
pub mod projection;
pub mod reach;
pub mod semantic;

pub use fmm::{distance_field, Fmm, FmmError, Order};
pub use grid::GridGeom;
