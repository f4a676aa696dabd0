//! Goal policies: `scripts/goal_policies/*.rhai`.
//!
//! A goal policy defines `fn decide(state)`. The runner calls it every k steps
//! (default 25) and whenever the current goal is reached or found unreachable. It
//! returns one of
//!
//! * `go_to(cells, stop)` — approach any of `cells` (an array of `[i, j]` map cells,
//!   or of regions from `state.regions_of`): arrive within the baseline's
//!   `approach_radius` (default 1 m) of a goal cell with a line of sight to it on
//!   the map (over the furniture the object stands on, not through a wall), calling
//!   STOP on arrival if `stop`, else deciding again. The same for stop and non-stop
//!   goals, so a non-stop `go_to` onto a receptacle drives next to it.
//!   `go_to(cells, stop, radius)` names the radius (metres, in (0, 3]) for this
//!   goal; `go_to(cells)` is `go_to(cells, true)`;
//! * `explore(frontier)` — drive to one of `state.frontiers`;
//! * `stop()` — end the episode here;
//! * `look_around()` — turn in place for this step and decide again on the next (for
//!   when nothing is known yet, e.g. the start facing a wall);
//! * `look_at(x, y)` — turn in place (toward the point, the shorter way) until the
//!   point (episode frame, metres) lies within the central half of the camera's
//!   horizontal field of view (bearing within `hfov / 4`, or within half a turn
//!   step if that is wider), then decide again with `reason` "faced" — at once,
//!   in the same step, if it already does. A point within half a cell of the agent
//!   counts as faced.
//!
//! `state` offers: `goal` (class name), `goal_class`, `step`, `x`, `y`, `yaw`
//! (episode frame), `reason` ("start", "periodic", "reached", "unreachable",
//! "faced"), `current` (the kind of the current goal: "none", "go_to", "explore",
//! "look_at"), `hfov` (the camera's horizontal field of view, degrees),
//! `explored_fraction` (of all map cells: it depends on the map size), `explored_m2`
//! (explored area, m²), `frontiers` (array of `#{index, x, y, size, distance}`, nearest
//! first), `detections` (recent detections `#{class, confidence, pixels, step}`),
//! `params` (the baseline's `goal_params` map), and the map queries
//! `cells_of(class, threshold)`, `regions_of(class, threshold)`,
//! `prob_at(class, x, y)`, `max_prob(class)`, and the geodesic ones below.
//!
//! A region (from `regions_of` or `belief_regions`) is `#{cells, size, max, mean,
//! mass, x, y}`: its cells (`[i, j]`), their count, the greatest and the mean value,
//! `mass` (the sum of the values over its cells: the expected number of target
//! cells in it, for a belief channel) and the centroid (episode frame).
//!
//! Geodesic queries (a distance field from the agent's cell over the mapper's
//! obstacle channel — obstacle ≥ 0.5 blocks, unknown cells are free, as for the
//! planner —, covering the bounds plus [`REACH_MARGIN`] cells; marched once per
//! decide call, at the first query that needs it, on blocks of several cells when
//! the window exceeds [`REACH_MAX_BLOCKS`]; see `nav_common::reach`):
//!
//! * `belief_regions(class, threshold, radius[, min_size])` — the regions of
//!   `regions_of` inside the bounds (outside them a channel holds only its
//!   background) with at least `min_size` cells (default 1), each with `distance`:
//!   the path length in metres from the agent to the nearest free cell within
//!   `radius` metres of the region with a line of sight to it — where a
//!   `go_to(region.cells, false, radius)` would arrive —, or, if none is
//!   reachable, to any free cell within the radius (the planner's fallback), or
//!   `()` if that is unreachable too. Nearest first, unreachable ones last. The
//!   view is sought from the region's outline cells (a line of sight into a
//!   region enters through them).
//! * `distance_to(cells, radius)` — the same `distance` for any cells or regions.
//!
//! Memory across calls: `state.remember(key, value)` keeps a value for the rest of
//! the episode and `state.recall(key)` returns it (or `()` if never set) — e.g. the
//! places a policy has already searched. At most [`MEMORY_KEYS`] keys; each value is
//! bounded by the sandbox's size limits like any script value.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use nav_common::fmm::Fmm;
use nav_common::reach::Reach;
use rhai::{Array, Dynamic, Engine, Map, Scope, AST};

use super::error::{function_spans, FnSpan, ScriptError};
use super::sandbox::{self, Limits};

/// What `decide` returned.
#[derive(Debug, Clone, PartialEq)]
pub enum Decision {
    /// `radius`: the script's approach radius, metres; `None` = the baseline's.
    GoTo {
        cells: Vec<[u32; 2]>,
        stop: bool,
        radius: Option<f32>,
    },
    Explore {
        frontier: usize,
    },
    Stop,
    LookAround,
    /// Turn in place until the point (episode frame, metres) is in view.
    LookAt {
        x: f32,
        y: f32,
    },
}

/// The semantic channels of the mapper's map, as the goal script reads them.
///
/// Nothing is copied up front: a channel is read (and kept, sparsely: only cells
/// above zero) the first time a query asks for it, so a decision costs the channels
/// the script uses, not the map's size. Only the mapper's written window
/// (`MapView::bounds`) is scanned; outside it a channel holds its background (0,
/// or a learned mapper's prior belief), which the queries account for. The map
/// itself stays with the mapper;
/// [`MapSnapshot::scoped`] lends it for the duration of one `decide` call only, and
/// a query after that finds it gone (an error, never a dangling read).
#[derive(Debug)]
pub struct MapSnapshot {
    pub width: u32,
    pub height: u32,
    pub resolution: f32,
    pub origin: [f32; 2],
    pub channels: usize,
    /// `MapView::bounds`: `[i0, j0, i1, j1)`.
    pub bounds: [u32; 4],
    source: Source,
    cache: Mutex<Vec<Option<CachedChannel>>>,
    /// The geodesic field from the agent's cell, marched at the first query that
    /// needs it (see [`MapSnapshot::reach`]).
    reach: Mutex<Option<([u32; 2], Arc<Reach>)>>,
}

/// Most blocks the `belief_regions` distance field marches: a larger window is
/// marched on blocks of 2×2 (3×3, …) cells (`nav_common::reach`, coarsening), which
/// keeps a decision on a house-sized map within a few milliseconds.
pub const REACH_MAX_BLOCKS: usize = 50_000;

/// Cells of unknown space around the bounds that the distance field covers (a path
/// may round a wall through space nothing has been written to).
pub const REACH_MARGIN: usize = 24;

/// A channel read once per decision: its sparse cells and its background value.
type CachedChannel = (SparseChannel, Option<f32>);

/// One channel inside the bounds, sparsely: (row-major cell index, value > 0),
/// ascending index.
pub type SparseChannel = Arc<Vec<(u32, f32)>>;

#[derive(Debug)]
enum Source {
    /// Borrowed for the duration of `scoped` (None afterwards): the semantic
    /// channels and the obstacle channel.
    Lent(Mutex<Option<(Lent, Lent)>>),
    /// The semantic channels and the obstacle channel (empty: no obstacles).
    Owned(Vec<f32>, Vec<f32>),
}

/// A `&[f32]` whose lifetime `MapSnapshot::scoped` guarantees by clearing it before
/// the borrow ends.
#[derive(Debug, Clone, Copy)]
struct Lent {
    ptr: *const f32,
    len: usize,
}

// SAFETY: `Lent` is only dereferenced under the `Source::Lent` mutex while
// `MapSnapshot::scoped` holds the borrow of the slice it came from; the slice is
// plain `f32` data, safe to read from any thread.
unsafe impl Send for Lent {}
unsafe impl Sync for Lent {}

impl MapSnapshot {
    /// Runs `f` with a snapshot that reads `semantic` (`channels × height × width`)
    /// and `obstacle` (`height × width`) on demand while `f` runs.
    #[allow(clippy::too_many_arguments)] // the map's fields
    pub fn scoped<R>(
        width: u32,
        height: u32,
        resolution: f32,
        origin: [f32; 2],
        channels: usize,
        bounds: [u32; 4],
        semantic: &[f32],
        obstacle: &[f32],
        f: impl FnOnce(Arc<MapSnapshot>) -> R,
    ) -> R {
        let snap = Arc::new(MapSnapshot {
            width,
            height,
            resolution,
            origin,
            channels,
            bounds,
            source: Source::Lent(Mutex::new(Some((
                Lent {
                    ptr: semantic.as_ptr(),
                    len: semantic.len(),
                },
                Lent {
                    ptr: obstacle.as_ptr(),
                    len: obstacle.len(),
                },
            )))),
            cache: Mutex::new(vec![None; channels]),
            reach: Mutex::new(None),
        });
        // Ends the loan however `f` ends, panics included.
        struct EndLoan<'a>(&'a MapSnapshot);
        impl Drop for EndLoan<'_> {
            fn drop(&mut self) {
                if let Source::Lent(m) = &self.0.source {
                    *m.lock().unwrap_or_else(|e| e.into_inner()) = None;
                }
            }
        }
        let _end = EndLoan(&snap);
        f(snap.clone())
    }

    /// A snapshot that owns its data (tests, tools), with no obstacles (see
    /// [`MapSnapshot::with_obstacle`]).
    pub fn owned(
        width: u32,
        height: u32,
        resolution: f32,
        origin: [f32; 2],
        channels: usize,
        semantic: Vec<f32>,
    ) -> Self {
        MapSnapshot {
            width,
            height,
            resolution,
            origin,
            channels,
            bounds: [0, 0, width, height],
            source: Source::Owned(semantic, Vec::new()),
            cache: Mutex::new(vec![None; channels]),
            reach: Mutex::new(None),
        }
    }

    /// An owned snapshot with an obstacle channel (`height × width`, ≥ 0.5 is an
    /// obstacle).
    pub fn with_obstacle(mut self, obstacle: Vec<f32>) -> Self {
        if let Source::Owned(_, o) = &mut self.source {
            *o = obstacle;
        }
        self
    }

    /// An owned snapshot whose written window is `bounds` (`[i0, j0, i1, j1)`).
    pub fn with_bounds(mut self, bounds: [u32; 4]) -> Self {
        self.bounds = bounds;
        self
    }

    fn with_data<R>(&self, f: impl FnOnce(&[f32]) -> R) -> Result<R, String> {
        self.with_both(|sem, _| f(sem))
    }

    /// Runs `f` on the semantic channels and the obstacle channel.
    fn with_both<R>(&self, f: impl FnOnce(&[f32], &[f32]) -> R) -> Result<R, String> {
        match &self.source {
            Source::Owned(v, o) => Ok(f(v, o)),
            Source::Lent(m) => {
                let guard = m.lock().unwrap_or_else(|e| e.into_inner());
                let (sem, obs) = guard.ok_or("the map can only be read while decide() runs")?;
                // SAFETY: see `Lent`: the loan is live while it is Some under the lock.
                let (sem, obs) = unsafe {
                    (
                        std::slice::from_raw_parts(sem.ptr, sem.len),
                        std::slice::from_raw_parts(obs.ptr, obs.len),
                    )
                };
                Ok(f(sem, obs))
            }
        }
    }

    /// The geodesic distance field from `start` (a map cell) over the bounds plus
    /// [`REACH_MARGIN`] cells: obstacle ≥ 0.5 blocks, unknown cells are free (as for
    /// the planner). Marched once per snapshot and start, at the first call.
    pub fn reach(&self, start: [u32; 2]) -> Result<Arc<Reach>, String> {
        let mut cached = self.reach.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((s, r)) = cached.as_ref() {
            if *s == start {
                return Ok(r.clone());
            }
        }
        let (w, h) = (self.width as usize, self.height as usize);
        let (cols, rows) = self.ranges();
        // Nothing written yet: the start cell alone (`Reach::solve` grows the
        // window to hold the start anyway).
        let window = if cols.is_empty() {
            [
                start[0] as usize,
                start[1] as usize,
                start[0] as usize,
                start[1] as usize,
            ]
        } else {
            [
                (cols.start as usize).saturating_sub(REACH_MARGIN),
                (rows.start as usize).saturating_sub(REACH_MARGIN),
                (cols.end as usize + REACH_MARGIN).min(w),
                (rows.end as usize + REACH_MARGIN).min(h),
            ]
        };
        let cells = (window[2].max(start[0] as usize + 1) - window[0].min(start[0] as usize))
            * (window[3].max(start[1] as usize + 1) - window[1].min(start[1] as usize));
        let mut factor = 1;
        while cells.div_ceil(factor * factor) > REACH_MAX_BLOCKS {
            factor += 1;
        }
        let reach = self.with_both(|_, obs| {
            Reach::solve(
                &mut Fmm::new(),
                w,
                h,
                self.resolution,
                window,
                factor,
                start,
                |i, j| obstacle_at(obs, w, i, j),
            )
        })?;
        let reach = Arc::new(reach.map_err(|e| e.to_string())?);
        *cached = Some((start, reach.clone()));
        Ok(reach)
    }

    /// [`Reach::approach_distance`] of `goals` within `radius` cells, on this map's
    /// obstacles.
    fn approach_distance(
        &self,
        reach: &Reach,
        goals: &[[u32; 2]],
        radius: f32,
    ) -> Result<Option<f32>, String> {
        let w = self.width as usize;
        self.with_both(|_, obs| {
            reach.approach_distance(goals, radius, |i, j| obstacle_at(obs, w, i, j))
        })
    }

    /// The map cell of a point of the episode frame, if it is on the map.
    pub fn cell_of(&self, x: f64, y: f64) -> Option<[u32; 2]> {
        let i = ((x as f32 - self.origin[0]) / self.resolution).floor();
        let j = ((y as f32 - self.origin[1]) / self.resolution).floor();
        (i >= 0.0 && j >= 0.0 && i < self.width as f32 && j < self.height as f32)
            .then_some([i as u32, j as u32])
    }

    /// The bounds clipped to the map: column and row ranges.
    fn ranges(&self) -> (std::ops::Range<u32>, std::ops::Range<u32>) {
        let [i0, j0, i1, j1] = self.bounds;
        let (i1, j1) = (i1.min(self.width), j1.min(self.height));
        if i0 >= i1 || j0 >= j1 {
            return (0..0, 0..0);
        }
        (i0..i1, j0..j1)
    }

    fn in_bounds(&self, k: u32) -> bool {
        let (cols, rows) = self.ranges();
        cols.contains(&(k % self.width)) && rows.contains(&(k / self.width))
    }

    /// Channel `c` inside the bounds, sparsely: (row-major cell index, value > 0),
    /// ascending index.
    pub fn channel(&self, c: usize) -> Result<SparseChannel, String> {
        Ok(self.channel_and_background(c)?.0)
    }

    /// What channel `c` holds outside the bounds (`None` if they cover the map).
    pub fn background(&self, c: usize) -> Result<Option<f32>, String> {
        Ok(self.channel_and_background(c)?.1)
    }

    fn channel_and_background(&self, c: usize) -> Result<(SparseChannel, Option<f32>), String> {
        if c >= self.channels {
            return Err(format!(
                "channel {c} is not in the map ({} channels)",
                self.channels
            ));
        }
        if let Some(ch) = &self.cache.lock().unwrap_or_else(|e| e.into_inner())[c] {
            return Ok(ch.clone());
        }
        let n = self.width as usize * self.height as usize;
        let (cols, rows) = self.ranges();
        let w = self.width as usize;
        // A cell outside the bounds: a corner the window does not hold.
        let outside = [0usize, n.saturating_sub(1)]
            .into_iter()
            .find(|&k| n > 0 && !self.in_bounds(k as u32));
        let (sparse, bg) = self.with_data(|data| {
            let mut out = Vec::new();
            let Some(ch) = data.get(c * n..(c + 1) * n) else {
                return (out, None);
            };
            // Maps are mostly zero: skip zero blocks with a test the compiler
            // vectorises, and look at single cells only in blocks with something.
            for j in rows.clone() {
                let row0 = j as usize * w + cols.start as usize;
                let row = &ch[row0..j as usize * w + cols.end as usize];
                for (b, block) in row.chunks(64).enumerate() {
                    if block.iter().fold(0.0f32, |m, &v| m.max(v)) <= 0.0 {
                        continue;
                    }
                    for (o, &v) in block.iter().enumerate() {
                        if v > 0.0 {
                            out.push(((row0 + b * 64 + o) as u32, v));
                        }
                    }
                }
            }
            (out, outside.map(|k| ch[k]))
        })?;
        let entry = (Arc::new(sparse), bg);
        self.cache.lock().unwrap_or_else(|e| e.into_inner())[c] = Some(entry.clone());
        Ok(entry)
    }

    /// The cells of channel `c` at or above `threshold`, ascending index: the
    /// sparse cells inside the bounds, and every cell outside them when the
    /// background reaches the threshold.
    fn cells_at_least(&self, c: usize, threshold: f64) -> Result<Vec<(u32, f32)>, String> {
        let (ch, bg) = self.channel_and_background(c)?;
        let mut cells: Vec<(u32, f32)> = ch
            .iter()
            .copied()
            .filter(|e| e.1 as f64 >= threshold)
            .collect();
        if let Some(bg) = bg.filter(|&b| b > 0.0 && b as f64 >= threshold) {
            let n = self.width * self.height;
            cells.extend((0..n).filter(|&k| !self.in_bounds(k)).map(|k| (k, bg)));
            cells.sort_unstable_by_key(|e| e.0);
        }
        Ok(cells)
    }

    fn value(&self, c: usize, k: u32) -> Result<f32, String> {
        if !self.in_bounds(k) {
            return Ok(self.background(c)?.unwrap_or(0.0));
        }
        let ch = self.channel(c)?;
        Ok(ch
            .binary_search_by_key(&k, |e| e.0)
            .map_or(0.0, |i| ch[i].1))
    }
}

/// Whether cell `(i, j)` of a `w`-wide obstacle channel is an obstacle (≥ 0.5); an
/// empty or short channel has none.
fn obstacle_at(obs: &[f32], w: usize, i: u32, j: u32) -> bool {
    obs.get(j as usize * w + i as usize)
        .is_some_and(|&v| v >= 0.5)
}

/// One 8-connected region of a channel's cells at or above a threshold.
struct Region {
    /// Row-major cell indices, ascending.
    members: Vec<u32>,
    max: f32,
    mean: f32,
    /// Sum of the values.
    mass: f64,
    /// Centroid, episode frame.
    x: f64,
    y: f64,
}

impl Region {
    fn to_map(&self, width: u32) -> Map {
        let mut r = Map::new();
        r.insert(
            "cells".into(),
            Dynamic::from_array(
                self.members
                    .iter()
                    .map(|&k| cell_value([k % width, k / width]))
                    .collect(),
            ),
        );
        r.insert("size".into(), Dynamic::from_int(self.members.len() as i64));
        r.insert("max".into(), Dynamic::from_float(self.max as f64));
        r.insert("mean".into(), Dynamic::from_float(self.mean as f64));
        r.insert("mass".into(), Dynamic::from_float(self.mass));
        r.insert("x".into(), Dynamic::from_float(self.x));
        r.insert("y".into(), Dynamic::from_float(self.y));
        r
    }

    /// The members with a 4-neighbour outside the region (or on the map's edge):
    /// where a view of the region starts.
    fn boundary(&self, width: u32, height: u32) -> Vec<[u32; 2]> {
        let inside = |i: i64, j: i64| {
            i >= 0
                && j >= 0
                && i < width as i64
                && j < height as i64
                && self
                    .members
                    .binary_search(&((j * width as i64 + i) as u32))
                    .is_ok()
        };
        self.members
            .iter()
            .map(|&k| ((k % width) as i64, (k / width) as i64))
            .filter(|&(i, j)| {
                !(inside(i - 1, j) && inside(i + 1, j) && inside(i, j - 1) && inside(i, j + 1))
            })
            .map(|(i, j)| [i as u32, j as u32])
            .collect()
    }
}

/// The data behind `state` (shared, so cloning the rhai value is cheap).
#[derive(Debug, Clone)]
pub struct DecisionState {
    pub goal: String,
    pub goal_class: i64,
    pub step: i64,
    pub pose: [f64; 3],
    pub reason: String,
    pub current: String,
    /// Explored cells / all map cells: depends on the map's size (a 1632² map
    /// makes it 11× smaller than a 480² one); prefer `explored_m2`.
    pub explored_fraction: f64,
    /// Explored area, square metres (explored cells × cell area).
    pub explored_m2: f64,
    /// (centroid x, centroid y, size, distance) of each proposed frontier.
    pub frontiers: Vec<([f32; 2], u32, f32)>,
    /// (class, confidence, pixels, step).
    pub detections: Vec<(u16, f32, u32, u32)>,
    pub class_names: Arc<Vec<String>>,
    pub map: Arc<MapSnapshot>,
    pub params: Map,
    /// The episode's script memory ([`Memory::default`] for a fresh episode).
    pub memory: Memory,
    /// The camera's horizontal field of view, degrees.
    pub hfov_deg: f64,
}

/// Most keys a policy's memory holds.
pub const MEMORY_KEYS: usize = 64;

/// What a goal policy remembers between `decide` calls of one episode.
#[derive(Debug, Clone, Default)]
pub struct Memory(Arc<Mutex<Map>>);

impl Memory {
    fn remember(&self, key: &str, value: Dynamic) -> Result<(), Box<rhai::EvalAltResult>> {
        let mut m = self.0.lock().unwrap_or_else(|e| e.into_inner());
        if !m.contains_key(key) && m.len() >= MEMORY_KEYS {
            return Err(format!(
                "remember(\"{key}\"): the memory already holds {MEMORY_KEYS} keys, the most it takes"
            )
            .into());
        }
        m.insert(key.into(), value);
        Ok(())
    }

    fn snapshot(&self) -> Map {
        self.0.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }

    fn recall(&self, key: &str) -> Dynamic {
        let m = self.0.lock().unwrap_or_else(|e| e.into_inner());
        m.get(key).cloned().unwrap_or(Dynamic::UNIT)
    }
}

#[derive(Debug, Clone)]
struct State(Arc<DecisionState>);

impl State {
    fn class(&self, name: &str) -> Result<usize, Box<rhai::EvalAltResult>> {
        self.0
            .class_names
            .iter()
            .position(|c| c == name)
            .filter(|&c| c < self.0.map.channels)
            .ok_or_else(|| {
                format!(
                    "unknown class `{name}` (or not in the map); known classes: {}",
                    self.0.class_names.join(", ")
                )
                .into()
            })
    }

    fn cells_of(&mut self, class: &str, threshold: f64) -> Result<Array, Box<rhai::EvalAltResult>> {
        let c = self.class(class)?;
        let w = self.0.map.width;
        Ok(self
            .0
            .map
            .cells_at_least(c, threshold)?
            .iter()
            .map(|&(k, _)| cell_value([k % w, k / w]))
            .collect())
    }

    /// 8-connected regions of cells at or above `threshold`, most probable first.
    fn regions_of(
        &mut self,
        class: &str,
        threshold: f64,
    ) -> Result<Array, Box<rhai::EvalAltResult>> {
        let c = self.class(class)?;
        let m = &self.0.map;
        let cells = m.cells_at_least(c, threshold)?;
        let mut regions = regions(m, &cells);
        regions.sort_by(|a, b| b.max.total_cmp(&a.max));
        Ok(regions
            .iter()
            .map(|r| Dynamic::from_map(r.to_map(m.width)))
            .collect())
    }

    /// The regions of `regions_of` inside the bounds with at least `min_size`
    /// cells, each with `distance`: the geodesic path length (metres) from the
    /// agent to the nearest free cell within `radius` metres of the region with a
    /// line of sight to it (or, failing that, any free cell within the radius), or
    /// `()` if none is reachable. Nearest first, unreachable ones last.
    fn belief_regions(
        &mut self,
        class: &str,
        threshold: f64,
        radius: f64,
        min_size: i64,
    ) -> Result<Array, Box<rhai::EvalAltResult>> {
        let c = self.class(class)?;
        if !(radius.is_finite() && radius >= 0.0) {
            return Err(
                format!("belief_regions: the radius must be metres >= 0, got {radius}").into(),
            );
        }
        let m = &self.0.map;
        let cells: Vec<(u32, f32)> = m
            .channel(c)?
            .iter()
            .copied()
            .filter(|e| e.1 as f64 >= threshold)
            .collect();
        let regions: Vec<Region> = regions(m, &cells)
            .into_iter()
            .filter(|r| r.members.len() as i64 >= min_size)
            .collect();
        let mut out: Vec<(f32, Map)> = Vec::with_capacity(regions.len());
        if !regions.is_empty() {
            let start = m
                .cell_of(self.0.pose[0], self.0.pose[1])
                .ok_or("belief_regions: the agent is off the map")?;
            let reach = m.reach(start)?;
            let r_cells = radius as f32 / m.resolution;
            for r in &regions {
                let goals = r.boundary(m.width, m.height);
                let d = m.approach_distance(&reach, &goals, r_cells)?;
                let mut map = r.to_map(m.width);
                map.insert(
                    "distance".into(),
                    d.map_or(Dynamic::UNIT, |d| Dynamic::from_float(d as f64)),
                );
                out.push((d.unwrap_or(f32::INFINITY), map));
            }
        }
        out.sort_by(|a, b| a.0.total_cmp(&b.0));
        Ok(out.into_iter().map(|(_, r)| Dynamic::from_map(r)).collect())
    }

    /// The geodesic path length (metres) from the agent to within `radius` metres
    /// of `cells` (the meaning of `belief_regions`' `distance`), or `()`.
    fn distance_to(
        &mut self,
        cells: Array,
        radius: f64,
    ) -> Result<Dynamic, Box<rhai::EvalAltResult>> {
        let goals = match go_to(cells, false)? {
            Decision::GoTo { cells, .. } => cells,
            _ => unreachable!("go_to returns GoTo"),
        };
        if !(radius.is_finite() && radius >= 0.0) {
            return Err(
                format!("distance_to: the radius must be metres >= 0, got {radius}").into(),
            );
        }
        let m = &self.0.map;
        let start = m
            .cell_of(self.0.pose[0], self.0.pose[1])
            .ok_or("distance_to: the agent is off the map")?;
        let reach = m.reach(start)?;
        let d = m.approach_distance(&reach, &goals, radius as f32 / m.resolution)?;
        Ok(d.map_or(Dynamic::UNIT, |d| Dynamic::from_float(d as f64)))
    }

    fn prob_at(&mut self, class: &str, x: f64, y: f64) -> Result<f64, Box<rhai::EvalAltResult>> {
        let c = self.class(class)?;
        let m = &self.0.map;
        let i = ((x as f32 - m.origin[0]) / m.resolution).floor();
        let j = ((y as f32 - m.origin[1]) / m.resolution).floor();
        if i < 0.0 || j < 0.0 || i >= m.width as f32 || j >= m.height as f32 {
            return Ok(0.0);
        }
        Ok(m.value(c, j as u32 * m.width + i as u32)? as f64)
    }

    fn max_prob(&mut self, class: &str) -> Result<f64, Box<rhai::EvalAltResult>> {
        let c = self.class(class)?;
        let m = &self.0.map;
        let bg = m.background(c)?.unwrap_or(0.0);
        Ok(m.channel(c)?
            .iter()
            .map(|e| e.1)
            .fold(bg.max(0.0), f32::max) as f64)
    }
}

/// 8-connected regions of `cells` (ascending index, with their values).
fn regions(m: &MapSnapshot, cells: &[(u32, f32)]) -> Vec<Region> {
    let (w, h) = (m.width as i64, m.height as i64);
    // Membership by binary search in the sorted cells; `seen` by position.
    let find = |k: u32| cells.binary_search_by_key(&k, |e| e.0).ok();
    let mut seen = vec![false; cells.len()];
    let mut regions = Vec::new();
    for s0 in 0..cells.len() {
        if seen[s0] {
            continue;
        }
        seen[s0] = true;
        let mut stack = vec![s0];
        let mut members = Vec::new();
        let mut vals = Vec::new();
        while let Some(p) = stack.pop() {
            let k = cells[p].0;
            members.push(k);
            vals.push(cells[p].1);
            let (i, j) = ((k as i64) % w, (k as i64) / w);
            for dj in -1..=1 {
                for di in -1..=1 {
                    let (ni, nj) = (i + di, j + dj);
                    if ni < 0 || nj < 0 || ni >= w || nj >= h || (di == 0 && dj == 0) {
                        continue;
                    }
                    if let Some(q) = find((nj * w + ni) as u32) {
                        if !seen[q] {
                            seen[q] = true;
                            stack.push(q);
                        }
                    }
                }
            }
        }
        members.sort_unstable();
        let max = vals.iter().copied().fold(0.0f32, f32::max);
        let mass: f64 = vals.iter().map(|&v| v as f64).sum();
        // In f32, as regions_of always had it.
        let mean = vals.iter().sum::<f32>() / vals.len() as f32;
        let (mut sx, mut sy) = (0.0f64, 0.0f64);
        for &k in &members {
            sx += (k % m.width) as f64;
            sy += (k / m.width) as f64;
        }
        let n = members.len() as f64;
        regions.push(Region {
            members,
            max,
            mean,
            mass,
            x: m.origin[0] as f64 + (sx / n + 0.5) * m.resolution as f64,
            y: m.origin[1] as f64 + (sy / n + 0.5) * m.resolution as f64,
        });
    }
    regions
}

fn cell_value(c: [u32; 2]) -> Dynamic {
    Dynamic::from_array(vec![
        Dynamic::from_int(c[0] as i64),
        Dynamic::from_int(c[1] as i64),
    ])
}

fn frontier_maps(s: &DecisionState) -> Array {
    s.frontiers
        .iter()
        .enumerate()
        .map(|(i, (c, size, dist))| {
            let mut m = Map::new();
            m.insert("index".into(), Dynamic::from_int(i as i64));
            m.insert("x".into(), Dynamic::from_float(c[0] as f64));
            m.insert("y".into(), Dynamic::from_float(c[1] as f64));
            m.insert("size".into(), Dynamic::from_int(*size as i64));
            m.insert("distance".into(), Dynamic::from_float(*dist as f64));
            Dynamic::from_map(m)
        })
        .collect()
}

fn detection_maps(s: &DecisionState) -> Array {
    s.detections
        .iter()
        .map(|&(class, conf, pixels, step)| {
            let mut m = Map::new();
            let name = s
                .class_names
                .get(class as usize)
                .cloned()
                .unwrap_or_default();
            m.insert("class".into(), Dynamic::from(name));
            m.insert("confidence".into(), Dynamic::from_float(conf as f64));
            m.insert("pixels".into(), Dynamic::from_int(pixels as i64));
            m.insert("step".into(), Dynamic::from_int(step as i64));
            Dynamic::from_map(m)
        })
        .collect()
}

/// Parses one goal cell: `[i, j]` or `#{i, j}`.
fn parse_cell(d: &Dynamic) -> Option<[u32; 2]> {
    if let Some(a) = d.read_lock::<Array>() {
        if a.len() == 2 {
            let i = a[0].as_int().ok()?;
            let j = a[1].as_int().ok()?;
            return (i >= 0 && j >= 0 && i <= u32::MAX as i64 && j <= u32::MAX as i64)
                .then_some([i as u32, j as u32]);
        }
        return None;
    }
    None
}

/// Default approach radius of `go_to` goals, metres (the planner's former
/// `goal_radius`).
pub const DEFAULT_APPROACH_RADIUS: f32 = 1.0;

/// Largest approach radius, metres: beyond it an object is hardly "in view".
pub const MAX_APPROACH_RADIUS: f32 = 3.0;

/// Checks an approach radius: a number of metres in (0, [`MAX_APPROACH_RADIUS`]].
pub fn check_approach_radius(r: f64) -> Result<f32, String> {
    if r.is_finite() && r > 0.0 && r <= MAX_APPROACH_RADIUS as f64 {
        Ok(r as f32)
    } else {
        Err(format!(
            "must be a number of metres in (0, {MAX_APPROACH_RADIUS}], got {r}"
        ))
    }
}

fn go_to_radius(
    cells: Array,
    stop: bool,
    radius: f64,
) -> Result<Decision, Box<rhai::EvalAltResult>> {
    let r = check_approach_radius(radius).map_err(|e| format!("go_to: the radius {e}"))?;
    match go_to(cells, stop)? {
        Decision::GoTo { cells, stop, .. } => Ok(Decision::GoTo {
            cells,
            stop,
            radius: Some(r),
        }),
        d => Ok(d),
    }
}

fn go_to(cells: Array, stop: bool) -> Result<Decision, Box<rhai::EvalAltResult>> {
    let mut out = Vec::new();
    for d in &cells {
        if let Some(c) = parse_cell(d) {
            out.push(c);
        } else if let Some(m) = d.read_lock::<Map>() {
            // A region from regions_of: take its cells.
            let inner = m
                .get("cells")
                .and_then(|c| c.read_lock::<Array>().map(|a| a.clone()));
            match inner {
                Some(a) => {
                    for c in &a {
                        out.push(
                            parse_cell(c).ok_or("go_to: a region's cells must be [i, j] pairs")?,
                        );
                    }
                }
                None => return Err("go_to: a map argument must be a region with `cells`".into()),
            }
        } else {
            return Err(format!(
                "go_to: cells must be [i, j] pairs or regions, got a {}",
                d.type_name()
            )
            .into());
        }
    }
    if out.is_empty() {
        return Err("go_to: no cells given".into());
    }
    Ok(Decision::GoTo {
        cells: out,
        stop,
        radius: None,
    })
}

fn look_at(x: f64, y: f64) -> Result<Decision, Box<rhai::EvalAltResult>> {
    if !(x.is_finite() && y.is_finite()) {
        return Err(format!("look_at: the point must be finite, got ({x}, {y})").into());
    }
    Ok(Decision::LookAt {
        x: x as f32,
        y: y as f32,
    })
}

fn explore(f: Map) -> Result<Decision, Box<rhai::EvalAltResult>> {
    let idx = f
        .get("index")
        .and_then(|v| v.as_int().ok())
        .ok_or("explore: the argument must be one of state.frontiers")?;
    if idx < 0 {
        return Err("explore: bad frontier index".into());
    }
    Ok(Decision::Explore {
        frontier: idx as usize,
    })
}

/// Registers `State`, its getters and queries, and the decision constructors.
pub fn register(engine: &mut Engine) {
    engine
        .register_type_with_name::<State>("State")
        .register_type_with_name::<Decision>("Decision")
        .register_get("goal", |s: &mut State| s.0.goal.clone())
        .register_get("goal_class", |s: &mut State| s.0.goal_class)
        .register_get("step", |s: &mut State| s.0.step)
        .register_get("x", |s: &mut State| s.0.pose[0])
        .register_get("y", |s: &mut State| s.0.pose[1])
        .register_get("yaw", |s: &mut State| s.0.pose[2])
        .register_get("reason", |s: &mut State| s.0.reason.clone())
        .register_get("current", |s: &mut State| s.0.current.clone())
        .register_get("explored_fraction", |s: &mut State| s.0.explored_fraction)
        .register_get("explored_m2", |s: &mut State| s.0.explored_m2)
        .register_get("frontiers", |s: &mut State| frontier_maps(&s.0))
        .register_get("detections", |s: &mut State| detection_maps(&s.0))
        .register_get("params", |s: &mut State| s.0.params.clone())
        .register_get("hfov", |s: &mut State| s.0.hfov_deg)
        .register_fn("cells_of", State::cells_of)
        .register_fn("regions_of", State::regions_of)
        .register_fn("belief_regions", State::belief_regions)
        .register_fn(
            "belief_regions",
            |s: &mut State, class: &str, threshold: f64, radius: f64| {
                s.belief_regions(class, threshold, radius, 1)
            },
        )
        .register_fn("distance_to", State::distance_to)
        .register_fn("prob_at", State::prob_at)
        .register_fn("max_prob", State::max_prob)
        .register_fn("remember", |s: &mut State, k: &str, v: Dynamic| {
            s.0.memory.remember(k, v)
        })
        .register_fn("recall", |s: &mut State, k: &str| s.0.memory.recall(k))
        .register_fn("go_to", go_to)
        .register_fn("go_to", |cells: Array| go_to(cells, true))
        .register_fn("go_to", go_to_radius)
        .register_fn("go_to", |cells: Array, stop: bool, radius: i64| {
            go_to_radius(cells, stop, radius as f64)
        })
        .register_fn("explore", explore)
        .register_fn("stop", || Decision::Stop)
        .register_fn("look_around", || Decision::LookAround)
        .register_fn("look_at", look_at)
        .register_fn("look_at", |x: i64, y: f64| look_at(x as f64, y))
        .register_fn("look_at", |x: f64, y: i64| look_at(x, y as f64))
        .register_fn("look_at", |x: i64, y: i64| look_at(x as f64, y as f64));
}

/// A compiled goal policy.
pub struct GoalPolicy {
    pub path: PathBuf,
    engine: Engine,
    ast: AST,
    limits: Limits,
    /// The script's function definitions, to place errors rhai gives no position.
    functions: Vec<FnSpan>,
}

impl std::fmt::Debug for GoalPolicy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "GoalPolicy({})", self.path.display())
    }
}

impl GoalPolicy {
    pub fn load(path: &Path) -> Result<Self, ScriptError> {
        let text = std::fs::read_to_string(path).map_err(|e| ScriptError {
            script: path.to_path_buf(),
            line: 0,
            column: 0,
            message: format!("cannot read the script: {e}"),
        })?;
        Self::compile(path, &text)
    }

    pub fn compile(path: &Path, text: &str) -> Result<Self, ScriptError> {
        Self::compile_with(path, text, Limits::default())
    }

    pub fn compile_with(path: &Path, text: &str, limits: Limits) -> Result<Self, ScriptError> {
        let mut engine = sandbox::engine(limits);
        register(&mut engine);
        let ast = engine
            .compile(text)
            .map_err(|e| ScriptError::parse(path, &e, &limits).or_at_end(text, true))?;
        if !ast
            .iter_functions()
            .any(|f| f.name == "decide" && f.params.len() == 1)
        {
            return Err(ScriptError {
                script: path.to_path_buf(),
                line: 0,
                column: 0,
                message: "a goal policy must define `fn decide(state)`".into(),
            });
        }
        Ok(GoalPolicy {
            path: path.to_path_buf(),
            engine,
            ast,
            limits,
            functions: function_spans(text),
        })
    }

    /// Calls `decide(state)`.
    pub fn decide(&self, state: DecisionState) -> Result<Decision, ScriptError> {
        // What the memory held before the call, for a traced re-run (sandbox doc):
        // the call may have changed it before it failed.
        let memory_before = state.memory.snapshot();
        let state = Arc::new(state);
        let out: Dynamic = self
            .engine
            .call_fn(
                &mut Scope::new(),
                &self.ast,
                "decide",
                (State(state.clone()),),
            )
            .map_err(|e| {
                let last = if sandbox::is_limit(&e) {
                    let mut tracing = sandbox::tracing_engine(self.limits);
                    register(&mut tracing);
                    let again = DecisionState {
                        memory: Memory(Arc::new(Mutex::new(memory_before))),
                        ..(*state).clone()
                    };
                    sandbox::last_position(|| {
                        tracing.call_fn::<Dynamic>(
                            &mut Scope::new(),
                            &self.ast,
                            "decide",
                            (State(Arc::new(again)),),
                        )
                    })
                } else {
                    rhai::Position::NONE
                };
                ScriptError::eval(&self.path, &e, last, &self.limits, &self.functions)
            })?;
        let type_name = out.type_name().to_string();
        // The value is checked after the call has returned, so rhai has no position
        // for it; the definition of `decide` is where to look.
        let at = self
            .functions
            .iter()
            .find(|f| f.name == "decide")
            .map_or((0, 0), |f| f.start);
        out.try_cast::<Decision>().ok_or_else(|| {
            ScriptError::at(
                &self.path,
                at,
                format!("decide returned a {type_name}; it must return go_to(cells, stop), explore(frontier), look_at(x, y), look_around() or stop()"),
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state() -> DecisionState {
        let names: Vec<String> = ["chair", "mug"].iter().map(|s| s.to_string()).collect();
        // 10×10 map; mug channel: a 2-cell region (0.9, 0.8) and a 1-cell one (0.4).
        let mut sem = vec![0f32; 2 * 100];
        sem[100 + 5 * 10 + 5] = 0.9;
        sem[100 + 5 * 10 + 6] = 0.8;
        sem[100 + 10 + 1] = 0.4;
        DecisionState {
            goal: "mug".into(),
            goal_class: 1,
            step: 25,
            pose: [0.0, 0.0, 0.0],
            reason: "periodic".into(),
            current: "explore".into(),
            explored_fraction: 0.3,
            explored_m2: 7.5,
            frontiers: vec![([1.0, 2.0], 12, 3.5), ([-1.0, 0.5], 40, 5.0)],
            detections: vec![],
            class_names: Arc::new(names),
            map: Arc::new(MapSnapshot::owned(10, 10, 0.5, [-2.5, -2.5], 2, sem)),
            params: Map::new(),
            memory: Memory::default(),
            hfov_deg: 79.0,
        }
    }

    fn run(src: &str) -> Result<Decision, ScriptError> {
        GoalPolicy::compile(Path::new("t.rhai"), src)?.decide(state())
    }

    #[test]
    fn queries_and_decisions() {
        let d = run("fn decide(s) { let r = s.regions_of(s.goal, 0.5); go_to(r[0].cells, true) }")
            .unwrap();
        assert_eq!(
            d,
            Decision::GoTo {
                cells: vec![[5, 5], [6, 5]],
                stop: true,
                radius: None
            }
        );
        // A region's mass is the sum of its values.
        let d = run(
            "fn decide(s) { let r = s.regions_of(s.goal, 0.3); look_at(r[0].mass, r[1].mass) }",
        )
        .unwrap();
        let Decision::LookAt { x, y } = d else {
            panic!("{d:?}")
        };
        assert!((x - 1.7).abs() < 1e-6 && (y - 0.4).abs() < 1e-6, "{x} {y}");
        assert_eq!(
            run("fn decide(s) { look_at(1, 2.5) }").unwrap(),
            Decision::LookAt { x: 1.0, y: 2.5 }
        );
        let e = run("fn decide(s) { look_at(1.0 / 0.0, 0.0) }").unwrap_err();
        assert!(
            e.message.contains("look_at: the point must be finite"),
            "{e}"
        );
        let d = run("fn decide(s) { explore(s.frontiers[1]) }").unwrap();
        assert_eq!(d, Decision::Explore { frontier: 1 });
        let d = run("fn decide(s) { if s.prob_at(\"mug\", 0.3, 0.3) > 0.85 { stop() } else { go_to([[0, 0]], false) } }").unwrap();
        assert_eq!(d, Decision::Stop);
        let d = run("fn decide(s) { let c = s.cells_of(\"mug\", 0.3); go_to(c, false) }").unwrap();
        assert_eq!(
            d,
            Decision::GoTo {
                cells: vec![[1, 1], [5, 5], [6, 5]],
                stop: false,
                radius: None
            }
        );
        // The approach radius for one goal, checked.
        let d = run("fn decide(s) { go_to([[1, 2]], false, 1.5) }").unwrap();
        assert_eq!(
            d,
            Decision::GoTo {
                cells: vec![[1, 2]],
                stop: false,
                radius: Some(1.5)
            }
        );
        let d = run("fn decide(s) { go_to([[1, 2]], true, 2) }").unwrap();
        assert!(matches!(d, Decision::GoTo { radius: Some(r), .. } if r == 2.0));
        for bad in ["0.0", "-1.0", "3.5"] {
            let e = run(&format!("fn decide(s) {{ go_to([[1, 2]], false, {bad}) }}"))
                .unwrap_err()
                .to_string();
            assert!(e.contains("go_to: the radius must be"), "{e}");
        }
    }

    #[test]
    fn memory_persists_across_calls_of_one_episode_only() {
        let p = GoalPolicy::compile(
            Path::new("m.rhai"),
            "fn decide(s) { let n = s.recall(\"n\"); if n == () { n = 0; } s.remember(\"n\", n + 1); if n >= 2 { stop() } else { look_around() } }",
        )
        .unwrap();
        let mem = Memory::default();
        let call = |m: &Memory| {
            let mut st = state();
            st.memory = m.clone();
            p.decide(st).unwrap()
        };
        assert_eq!(call(&mem), Decision::LookAround);
        assert_eq!(call(&mem), Decision::LookAround);
        assert_eq!(call(&mem), Decision::Stop);
        // A new episode starts with an empty memory.
        assert_eq!(call(&Memory::default()), Decision::LookAround);
        let e =
            run("fn decide(s) { for i in 0..100 { s.remember(`k${i}`, i); } stop() }").unwrap_err();
        assert!(e.message.contains("64 keys"), "{e}");
    }

    #[test]
    fn errors_name_script_line_and_column() {
        let e =
            GoalPolicy::compile(Path::new("p.rhai"), "fn decide(s) {\n  let x = ;\n}").unwrap_err();
        assert_eq!((e.line, e.script.to_str().unwrap()), (2, "p.rhai"));
        let e = GoalPolicy::compile(Path::new("p.rhai"), "fn choose(s) { stop() }").unwrap_err();
        assert!(e.message.contains("fn decide(state)"), "{e}");
        let e =
            run("fn decide(s) {\n  let r = s.regions_of(\"cup\", 0.5);\n  stop()\n}").unwrap_err();
        assert_eq!(e.line, 2, "{e}");
        assert!(
            e.message.contains("unknown class `cup`") && e.message.contains("mug"),
            "{e}"
        );
        let e = run("fn decide(s) { 42 }").unwrap_err();
        assert!(e.message.contains("returned a i64"), "{e}");
    }

    #[test]
    fn sandbox_stops_loops_eval_and_imports() {
        // Small limits keep this test fast in debug builds; the mechanism is the same.
        let limits = Limits {
            max_operations: 50_000,
            max_array_size: 1_000,
            ..Limits::default()
        };
        let run =
            |src: &str| GoalPolicy::compile_with(Path::new("t.rhai"), src, limits)?.decide(state());
        let e = run("fn decide(s) {\n  loop { }\n}").unwrap_err();
        assert!(e.message.contains("too many operations"), "{e}");
        assert!(e.to_string().starts_with("t.rhai:"), "{e}");
        let e = run("fn decide(s) { eval(\"stop()\") }").unwrap_err();
        assert!(e.to_string().contains("eval"), "{e}");
        assert!(run("import \"x\" as y;\nfn decide(s) { stop() }").is_err());
        let e = run("fn f(n) { f(n + 1) }\nfn decide(s) { f(0) }").unwrap_err();
        assert!(
            e.message.contains("recursed too deeply") || e.message.contains("call"),
            "{e}"
        );
        let e = run("fn decide(s) {\n  let a = [];\n  loop { a.push(1); }\n}").unwrap_err();
        assert!(
            e.message.contains("array size limit (1000 elements") && e.line == 3,
            "{e}"
        );
    }

    /// A lent map is readable during the call and gone after it.
    #[test]
    fn a_lent_map_is_readable_only_while_lent() {
        let sem = vec![0.0, 0.7, 0.0, 0.0];
        let kept = MapSnapshot::scoped(2, 2, 1.0, [0.0, 0.0], 1, [0, 0, 2, 2], &sem, &[], |m| {
            assert_eq!(m.channel(0).unwrap().as_slice(), &[(1, 0.7)]);
            assert_eq!(m.value(0, 1).unwrap(), 0.7);
            let fresh =
                MapSnapshot::scoped(2, 2, 1.0, [0.0, 0.0], 1, [0, 0, 2, 2], &sem, &[], |m| m);
            assert!(fresh.channel(0).is_err());
            m
        });
        // Cached channels stay readable; nothing else is.
        assert!(kept.channel(0).is_ok());
        assert!(kept.channel(1).is_err());
    }
}
