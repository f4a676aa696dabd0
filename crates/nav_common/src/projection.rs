//! Depth frame → point cloud → height-binned top-down maps, the way Neural SLAM /
//! SemExp build their geometric maps.
//!
//! Each valid depth pixel becomes a point in the episode frame. Points whose height
//! above the floor lies in [`ProjectionConfig::obstacle_min_h`,
//! `obstacle_max_h`] vote for an obstacle in their cell; every point votes for
//! "explored". A cell becomes obstacle (or explored) in this frame once its votes reach
//! the threshold, and the global maps keep the maximum over frames (SemExp's
//! `max(old, new)` update). Depth at the far clip means "nothing seen" and is
//! dropped, as in SemExp.
//!
//! With `ray_fill`, the free space between the camera and what each image column
//! sees is also marked explored (occupancy-grid ray casting): a level camera 0.88 m
//! up with a 59° vertical field of view sees no floor closer than about 1.4 m, so
//! the point cloud alone leaves a blind band in front of the agent that frontier
//! exploration would keep driving into.

/// Camera and thresholds of the projection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProjectionConfig {
    pub width: usize,
    pub height: usize,
    pub hfov_deg: f32,
    pub camera_height: f32,
    pub min_depth: f32,
    pub max_depth: f32,
    /// Obstacle height band above the floor, metres (SemExp: 0.25 m to agent height + 1 m).
    pub obstacle_min_h: f32,
    pub obstacle_max_h: f32,
    /// Points per cell needed to mark it obstacle / explored in one frame.
    pub obstacle_votes: u16,
    pub explored_votes: u16,
    /// Mark the free space along each column's ray explored (see the module doc).
    pub ray_fill: bool,
}

/// A top-down grid in the episode frame: `width × height` cells of `res` metres,
/// cell (0, 0)'s corner at `origin`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapGeom {
    pub width: usize,
    pub height: usize,
    pub res: f32,
    pub origin: [f32; 2],
}

impl MapGeom {
    /// A square map of `size` cells centred on the episode origin.
    pub fn centered(size: usize, res: f32) -> Self {
        let half = size as f32 * res / 2.0;
        MapGeom {
            width: size,
            height: size,
            res,
            origin: [-half, -half],
        }
    }

    pub fn len(&self) -> usize {
        self.width * self.height
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Cell index of an episode-frame point, if inside.
    #[inline]
    pub fn index_of(&self, x: f32, y: f32) -> Option<usize> {
        self.cell_of(x, y)
            .map(|[i, j]| j as usize * self.width + i as usize)
    }

    /// The cell of a point, as `index_of` finds it (without dividing an index
    /// back into column and row: the projector asks for every depth pixel).
    #[inline]
    pub fn cell_of(&self, x: f32, y: f32) -> Option<[u32; 2]> {
        let fi = (x - self.origin[0]) / self.res;
        let fj = (y - self.origin[1]) / self.res;
        let (wf, hf) = (side_limit(self.width), side_limit(self.height));
        if fi >= 0.0 && fj >= 0.0 && fi < wf && fj < hf {
            Some([to_cell(fi), to_cell(fj)])
        } else {
            None
        }
    }

    pub fn center(&self, c: [u32; 2]) -> [f32; 2] {
        [
            self.origin[0] + (c[0] as f32 + 0.5) * self.res,
            self.origin[1] + (c[1] as f32 + 0.5) * self.res,
        ]
    }
}

/// The largest grid side (cells, exclusive) whose coordinates [`to_cell`] takes:
/// 2³¹. The range checks compare against `min(side, CELL_LIMIT)`, so a coordinate
/// that passes them fits an `i32` whatever the grid.
const CELL_LIMIT: f32 = 2_147_483_648.0;

/// The side of a grid as the range checks of a cell coordinate use it.
#[inline]
fn side_limit(n: usize) -> f32 {
    (n as f32).min(CELL_LIMIT)
}

/// A cell coordinate from a coordinate in cells checked to lie in
/// `[0, side_limit(n))`: its truncation, as `as u32` gives it, in one instruction.
/// `as` from a float saturates, a compare-and-select sequence per value; the
/// projection converts two per depth pixel and per ray sample.
#[inline]
fn to_cell(f: f32) -> u32 {
    debug_assert!(
        (0.0..CELL_LIMIT).contains(&f),
        "{f} is not a cell coordinate"
    );
    // SAFETY: every caller has checked 0 <= f < side_limit(n) <= 2^31 (or passes
    // 0.0), so f is finite and its truncation fits an i32.
    unsafe { f.to_int_unchecked::<i32>() as u32 }
}

/// A half-open window of cells `[i0, i1) × [j0, j1)` of a map (empty when
/// `i0 >= i1` or `j0 >= j1`): what a map has written, as `MapView::bounds`
/// reports it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CellWindow {
    pub i0: u32,
    pub j0: u32,
    pub i1: u32,
    pub j1: u32,
}

impl Default for CellWindow {
    fn default() -> Self {
        Self::EMPTY
    }
}

impl CellWindow {
    /// No cell (`[0, 0, 0, 0]`).
    pub const EMPTY: CellWindow = CellWindow {
        i0: 0,
        j0: 0,
        i1: 0,
        j1: 0,
    };

    pub fn is_empty(&self) -> bool {
        self.i0 >= self.i1 || self.j0 >= self.j1
    }

    /// Grows the window to hold cell (i, j).
    #[inline]
    pub fn include(&mut self, i: u32, j: u32) {
        if self.is_empty() {
            *self = CellWindow {
                i0: i,
                j0: j,
                i1: i + 1,
                j1: j + 1,
            };
        } else {
            self.i0 = self.i0.min(i);
            self.j0 = self.j0.min(j);
            self.i1 = self.i1.max(i + 1);
            self.j1 = self.j1.max(j + 1);
        }
    }

    /// Grows the window to hold cell index `k` of a map `width` cells wide.
    #[inline]
    pub fn include_index(&mut self, k: usize, width: usize) {
        self.include((k % width) as u32, (k / width) as u32);
    }

    /// Grows the window to hold `other`.
    pub fn union(&mut self, other: &CellWindow) {
        if other.is_empty() {
            return;
        }
        self.include(other.i0, other.j0);
        self.include(other.i1 - 1, other.j1 - 1);
    }

    /// `[i0, j0, i1, j1]`, as `MapView::bounds`.
    pub fn bounds(&self) -> [u32; 4] {
        if self.is_empty() {
            [0; 4]
        } else {
            [self.i0, self.j0, self.i1, self.j1]
        }
    }

    /// The column range and the row range.
    pub fn ranges(&self) -> (std::ops::Range<usize>, std::ops::Range<usize>) {
        if self.is_empty() {
            return (0..0, 0..0);
        }
        (
            self.i0 as usize..self.i1 as usize,
            self.j0 as usize..self.j1 as usize,
        )
    }

    /// Sets the window's cells of a `width`-wide grid `grid` to `value`: how a
    /// map is cleared without touching (or paging in) the rest of it.
    pub fn fill<T: Copy>(&self, grid: &mut [T], width: usize, value: T) {
        let (cols, rows) = self.ranges();
        for j in rows {
            grid[j * width + cols.start..j * width + cols.end].fill(value);
        }
    }
}

/// Precomputed per-pixel ray slopes for one camera.
#[derive(Debug, Clone)]
pub struct Projector {
    pub cfg: ProjectionConfig,
    /// Lateral offset per metre of depth for each column (positive to the right).
    lateral: Vec<f32>,
    /// Height offset per metre of depth for each row (positive up).
    rise: Vec<f32>,
}

/// Where the points of one frame fell: the cells of this frame's points and their
/// votes, reused across frames without clearing whole maps. The vote counts cover
/// only the frame's window (the cells the camera can reach from the pose,
/// [`Projector::frame_window`]), not the whole map: a few hundred kB whatever the
/// map size.
#[derive(Debug, Clone, Default)]
pub struct FrameVotes {
    /// Per local cell ([`FrameVotes::local`]), the frame's explored and obstacle
    /// votes side by side (saturating): one cache line per point, where two
    /// arrays cost a load from each.
    counts: Vec<[u16; 2]>,
    /// Map cells touched this frame (each once), with their local index.
    touched: Vec<(u32, u32)>,
    /// This frame's window; the local index of cell (i, j) is
    /// `(j − j0) · (i1 − i0) + (i − i0)`.
    pub window: CellWindow,
    /// The touched cells' window.
    pub written: CellWindow,
}

impl FrameVotes {
    /// The local index of map cell (i, j), inside `window`.
    #[inline]
    pub fn local(&self, i: u32, j: u32) -> usize {
        let w = &self.window;
        (j - w.j0) as usize * (w.i1 - w.i0) as usize + (i - w.i0) as usize
    }

    /// The map cells touched by the last frame, each once, in the order the
    /// frame's pixels first touched them: `(map index, local index)`.
    pub fn touched(&self) -> &[(u32, u32)] {
        &self.touched
    }

    /// The last frame's explored and obstacle votes at local index `l`.
    #[inline]
    pub fn votes_at(&self, l: usize) -> (u16, u16) {
        let [e, o] = self.counts[l];
        (e, o)
    }

    /// Zeroes the last frame's counts (its touched cells').
    fn clear(&mut self) {
        for &(_, l) in &self.touched {
            self.counts[l as usize] = [0; 2];
        }
        self.touched.clear();
    }
}

/// One depth frame projected once: per pixel the map cell its point falls in and
/// its height, and per image column what the ray fill needs. The obstacle and
/// explored votes ([`Projector::vote_points`]), the label votes
/// (`semantic::SemanticVotes`) and the ray fill all read it, so a frame's pixels
/// are projected once, not once per reader (each reader used to run
/// [`Projector::for_each_point`] itself).
#[derive(Debug, Clone, Default)]
pub struct FramePoints {
    /// Per pixel, row-major: the cell (i, j) of its point, or [`FramePoints::NONE`]
    /// when the pixel has no point (depth out of range) or the point is off the map.
    cells: Vec<[u32; 2]>,
    /// Per pixel: the point's height above the floor (meaningless where `cells`
    /// is `NONE`).
    heights: Vec<f32>,
    /// Per column: the nearest depth of a point in the obstacle band (infinite if
    /// none) and the farthest depth of any other point (0 if none), over the
    /// column's valid pixels, on the map or not.
    nearest_obstacle: Vec<f32>,
    farthest: Vec<f32>,
    /// The frame's window ([`Projector::frame_window`] at its pose): every cell of
    /// `cells` lies inside it.
    pub window: CellWindow,
}

impl FramePoints {
    /// The cell of a pixel without a point on the map.
    pub const NONE: [u32; 2] = [u32::MAX, u32::MAX];

    /// The cell of each pixel (row-major), `NONE` where there is no point.
    pub fn cells(&self) -> &[[u32; 2]] {
        &self.cells
    }

    /// The height above the floor of each pixel's point.
    pub fn heights(&self) -> &[f32] {
        &self.heights
    }
}

impl Projector {
    pub fn new(cfg: ProjectionConfig) -> Self {
        let f = (cfg.width as f32 / 2.0) / (cfg.hfov_deg.to_radians() / 2.0).tan();
        let (cx, cy) = (cfg.width as f32 / 2.0, cfg.height as f32 / 2.0);
        Projector {
            lateral: (0..cfg.width).map(|u| (u as f32 + 0.5 - cx) / f).collect(),
            rise: (0..cfg.height).map(|v| (cy - v as f32 - 0.5) / f).collect(),
            cfg,
        }
    }

    /// Whether a depth reading is a point (strictly inside the range: the far clip
    /// means nothing was hit within range).
    #[inline]
    pub fn valid(&self, d: f32) -> bool {
        // `&`, not `&&`: no branch, so `project`'s row loop vectorises.
        d.is_finite() & (d >= self.cfg.min_depth) & (d < self.cfg.max_depth - 1e-3)
    }

    /// Calls `f(u, v, x, y, h)` for every valid pixel with its episode-frame point
    /// and height above the floor. `pose` = (x, y, yaw) in the episode frame.
    #[inline]
    pub fn for_each_point(
        &self,
        depth: &[f32],
        pose: [f32; 3],
        mut f: impl FnMut(usize, usize, f32, f32, f32),
    ) {
        let (s, c) = pose[2].sin_cos();
        let (w, h) = (self.cfg.width, self.cfg.height);
        for v in 0..h {
            let rise = self.rise[v];
            let row = &depth[v * w..(v + 1) * w];
            for (u, &d) in row.iter().enumerate() {
                if !self.valid(d) {
                    continue;
                }
                let lat = self.lateral[u] * d;
                // forward = (c, s), right = (s, -c)
                let x = pose[0] + c * d + s * lat;
                let y = pose[1] + s * d - c * lat;
                f(u, v, x, y, self.cfg.camera_height + rise * d);
            }
        }
    }

    /// The farthest any point of a frame can land from the camera, horizontally,
    /// metres: a point at z-depth d in column u is `d·√(1 + lateral[u]²)` away.
    pub fn reach(&self) -> f32 {
        let lat = self.lateral.iter().fold(0f32, |m, l| m.max(l.abs()));
        self.cfg.max_depth * (1.0 + lat * lat).sqrt()
    }

    /// The cells of `geom` that a frame taken at `pose` can touch (points, rays),
    /// clipped to the map, with a cell of slack on each side.
    pub fn frame_window(&self, pose: [f32; 3], geom: &MapGeom) -> CellWindow {
        let r = self.reach() + geom.res;
        let cells = |lo: f32, hi: f32, origin: f32, n: usize| -> (u32, u32) {
            let a = ((lo - origin) / geom.res).floor().max(0.0);
            let b = ((hi - origin) / geom.res).floor() + 1.0;
            let b = b.clamp(0.0, n as f32);
            (a.min(b) as u32, b as u32)
        };
        let (i0, i1) = cells(pose[0] - r, pose[0] + r, geom.origin[0], geom.width);
        let (j0, j1) = cells(pose[1] - r, pose[1] + r, geom.origin[1], geom.height);
        CellWindow { i0, j0, i1, j1 }
    }

    /// Projects one depth frame taken at `pose` onto `geom` into `out`: the points
    /// [`Projector::for_each_point`] visits, each with its cell, in the same order
    /// and by the same arithmetic (so every reader sees the points it saw).
    pub fn project(&self, depth: &[f32], pose: [f32; 3], geom: &MapGeom, out: &mut FramePoints) {
        let (s, c) = pose[2].sin_cos();
        let (w, h) = (self.cfg.width, self.cfg.height);
        let n = w * h;
        out.cells.resize(n, FramePoints::NONE);
        out.heights.resize(n, 0.0);
        out.nearest_obstacle.clear();
        out.nearest_obstacle.resize(w, f32::INFINITY);
        out.farthest.clear();
        out.farthest.resize(w, 0.0);
        out.window = self.frame_window(pose, geom);
        let (lo, hi) = (self.cfg.obstacle_min_h, self.cfg.obstacle_max_h);
        let (wf, hf) = (side_limit(geom.width), side_limit(geom.height));
        for v in 0..h {
            let rise = self.rise[v];
            let row = &depth[v * w..(v + 1) * w];
            let cells = &mut out.cells[v * w..(v + 1) * w];
            let heights = &mut out.heights[v * w..(v + 1) * w];
            let nearest = &mut out.nearest_obstacle[..w];
            let farthest = &mut out.farthest[..w];
            // Without a branch per pixel (selects), so that the row vectorises;
            // the arithmetic is for_each_point's and MapGeom::cell_of's, operation
            // for operation.
            for u in 0..w {
                let d = row[u];
                let ok = self.valid(d);
                // forward = (c, s), right = (s, -c).
                let lat = self.lateral[u] * d;
                let x = pose[0] + c * d + s * lat;
                let y = pose[1] + s * d - c * lat;
                let ht = self.cfg.camera_height + rise * d;
                heights[u] = ht;
                let fi = (x - geom.origin[0]) / geom.res;
                let fj = (y - geom.origin[1]) / geom.res;
                let on = ok & (fi >= 0.0) & (fj >= 0.0) & (fi < wf) & (fj < hf);
                let (i, j) = (
                    to_cell(if on { fi } else { 0.0 }),
                    to_cell(if on { fj } else { 0.0 }),
                );
                cells[u] = if on { [i, j] } else { FramePoints::NONE };
                let band = ht >= lo && ht <= hi;
                let n = nearest[u].min(d);
                nearest[u] = if ok & band { n } else { nearest[u] };
                let f = farthest[u].max(d);
                farthest[u] = if ok & !band { f } else { farthest[u] };
            }
        }
    }

    /// The obstacle and explored votes of a frame projected onto `geom`
    /// ([`Projector::project`]) into `votes` (its buffers sized to the frame window).
    pub fn vote_points(&self, points: &FramePoints, geom: &MapGeom, votes: &mut FrameVotes) {
        votes.clear();
        votes.window = points.window;
        votes.written = CellWindow::EMPTY;
        let (cols, rows) = votes.window.ranges();
        let need = cols.len() * rows.len();
        if votes.counts.len() < need {
            votes.counts = vec![[0; 2]; need];
        }
        let (lo, hi) = (self.cfg.obstacle_min_h, self.cfg.obstacle_max_h);
        let win = votes.window;
        let ww = (win.i1 - win.i0) as usize;
        let wh = win.j1.saturating_sub(win.j0);
        let (counts, touched, written) =
            (&mut votes.counts, &mut votes.touched, &mut votes.written);
        for (&[i, j], &h) in points.cells.iter().zip(&points.heights) {
            // Inside the window by construction (`NONE` is not: its coordinates
            // minus the window's origin are far beyond it); one unsigned compare
            // per axis.
            let (li, lj) = (i.wrapping_sub(win.i0), j.wrapping_sub(win.j0));
            if li as usize >= ww || lj >= wh {
                debug_assert!(
                    [i, j] == FramePoints::NONE,
                    "point outside the frame window"
                );
                continue;
            }
            let l = lj as usize * ww + li as usize;
            let c = counts[l];
            if c[0] == 0 {
                touched.push(((j as usize * geom.width + i as usize) as u32, l as u32));
                written.include(i, j);
            }
            let band = (h >= lo) & (h <= hi);
            counts[l] = [c[0].saturating_add(1), c[1].saturating_add(band as u16)];
        }
    }
}

/// Samples of a ray whose cells [`GeometricMap::fill_rays`] computes at once.
const RAY_CHUNK: usize = 64;

/// The cells of a chunk of ray samples, and whether each is on the map.
struct RayChunk {
    i: [u32; RAY_CHUNK],
    j: [u32; RAY_CHUNK],
    on: [bool; RAY_CHUNK],
}

/// The obstacle and explored maps of Neural SLAM / SemExp, built from depth.
#[derive(Debug, Clone)]
pub struct GeometricMap {
    pub geom: MapGeom,
    pub projector: Projector,
    /// 1.0 where an obstacle was seen, else 0.0.
    pub obstacle: Vec<f32>,
    /// 1.0 where anything was seen, else 0.0.
    pub explored: Vec<f32>,
    pub votes: FrameVotes,
    /// The last frame, projected (what the label votes of the same frame read).
    pub points: FramePoints,
    /// The cells written since the last reset (outside it, both maps are 0).
    pub written: CellWindow,
}

impl GeometricMap {
    pub fn new(geom: MapGeom, cfg: ProjectionConfig) -> Self {
        GeometricMap {
            geom,
            projector: Projector::new(cfg),
            obstacle: vec![0.0; geom.len()],
            explored: vec![0.0; geom.len()],
            votes: FrameVotes::default(),
            points: FramePoints::default(),
            written: CellWindow::EMPTY,
        }
    }

    /// Back to an empty map: clears only the written window.
    pub fn reset(&mut self) {
        let w = self.geom.width;
        self.written.fill(&mut self.obstacle, w, 0.0);
        self.written.fill(&mut self.explored, w, 0.0);
        self.written = CellWindow::EMPTY;
        self.votes.clear();
    }

    /// Integrates one depth frame taken at `pose` (episode frame). Also marks the
    /// agent's own footprint explored and free (it is standing there).
    pub fn update(&mut self, depth: &[f32], pose: [f32; 3], agent_radius: f32) {
        self.projector
            .project(depth, pose, &self.geom, &mut self.points);
        self.projector
            .vote_points(&self.points, &self.geom, &mut self.votes);
        let cfg = &self.projector.cfg;
        let (need_e, need_o) = (cfg.explored_votes, cfg.obstacle_votes);
        for &(k, l) in self.votes.touched() {
            let (k, l) = (k as usize, l as usize);
            let (e, o) = self.votes.votes_at(l);
            if e >= need_e {
                self.explored[k] = 1.0;
            }
            if o >= need_o {
                self.obstacle[k] = 1.0;
            }
        }
        // Touched cells may stay 0 (too few votes): a superset is still sound.
        self.written.union(&self.votes.written);
        if cfg.ray_fill {
            self.fill_rays(pose);
        }
        let r = (agent_radius / self.geom.res).ceil() as i64;
        if let Some(c) = self.geom.cell_of(pose[0], pose[1]) {
            // The agent's cell is always inside the written window.
            self.written.include(c[0], c[1]);
            for dj in -r..=r {
                for di in -r..=r {
                    if di * di + dj * dj > r * r {
                        continue;
                    }
                    let (i, j) = (c[0] as i64 + di, c[1] as i64 + dj);
                    if i >= 0
                        && j >= 0
                        && (i as usize) < self.geom.width
                        && (j as usize) < self.geom.height
                    {
                        let k = j as usize * self.geom.width + i as usize;
                        self.explored[k] = 1.0;
                        self.obstacle[k] = 0.0;
                        self.written.include(i as u32, j as u32);
                    }
                }
            }
        }
    }

    /// For every column, marks explored the cells from the camera to the nearest
    /// obstacle-band point of that column (or its farthest point, if it has no
    /// obstacle), at half-cell steps.
    /// The column's nearest obstacle and farthest point come from the frame's
    /// projection (`self.points`).
    fn fill_rays(&mut self, pose: [f32; 3]) {
        let p = &self.projector;
        let (s, c) = pose[2].sin_cos();
        let (ox, oy, res) = (self.geom.origin[0], self.geom.origin[1], self.geom.res);
        let (wf, hf) = (side_limit(self.geom.width), side_limit(self.geom.height));
        let mut ray = RayChunk {
            i: [0; RAY_CHUNK],
            j: [0; RAY_CHUNK],
            on: [false; RAY_CHUNK],
        };
        for u in 0..p.cfg.width {
            let nearest_obstacle = self.points.nearest_obstacle[u];
            let farthest = self.points.farthest[u];
            // Forward depth of the free stretch; stop a cell short of the obstacle.
            let reach = if nearest_obstacle.is_finite() {
                nearest_obstacle - self.geom.res
            } else {
                farthest
            };
            if reach <= 0.0 {
                continue;
            }
            let lat = p.lateral[u];
            let len = reach * (1.0 + lat * lat).sqrt();
            let steps = (len / (self.geom.res * 0.5)).ceil() as usize;
            // The samples inside the (convex) map are consecutive along the
            // straight ray, so the first and the last bound them all.
            let mut ends: Option<(usize, usize)> = None;
            // A chunk of samples at a time: their cells first, in a loop without a
            // branch (so that it vectorises: three divisions per sample), then the
            // stores. The arithmetic is `MapGeom::index_of`'s of the point at
            // `reach · k / steps`, operation for operation.
            let steps_f = steps as f32;
            let mut k0 = 1;
            while k0 <= steps {
                let n = (steps + 1 - k0).min(RAY_CHUNK);
                let (ci, cj, on) = (&mut ray.i[..n], &mut ray.j[..n], &mut ray.on[..n]);
                for t in 0..n {
                    // `k as f32` of the usize k, bit for bit (k < 2^31: a ray
                    // is a few hundred samples); from an i32 it vectorises.
                    let k = (k0 + t) as i32 as f32;
                    let d = reach * k / steps_f;
                    let x = pose[0] + c * d + s * lat * d;
                    let y = pose[1] + s * d - c * lat * d;
                    let fi = (x - ox) / res;
                    let fj = (y - oy) / res;
                    let ok = (fi >= 0.0) & (fj >= 0.0) & (fi < wf) & (fj < hf);
                    ci[t] = to_cell(if ok { fi } else { 0.0 });
                    cj[t] = to_cell(if ok { fj } else { 0.0 });
                    on[t] = ok;
                }
                for t in 0..n {
                    if on[t] {
                        let idx = cj[t] as usize * self.geom.width + ci[t] as usize;
                        self.explored[idx] = 1.0;
                        ends = Some((ends.map_or(idx, |e| e.0), idx));
                    }
                }
                k0 += n;
            }
            if let Some((a, b)) = ends {
                self.written.include_index(a, self.geom.width);
                self.written.include_index(b, self.geom.width);
            }
        }
    }

    /// Marks the cells just ahead of the agent as obstacle: called after a blocked
    /// forward step, so the planner stops trying to drive through an obstacle the
    /// depth camera did not see (too low, too close).
    pub fn mark_collision(&mut self, pose: [f32; 3], agent_radius: f32, step: f32) {
        let (s, c) = pose[2].sin_cos();
        let ahead = agent_radius + step * 0.5;
        let n = (2.0 * agent_radius / self.geom.res).ceil() as i32;
        for k in -n..=n {
            let lat = k as f32 * self.geom.res * 0.5;
            let x = pose[0] + c * ahead + s * lat;
            let y = pose[1] + s * ahead - c * lat;
            if let Some(idx) = self.geom.index_of(x, y) {
                self.obstacle[idx] = 1.0;
                self.explored[idx] = 1.0;
                self.written.include_index(idx, self.geom.width);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::{prop_oneof, Just};

    fn cfg() -> ProjectionConfig {
        ProjectionConfig {
            width: 160,
            height: 120,
            hfov_deg: 79.0,
            camera_height: 0.88,
            min_depth: 0.5,
            max_depth: 5.0,
            obstacle_min_h: 0.25,
            obstacle_max_h: 1.88,
            obstacle_votes: 1,
            explored_votes: 1,
            ray_fill: false,
        }
    }

    /// A synthetic frame of a wall 2 m ahead (z-depth 2 everywhere above the floor
    /// horizon, floor below): obstacle cells appear 2 m ahead along the heading.
    #[test]
    fn wall_ahead_projects_to_a_line_of_obstacles() {
        let c = cfg();
        let f = (c.width as f32 / 2.0) / (c.hfov_deg.to_radians() / 2.0).tan();
        let mut depth = vec![0f32; c.width * c.height];
        for v in 0..c.height {
            let rise = (c.height as f32 / 2.0 - v as f32 - 0.5) / f;
            let floor = if rise < 0.0 {
                c.camera_height / -rise
            } else {
                f32::INFINITY
            };
            for u in 0..c.width {
                depth[v * c.width + u] = floor.min(2.0).clamp(c.min_depth, c.max_depth);
            }
        }
        let geom = MapGeom::centered(200, 0.05);
        let mut map = GeometricMap::new(geom, c);
        // Facing +y from the origin: the wall is the line y = 2.
        map.update(&depth, [0.0, 0.0, std::f32::consts::FRAC_PI_2], 0.18);
        // Points at y = 2 land on either side of the cell boundary at y = 2.
        let wall = [
            geom.index_of(0.0, 2.01).unwrap(),
            geom.index_of(0.0, 1.99).unwrap(),
        ];
        assert!(wall.iter().any(|&k| map.obstacle[k] == 1.0));
        // The floor is in view from about 1.43 m (0.88 m / tan(half the vertical FOV)).
        let floor_cell = geom.index_of(0.0, 1.7).unwrap();
        assert_eq!(map.obstacle[floor_cell], 0.0);
        assert_eq!(map.explored[floor_cell], 1.0);
        let behind = geom.index_of(0.0, -1.0).unwrap();
        assert_eq!(map.explored[behind], 0.0);
        // Every obstacle cell lies on the wall line.
        for (k, &o) in map.obstacle.iter().enumerate() {
            if o > 0.0 {
                let y = geom.origin[1] + ((k / geom.width) as f32 + 0.5) * geom.res;
                assert!((y - 2.0).abs() < 0.06, "obstacle at y = {y}");
            }
        }
    }

    #[test]
    fn far_clip_is_not_a_point() {
        let c = cfg();
        let p = Projector::new(c);
        let depth = vec![c.max_depth; c.width * c.height];
        let mut n = 0;
        p.for_each_point(&depth, [0.0, 0.0, 0.0], |_, _, _, _, _| n += 1);
        assert_eq!(n, 0);
    }

    /// What the readers of a frame computed before it was projected once: each
    /// ran `for_each_point` and `cell_of` itself, and the ray fill scanned each
    /// column's pixels for its nearest obstacle-band depth and farthest other depth.
    fn reference(
        p: &Projector,
        depth: &[f32],
        pose: [f32; 3],
        geom: &MapGeom,
    ) -> (Vec<[u32; 2]>, Vec<f32>, Vec<f32>, Vec<f32>) {
        let (w, h) = (p.cfg.width, p.cfg.height);
        let mut cells = vec![FramePoints::NONE; w * h];
        let mut heights = vec![f32::NAN; w * h];
        p.for_each_point(depth, pose, |u, v, x, y, ht| {
            heights[v * w + u] = ht;
            if let Some(c) = geom.cell_of(x, y) {
                cells[v * w + u] = c;
            }
        });
        let (mut nearest, mut farthest) = (vec![f32::INFINITY; w], vec![0f32; w]);
        for u in 0..w {
            for v in 0..h {
                let d = depth[v * w + u];
                if !p.valid(d) {
                    continue;
                }
                let ht = p.cfg.camera_height + p.rise[v] * d;
                if ht >= p.cfg.obstacle_min_h && ht <= p.cfg.obstacle_max_h {
                    nearest[u] = nearest[u].min(d);
                } else {
                    farthest[u] = farthest[u].max(d);
                }
            }
        }
        (cells, heights, nearest, farthest)
    }

    /// A 32 × 24 frame's raw depth codes, a pose near the origin, and the side
    /// of a map centred there: 40 cells (2 m, which the frame overhangs) or 400.
    fn frame_on_map() -> impl proptest::strategy::Strategy<Value = (Vec<u32>, f32, f32, f32, usize)>
    {
        (
            proptest::collection::vec(0u32..1000, 32 * 24),
            -3.0f32..3.0,
            -3.0f32..3.0,
            -7.0f32..7.0,
            prop_oneof![Just(40usize), Just(400)],
        )
    }

    proptest::proptest! {
        /// The one-pass projection gives every reader exactly what its own pass
        /// gave: the same points (depths out of range, NaN and infinities dropped),
        /// in the same cells, at the same heights bit for bit, points off the map
        /// dropped (a small map the frame overhangs), and the same column extremes.
        #[test]
        fn project_is_the_per_reader_projection_bit_for_bit(
            (raw, x, y, yaw, size) in frame_on_map(),
        ) {
            let c = ProjectionConfig { width: 32, height: 24, ..cfg() };
            let p = Projector::new(c);
            // Mostly depths in and around [min, max], some special values.
            let depth: Vec<f32> = raw
                .iter()
                .map(|&r| match r {
                    0 => f32::NAN,
                    1 => f32::INFINITY,
                    2 => f32::NEG_INFINITY,
                    3 => c.max_depth,
                    4 => c.max_depth - 1e-3,
                    5 => c.min_depth,
                    r => r as f32 / 1000.0 * 6.0,
                })
                .collect();
            let geom = MapGeom::centered(size, 0.05);
            let mut points = FramePoints::default();
            p.project(&depth, [x, y, yaw], &geom, &mut points);
            let (cells, heights, nearest, farthest) = reference(&p, &depth, [x, y, yaw], &geom);
            proptest::prop_assert_eq!(points.cells(), &cells[..]);
            for (k, (&a, &b)) in points.heights().iter().zip(&heights).enumerate() {
                if !b.is_nan() {
                    proptest::prop_assert_eq!(a.to_bits(), b.to_bits(), "pixel {}", k);
                }
            }
            proptest::prop_assert_eq!(&points.nearest_obstacle, &nearest);
            proptest::prop_assert_eq!(&points.farthest, &farthest);
            let window = p.frame_window([x, y, yaw], &geom);
            proptest::prop_assert_eq!(points.window, window);
            for &[i, j] in points.cells().iter().filter(|&&c| c != FramePoints::NONE) {
                proptest::prop_assert!(i >= window.i0 && i < window.i1 && j >= window.j0 && j < window.j1);
            }
        }

        /// The ray fill marks exactly the cells of its samples by the definition —
        /// the point at `reach · k / steps` along each column's ray, `index_of` of
        /// it, every sample on the map — and its written window bounds them, on a
        /// map the rays overhang (size 40) and one they do not.
        #[test]
        fn the_ray_fill_marks_the_cells_of_its_samples(
            (raw, x, y, yaw, size) in frame_on_map(),
        ) {
            let c = ProjectionConfig { width: 32, height: 24, ray_fill: true, ..cfg() };
            let depth: Vec<f32> = raw
                .iter()
                .map(|&r| if r == 0 { c.max_depth } else { r as f32 / 1000.0 * 6.0 })
                .collect();
            let geom = MapGeom::centered(size, 0.05);
            let mut map = GeometricMap::new(geom, c);
            map.update(&depth, [x, y, yaw], 0.0);
            // The same frame without the fill, then the fill by its definition.
            let mut want = GeometricMap::new(geom, ProjectionConfig { ray_fill: false, ..c });
            want.update(&depth, [x, y, yaw], 0.0);
            let (s, co) = yaw.sin_cos();
            let p = &want.projector;
            for u in 0..c.width {
                let (near, far) = (want.points.nearest_obstacle[u], want.points.farthest[u]);
                let reach = if near.is_finite() { near - geom.res } else { far };
                if reach <= 0.0 {
                    continue;
                }
                let lat = p.lateral[u];
                let steps = (reach * (1.0 + lat * lat).sqrt() / (geom.res * 0.5)).ceil() as usize;
                for k in 1..=steps {
                    let d = reach * k as f32 / steps as f32;
                    let (px, py) = (x + co * d + s * lat * d, y + s * d - co * lat * d);
                    if let Some(idx) = geom.index_of(px, py) {
                        want.explored[idx] = 1.0;
                        want.written.include_index(idx, geom.width);
                    }
                }
            }
            proptest::prop_assert_eq!(&map.explored, &want.explored);
            proptest::prop_assert_eq!(&map.obstacle, &want.obstacle);
            proptest::prop_assert_eq!(map.written, want.written);
        }

        /// Frame after frame, the maps are the votes by their definition: a cell
        /// is explored once the points of one frame in it reach `explored_votes`,
        /// an obstacle once those in the height band reach `obstacle_votes`, the
        /// agent's disc explored and free, the maps the maximum over frames; the
        /// written window bounds every cell a point or the disc touched. Counted
        /// here per cell in a map from `for_each_point`, on a map the frames
        /// overhang (size 40) and one they do not, thresholds 1 to 3.
        #[test]
        fn the_votes_are_the_counts_by_their_definition(
            frames in proptest::collection::vec(frame_on_map(), 1..4),
            need_o in 1u16..4,
            need_e in 1u16..4,
        ) {
            let c = ProjectionConfig {
                width: 32,
                height: 24,
                obstacle_votes: need_o,
                explored_votes: need_e,
                ..cfg()
            };
            let size = frames[0].4;
            let geom = MapGeom::centered(size, 0.05);
            let mut map = GeometricMap::new(geom, c);
            let (mut explored, mut obstacle) = (vec![0f32; geom.len()], vec![0f32; geom.len()]);
            let mut written = CellWindow::EMPTY;
            for (raw, x, y, yaw, _) in &frames {
                let depth: Vec<f32> = raw.iter().map(|&r| r as f32 / 1000.0 * 6.0).collect();
                let pose = [*x, *y, *yaw];
                let radius = 0.1;
                map.update(&depth, pose, radius);
                let mut votes: std::collections::HashMap<usize, (u32, u32)> = Default::default();
                map.projector.for_each_point(&depth, pose, |_, _, px, py, ht| {
                    if let Some(k) = geom.index_of(px, py) {
                        let v = votes.entry(k).or_default();
                        v.0 += 1;
                        v.1 += (ht >= c.obstacle_min_h && ht <= c.obstacle_max_h) as u32;
                    }
                });
                for (&k, &(e, o)) in &votes {
                    written.include_index(k, geom.width);
                    if e >= need_e as u32 {
                        explored[k] = 1.0;
                    }
                    if o >= need_o as u32 {
                        obstacle[k] = 1.0;
                    }
                }
                let r = (radius / geom.res).ceil() as i64;
                // Off a small map, the pose has no disc.
                let ac = geom.cell_of(pose[0], pose[1]).unwrap_or([u32::MAX / 2; 2]);
                if ac[0] < size as u32 {
                    written.include(ac[0], ac[1]);
                }
                for dj in -r..=r {
                    for di in -r..=r {
                        let (i, j) = (ac[0] as i64 + di, ac[1] as i64 + dj);
                        if di * di + dj * dj <= r * r && i >= 0 && j >= 0 && i < size as i64 && j < size as i64 {
                            let k = j as usize * size + i as usize;
                            explored[k] = 1.0;
                            obstacle[k] = 0.0;
                            written.include(i as u32, j as u32);
                        }
                    }
                }
                proptest::prop_assert_eq!(&map.explored, &explored);
                proptest::prop_assert_eq!(&map.obstacle, &obstacle);
                proptest::prop_assert_eq!(map.written, written);
            }
        }
    }
}
