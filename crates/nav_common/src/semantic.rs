//! Per-class voting of detector-labelled depth points into binary semantic channels,
//! as SemExp builds its semantic map (`cat_pred_threshold`).
//!
//! A cell of channel c becomes 1 once, in a single frame, at least `class_votes`
//! points labelled c (label = c + 1; 0 = nothing) and no higher than `max_height`
//! fall into it; the channels keep the maximum over frames. The semantic map is
//! `channels × geom.len()`, channel-major.

use crate::projection::{
    CellWindow, FramePoints, GeometricMap, MapGeom, ProjectionConfig, Projector,
};

/// One frame's labelled-point counts, reused across frames (reset through the
/// cells touched, not by clearing the whole buffer). The counts cover the frame's
/// window only ([`Projector::frame_window`]): `channels ×` a few ten thousand
/// cells, whatever the map size.
#[derive(Debug, Clone, Default)]
pub struct SemanticVotes {
    votes: Vec<u16>,
    /// (semantic-map index `channel × cells + cell`, vote index).
    touched: Vec<(u32, u32)>,
    /// The cells set to 1 since the last [`SemanticVotes::clear_written`].
    written: CellWindow,
}

/// What one frame's voting needs besides the frame.
#[derive(Debug, Clone, Copy)]
pub struct VoteRule<'a> {
    pub channels: usize,
    /// `label_ok[l]`: whether label l (class l − 1) is trusted in this frame;
    /// `channels + 1` entries.
    pub label_ok: &'a [bool],
    /// Points above this height (metres above the floor) are ignored.
    pub max_height: f32,
    /// Labelled points per cell per frame needed to mark it.
    pub class_votes: u16,
}

impl SemanticVotes {
    /// The semantic-map indices (`channel × cells + cell`) the last frame marked:
    /// those whose votes reached `class_votes`.
    pub fn marked(&self, class_votes: u16) -> impl Iterator<Item = usize> + '_ {
        self.touched
            .iter()
            .filter(move |&&(_, l)| self.votes[l as usize] >= class_votes)
            .map(|&(i, _)| i as usize)
    }

    /// The window of the cells set to 1 since the last clear.
    pub fn written(&self) -> CellWindow {
        self.written
    }

    /// Forgets the written window (a new episode).
    pub fn clear_written(&mut self) {
        self.written = CellWindow::EMPTY;
    }

    /// Votes the labelled points of one frame, projected onto `geom`
    /// ([`Projector::project`]), with `labels` the frame's per-pixel labels, and
    /// sets the cells that reach the threshold to 1 in `semantic`.
    pub fn integrate_points(
        &mut self,
        points: &FramePoints,
        labels: &[u16],
        geom: &MapGeom,
        rule: VoteRule<'_>,
        semantic: &mut [f32],
    ) {
        let n = geom.len();
        let c = rule.channels;
        debug_assert_eq!(semantic.len(), n * c);
        debug_assert_eq!(labels.len(), points.cells().len());
        for &(_, l) in &self.touched {
            self.votes[l as usize] = 0;
        }
        self.touched.clear();
        let win = points.window;
        let (cols, rows) = win.ranges();
        let wn = cols.len() * rows.len();
        if self.votes.len() < wn * c {
            self.votes = vec![0; wn * c];
        }
        let ww = cols.len();
        let wh = rows.len();
        let (votes, touched) = (&mut self.votes, &mut self.touched);
        let cells = points.cells().iter().zip(points.heights());
        for (&label, (&[i, j], &ht)) in labels.iter().zip(cells) {
            let l = label as usize;
            if l == 0 || l > c || !rule.label_ok[l] || ht > rule.max_height {
                continue;
            }
            if [i, j] == FramePoints::NONE {
                continue;
            }
            let (li, lj) = (
                i.wrapping_sub(win.i0) as usize,
                j.wrapping_sub(win.j0) as usize,
            );
            if li >= ww || lj >= wh {
                debug_assert!(false, "point outside the frame window");
                continue;
            }
            let k = j as usize * geom.width + i as usize;
            let local = lj * ww + li;
            let idx = (l - 1) * n + k;
            let vi = (l - 1) * wn + local;
            if votes[vi] == 0 {
                touched.push((idx as u32, vi as u32));
            }
            votes[vi] = votes[vi].saturating_add(1);
        }
        for &(idx, vi) in &self.touched {
            if self.votes[vi as usize] >= rule.class_votes {
                semantic[idx as usize] = 1.0;
                self.written.include_index(idx as usize % n, geom.width);
            }
        }
    }
}

/// The camera, as the projection needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    pub width: usize,
    pub height: usize,
    pub hfov_deg: f32,
    /// Height above the floor, metres.
    pub height_m: f32,
    pub min_depth: f32,
    pub max_depth: f32,
}

impl From<&navlab_plugin_api::CameraInfo> for Camera {
    /// The projection's view of the episode's camera.
    fn from(cam: &navlab_plugin_api::CameraInfo) -> Self {
        Camera {
            width: cam.width as usize,
            height: cam.height as usize,
            hfov_deg: cam.hfov_deg,
            height_m: cam.height_m,
            min_depth: cam.min_depth,
            max_depth: cam.max_depth,
        }
    }
}

/// The tunable settings of the detector-based map (the defaults are SemExp's),
/// written once for every mapper built on [`DetectorMap`]: a mapper's parameter
/// struct holds it as `#[serde(flatten)] detector: DetectorParams`, so the keys
/// stay flat (`min_confidence = 0.8`), and lists [`DETECTOR_PARAM_DOCS`] in its
/// `DOCS` (with `navlab_plugin_api::concat_docs`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct DetectorParams {
    /// Map side in cells; the map is centred on the episode start.
    pub map_size: u32,
    /// Cell edge, metres.
    pub resolution: f64,
    pub obstacle_min_h: f64,
    pub obstacle_max_h: f64,
    pub obstacle_votes: u32,
    pub explored_votes: u32,
    pub class_votes: u32,
    /// Detections below this confidence are ignored.
    pub min_confidence: f64,
    pub ray_fill: bool,
}

/// The default map side, cells: 1632 × 0.05 m = 81.6 m, so the map centred on the
/// start reaches ±40.8 m, past [`navlab_plugin_api::HOUSE_REACH_M`] (every point of
/// an accepted house is within 40 m of any start, whatever the heading) with a
/// 0.8 m margin; a multiple of 32, the planner's window granularity. Readers scan
/// the written window (`MapView::bounds`), not the whole map, so the size costs
/// memory (allocated zeroed, paged in only where written), not time per step.
pub const DEFAULT_MAP_SIZE: u32 = 1632;

/// The footprint marked explored and free around the agent every frame, metres.
pub const AGENT_FOOTPRINT_M: f32 = 0.18;

impl Default for DetectorParams {
    fn default() -> Self {
        DetectorParams {
            map_size: DEFAULT_MAP_SIZE,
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

/// The docs of [`DetectorParams`]' keys, in field order.
pub const DETECTOR_PARAM_DOCS: [navlab_plugin_api::ParamDoc; 9] = [
    (
        "map_size",
        "integer",
        "map side in cells (the map is centred on the start; default 1632 at 0.05 m covers any accepted house from any start)",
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

impl DetectorParams {
    /// Ranges and relations the types cannot express.
    pub fn check(&self) -> Result<(), String> {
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

    /// The map's grid: `map_size` cells of `resolution` centred on the start.
    pub fn geom(&self) -> MapGeom {
        MapGeom::centered(self.map_size as usize, self.resolution as f32)
    }

    /// The map's configuration for a camera (after [`DetectorParams::check`]).
    pub fn config(&self, cam: Camera) -> DetectorMapConfig {
        DetectorMapConfig {
            geom: self.geom(),
            projection: ProjectionConfig {
                width: cam.width,
                height: cam.height,
                hfov_deg: cam.hfov_deg,
                camera_height: cam.height_m,
                min_depth: cam.min_depth,
                max_depth: cam.max_depth,
                obstacle_min_h: self.obstacle_min_h as f32,
                obstacle_max_h: self.obstacle_max_h as f32,
                obstacle_votes: self.obstacle_votes as u16,
                explored_votes: self.explored_votes as u16,
                ray_fill: self.ray_fill,
            },
            min_confidence: self.min_confidence,
            class_votes: self.class_votes as u16,
            agent_radius: AGENT_FOOTPRINT_M,
        }
    }
}

/// What a [`DetectorMap`] is built with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectorMapConfig {
    pub geom: MapGeom,
    pub projection: ProjectionConfig,
    /// Detections below this confidence are not trusted (≤ 0: every label is).
    pub min_confidence: f64,
    /// Labelled points per cell per frame needed to mark a class.
    pub class_votes: u16,
    /// The agent's footprint marked explored and free every frame, metres.
    pub agent_radius: f32,
}

/// The detector-label half of the baseline's per-frame mapping: a frame's labels
/// are trusted for the classes that have a detection of at least `min_confidence`
/// in it, and each trusted label votes for its class in the cell its point falls
/// in (points above `max_height` ignored; `class_votes` points per cell per frame
/// mark the cell). Shared by [`DetectorMap`] and the dataset's context maps, so the
/// context a learned mapper is trained on is made by the same rule it sees at run
/// time.
#[derive(Debug, Clone)]
pub struct LabelVotes {
    pub min_confidence: f64,
    pub class_votes: u16,
    pub max_height: f32,
    votes: SemanticVotes,
    label_ok: Vec<bool>,
    /// [`LabelVotes::integrate`]'s projection of its frame, kept for the next.
    points: FramePoints,
}

impl LabelVotes {
    pub fn new(min_confidence: f64, class_votes: u16, max_height: f32, channels: usize) -> Self {
        LabelVotes {
            min_confidence,
            class_votes,
            max_height,
            votes: SemanticVotes::default(),
            label_ok: vec![true; channels + 1],
            points: FramePoints::default(),
        }
    }

    /// Integrates one frame into `semantic` (`channels × geom.len()`): depth
    /// (metres) and per-pixel labels (class + 1, 0 = none), the frame's detections
    /// as (class, confidence), taken at `pose` = (x, y, yaw).
    #[allow(clippy::too_many_arguments)] // one input of the frame each
    pub fn integrate(
        &mut self,
        projector: &Projector,
        geom: &MapGeom,
        depth: &[f32],
        labels: &[u16],
        detections: impl IntoIterator<Item = (u16, f32)>,
        pose: [f32; 3],
        semantic: &mut [f32],
    ) {
        let mut points = std::mem::take(&mut self.points);
        projector.project(depth, pose, geom, &mut points);
        self.integrate_points(&points, geom, labels, detections, semantic);
        self.points = points;
    }

    /// [`LabelVotes::integrate`] of a frame already projected onto `geom`.
    pub fn integrate_points(
        &mut self,
        points: &FramePoints,
        geom: &MapGeom,
        labels: &[u16],
        detections: impl IntoIterator<Item = (u16, f32)>,
        semantic: &mut [f32],
    ) {
        let c = self.label_ok.len() - 1;
        let min = self.min_confidence;
        self.label_ok.iter_mut().for_each(|v| *v = min <= 0.0);
        for (class, confidence) in detections {
            if (confidence as f64) >= min && (class as usize) < c {
                self.label_ok[class as usize + 1] = true;
            }
        }
        let rule = VoteRule {
            channels: c,
            label_ok: &self.label_ok,
            max_height: self.max_height,
            class_votes: self.class_votes,
        };
        self.votes
            .integrate_points(points, labels, geom, rule, semantic);
    }

    /// The semantic-map indices (`channel × cells + cell`) marked by the last
    /// [`LabelVotes::integrate`].
    pub fn marked(&self) -> impl Iterator<Item = usize> + '_ {
        self.votes.marked(self.class_votes)
    }

    /// The window of every cell set to 1 since the last [`LabelVotes::clear_written`].
    pub fn written(&self) -> CellWindow {
        self.votes.written()
    }

    pub fn clear_written(&mut self) {
        self.votes.clear_written();
    }
}

/// The semantic mapping baseline's per-frame mapping, shared by the
/// `semantic_mapper` and `contextual_mapper` plugins: the geometric map
/// ([`GeometricMap`]) plus one binary channel per class from the detector's labels
/// ([`LabelVotes`]).
#[derive(Debug, Clone)]
pub struct DetectorMap {
    pub cfg: DetectorMapConfig,
    pub geo: GeometricMap,
    pub channels: usize,
    /// `channels × geom.len()`, channel-major, 0 / 1.
    pub semantic: Vec<f32>,
    /// One word per cell, bit `c` set when channel `c` of `semantic` is 1 (maps
    /// of at most [`MARK_CHANNELS`] channels; empty otherwise): what a crop of
    /// every channel reads, one word instead of a word per channel a cell
    /// ([`crate::egocentric::crop_centred_marks`]). Written where `semantic` is.
    marks: Vec<u32>,
    labels: LabelVotes,
}

/// The most channels [`DetectorMap::marks`] holds.
pub const MARK_CHANNELS: usize = 32;

fn marks_for(channels: usize, cells: usize) -> Vec<u32> {
    if channels <= MARK_CHANNELS {
        vec![0; cells]
    } else {
        Vec::new()
    }
}

impl DetectorMapConfig {
    fn label_votes(&self, channels: usize) -> LabelVotes {
        LabelVotes::new(
            self.min_confidence,
            self.class_votes,
            self.projection.obstacle_max_h,
            channels,
        )
    }
}

impl DetectorMap {
    pub fn new(cfg: DetectorMapConfig, channels: usize) -> Self {
        DetectorMap {
            geo: GeometricMap::new(cfg.geom, cfg.projection),
            channels,
            semantic: vec![0.0; channels * cfg.geom.len()],
            marks: marks_for(channels, cfg.geom.len()),
            labels: cfg.label_votes(channels),
            cfg,
        }
    }

    /// A blank map of `channels` classes for a new episode (reusing the buffers
    /// when the configuration is unchanged).
    ///
    /// Only the written window ([`DetectorMap::written`]) is cleared: a 1632² map
    /// of 26 channels is 277 MB of f32, most of which an episode never touches
    /// (and, allocated zeroed, never pages in).
    pub fn reset(&mut self, cfg: DetectorMapConfig, channels: usize) {
        let same = self.cfg.geom == cfg.geom && self.cfg.projection == cfg.projection;
        if same && channels == self.channels {
            let written = self.written();
            let n = cfg.geom.len();
            for ch in 0..channels {
                written.fill(
                    &mut self.semantic[ch * n..(ch + 1) * n],
                    cfg.geom.width,
                    0.0,
                );
            }
            if !self.marks.is_empty() {
                written.fill(&mut self.marks, cfg.geom.width, 0);
            }
            self.geo.reset();
        } else {
            self.geo = GeometricMap::new(cfg.geom, cfg.projection);
            self.semantic = vec![0.0; channels * cfg.geom.len()];
            self.marks = marks_for(channels, cfg.geom.len());
        }
        self.cfg = cfg;
        self.channels = channels;
        self.labels = cfg.label_votes(channels);
    }

    /// The window outside which every cell of every channel is 0 (the agent's
    /// cell included once it has been on the map): `MapView::bounds`.
    pub fn written(&self) -> CellWindow {
        let mut w = self.geo.written;
        w.union(&self.labels.written());
        w
    }

    /// A new map, or `old` reset (see [`DetectorMap::reset`]).
    pub fn reset_or_new(old: &mut Option<DetectorMap>, cfg: DetectorMapConfig, channels: usize) {
        match old {
            Some(m) => m.reset(cfg, channels),
            None => *old = Some(DetectorMap::new(cfg, channels)),
        }
    }

    /// Integrates one frame: depth (metres) and per-pixel labels (class + 1, 0 =
    /// none) of the camera, the frame's detections as (class, confidence), taken at
    /// `pose` = (x, y, yaw) in the map's frame. The caller checks the image sizes.
    pub fn update(
        &mut self,
        depth: &[f32],
        labels: &[u16],
        detections: impl IntoIterator<Item = (u16, f32)>,
        pose: [f32; 3],
    ) {
        self.geo.update(depth, pose, self.cfg.agent_radius);
        // The frame the geometric map just projected: one projection per frame.
        self.labels.integrate_points(
            &self.geo.points,
            &self.geo.geom,
            labels,
            detections,
            &mut self.semantic,
        );
        if !self.marks.is_empty() {
            let n = self.cfg.geom.len();
            for idx in self.labels.marked() {
                self.marks[idx % n] |= 1 << (idx / n);
            }
        }
    }

    /// Per cell, the channels that are 1 as bits (see the field's doc); `None`
    /// for a map of more than [`MARK_CHANNELS`] channels.
    pub fn marks(&self) -> Option<&[u32]> {
        (!self.marks.is_empty()).then_some(&self.marks[..])
    }

    /// [`crate::egocentric::crop_centred`] of the semantic map for an agent at
    /// `pose` = [x, y, yaw] — from the marks where the map keeps them (the same
    /// crop, one word read per crop cell).
    pub fn crop_centred<T: From<bool> + Copy>(
        &self,
        pose: [f64; 3],
        size: usize,
        res: f64,
        out: &mut [T],
    ) {
        let (c, geom) = (self.channels, &self.cfg.geom);
        match self.marks() {
            Some(m) => crate::egocentric::crop_centred_marks(m, c, geom, pose, size, res, out),
            None => crate::egocentric::crop_centred(&self.semantic, c, geom, pose, size, res, out),
        }
    }

    /// Whether a frame of `width × height` pixels with `depth_len` depth and
    /// `labels_len` label values is one of the camera's; the error says what differs.
    pub fn check_frame(
        &self,
        width: usize,
        height: usize,
        depth_len: usize,
        labels_len: usize,
    ) -> Result<(), String> {
        let cfg = &self.cfg.projection;
        let (w, h) = (width, height);
        if w != cfg.width || h != cfg.height || depth_len != w * h || labels_len != w * h {
            return Err(format!(
                "observation is {w}x{h} with {depth_len} depth and {labels_len} label values; \
                 the camera is {}x{}",
                cfg.width, cfg.height
            ));
        }
        Ok(())
    }

    /// The semantic-map indices (`channel × cells + cell`) marked by the last
    /// [`DetectorMap::update`] (set to 1 then; they may have been 1 before).
    pub fn marked(&self) -> impl Iterator<Item = usize> + '_ {
        self.labels.marked()
    }

    /// Channel `c` of the semantic map.
    pub fn channel(&self, c: usize) -> &[f32] {
        let n = self.cfg.geom.len();
        &self.semantic[c * n..(c + 1) * n]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::projection::ProjectionConfig;

    #[test]
    fn labelled_points_mark_their_channel_once_over_threshold() {
        let cfg = ProjectionConfig {
            width: 8,
            height: 6,
            hfov_deg: 79.0,
            camera_height: 0.88,
            min_depth: 0.5,
            max_depth: 5.0,
            obstacle_min_h: 0.25,
            obstacle_max_h: 1.88,
            obstacle_votes: 1,
            explored_votes: 1,
            ray_fill: false,
        };
        let p = Projector::new(cfg);
        let geom = MapGeom::centered(100, 0.05);
        // Every pixel 1 m ahead, all labelled class 1 (label 2).
        let depth = vec![1.0f32; 48];
        let labels = vec![2u16; 48];
        let ok = [false, true, true];
        let mut sem = vec![0.0f32; 2 * geom.len()];
        let mut v = SemanticVotes::default();
        let rule = VoteRule {
            channels: 2,
            label_ok: &ok,
            max_height: 1.88,
            class_votes: 1,
        };
        let mut points = FramePoints::default();
        p.project(&depth, [0.0, 0.0, 0.0], &geom, &mut points);
        v.integrate_points(&points, &labels, &geom, rule, &mut sem);
        let n = geom.len();
        assert!(sem[..n].iter().all(|&x| x == 0.0));
        assert!(sem[n..].contains(&1.0));
        // Untrusted labels vote for nothing; a huge threshold marks nothing.
        let mut sem2 = vec![0.0f32; 2 * n];
        let never = VoteRule {
            class_votes: 1000,
            ..rule
        };
        v.integrate_points(&points, &labels, &geom, never, &mut sem2);
        assert!(sem2.iter().all(|&x| x == 0.0));
    }

    #[test]
    fn the_marks_are_the_semantic_channels_bits_through_updates_and_resets() {
        let params = DetectorParams {
            map_size: 120,
            min_confidence: 0.0,
            ..DetectorParams::default()
        };
        let cam = Camera {
            width: 16,
            height: 12,
            hfov_deg: 79.0,
            height_m: 0.88,
            min_depth: 0.5,
            max_depth: 5.0,
        };
        let channels = 5;
        let mut map = DetectorMap::new(params.config(cam), channels);
        let n = map.cfg.geom.len();
        let agree = |map: &DetectorMap| {
            let marks = map.marks().expect("5 channels have marks");
            (0..n).all(|k| {
                (0..channels).all(|c| (marks[k] >> c & 1 == 1) == (map.semantic[c * n + k] == 1.0))
            })
        };
        // Frames of walls 1–2 m away labelled with different classes per column,
        // from a few poses.
        for (step, pose) in [[0.0, 0.0, 0.0], [0.2, 0.1, 0.8], [-0.3, 0.4, 2.5]]
            .iter()
            .enumerate()
        {
            let depth: Vec<f32> = (0..16 * 12).map(|p| 1.0 + (p % 16) as f32 / 16.0).collect();
            let labels: Vec<u16> = (0..16 * 12)
                .map(|p| ((p % 16 + step) % (channels + 1)) as u16)
                .collect();
            map.update(&depth, &labels, [], *pose);
            assert!(agree(&map), "after frame {step}");
        }
        assert!(map.semantic.contains(&1.0));
        map.reset(params.config(cam), channels);
        assert!(map.marks().unwrap().iter().all(|&m| m == 0));
        // More channels than bits: no marks, and the crop reads the channels.
        let wide = DetectorMap::new(params.config(cam), MARK_CHANNELS + 1);
        assert!(wide.marks().is_none());
    }
}
