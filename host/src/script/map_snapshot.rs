//! The mapper's map as a goal script reads it: [`MapSnapshot`] (channels read
//! lazily and sparsely, lent for one `decide` call), its geodesic field
//! ([`MapSnapshot::reach`]) and the 8-connected regions of a channel.

use std::sync::{Arc, Mutex};

use nav_common::fmm::Fmm;
use nav_common::reach::Reach;
use rhai::{Dynamic, Map};

use super::cells::{pair, CellCount, Cells};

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
    /// Cells of one channel that read as 0 (row-major, ascending): where the
    /// verified stop rule looked for the goal and did not see it
    /// (`runtime::stop_rule`).
    masked: Option<Masked>,
}

/// A channel and the cells of it that read as 0.
#[derive(Debug, Clone)]
pub struct Masked {
    pub channel: usize,
    /// Row-major cell indices, ascending.
    pub cells: Arc<Vec<u32>>,
}

impl Masked {
    fn hides(&self, c: usize, k: u32) -> bool {
        c == self.channel && self.cells.binary_search(&k).is_ok()
    }
}

/// Most blocks the `belief_regions` distance field marches: a larger window is
/// marched on blocks of 2×2 (3×3, …) cells (`nav_common::reach`, coarsening), which
/// keeps a decision on a house-sized map within a few milliseconds.
pub const REACH_MAX_BLOCKS: usize = 50_000;

/// Cells of unknown space around the bounds that the distance field covers (a path
/// may round a wall through space nothing has been written to).
pub const REACH_MARGIN: usize = 24;

thread_local! {
    /// The fast-marching workspace of [`MapSnapshot::reach`], kept by each worker
    /// thread across decisions and episodes: a fresh one per decision allocated
    /// (and page-faulted in) the window's buffers every time. A solve's result does
    /// not depend on what the workspace solved before (`fmm` tests).
    static REACH_WORKSPACE: std::cell::RefCell<Fmm> = std::cell::RefCell::new(Fmm::new());
}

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
        masked: Option<Masked>,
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
            masked,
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
            masked: None,
        }
    }

    /// An owned snapshot whose channel `masked.channel` reads 0 at `masked.cells`.
    pub fn with_masked(mut self, masked: Masked) -> Self {
        self.masked = Some(masked);
        self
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
            REACH_WORKSPACE.with_borrow_mut(|fmm| {
                Reach::solve(fmm, w, h, self.resolution, window, factor, start, |i, j| {
                    obstacle_at(obs, w, i, j)
                })
            })
        })?;
        let reach = Arc::new(reach.map_err(|e| e.to_string())?);
        *cached = Some((start, reach.clone()));
        Ok(reach)
    }

    /// [`Reach::approach_distance`] of `goals` within `radius` cells, on this map's
    /// obstacles.
    pub(super) fn approach_distance(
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
        let masked = self.masked.as_ref().filter(|m| m.channel == c);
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
            if let Some(m) = masked {
                out.retain(|e| !m.hides(c, e.0));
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
    pub(super) fn cells_at_least(
        &self,
        c: usize,
        threshold: f64,
    ) -> Result<Vec<(u32, f32)>, String> {
        let (ch, bg) = self.channel_and_background(c)?;
        let mut cells: Vec<(u32, f32)> = ch
            .iter()
            .copied()
            .filter(|e| e.1 as f64 >= threshold)
            .collect();
        if let Some(bg) = bg.filter(|&b| b > 0.0 && b as f64 >= threshold) {
            let n = self.width * self.height;
            let hidden = |k: u32| self.masked.as_ref().is_some_and(|m| m.hides(c, k));
            cells.extend(
                (0..n)
                    .filter(|&k| !self.in_bounds(k) && !hidden(k))
                    .map(|k| (k, bg)),
            );
            cells.sort_unstable_by_key(|e| e.0);
        }
        Ok(cells)
    }

    pub(super) fn value(&self, c: usize, k: u32) -> Result<f32, String> {
        if self.masked.as_ref().is_some_and(|m| m.hides(c, k)) && c < self.channels {
            return Ok(0.0);
        }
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
pub(super) fn obstacle_at(obs: &[f32], w: usize, i: u32, j: u32) -> bool {
    obs.get(j as usize * w + i as usize)
        .is_some_and(|&v| v >= 0.5)
}

/// One 8-connected region of a channel's cells at or above a threshold.
pub(super) struct Region {
    /// Row-major cell indices, ascending.
    pub(super) members: Vec<u32>,
    /// See [`Region::boundary`].
    boundary: Vec<[u32; 2]>,
    pub(super) max: f32,
    pub(super) mean: f32,
    /// Sum of the values.
    pub(super) mass: f64,
    /// Centroid, episode frame.
    pub(super) x: f64,
    pub(super) y: f64,
}

impl Region {
    /// The region as a script's map; its cells count in `count` (see
    /// [`Cells::from_indices`]).
    pub(super) fn to_map(
        &self,
        width: u32,
        count: &Arc<CellCount>,
        max: usize,
    ) -> Result<Map, String> {
        let mut r = Map::new();
        r.insert(
            "cells".into(),
            Dynamic::from(Cells::from_indices(&self.members, width, count, max)?),
        );
        r.insert("size".into(), Dynamic::from_int(self.members.len() as i64));
        r.insert("max".into(), Dynamic::from_float(self.max as f64));
        r.insert("mean".into(), Dynamic::from_float(self.mean as f64));
        r.insert("mass".into(), Dynamic::from_float(self.mass));
        r.insert("x".into(), Dynamic::from_float(self.x));
        r.insert("y".into(), Dynamic::from_float(self.y));
        Ok(r)
    }

    /// The members with a 4-neighbour outside the region (or on the map's edge):
    /// where a view of the region starts. Ascending index.
    pub(super) fn boundary(&self) -> &[[u32; 2]] {
        &self.boundary
    }
}

/// Positions in a sorted cell list by cell, over the list's bounding box: what a
/// binary search per neighbour looked up (the flood fill asks 8 per cell, the
/// boundary 4), at one load each.
struct CellIndex {
    /// The box `[i0, j0, i1, j1)`, map cells.
    bbox: [u32; 4],
    /// Box-sized, row-major: the cell's position in the list, `u32::MAX` if absent.
    pos: Vec<u32>,
}

impl CellIndex {
    fn new(width: u32, cells: &[(u32, f32)]) -> CellIndex {
        let mut bbox = [u32::MAX, u32::MAX, 0, 0];
        for &(k, _) in cells {
            let (i, j) = (k % width, k / width);
            bbox = [
                bbox[0].min(i),
                bbox[1].min(j),
                bbox[2].max(i + 1),
                bbox[3].max(j + 1),
            ];
        }
        if cells.is_empty() {
            bbox = [0; 4];
        }
        let bw = (bbox[2] - bbox[0]) as usize;
        let mut pos = vec![u32::MAX; bw * (bbox[3] - bbox[1]) as usize];
        for (p, &(k, _)) in cells.iter().enumerate() {
            let (i, j) = (k % width, k / width);
            pos[(j - bbox[1]) as usize * bw + (i - bbox[0]) as usize] = p as u32;
        }
        CellIndex { bbox, pos }
    }

    /// The position of map cell `(i, j)` in the list (coordinates may be off the
    /// map: then none).
    #[inline]
    fn find(&self, i: i64, j: i64) -> Option<usize> {
        let [i0, j0, i1, j1] = self.bbox.map(i64::from);
        if i < i0 || j < j0 || i >= i1 || j >= j1 {
            return None;
        }
        let p = self.pos[((j - j0) * (i1 - i0) + (i - i0)) as usize];
        (p != u32::MAX).then_some(p as usize)
    }
}

/// 8-connected regions of `cells` (ascending index, with their values).
pub(super) fn regions(m: &MapSnapshot, cells: &[(u32, f32)]) -> Vec<Region> {
    let (w, h) = (m.width as i64, m.height as i64);
    let index = CellIndex::new(m.width, cells);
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
                    if let Some(q) = index.find(ni, nj) {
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
        // A 4-neighbour of a member that is in `cells` is in the same 8-connected
        // region: membership of the region is membership of the list.
        let inside =
            |i: i64, j: i64| i >= 0 && j >= 0 && i < w && j < h && index.find(i, j).is_some();
        let boundary = members
            .iter()
            .map(|&k| ((k % m.width) as i64, (k / m.width) as i64))
            .filter(|&(i, j)| {
                !(inside(i - 1, j) && inside(i + 1, j) && inside(i, j - 1) && inside(i, j + 1))
            })
            .map(|(i, j)| [i as u32, j as u32])
            .collect();
        regions.push(Region {
            members,
            boundary,
            max,
            mean,
            mass,
            x: m.origin[0] as f64 + (sx / n + 0.5) * m.resolution as f64,
            y: m.origin[1] as f64 + (sy / n + 0.5) * m.resolution as f64,
        });
    }
    regions
}

pub(super) fn cell_value(c: [u32; 2]) -> Dynamic {
    Dynamic::from_array(pair(c))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The regions and boundaries of a map with blobs that touch only at a corner,
    /// touch the map's edge, and surround a hole, against the definitions cell by cell
    /// (8-connected components by repeated merging; boundary: a 4-neighbour not in
    /// the region or off the map).
    #[test]
    fn regions_and_boundaries_are_the_definitions() {
        let rows = [
            "##....#...", //
            "##...###..",
            "....#.#.#.",
            "...#..###.",
            "#.........",
            "#....##..#",
        ];
        let (w, h) = (rows[0].len() as u32, rows.len() as u32);
        let mut data = vec![0.0f32; (w * h) as usize];
        for (j, r) in rows.iter().enumerate() {
            for (i, b) in r.bytes().enumerate() {
                if b == b'#' {
                    data[j * w as usize + i] = 0.25 + 0.01 * (i + j) as f32;
                }
            }
        }
        let m = MapSnapshot::owned(w, h, 0.05, [0.0, 0.0], 1, data.clone());
        let cells = m.cells_at_least(0, 0.1).expect("channel 0");
        let got = regions(&m, &cells);

        // Components by label merging until nothing changes.
        let n = (w * h) as usize;
        let on = |i: i64, j: i64| {
            i >= 0
                && j >= 0
                && i < w as i64
                && j < h as i64
                && data[(j * w as i64 + i) as usize] > 0.0
        };
        let mut label: Vec<usize> = (0..n).collect();
        loop {
            let mut changed = false;
            for k in 0..n {
                let (i, j) = ((k as u32 % w) as i64, (k as u32 / w) as i64);
                if !on(i, j) {
                    continue;
                }
                for (di, dj) in [
                    (-1, -1),
                    (0, -1),
                    (1, -1),
                    (-1, 0),
                    (1, 0),
                    (-1, 1),
                    (0, 1),
                    (1, 1),
                ] {
                    if on(i + di, j + dj) {
                        let q = ((j + dj) * w as i64 + i + di) as usize;
                        if label[q] < label[k] {
                            label[k] = label[q];
                            changed = true;
                        }
                    }
                }
            }
            if !changed {
                break;
            }
        }
        let mut want: Vec<Vec<u32>> = Vec::new();
        for k in 0..n {
            if data[k] > 0.0 && label[k] == k {
                want.push(
                    (0..n)
                        .filter(|&q| data[q] > 0.0 && label[q] == k)
                        .map(|q| q as u32)
                        .collect(),
                );
            }
        }
        let mut members: Vec<Vec<u32>> = got.iter().map(|r| r.members.clone()).collect();
        members.sort();
        want.sort();
        assert_eq!(members, want);
        assert_eq!(want.len(), 5, "{want:?}");
        for r in &got {
            let inside = |i: i64, j: i64| {
                i >= 0
                    && j >= 0
                    && i < w as i64
                    && j < h as i64
                    && r.members.contains(&((j * w as i64 + i) as u32))
            };
            let brute: Vec<[u32; 2]> = r
                .members
                .iter()
                .map(|&k| ((k % w) as i64, (k / w) as i64))
                .filter(|&(i, j)| {
                    !(inside(i - 1, j) && inside(i + 1, j) && inside(i, j - 1) && inside(i, j + 1))
                })
                .map(|(i, j)| [i as u32, j as u32])
                .collect();
            assert_eq!(r.boundary(), &brute[..]);
        }
        // The blob joined at corners around the hole at (7, 2): 11 cells, of which
        // only (6, 1) has all four 4-neighbours in it.
        let blob = got
            .iter()
            .find(|r| r.members.contains(&(w + 6)))
            .expect("blob");
        assert_eq!(blob.members.len(), 11);
        assert_eq!(blob.boundary().len(), 10);
        assert!(!blob.boundary().contains(&[6, 1]));
    }
}
