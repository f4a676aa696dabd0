//! `semantic_mapper` — the "Neural SLAM" semantic mapping baseline as SemExp builds
//! it (Chaplot et al. 2020): depth → point cloud → height-pooled obstacle and
//! explored maps, and one semantic channel per class from the detector's labels.
//!
//! A cell of semantic channel c becomes 1 once, in a single frame, at least
//! `class_votes` points labelled c fall into it (SemExp's `cat_pred_threshold`);
//! maps keep the maximum over frames. The map is `map_size × map_size` cells of
//! `resolution` metres centred on the episode start (1632 × 1632 at 5 cm by
//! default: ±40.8 m, enough for any house the host accepts, from any start; SemExp's
//! full map is 480 × 480). `MapView::bounds` is the written window.

use nav_common::semantic::{Camera, DetectorMap, DetectorParams, DETECTOR_PARAM_DOCS};
use navlab_plugin_api::abi_stable::std_types::RSlice;
use navlab_plugin_api::{
    export_plugin, Component, EpisodeInfo, MapView, Mapper, Observation, ParamDoc, Params,
    PluginError,
};
use serde::{Deserialize, Serialize};

/// The semantic mapper's parameters: exactly the shared detector map's
/// (`nav_common::semantic::DetectorParams`, keys flat: `min_confidence = 0.8`).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct SemanticParams {
    #[serde(flatten)]
    pub detector: DetectorParams,
}

impl Params for SemanticParams {
    const DOCS: &'static [ParamDoc] = &DETECTOR_PARAM_DOCS;
    fn check(&self) -> Result<(), String> {
        self.detector.check()
    }
}

pub struct SemanticMapper {
    params: SemanticParams,
    /// The detector-based map (nav_common::semantic), built at the first reset.
    map: Option<DetectorMap>,
    empty: Vec<f32>,
}

impl Component for SemanticMapper {
    type Params = SemanticParams;
    const NAME: &'static str = "semantic_mapper";
    const DESCRIPTION: &'static str =
        "Neural SLAM / SemExp semantic map: height-binned depth projection, one binary channel per class";
    fn new(params: SemanticParams) -> Result<Self, PluginError> {
        Ok(SemanticMapper {
            params,
            map: None,
            empty: Vec::new(),
        })
    }
}

impl Mapper for SemanticMapper {
    // Depth, labels and detections only: no colour image to render.
    const READS_RGB: bool = false;

    fn reset(&mut self, ep: &EpisodeInfo) -> Result<(), PluginError> {
        let cfg = self.params.detector.config(Camera::from(&ep.camera));
        DetectorMap::reset_or_new(&mut self.map, cfg, ep.classes.len());
        Ok(())
    }

    fn update(&mut self, obs: &Observation<'_>) -> Result<(), PluginError> {
        let Some(map) = self.map.as_mut() else {
            return Err(PluginError::failed("update called before reset"));
        };
        map.check_frame(
            obs.width as usize,
            obs.height as usize,
            obs.depth.len(),
            obs.labels.len(),
        )
        .map_err(PluginError::failed)?;
        map.update(
            obs.depth.as_slice(),
            obs.labels.as_slice(),
            obs.detections.iter().map(|d| (d.class, d.confidence)),
            [obs.pose.x, obs.pose.y, obs.pose.yaw],
        );
        Ok(())
    }

    fn map(&self) -> MapView<'_> {
        let geom = self.params.detector.geom();
        let (channels, obstacle, explored, semantic, bounds): (
            usize,
            &[f32],
            &[f32],
            &[f32],
            [u32; 4],
        ) = match &self.map {
            Some(m) => (
                m.channels,
                &m.geo.obstacle,
                &m.geo.explored,
                &m.semantic,
                m.written().bounds(),
            ),
            None => (0, &self.empty, &self.empty, &self.empty, [0; 4]),
        };
        MapView {
            width: geom.width as u32,
            height: geom.height as u32,
            channels: channels as u32,
            resolution: geom.res,
            origin: geom.origin,
            obstacle: RSlice::from_slice(obstacle),
            explored: RSlice::from_slice(explored),
            semantic: RSlice::from_slice(semantic),
            bounds,
        }
    }
}

export_plugin! {
    description: "Neural SLAM / SemExp semantic mapping baseline",
    mappers: [SemanticMapper],
    explorations: [],
    planners: [],
}
