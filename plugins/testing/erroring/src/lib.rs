//! `navlab_test_erroring` — a test fixture, not a baseline: components that fail
//! without panicking, for the loading tests and for `navlab plugins check`.
//!
//! * `erroring_mapper` — `update` returns `Err` at step [`ERROR_STEP`].
//! * `erroring_planner` — `plan` returns `Err` at step [`ERROR_STEP`].
//! * `malformed_mapper` — `map()` breaks the contract from the first step: an
//!   obstacle array one cell short, a semantic array of the wrong length, NaN in
//!   the explored map.
//! * `shifting_mapper` — a valid map whose width changes at step
//!   [`SHIFT_STEP`] (shapes must stay fixed within an episode).
//! * `nan_mapper` — a map of the right shape whose semantic channels hold one NaN
//!   (at index [`NAN_INDEX`]) from the first step: a value bug, not a shape bug.
//! * `lying_mapper` — a well-shaped, finite map whose reported `bounds` (the
//!   written window) leave out cells it has explored: outside the bounds the map
//!   must be 0.
//! * `blind_mapper` — a valid, finite map that never explores a cell: it passes
//!   every per-step rule, but a map that does not grow with what the agent sees
//!   is no map.
//! * `offside_mapper` — a valid map that lies 20 m away from the start: it never
//!   holds the agent.
//! * `bad_frontiers` — proposes a frontier with a NaN distance and one whose target
//!   lies outside the map.
//!
//! The registry never loads this library from the binary's own folder (it starts
//! with `libnavlab_test_`); tests load it explicitly.

use navlab_plugin_api::abi_stable::std_types::{RSlice, RVec};
use navlab_plugin_api::{
    export_plugin, AgentState, Component, EpisodeInfo, ExplorationPolicy, Frontier, Goal, MapView,
    Mapper, Observation, Params, Plan, Planner, PluginError,
};
use serde::{Deserialize, Serialize};

/// The step at which `erroring_mapper` and `erroring_planner` fail.
pub const ERROR_STEP: u32 = 2;
/// The step from which `shifting_mapper` reports a wider map.
pub const SHIFT_STEP: u32 = 5;
/// The semantic value `nan_mapper` sets to NaN.
pub const NAN_INDEX: usize = 1000;

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NoParams {}

impl Params for NoParams {
    const DOCS: &'static [(&'static str, &'static str, &'static str)] = &[];
}

const SIDE: u32 = 32;
const RES: f32 = 0.25;

/// Buffers of a `side × side` map with `channels` semantic channels.
struct Buffers {
    width: u32,
    height: u32,
    channels: u32,
    obstacle: Vec<f32>,
    explored: Vec<f32>,
    semantic: Vec<f32>,
    /// What `view` reports as `bounds`; the whole map unless a fixture lies.
    bounds: [u32; 4],
}

impl Buffers {
    fn new(width: u32, height: u32, channels: u32) -> Self {
        let n = (width * height) as usize;
        Buffers {
            width,
            height,
            channels,
            obstacle: vec![0.0; n],
            explored: vec![0.0; n],
            semantic: vec![0.0; n * channels as usize],
            bounds: [0, 0, width, height],
        }
    }

    fn view(&self) -> MapView<'_> {
        MapView {
            width: self.width,
            height: self.height,
            channels: self.channels,
            resolution: RES,
            origin: [
                -(self.width as f32) * RES / 2.0,
                -(self.height as f32) * RES / 2.0,
            ],
            obstacle: RSlice::from_slice(&self.obstacle),
            explored: RSlice::from_slice(&self.explored),
            semantic: RSlice::from_slice(&self.semantic),
            bounds: self.bounds,
        }
    }
}

pub struct ErroringMapper(Buffers);

impl Component for ErroringMapper {
    type Params = NoParams;
    const NAME: &'static str = "erroring_mapper";
    const DESCRIPTION: &'static str = "test fixture: update returns Err at step 2";
    fn new(_: NoParams) -> Result<Self, PluginError> {
        Ok(ErroringMapper(Buffers::new(SIDE, SIDE, 0)))
    }
}

impl Mapper for ErroringMapper {
    fn reset(&mut self, episode: &EpisodeInfo) -> Result<(), PluginError> {
        self.0 = Buffers::new(SIDE, SIDE, episode.classes.len() as u32);
        Ok(())
    }
    fn update(&mut self, obs: &Observation<'_>) -> Result<(), PluginError> {
        if obs.step == ERROR_STEP {
            return Err(PluginError::failed(format!(
                "erroring_mapper: deliberate failure at step {}",
                obs.step
            )));
        }
        Ok(())
    }
    fn map(&self) -> MapView<'_> {
        self.0.view()
    }
}

pub struct MalformedMapper(Buffers);

impl Component for MalformedMapper {
    type Params = NoParams;
    const NAME: &'static str = "malformed_mapper";
    const DESCRIPTION: &'static str = "test fixture: map() has wrong array lengths and NaN values";
    fn new(_: NoParams) -> Result<Self, PluginError> {
        Ok(MalformedMapper(Buffers::new(SIDE, SIDE, 0)))
    }
}

impl Mapper for MalformedMapper {
    fn reset(&mut self, episode: &EpisodeInfo) -> Result<(), PluginError> {
        let mut b = Buffers::new(SIDE, SIDE, episode.classes.len() as u32);
        b.obstacle.pop();
        b.semantic.truncate((SIDE * SIDE) as usize);
        b.explored[7] = f32::NAN;
        self.0 = b;
        Ok(())
    }
    fn update(&mut self, _: &Observation<'_>) -> Result<(), PluginError> {
        Ok(())
    }
    fn map(&self) -> MapView<'_> {
        self.0.view()
    }
}

pub struct NanMapper(Buffers);

impl Component for NanMapper {
    type Params = NoParams;
    const NAME: &'static str = "nan_mapper";
    const DESCRIPTION: &'static str = "test fixture: a well-shaped map with a NaN semantic value";
    fn new(_: NoParams) -> Result<Self, PluginError> {
        Ok(NanMapper(Buffers::new(SIDE, SIDE, 0)))
    }
}

impl Mapper for NanMapper {
    fn reset(&mut self, episode: &EpisodeInfo) -> Result<(), PluginError> {
        let mut b = Buffers::new(SIDE, SIDE, episode.classes.len() as u32);
        // The lower half explored: frontiers along the middle, so that an episode
        // goes on long enough for the runtime's sampled check to reach the NaN.
        let half = b.explored.len() / 2;
        b.explored[..half].iter_mut().for_each(|v| *v = 1.0);
        if let Some(v) = b.semantic.get_mut(NAN_INDEX) {
            *v = f32::NAN;
        }
        self.0 = b;
        Ok(())
    }
    fn update(&mut self, _: &Observation<'_>) -> Result<(), PluginError> {
        Ok(())
    }
    fn map(&self) -> MapView<'_> {
        self.0.view()
    }
}

pub struct LyingMapper(Buffers);

impl Component for LyingMapper {
    type Params = NoParams;
    const NAME: &'static str = "lying_mapper";
    const DESCRIPTION: &'static str =
        "test fixture: explored cells outside the bounds the map reports";
    fn new(_: NoParams) -> Result<Self, PluginError> {
        Ok(LyingMapper(Buffers::new(SIDE, SIDE, 0)))
    }
}

impl Mapper for LyingMapper {
    fn reset(&mut self, episode: &EpisodeInfo) -> Result<(), PluginError> {
        let mut b = Buffers::new(SIDE, SIDE, episode.classes.len() as u32);
        // The lower half explored, but the bounds claim only a 4 × 4 corner.
        let half = b.explored.len() / 2;
        b.explored[..half].iter_mut().for_each(|v| *v = 1.0);
        b.bounds = [0, 0, 4, 4];
        self.0 = b;
        Ok(())
    }
    fn update(&mut self, _: &Observation<'_>) -> Result<(), PluginError> {
        Ok(())
    }
    fn map(&self) -> MapView<'_> {
        self.0.view()
    }
}

pub struct BlindMapper(Buffers);

impl Component for BlindMapper {
    type Params = NoParams;
    const NAME: &'static str = "blind_mapper";
    const DESCRIPTION: &'static str = "test fixture: a valid map that never explores";
    fn new(_: NoParams) -> Result<Self, PluginError> {
        Ok(BlindMapper(Buffers::new(SIDE, SIDE, 0)))
    }
}

impl Mapper for BlindMapper {
    fn reset(&mut self, episode: &EpisodeInfo) -> Result<(), PluginError> {
        self.0 = Buffers::new(SIDE, SIDE, episode.classes.len() as u32);
        Ok(())
    }
    fn update(&mut self, _: &Observation<'_>) -> Result<(), PluginError> {
        Ok(())
    }
    fn map(&self) -> MapView<'_> {
        self.0.view()
    }
}

pub struct OffsideMapper(Buffers);

impl Component for OffsideMapper {
    type Params = NoParams;
    const NAME: &'static str = "offside_mapper";
    const DESCRIPTION: &'static str = "test fixture: a map 20 m away from the agent";
    fn new(_: NoParams) -> Result<Self, PluginError> {
        Ok(OffsideMapper(Buffers::new(SIDE, SIDE, 0)))
    }
}

impl Mapper for OffsideMapper {
    fn reset(&mut self, episode: &EpisodeInfo) -> Result<(), PluginError> {
        self.0 = Buffers::new(SIDE, SIDE, episode.classes.len() as u32);
        Ok(())
    }
    fn update(&mut self, _: &Observation<'_>) -> Result<(), PluginError> {
        Ok(())
    }
    fn map(&self) -> MapView<'_> {
        MapView {
            origin: [20.0, 20.0],
            ..self.0.view()
        }
    }
}

pub struct ShiftingMapper {
    narrow: Buffers,
    wide: Buffers,
    step: u32,
}

impl Component for ShiftingMapper {
    type Params = NoParams;
    const NAME: &'static str = "shifting_mapper";
    const DESCRIPTION: &'static str = "test fixture: the map's width changes at step 5";
    fn new(_: NoParams) -> Result<Self, PluginError> {
        Ok(ShiftingMapper {
            narrow: Buffers::new(SIDE, SIDE, 0),
            wide: Buffers::new(SIDE + 8, SIDE, 0),
            step: 0,
        })
    }
}

impl Mapper for ShiftingMapper {
    fn reset(&mut self, episode: &EpisodeInfo) -> Result<(), PluginError> {
        let c = episode.classes.len() as u32;
        self.narrow = Buffers::new(SIDE, SIDE, c);
        self.wide = Buffers::new(SIDE + 8, SIDE, c);
        self.step = 0;
        Ok(())
    }
    fn update(&mut self, obs: &Observation<'_>) -> Result<(), PluginError> {
        self.step = obs.step;
        Ok(())
    }
    fn map(&self) -> MapView<'_> {
        if self.step >= SHIFT_STEP {
            self.wide.view()
        } else {
            self.narrow.view()
        }
    }
}

pub struct ErroringPlanner;

impl Component for ErroringPlanner {
    type Params = NoParams;
    const NAME: &'static str = "erroring_planner";
    const DESCRIPTION: &'static str = "test fixture: plan returns Err at step 2";
    fn new(_: NoParams) -> Result<Self, PluginError> {
        Ok(ErroringPlanner)
    }
}

impl Planner for ErroringPlanner {
    fn reset(&mut self, _: &EpisodeInfo) -> Result<(), PluginError> {
        Ok(())
    }
    fn plan(&mut self, _: &MapView<'_>, agent: &AgentState, _: &Goal) -> Result<Plan, PluginError> {
        if agent.step == ERROR_STEP {
            return Err(PluginError::failed(format!(
                "erroring_planner: deliberate failure at step {}",
                agent.step
            )));
        }
        // Turning in place keeps the agent clear of walls for the steps before.
        Ok(Plan {
            action: navlab_plugin_api::Action::TurnLeft,
            status: navlab_plugin_api::PlanStatus::Planning,
        })
    }
}

pub struct BadFrontiers;

impl Component for BadFrontiers {
    type Params = NoParams;
    const NAME: &'static str = "bad_frontiers";
    const DESCRIPTION: &'static str =
        "test fixture: proposes a NaN distance and a target outside the map";
    fn new(_: NoParams) -> Result<Self, PluginError> {
        Ok(BadFrontiers)
    }
}

impl ExplorationPolicy for BadFrontiers {
    fn reset(&mut self, _: &EpisodeInfo) -> Result<(), PluginError> {
        Ok(())
    }
    fn propose(
        &mut self,
        map: &MapView<'_>,
        _: &AgentState,
    ) -> Result<RVec<Frontier>, PluginError> {
        Ok(vec![
            Frontier {
                centroid: [0.0, 0.0],
                target: [0, 0],
                size: 1,
                distance: f32::NAN,
            },
            Frontier {
                centroid: [0.0, 0.0],
                target: [map.width, map.height + 3],
                size: 1,
                distance: 1.0,
            },
        ]
        .into())
    }
}

export_plugin! {
    description: "Test fixture: components that return errors or malformed maps",
    mappers: [LyingMapper, ErroringMapper, MalformedMapper, NanMapper, ShiftingMapper, BlindMapper, OffsideMapper],
    explorations: [BadFrontiers],
    planners: [ErroringPlanner],
}
