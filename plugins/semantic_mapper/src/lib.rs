//! `semantic_mapper` — the "Neural SLAM" semantic mapping baseline as SemExp builds
//! it (Chaplot et al. 2020): depth → point cloud → height-pooled obstacle and
//! explored maps, and one semantic channel per class from the detector's labels.
//!
//! A cell of semantic channel c becomes 1 once, in a single frame, at least
//! `class_votes` points labelled c fall into it (SemExp's `cat_pred_threshold`);
//! maps keep the maximum over frames. The map is `map_size × map_size` cells of
//! `resolution` metres centred on the episode start (480 × 480 at 5 cm by default,
//! SemExp's full map).

use nav_common::projection::{GeometricMap, MapGeom, ProjectionConfig};
use nav_common::semantic::{SemanticVotes, VoteRule};
use navlab_plugin_api::abi_stable::std_types::RSlice;
use navlab_plugin_api::{
    export_plugin, Component, EpisodeInfo, MapView, Mapper, Observation, Params, PluginError,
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
        SemanticParams {
            map_size: 480,
            resolution: 0.05,
            obstacle_min_h: 0.25,
            obstacle_max_h: 1.88,
            obstacle_votes: 1,
            explored_votes: 1,
            class_votes: 5,
            min_confidence: 0.5,
            ray_fill: true,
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
        if !(16..=4096).contains(&self.map_size) {
            return Err(format!(
                "map_size must be in 16..=4096, got {}",
                self.map_size
            ));
        }
        if !(self.resolution > 0.005 && self.resolution <= 1.0) {
            return Err(format!(
                "resolution must be in (0.005, 1] m, got {}",
                self.resolution
            ));
        }
        if self.obstacle_min_h >= self.obstacle_max_h || self.obstacle_min_h.is_nan() {
            return Err("obstacle_min_h must be below obstacle_max_h".into());
        }
        if self.obstacle_votes == 0 || self.explored_votes == 0 || self.class_votes == 0 {
            return Err("vote thresholds must be at least 1".into());
        }
        if self.obstacle_votes > u16::MAX as u32
            || self.explored_votes > u16::MAX as u32
            || self.class_votes > u16::MAX as u32
        {
            return Err(format!("vote thresholds must be at most {}", u16::MAX));
        }
        Ok(())
    }
}

pub struct SemanticMapper {
    params: SemanticParams,
    geo: Option<GeometricMap>,
    channels: usize,
    semantic: Vec<f32>,
    /// Labelled point counts of the current frame (nav_common::semantic).
    votes: SemanticVotes,
    label_ok: Vec<bool>,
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
            geo: None,
            channels: 0,
            semantic: Vec::new(),
            votes: SemanticVotes::default(),
            label_ok: Vec::new(),
            empty: Vec::new(),
        })
    }
}

impl SemanticMapper {
    fn geom(&self) -> MapGeom {
        MapGeom::centered(self.params.map_size as usize, self.params.resolution as f32)
    }
}

impl Mapper for SemanticMapper {
    fn reset(&mut self, ep: &EpisodeInfo) -> Result<(), PluginError> {
        let p = &self.params;
        let cam = ep.camera;
        let cfg = ProjectionConfig {
            width: cam.width as usize,
            height: cam.height as usize,
            hfov_deg: cam.hfov_deg,
            camera_height: cam.height_m,
            min_depth: cam.min_depth,
            max_depth: cam.max_depth,
            obstacle_min_h: p.obstacle_min_h as f32,
            obstacle_max_h: p.obstacle_max_h as f32,
            obstacle_votes: p.obstacle_votes as u16,
            explored_votes: p.explored_votes as u16,
            ray_fill: p.ray_fill,
        };
        let geom = self.geom();
        match &mut self.geo {
            Some(g) if g.geom == geom && g.projector.cfg == cfg => g.reset(),
            _ => self.geo = Some(GeometricMap::new(geom, cfg)),
        }
        self.channels = ep.classes.len();
        let n = geom.len() * self.channels;
        self.semantic.clear();
        self.semantic.resize(n, 0.0);
        self.votes = SemanticVotes::default();
        self.label_ok = vec![true; self.channels + 1];
        Ok(())
    }

    fn update(&mut self, obs: &Observation<'_>) -> Result<(), PluginError> {
        let Some(geo) = self.geo.as_mut() else {
            return Err(PluginError::failed("update called before reset"));
        };
        let (w, h) = (obs.width as usize, obs.height as usize);
        if w != geo.projector.cfg.width
            || h != geo.projector.cfg.height
            || obs.depth.len() != w * h
            || obs.labels.len() != w * h
        {
            return Err(PluginError::failed(format!(
                "observation is {w}x{h} with {} depth and {} label values; the camera is {}x{}",
                obs.depth.len(),
                obs.labels.len(),
                geo.projector.cfg.width,
                geo.projector.cfg.height
            )));
        }
        let pose = [obs.pose.x, obs.pose.y, obs.pose.yaw];
        geo.update(obs.depth.as_slice(), pose, 0.18);

        // Which labels to trust this frame: classes with a detection above the
        // confidence floor.
        let c = self.channels;
        self.label_ok
            .iter_mut()
            .for_each(|v| *v = self.params.min_confidence <= 0.0);
        for d in obs.detections.iter() {
            if (d.confidence as f64) >= self.params.min_confidence && (d.class as usize) < c {
                self.label_ok[d.class as usize + 1] = true;
            }
        }
        let rule = VoteRule {
            channels: c,
            label_ok: &self.label_ok,
            max_height: self.params.obstacle_max_h as f32,
            class_votes: self.params.class_votes as u16,
        };
        self.votes.integrate(
            &geo.projector,
            obs.depth.as_slice(),
            obs.labels.as_slice(),
            pose,
            &geo.geom,
            rule,
            &mut self.semantic,
        );
        Ok(())
    }

    fn map(&self) -> MapView<'_> {
        let geom = self.geom();
        let (obstacle, explored): (&[f32], &[f32]) = match &self.geo {
            Some(g) => (&g.obstacle, &g.explored),
            None => (&self.empty, &self.empty),
        };
        MapView {
            width: geom.width as u32,
            height: geom.height as u32,
            channels: if self.geo.is_some() {
                self.channels as u32
            } else {
                0
            },
            resolution: geom.res,
            origin: geom.origin,
            obstacle: RSlice::from_slice(obstacle),
            explored: RSlice::from_slice(explored),
            semantic: RSlice::from_slice(&self.semantic),
        }
    }
}

export_plugin! {
    description: "Neural SLAM / SemExp semantic mapping baseline",
    mappers: [SemanticMapper],
    explorations: [],
    planners: [],
}
