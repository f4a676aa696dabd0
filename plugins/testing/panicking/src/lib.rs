//! `navlab_test_panicking` — a test fixture, not a baseline: components that panic,
//! so that the tests can show a panic comes back to the host as an
//! `ErrorKind::Panicked` error instead of aborting the process.
//!
//! * `panicking_mapper` works normally (a small empty map) until the observation
//!   of step 3, where `update` panics.
//! * `panicking_planner` panics in `new`, i.e. while the host constructs it.
//!
//! The registry never loads this library from the binary's own folder (it starts
//! with `libnavlab_test_`); tests load it explicitly.

use navlab_plugin_api::abi_stable::std_types::RSlice;
use navlab_plugin_api::{
    export_plugin, AgentState, Component, EpisodeInfo, Goal, MapView, Mapper, Observation, Params,
    Plan, Planner, PluginError,
};
use serde::{Deserialize, Serialize};

/// The step whose `update` panics.
pub const PANIC_STEP: u32 = 3;

/// No parameters (still `deny_unknown_fields`, like every component should be).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NoParams {}

impl Params for NoParams {
    const DOCS: &'static [(&'static str, &'static str, &'static str)] = &[];
}

const SIDE: u32 = 32;
const RES: f32 = 0.25;

pub struct PanickingMapper {
    obstacle: Vec<f32>,
    explored: Vec<f32>,
    semantic: Vec<f32>,
    channels: u32,
}

impl Component for PanickingMapper {
    type Params = NoParams;
    const NAME: &'static str = "panicking_mapper";
    const DESCRIPTION: &'static str = "test fixture: update panics at step 3";
    fn new(_: NoParams) -> Result<Self, PluginError> {
        let n = (SIDE * SIDE) as usize;
        Ok(PanickingMapper {
            obstacle: vec![0.0; n],
            explored: vec![0.0; n],
            semantic: Vec::new(),
            channels: 0,
        })
    }
}

impl Mapper for PanickingMapper {
    fn reset(&mut self, episode: &EpisodeInfo) -> Result<(), PluginError> {
        self.channels = episode.classes.len() as u32;
        self.semantic = vec![0.0; (self.channels * SIDE * SIDE) as usize];
        Ok(())
    }

    fn update(&mut self, obs: &Observation<'_>) -> Result<(), PluginError> {
        if obs.step == PANIC_STEP {
            panic!("panicking_mapper: deliberate panic at step {}", obs.step);
        }
        Ok(())
    }

    fn map(&self) -> MapView<'_> {
        MapView {
            width: SIDE,
            height: SIDE,
            channels: self.channels,
            resolution: RES,
            origin: [-(SIDE as f32) * RES / 2.0; 2],
            obstacle: RSlice::from_slice(&self.obstacle),
            explored: RSlice::from_slice(&self.explored),
            semantic: RSlice::from_slice(&self.semantic),
            bounds: [0, 0, SIDE, SIDE],
        }
    }
}

pub struct PanickingPlanner;

impl Component for PanickingPlanner {
    type Params = NoParams;
    const NAME: &'static str = "panicking_planner";
    const DESCRIPTION: &'static str = "test fixture: panics while being constructed";
    fn new(_: NoParams) -> Result<Self, PluginError> {
        panic!("panicking_planner: deliberate panic in new");
    }
}

impl Planner for PanickingPlanner {
    fn reset(&mut self, _: &EpisodeInfo) -> Result<(), PluginError> {
        Ok(())
    }
    fn plan(&mut self, _: &MapView<'_>, _: &AgentState, _: &Goal) -> Result<Plan, PluginError> {
        Err(PluginError::failed("unreachable: new always panics"))
    }
}

export_plugin! {
    description: "Test fixture: components that panic (in update at step 3, in new)",
    mappers: [PanickingMapper],
    explorations: [],
    planners: [PanickingPlanner],
}
