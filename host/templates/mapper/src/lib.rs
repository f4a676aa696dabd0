//! `{{name}}`: a navlab mapper. Depth pixels are projected into a top-down grid
//! around the episode start: a point between `obstacle_min_height` and
//! `obstacle_max_height` above the floor marks its cell as obstacle, the cells on
//! the way to it (and to far-clip pixels, which mean "nothing seen within range")
//! are explored, and a cell where at least `class_votes` pixels of one frame carry
//! the detector's label c is marked in semantic channel c (one stray label — a
//! detector false positive — is not enough; SemExp votes the same way). Replace
//! `update` with your own idea.

use navlab_plugin_api::prelude::*;

/// Parameters, from the experiment's `params: #{ {{name}}: #{ … } }`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(crate = "navlab_plugin_api::serde", default, deny_unknown_fields)]
pub struct {{Name}}Params {
    pub resolution: f64,
    pub obstacle_min_height: f64,
    pub obstacle_max_height: f64,
    pub pixel_stride: u32,
    pub class_votes: u32,
}

impl Default for {{Name}}Params {
    fn default() -> Self {
        {{Name}}Params {
            resolution: 0.1,
            obstacle_min_height: 0.1,
            obstacle_max_height: 1.5,
            pixel_stride: 2,
            class_votes: 3,
        }
    }
}

impl Params for {{Name}}Params {
    // `navlab plugins show {{name}}` prints these with the defaults above.
    const DOCS: &'static [ParamDoc] = &[
        ("resolution", "float", "cell edge, metres"),
        ("obstacle_min_height", "float", "points higher than this above the floor are obstacles, metres"),
        ("obstacle_max_height", "float", "points higher than this (ceiling) are ignored, metres"),
        ("pixel_stride", "integer", "project every n-th pixel of every n-th row"),
        ("class_votes", "integer", "labelled pixels of one frame a cell needs to join a class channel"),
    ];
    fn check(&self) -> Result<(), String> {
        if !(0.01..=0.5).contains(&self.resolution) {
            return Err(format!("resolution = {} m: expected 0.01 to 0.5", self.resolution));
        }
        if self.obstacle_min_height >= self.obstacle_max_height {
            return Err("obstacle_min_height must be below obstacle_max_height".into());
        }
        if self.pixel_stride == 0 {
            return Err("pixel_stride must be at least 1".into());
        }
        Ok(())
    }
}

pub struct {{Name}} {
    params: {{Name}}Params,
    camera: Option<CameraInfo>,
    /// Cells per side: the map reaches HOUSE_REACH_M (plus the sensor range) from
    /// the start in every direction, so no goal instance falls off its edge.
    side: u32,
    obstacle: Vec<f32>,
    explored: Vec<f32>,
    /// `channels × side × side`, channel-major.
    semantic: Vec<f32>,
    channels: u32,
    /// The written window `[i0, j0, i1, j1)` (see `MapView::bounds`).
    bounds: [u32; 4],
    /// This frame's labelled pixels per (semantic index), cleared every update.
    votes: std::collections::HashMap<usize, u32>,
}

impl Component for {{Name}} {
    type Params = {{Name}}Params;
    const NAME: &'static str = "{{name}}";
    const DESCRIPTION: &'static str = "depth projection into obstacle, explored and per-class maps";
    fn new(params: {{Name}}Params) -> Result<Self, PluginError> {
        Ok({{Name}} {
            params,
            camera: None,
            side: 0,
            obstacle: Vec::new(),
            explored: Vec::new(),
            semantic: Vec::new(),
            channels: 0,
            bounds: [0; 4],
            votes: Default::default(),
        })
    }
}

impl {{Name}} {
    fn origin(&self) -> [f32; 2] {
        let half = self.side as f32 * self.params.resolution as f32 / 2.0;
        [-half, -half]
    }
    /// The cell of an episode-frame point, growing the written window to hold it.
    fn touch(&mut self, x: f32, y: f32) -> Option<usize> {
        let [ox, oy] = self.origin();
        let res = self.params.resolution as f32;
        let (i, j) = (((x - ox) / res).floor(), ((y - oy) / res).floor());
        if i < 0.0 || j < 0.0 || i >= self.side as f32 || j >= self.side as f32 {
            return None;
        }
        let (i, j) = (i as u32, j as u32);
        let b = &mut self.bounds;
        if b[0] >= b[2] || b[1] >= b[3] {
            *b = [i, j, i + 1, j + 1];
        } else {
            *b = [b[0].min(i), b[1].min(j), b[2].max(i + 1), b[3].max(j + 1)];
        }
        Some(j as usize * self.side as usize + i as usize)
    }
}

impl Mapper for {{Name}} {
    // This mapper reads depth only: the host need not render colour for it
    // (remove this line if `update` comes to read `obs.rgb`).
    const READS_RGB: bool = false;

    fn reset(&mut self, episode: &EpisodeInfo) -> Result<(), PluginError> {
        let reach = HOUSE_REACH_M + episode.camera.max_depth;
        self.side = (2.0 * reach / self.params.resolution as f32).ceil() as u32;
        self.channels = episode.classes.len() as u32;
        let n = self.side as usize * self.side as usize;
        for (buf, len) in [
            (&mut self.obstacle, n),
            (&mut self.explored, n),
            (&mut self.semantic, n * self.channels as usize),
        ] {
            buf.clear();
            buf.resize(len, 0.0);
        }
        self.bounds = [0; 4];
        self.camera = Some(episode.camera);
        Ok(())
    }

    fn update(&mut self, obs: &Observation<'_>) -> Result<(), PluginError> {
        let cam = self
            .camera
            .ok_or_else(|| PluginError::failed("update called before reset"))?;
        let (w, h) = (obs.width as usize, obs.height as usize);
        if obs.depth.len() != w * h || obs.labels.len() != w * h {
            return Err(PluginError::failed(format!(
                "a {w}×{h} frame needs {} depth and label pixels, got {} and {}",
                w * h,
                obs.depth.len(),
                obs.labels.len()
            )));
        }
        let (f, p) = (cam.focal(), obs.pose);
        let (cos, sin) = (p.yaw.cos(), p.yaw.sin());
        let res = self.params.resolution as f32;
        let n = self.side as usize * self.side as usize;
        let stride = self.params.pixel_stride as usize;
        // The agent's own cell is explored (the map always holds the agent).
        if let Some(k) = self.touch(p.x, p.y) {
            self.explored[k] = 1.0;
        }
        for v in (0..h).step_by(stride) {
            for u in (0..w).step_by(stride) {
                let d = obs.depth[v * w + u];
                // z-depth from a level camera: forward d, left and up from the pixel.
                let far = d >= cam.max_depth - 1e-3;
                let left = -(u as f32 + 0.5 - w as f32 / 2.0) * d / f;
                let z = cam.height_m - (v as f32 + 0.5 - h as f32 / 2.0) * d / f;
                let (x, y) = (p.x + d * cos - left * sin, p.y + d * sin + left * cos);
                // Free space along the ray (a step of one cell).
                let steps = (d / res) as usize;
                for s in 0..steps {
                    let t = s as f32 / steps as f32;
                    if let Some(k) = self.touch(p.x + (x - p.x) * t, p.y + (y - p.y) * t) {
                        self.explored[k] = 1.0;
                    }
                }
                if far || z < 0.0 {
                    continue; // nothing seen there, or the floor
                }
                let Some(k) = self.touch(x, y) else { continue };
                self.explored[k] = 1.0;
                if z >= self.params.obstacle_min_height as f32
                    && z <= self.params.obstacle_max_height as f32
                {
                    self.obstacle[k] = 1.0;
                }
                let label = obs.labels[v * w + u] as usize;
                if label > 0 && label <= self.channels as usize {
                    *self.votes.entry((label - 1) * n + k).or_default() += 1;
                }
            }
        }
        for (idx, count) in self.votes.drain() {
            if count >= self.params.class_votes {
                self.semantic[idx] = 1.0;
            }
        }
        Ok(())
    }

    fn map(&self) -> MapView<'_> {
        MapView {
            width: self.side,
            height: self.side,
            channels: self.channels,
            resolution: self.params.resolution as f32,
            origin: self.origin(),
            obstacle: RSlice::from_slice(&self.obstacle),
            explored: RSlice::from_slice(&self.explored),
            semantic: RSlice::from_slice(&self.semantic),
            bounds: self.bounds,
        }
    }
}

export_plugin! {
    description: "{{name}}: a navlab mapper plugin",
    mappers: [{{Name}}],
    explorations: [],
    planners: [],
}
