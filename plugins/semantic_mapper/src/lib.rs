//! `semantic_mapper` — the "Neural SLAM" semantic mapping baseline as SemExp builds
//! it (Chaplot et al. 2020): depth → point cloud → height-pooled obstacle and
//! explored maps, and one semantic channel per class from the detector's labels.
//!
//! A cell of semantic channel c becomes 1 once, in a single frame, at least
//! `class_votes` points labelled c fall into it (SemExp's `cat_pred_threshold`);
//! maps keep the maximum over frames. The map is `map_size × map_size` cells of
//! `resolution` metres centred on the episode start (480 × 480 at 5 cm by default,
//! SemExp's full map).

use nav_common::semantic::{Camera, DetectorMap, DetectorParams};
use navlab_plugin_api::abi_stable::std_types::RSlice;
use navlab_plugin_api::{
    export_plugin, CameraInfo, Component, EpisodeInfo, MapView, Mapper, Observation, Params,
    PluginError,
};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SemanticParams {
    pub map_size: u32,
    pub resolution: f64,
    pub obstacle_min_h: f64,
    pub obstacle_max_h: f64,
    pub obstacle_votes: u32,
    pub explored_votes: u32,
    pub class_votes: u32,
    /// Detections below this confidence are ignored.
    pub min_confidence: f64,
    /// Mark the free space along each image column explored (see nav_common::projection).
    pub ray_fill: bool,
}

impl Default for SemanticParams {
    fn default() -> Self {
        let d = DetectorParams::default();
        SemanticParams {
            map_size: d.map_size,
            resolution: d.resolution,
            obstacle_min_h: d.obstacle_min_h,
            obstacle_max_h: d.obstacle_max_h,
            obstacle_votes: d.obstacle_votes,
            explored_votes: d.explored_votes,
            class_votes: d.class_votes,
            min_confidence: d.min_confidence,
            ray_fill: d.ray_fill,
        }
    }
}

impl Params for SemanticParams {
    const DOCS: &'static [(&'static str, &'static str, &'static str)] = &[
        (
            "map_size",
            "integer",
            "map side in cells (the map is centred on the start)",
        ),
        ("resolution", "float", "cell edge in metres"),
        (
            "obstacle_min_h",
            "float",
            "lowest point height counted as obstacle, metres",
        ),
        (
            "obstacle_max_h",
            "float",
            "highest point height counted as obstacle, metres",
        ),
        (
            "obstacle_votes",
            "integer",
            "points per cell per frame to mark an obstacle",
        ),
        (
            "explored_votes",
            "integer",
            "points per cell per frame to mark explored",
        ),
        (
            "class_votes",
            "integer",
            "labelled points per cell per frame to mark a class",
        ),
        (
            "min_confidence",
            "float",
            "detections below this confidence are ignored",
        ),
        (
            "ray_fill",
            "bool",
            "mark the free space along each image column explored",
        ),
    ];
    fn check(&self) -> Result<(), String> {
        self.detector().check()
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

impl SemanticParams {
    /// The shared detector map's settings.
    pub fn detector(&self) -> DetectorParams {
        DetectorParams {
            map_size: self.map_size,
            resolution: self.resolution,
            obstacle_min_h: self.obstacle_min_h,
            obstacle_max_h: self.obstacle_max_h,
            obstacle_votes: self.obstacle_votes,
            explored_votes: self.explored_votes,
            class_votes: self.class_votes,
            min_confidence: self.min_confidence,
            ray_fill: self.ray_fill,
        }
    }
}

/// The projection's view of the episode's camera.
fn camera(cam: &CameraInfo) -> Camera {
    Camera {
        width: cam.width as usize,
        height: cam.height as usize,
        hfov_deg: cam.hfov_deg,
        height_m: cam.height_m,
        min_depth: cam.min_depth,
        max_depth: cam.max_depth,
    }
}

impl Mapper for SemanticMapper {
    fn reset(&mut self, ep: &EpisodeInfo) -> Result<(), PluginError> {
        let cfg = self.params.detector().config(camera(&ep.camera));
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
        let geom = self.params.detector().geom();
        let (channels, obstacle, explored, semantic): (usize, &[f32], &[f32], &[f32]) =
            match &self.map {
                Some(m) => (m.channels, &m.geo.obstacle, &m.geo.explored, &m.semantic),
                None => (0, &self.empty, &self.empty, &self.empty),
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
        }
    }
}

export_plugin! {
    description: "Neural SLAM / SemExp semantic mapping baseline",
    mappers: [SemanticMapper],
    explorations: [],
    planners: [],
}
