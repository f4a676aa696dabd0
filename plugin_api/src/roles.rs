//! The three roles a plugin can implement, as plain Rust traits. A plugin type
//! implements [`Component`] (its name, description and typed parameters) and one
//! role trait; [`crate::export_plugin!`] does the rest.
//!
//! The host drives one episode at a time per component instance:
//! `reset` → (`update` | `propose` | `plan`)* → `reset` → … Returned errors end the
//! episode as errored (the run goes on); a panic is caught at the boundary and
//! reported the same way. After an error the host drops the instance and builds a
//! new one, so a component need not recover from its own failures.

use abi_stable::std_types::RVec;

use crate::params::Params;
use crate::types::{
    AgentState, EpisodeInfo, Frontier, Goal, MapView, Observation, Plan, PluginError,
};

/// What every component has: a name (unique within its library and role), a
/// one-line description, and a typed parameter struct.
pub trait Component: Sized + Send + 'static {
    type Params: Params;
    const NAME: &'static str;
    const DESCRIPTION: &'static str;

    /// Builds the component from parsed and checked parameters.
    fn new(params: Self::Params) -> Result<Self, PluginError>;
}

/// Builds maps from observations.
///
/// Contract: after `reset`, the map is empty (nothing explored). `update` is called
/// exactly once per step with that step's observation, before exploration and
/// planning see the map. `map` returns views into the mapper's own buffers; their
/// shape (`width`, `height`, `channels`, `resolution`, `origin`) must stay fixed
/// within an episode, and all values must be finite. `bounds` is the written
/// window: outside it obstacle and explored are 0 and each semantic channel is its
/// constant background; it lies within the map and only grows within an episode
/// (see [`MapView`]).
pub trait Mapper: Component {
    /// Whether `update` reads [`Observation::rgb`]. A mapper that does not says
    /// `false`: the host then renders no colour image for its episodes (most of
    /// a frame's cost) and hands it an empty `rgb`; depth, labels and detections
    /// are the same either way.
    const READS_RGB: bool = true;

    fn reset(&mut self, episode: &EpisodeInfo) -> Result<(), PluginError>;
    fn update(&mut self, obs: &Observation<'_>) -> Result<(), PluginError>;
    fn map(&self) -> MapView<'_>;
}

/// Proposes where to explore.
///
/// Contract: `propose` returns candidate frontiers on the current map, each with
/// its geodesic distance from the agent (`f32::INFINITY` is never returned: drop
/// unreachable ones); an empty list means nothing is left to explore. The host (or
/// the goal script) chooses among them. `reject` tells the policy that the host
/// gave up on a frontier, so that it can blacklist it.
pub trait ExplorationPolicy: Component {
    fn reset(&mut self, episode: &EpisodeInfo) -> Result<(), PluginError>;
    fn propose(
        &mut self,
        map: &MapView<'_>,
        agent: &AgentState,
    ) -> Result<RVec<Frontier>, PluginError>;
    fn reject(&mut self, _frontier: &Frontier) {}
}

/// Turns a goal into the next action.
///
/// Contract: `plan` is called every step with the current map and goal. It returns
/// `Reached` once the agent is within reach of a goal cell — for a goal with an
/// `approach_radius`, at a cell within that radius with a line of sight to a goal
/// cell (see [`Goal`]) — with `Action::Stop` when the goal asks to stop on arrival,
/// and `Unreachable` when no goal cell can be reached (or approached) on the current
/// map (the host then asks for another goal).
pub trait Planner: Component {
    fn reset(&mut self, episode: &EpisodeInfo) -> Result<(), PluginError>;
    fn plan(
        &mut self,
        map: &MapView<'_>,
        agent: &AgentState,
        goal: &Goal,
    ) -> Result<Plan, PluginError>;
}
