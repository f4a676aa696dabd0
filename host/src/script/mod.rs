//! rhai scripting: sandboxed engines, goal policies and experiment declarations.
//!
//! * [`sandbox`] — the one way an [`rhai::Engine`] is made here: no modules or
//!   files, `eval` off, bounded operations, call depth and data sizes.
//! * [`goal_policy`] — `scripts/goal_policies/*.rhai`: `decide(state)` every k steps
//!   returns `go_to(cells, stop[, radius])` (approach the cells within view),
//!   `explore(frontier)`, `look_at(x, y)`, `look_around()` or `stop()`; `state`
//!   offers the map queries, geodesic ones included (`belief_regions`).
//! * [`cells`] — [`Cells`]: a region's cells, an immutable list a copy of which
//!   costs a reference count (regions are copied freely by scripts).
//! * [`map_snapshot`] — the map as `state` reads it: lazily read channels lent for
//!   one call, the geodesic field, regions.
//! * [`close_view`] — per map cell, the nearest distance the camera has seen it
//!   from this episode (`state.seen_within`).
//! * [`error`] — [`ScriptError`]: script, line and column of any failure.

pub mod cells;
pub mod close_view;
#[cfg(test)]
mod docs_check;
pub mod error;
pub mod goal_policy;
pub mod map_snapshot;
pub mod sandbox;

pub use cells::Cells;
pub use close_view::CloseView;
pub use error::ScriptError;
pub use goal_policy::{Decision, DecisionState, GoalPolicy, MapSnapshot, Memory};
