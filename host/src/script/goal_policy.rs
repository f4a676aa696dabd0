//! Goal policies: `scripts/goal_policies/*.rhai`.
//!
//! A goal policy defines `fn decide(state)`. The runner calls it every k steps
//! (default 25) and whenever the current goal is reached or found unreachable. It
//! returns one of
//!
//! * `go_to(cells, stop)` — approach any of `cells` (an array of `[i, j]` map cells,
//!   or of regions from `state.regions_of`, or a region's `cells`): arrive within the baseline's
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
//! "faced", "unverified": the verified stop rule refused the last STOP, see
//! `runtime::stop_rule`), `current` (the kind of the current goal: "none", "go_to", "explore",
//! "look_at"), `hfov` (the camera's horizontal field of view, degrees),
//! `explored_fraction` (of all map cells: it depends on the map size), `explored_m2`
//! (explored area, m²), `frontiers` (array of `#{index, x, y, size, distance}`, nearest
//! first), `detections` (recent detections `#{class, confidence, pixels, step}`),
//! `params` (the baseline's `goal_params` map), and the map queries
//! `cells_of(class, threshold)`, `regions_of(class, threshold)`,
//! `prob_at(class, x, y)`, `max_prob(class)`, and the geodesic ones below.
//!
//! A region (from `regions_of` or `belief_regions`) is `#{cells, size, max, mean,
//! mass, x, y}`: its cells (a read-only list of `[i, j]`, [`Cells`]), their count, the greatest and the mean value,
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
//! What the camera has seen: `seen_within(cells, range)` — the share (0 to 1) of
//! `cells` (as for `go_to`) whose surface the camera has seen from within `range`
//! metres at any step of the episode, between decisions too (see
//! [`super::close_view`]): a receptacle looked at from detection range is one the
//! detector has had its chance at. Keeping that record costs a projection of every
//! depth frame, so the runtime keeps it only for scripts whose text names
//! `seen_within`; a script that does can say per experiment whether it will ask,
//! with `fn uses_seen_within(params)` (called once per episode with the goal
//! params; [`GoalPolicy::uses_close_view`]).
//!
//! Memory across calls: `state.remember(key, value)` keeps a value for the rest of
//! the episode and `state.recall(key)` returns it (or `()` if never set) — e.g. the
//! places a policy has already searched. At most [`MEMORY_KEYS`] keys; each value is
//! bounded by the sandbox's size limits like any script value.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use rhai::{Array, Dynamic, Engine, Map, Scope, AST};

use super::cells::{self, cell_value_of, CellCount, Cells};
use super::close_view::CloseView;
use super::error::{function_spans, FnSpan, ScriptError};
use super::map_snapshot::{cell_value, regions, Region};
pub use super::map_snapshot::{MapSnapshot, REACH_MARGIN, REACH_MAX_BLOCKS};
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
    /// What the camera has seen from how close, on the map's cells; kept only for
    /// policies that name `seen_within` and ask for it with these params
    /// ([`GoalPolicy::uses_close_view`]).
    pub close_view: Option<Arc<CloseView>>,
}

/// Most keys a policy's memory holds.
pub const MEMORY_KEYS: usize = 64;

/// What a goal policy remembers between `decide` calls of one episode, and the
/// region cells its script holds ([`CellCount`]: remembered regions stay alive).
#[derive(Debug, Clone, Default)]
pub struct Memory {
    map: Arc<Mutex<Map>>,
    cells: Arc<CellCount>,
}

impl Memory {
    fn remember(&self, key: &str, value: Dynamic) -> Result<(), Box<rhai::EvalAltResult>> {
        let mut m = self.map.lock().unwrap_or_else(|e| e.into_inner());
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
        self.map.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }

    fn recall(&self, key: &str) -> Dynamic {
        let m = self.map.lock().unwrap_or_else(|e| e.into_inner());
        m.get(key).cloned().unwrap_or(Dynamic::UNIT)
    }
}

/// `state`: the decision's data, and the most region cells the script may hold
/// (the sandbox's array limit, [`Cells`]).
#[derive(Debug, Clone)]
pub(super) struct State(Arc<DecisionState>, usize);

/// `state` as a script sees it (for tests that call script functions directly).
#[cfg(test)]
pub(super) fn state_value(s: DecisionState) -> State {
    State(Arc::new(s), Limits::default().max_array_size)
}

impl State {
    /// A region as the script gets it; `what` names the query in errors.
    fn region_map(&self, r: &Region, what: &str) -> Result<Map, Box<rhai::EvalAltResult>> {
        r.to_map(self.0.map.width, &self.0.memory.cells, self.1)
            .map_err(|e| format!("{what}: {e}").into())
    }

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
        regions
            .iter()
            .map(|r| Ok(Dynamic::from_map(self.region_map(r, "regions_of")?)))
            .collect()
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
                let d = m.approach_distance(&reach, r.boundary(), r_cells)?;
                let mut map = self.region_map(r, "belief_regions")?;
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
        cells: Dynamic,
        radius: f64,
    ) -> Result<Dynamic, Box<rhai::EvalAltResult>> {
        let goals = parse_cells(&cells, "distance_to")?;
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

    /// The share of `cells` seen from within `range` metres ([`CloseView`]).
    fn seen_within(&mut self, cells: Dynamic, range: f64) -> Result<f64, Box<rhai::EvalAltResult>> {
        let cells = parse_cells(&cells, "seen_within")?;
        if !(range.is_finite() && range >= 0.0) {
            return Err(format!("seen_within: the range must be metres >= 0, got {range}").into());
        }
        match &self.0.close_view {
            Some(v) => Ok(v.seen_within(&cells, range as f32)),
            None => Err(
                "seen_within: the runtime kept no close view for this episode \
                         (it keeps one for scripts whose text names `seen_within`, unless \
                         their `uses_seen_within(params)` returns false for these params)"
                    .into(),
            ),
        }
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
    cells: Dynamic,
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

fn go_to(cells: Dynamic, stop: bool) -> Result<Decision, Box<rhai::EvalAltResult>> {
    Ok(Decision::GoTo {
        cells: parse_cells(&cells, "go_to")?,
        stop,
        radius: None,
    })
}

/// The cells a script names: a region's `cells` ([`Cells`]), or an array of
/// `[i, j]` pairs, regions and cell lists; at least one. Errors name the script
/// function `what`.
fn parse_cells(cells: &Dynamic, what: &str) -> Result<Vec<[u32; 2]>, Box<rhai::EvalAltResult>> {
    let mut out = Vec::new();
    if let Some(c) = cells.read_lock::<Cells>() {
        out.extend_from_slice(c.as_slice());
    } else if let Some(a) = cells.read_lock::<Array>() {
        for (k, d) in a.iter().enumerate() {
            push_cells(d, k, what, &mut out)?;
        }
    } else {
        return Err(format!(
            "{what}: cells must be an array of [i, j] pairs or regions, or a region's `cells`, got a {}",
            script_type(cells)
        )
        .into());
    }
    if out.is_empty() {
        return Err(format!("{what}: no cells given").into());
    }
    Ok(out)
}

/// Element `k` of a cell array: `[i, j]`, a region or a region's `cells`.
fn push_cells(
    d: &Dynamic,
    k: usize,
    what: &str,
    out: &mut Vec<[u32; 2]>,
) -> Result<(), Box<rhai::EvalAltResult>> {
    let bad_region = || {
        format!(
            "{what}: element {k} is a region whose cells are not [i, j] pairs (two integers >= 0)"
        )
    };
    if let Some(c) = cell_value_of(d) {
        out.push(c);
    } else if let Some(c) = d.read_lock::<Cells>() {
        out.extend_from_slice(c.as_slice());
    } else if let Some(m) = d.read_lock::<Map>() {
        // A region: take its cells (a `Cells`, or the pairs of a script's own map).
        let inner = m.get("cells").ok_or_else(|| {
            format!("{what}: element {k} is a map without `cells`; a map must be a region")
        })?;
        if let Some(c) = inner.read_lock::<Cells>() {
            out.extend_from_slice(c.as_slice());
        } else if let Some(a) = inner.read_lock::<Array>() {
            for c in a.iter() {
                out.push(cell_value_of(c).ok_or_else(bad_region)?);
            }
        } else {
            return Err(bad_region().into());
        }
    } else {
        return Err(format!(
            "{what}: element {k} must be [i, j] (two integers >= 0), a region or a region's `cells`, got {}",
            match d.read_lock::<Array>() {
                Some(a) => format!("an array of {} values", a.len()),
                None => format!("a {}", script_type(d)),
            }
        )
        .into());
    }
    Ok(())
}

/// The name a script knows a value's type by (rhai gives a custom type's Rust path).
fn script_type(d: &Dynamic) -> String {
    if d.is::<State>() {
        "State".into()
    } else if d.is::<Decision>() {
        "Decision".into()
    } else if d.is::<Cells>() {
        "Cells".into()
    } else {
        d.type_name().into()
    }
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
    cells::register(engine);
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
        .register_fn("seen_within", State::seen_within)
        .register_fn(
            "seen_within",
            |s: &mut State, cells: Dynamic, range: i64| s.seen_within(cells, range as f64),
        )
        .register_fn("prob_at", State::prob_at)
        .register_fn("max_prob", State::max_prob)
        .register_fn("remember", |s: &mut State, k: &str, v: Dynamic| {
            s.0.memory.remember(k, v)
        })
        .register_fn("recall", |s: &mut State, k: &str| s.0.memory.recall(k))
        .register_fn("go_to", go_to)
        .register_fn("go_to", |cells: Dynamic| go_to(cells, true))
        .register_fn("go_to", go_to_radius)
        .register_fn("go_to", |cells: Dynamic, stop: bool, radius: i64| {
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

/// The optional script function that says whether `seen_within` will be asked.
const USES_CLOSE_VIEW: &str = "uses_seen_within";

/// A compiled goal policy.
pub struct GoalPolicy {
    pub path: PathBuf,
    engine: Engine,
    ast: AST,
    limits: Limits,
    /// The script's function definitions, to place errors rhai gives no position.
    functions: Vec<FnSpan>,
    /// Whether the text names `seen_within` (see [`GoalPolicy::uses_close_view`]).
    close_view: bool,
    /// Whether it defines `fn uses_seen_within(params)`.
    close_view_fn: bool,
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
        let close_view_fn = ast
            .iter_functions()
            .any(|f| f.name == USES_CLOSE_VIEW && f.params.len() == 1);
        Ok(GoalPolicy {
            path: path.to_path_buf(),
            engine,
            ast,
            limits,
            functions: function_spans(text),
            close_view: text.contains("seen_within"),
            close_view_fn,
        })
    }

    /// Whether the runtime must keep a [`CloseView`] for this policy with these
    /// goal params: projecting every depth frame once more costs every step, so
    /// only scripts that can call `state.seen_within` pay for it. The text is
    /// searched as it is (comments and strings too): with modules off, a call can
    /// only come from these characters, so a false "yes" costs time and a "no" is
    /// always right. A script that names it may define `fn uses_seen_within(params)`
    /// to say whether these params will ever ask (belief_search.rhai does: only
    /// with `seen_range` > 0); it must return a bool. If it says no and `decide`
    /// asks anyway, the call fails with an error that says so.
    pub fn uses_close_view(&self, params: &Map) -> Result<bool, ScriptError> {
        if !self.close_view {
            return Ok(false);
        }
        if !self.close_view_fn {
            return Ok(true);
        }
        let out: Dynamic = self
            .engine
            .call_fn(
                &mut Scope::new(),
                &self.ast,
                USES_CLOSE_VIEW,
                (Dynamic::from_map(params.clone()),),
            )
            .map_err(|e| {
                ScriptError::eval(
                    &self.path,
                    &e,
                    rhai::Position::NONE,
                    &self.limits,
                    &self.functions,
                )
            })?;
        let type_name = script_type(&out);
        let at = self
            .functions
            .iter()
            .find(|f| f.name == USES_CLOSE_VIEW)
            .map_or((0, 0), |f| f.start);
        out.as_bool().map_err(|_| {
            ScriptError::at(
                &self.path,
                at,
                format!("{USES_CLOSE_VIEW} returned a {type_name}; it must return true or false"),
            )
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
                (State(state.clone(), self.limits.max_array_size),),
            )
            .map_err(|e| {
                let last = if sandbox::is_limit(&e) {
                    let mut tracing = sandbox::tracing_engine(self.limits);
                    register(&mut tracing);
                    let again = DecisionState {
                        memory: Memory {
                            map: Arc::new(Mutex::new(memory_before)),
                            cells: state.memory.cells.clone(),
                        },
                        ..(*state).clone()
                    };
                    sandbox::last_position(|| {
                        tracing.call_fn::<Dynamic>(
                            &mut Scope::new(),
                            &self.ast,
                            "decide",
                            (State(Arc::new(again), self.limits.max_array_size),),
                        )
                    })
                } else {
                    rhai::Position::NONE
                };
                ScriptError::eval(&self.path, &e, last, &self.limits, &self.functions)
            })?;
        let type_name = script_type(&out);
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
            close_view: Some(Arc::new(CloseView::new(10, 10, 0.5, [-2.5, -2.5]))),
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
        // A region, a region's cells and pairs mix in one array, in order; a copy
        // of a region keeps its cells.
        let d = run("fn decide(s) { let r = s.regions_of(s.goal, 0.3); let q = r[1]; go_to([q, r[0].cells, [0, 0]], false) }")
            .unwrap();
        assert_eq!(
            d,
            Decision::GoTo {
                cells: vec![[1, 1], [5, 5], [6, 5], [0, 0]],
                stop: false,
                radius: None
            }
        );
        for (call, says) in [
            ("go_to(5)", "go_to: cells must be an array of [i, j] pairs or regions, or a region's `cells`, got a i64"),
            ("go_to([[1, 2], 5], true)", "go_to: element 1 must be [i, j] (two integers >= 0), a region or a region's `cells`, got a i64"),
            ("go_to([[1, 2, 3]], true)", "go_to: element 0 must be [i, j] (two integers >= 0), a region or a region's `cells`, got an array of 3 values"),
            ("go_to([[-1, 2]], true)", "got an array of 2 values"),
            ("go_to([s], true)", "element 0 must be [i, j] (two integers >= 0), a region or a region's `cells`, got a State"),
            ("go_to([#{x: 1}], true)", "go_to: element 0 is a map without `cells`; a map must be a region"),
            ("go_to([[0, 0], #{cells: [[1]]}], true)", "go_to: element 1 is a region whose cells are not [i, j] pairs"),
            ("go_to([], true)", "go_to: no cells given"),
            ("s.distance_to(3, 1.0)", "distance_to: cells must be an array"),
            ("s.regions_of(s.goal, 0.5)[0].cells", "decide returned a Cells; it must return go_to"),
        ] {
            let e = run(&format!("fn decide(s) {{ {call} }}")).unwrap_err();
            assert!(e.message.contains(says), "{call}: {e}");
        }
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

    /// The region cells a script holds count against the array limit (rhai's own
    /// count does not look inside a `Cells`): lists kept in a variable and in the
    /// memory count, across calls; lists dropped do not.
    #[test]
    fn the_region_cells_a_script_holds_are_bounded() {
        // The fixture's mug regions at 0.3: 2 cells and 1 cell.
        let limits = Limits {
            max_array_size: 7,
            ..Limits::default()
        };
        let compile =
            |src: &str| GoalPolicy::compile_with(Path::new("c.rhai"), src, limits).unwrap();
        let ask = "let r = s.regions_of(s.goal, 0.3);";
        // Asked again and again, dropped each time: fine.
        let p = compile(&format!(
            "fn decide(s) {{ for i in 0..50 {{ {ask} }} stop() }}"
        ));
        assert_eq!(p.decide(state()).unwrap(), Decision::Stop);
        // Kept: two calls' regions hold 6 cells, and the third call's first region
        // (2 cells) would make 8.
        let p = compile(&format!(
            "fn decide(s) {{ let keep = []; for i in 0..3 {{ {ask} keep.push(r); }} stop() }}"
        ));
        let e = p.decide(state()).unwrap_err();
        assert!(
            e.message.contains("regions_of: the script would hold 8 region cells at once, more than the sandbox's limit of 7"),
            "{e}"
        );
        // Remembered: two calls keep 6, the third call's query fails.
        let p = compile(&format!(
            "fn decide(s) {{ {ask} let n = s.recall(\"n\"); if n == () {{ n = 0; }} s.remember(`r${{n}}`, r); s.remember(\"n\", n + 1); stop() }}"
        ));
        let mem = Memory::default();
        let call = |m: &Memory| {
            let mut st = state();
            st.memory = m.clone();
            p.decide(st)
        };
        assert!(call(&mem).is_ok() && call(&mem).is_ok());
        assert_eq!(mem.cells.held(), 6);
        let e = call(&mem).unwrap_err();
        assert!(e.message.contains("would hold 8 region cells"), "{e}");
        // Another episode's memory starts from nothing.
        assert!(call(&Memory::default()).is_ok());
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
        let kept = MapSnapshot::scoped(
            2,
            2,
            1.0,
            [0.0, 0.0],
            1,
            [0, 0, 2, 2],
            &sem,
            &[],
            None,
            |m| {
                assert_eq!(m.channel(0).unwrap().as_slice(), &[(1, 0.7)]);
                assert_eq!(m.value(0, 1).unwrap(), 0.7);
                let fresh = MapSnapshot::scoped(
                    2,
                    2,
                    1.0,
                    [0.0, 0.0],
                    1,
                    [0, 0, 2, 2],
                    &sem,
                    &[],
                    None,
                    |m| m,
                );
                assert!(fresh.channel(0).is_err());
                m
            },
        );
        // Cached channels stay readable; nothing else is.
        assert!(kept.channel(0).is_ok());
        assert!(kept.channel(1).is_err());
    }
}
