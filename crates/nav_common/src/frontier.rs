//! Frontier extraction (Yamauchi 1997, "A frontier-based approach for autonomous
//! exploration"): frontier cells are known-free cells next to unknown ones; they are
//! grouped into 8-connected regions, and regions smaller than a threshold dropped.
//!
//! * [`FrontierExtractor`] finds them afresh on a map (a pass over every cell);
//! * [`FrontierSet`] keeps the frontier cells of a map that changes a little per
//!   call (a mapper's frame touches a wedge of it) up to date from the cells that
//!   changed, and groups only them: what a policy proposing every few steps on a
//!   house-sized map needs. Its regions are the extractor's on the same map.

use std::collections::BTreeSet;

use crate::morph::union_window;

/// One frontier region.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontierRegion {
    /// Cell indices (row-major) of the region.
    pub cells: Vec<u32>,
    /// Mean cell coordinates (i, j).
    pub centroid: [f32; 2],
    /// The region's cell with the smallest distance (if a distance field was given),
    /// else the cell nearest the centroid.
    pub target: u32,
    /// Distance of `target` in the given field (`f32::INFINITY` if none was given or
    /// the region is unreachable).
    pub distance: f32,
}

/// Reusable scratch space, so that extraction allocates nothing per call on a map
/// of fixed size once warmed up (apart from the returned regions).
#[derive(Debug, Default, Clone)]
pub struct FrontierExtractor {
    mask: Vec<bool>,
    seen: Vec<bool>,
    stack: Vec<u32>,
}

impl FrontierExtractor {
    /// Frontier regions of a map. A cell is *known free* when `explored ≥ 0.5` and
    /// `obstacle < 0.5`, *unknown* when `explored < 0.5`. `distance` (same shape), if
    /// given, picks each region's target and distance.
    pub fn extract(
        &mut self,
        width: usize,
        height: usize,
        obstacle: &[f32],
        explored: &[f32],
        min_size: usize,
        distance: Option<&[f32]>,
    ) -> Vec<FrontierRegion> {
        let n = width * height;
        if n == 0 || obstacle.len() < n || explored.len() < n {
            return Vec::new();
        }
        self.mask.clear();
        self.mask.resize(n, false);
        self.seen.clear();
        self.seen.resize(n, false);
        let free = |k: usize| explored[k] >= 0.5 && obstacle[k] < 0.5;
        let unknown = |k: usize| explored[k] < 0.5;
        for j in 0..height {
            for i in 0..width {
                let k = j * width + i;
                if !free(k) {
                    continue;
                }
                let edge = (i > 0 && unknown(k - 1))
                    || (i + 1 < width && unknown(k + 1))
                    || (j > 0 && unknown(k - width))
                    || (j + 1 < height && unknown(k + width));
                self.mask[k] = edge;
            }
        }
        let mut regions = Vec::new();
        for start in 0..n {
            if !self.mask[start] || self.seen[start] {
                continue;
            }
            let cells = grow(
                start as u32,
                width,
                height,
                &self.mask,
                &mut self.seen,
                &mut self.stack,
            );
            if cells.len() < min_size {
                continue;
            }
            let (mut si, mut sj) = (0f64, 0f64);
            for &k in &cells {
                si += (k as usize % width) as f64;
                sj += (k as usize / width) as f64;
            }
            let centroid = [
                (si / cells.len() as f64) as f32,
                (sj / cells.len() as f64) as f32,
            ];
            let (target, dist) = match distance {
                Some(d) => cells
                    .iter()
                    .map(|&k| (k, d[k as usize]))
                    .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
                    .expect("non-empty"),
                None => {
                    let k = *cells
                        .iter()
                        .min_by(|&&a, &&b| {
                            let da = dist2(a, width, centroid);
                            let db = dist2(b, width, centroid);
                            da.total_cmp(&db).then(a.cmp(&b))
                        })
                        .expect("non-empty");
                    (k, f32::INFINITY)
                }
            };
            regions.push(FrontierRegion {
                cells,
                centroid,
                target,
                distance: dist,
            });
        }
        regions
    }
}

/// The frontier cells of a map kept up to date from the cells that changed.
///
/// A cell is *free* when it is explored and not blocked, *unknown* when it is not
/// explored, and a *frontier* cell when it is free with an unknown 4-neighbour
/// inside the map — [`FrontierExtractor`]'s rule, with the obstacle test given as
/// `blocked` (e.g. a dilation). A frontier cell's state depends on its own
/// explored and blocked state and its neighbours' explored state, so an update
/// recomputes only the cells whose explored state changed, their 4-neighbours,
/// and the cells whose blocked state changed (which the caller lists: an
/// [`crate::dilation::IncrementalDilation::with_flips`] logs them). Finding the
/// explored changes costs one comparison per cell of the scanned window (a
/// mapper's written bounds), row by row as the dilation does.
#[derive(Debug, Clone, Default)]
pub struct FrontierSet {
    width: usize,
    height: usize,
    /// Explored as of the last update, map-sized.
    known: Vec<bool>,
    /// Frontier cells as of the last update, map-sized, and as a sorted set (the
    /// row-major order in which the extractor meets them).
    front: Vec<bool>,
    cells: BTreeSet<u32>,
    /// The union of the windows scanned (as for the dilation: a window that
    /// shrank still clears what left it).
    span: Option<[usize; 4]>,
    /// Scratch: one row, the cells to recompute, the grouping's marks and stack.
    row: Vec<bool>,
    dirty: Vec<u32>,
    /// Map-sized, false between updates: whether a cell is in `dirty`.
    queued: Vec<bool>,
    seen: Vec<bool>,
    stack: Vec<u32>,
}

impl FrontierSet {
    /// Forgets the map (a new episode), keeping the allocations.
    pub fn clear(&mut self) {
        // Only the span's rows: explored and frontier cells lie in it (a
        // frontier cell is explored).
        if let Some([i0, j0, i1, j1]) = self.span {
            for j in j0..j1 {
                let row = j * self.width;
                self.known[row + i0..row + i1].fill(false);
                self.front[row + i0..row + i1].fill(false);
            }
        }
        self.cells.clear();
        self.span = None;
    }

    fn fit(&mut self, width: usize, height: usize) {
        if self.width != width || self.height != height || self.known.len() != width * height {
            self.width = width;
            self.height = height;
            self.known = vec![false; width * height];
            self.front = vec![false; width * height];
            self.seen = vec![false; width * height];
            self.cells.clear();
            self.span = None;
        }
    }

    /// Number of frontier cells.
    pub fn len(&self) -> usize {
        self.cells.len()
    }

    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }

    /// Brings the set up to date on a `width × height` map: `explored` (map-sized,
    /// a cell is explored at 0.5 or more) is scanned over `window`
    /// `[i0, j0, i1, j1)` and every window scanned before
    /// (outside them nothing may be explored: a mapper's bounds), `blocked(k)` is
    /// the current obstacle test and `blocked_changed` every cell whose `blocked`
    /// answer may differ from the last update's (duplicates are fine; a cell
    /// that becomes explored is recomputed anyway, so only blocked flips of
    /// cells already explored matter). A map of a new size starts empty, and a
    /// map-sized `explored` of another size changes nothing. A cell is explored
    /// at 0.5 or more: a NaN is not (the extractor takes it as neither free nor
    /// unknown; maps with NaN break the plugin contract). Returns how many
    /// frontier cells changed.
    pub fn update(
        &mut self,
        width: usize,
        height: usize,
        window: [usize; 4],
        explored: &[f32],
        blocked: impl Fn(usize) -> bool,
        blocked_changed: &[u32],
    ) -> usize {
        self.fit(width, height);
        if explored.len() != width * height {
            // Not this map's: nothing can be read (the callers check sizes).
            return 0;
        }
        let mut dirty = std::mem::take(&mut self.dirty);
        dirty.clear();
        // Each cell once: a newly explored cell and its neighbours are mostly
        // the neighbours of other newly explored cells (a frame explores a
        // wedge), so without this a cell was recomputed about three times.
        let mut queued = std::mem::take(&mut self.queued);
        if queued.len() != width * height {
            // Taken by an update cut short by a panic (which the plugin guard
            // survives), or a new map.
            queued.clear();
            queued.resize(width * height, false);
        }
        let (i1, j1) = (window[2].min(width), window[3].min(height));
        if window[0] < i1 && window[1] < j1 {
            let [i0, j0, i1, j1] = union_window(self.span, [window[0], window[1], i1, j1]);
            self.span = Some([i0, j0, i1, j1]);
            let mut row = std::mem::take(&mut self.row);
            for j in j0..j1 {
                let k0 = j * width;
                row.clear();
                // A slice, not an index closure: this loop vectorises.
                row.extend(explored[k0 + i0..k0 + i1].iter().map(|&v| v >= 0.5));
                if row[..] == self.known[k0 + i0..k0 + i1] {
                    continue;
                }
                for (i, &now) in (i0..i1).zip(&row) {
                    let k = k0 + i;
                    if now != self.known[k] {
                        self.known[k] = now;
                        let mut queue = |m: usize| {
                            if !queued[m] {
                                queued[m] = true;
                                dirty.push(m as u32);
                            }
                        };
                        queue(k);
                        if i > 0 {
                            queue(k - 1);
                        }
                        if i + 1 < width {
                            queue(k + 1);
                        }
                        if j > 0 {
                            queue(k - width);
                        }
                        if j + 1 < height {
                            queue(k + width);
                        }
                    }
                }
            }
            self.row = row;
        }
        for &k in blocked_changed {
            let k = k as usize;
            if k < width * height && !queued[k] {
                queued[k] = true;
                dirty.push(k as u32);
            }
        }
        for &k in &dirty {
            queued[k as usize] = false;
        }
        self.queued = queued;
        let mut changed = 0;
        for &k in &dirty {
            let k = k as usize;
            let (i, j) = (k % width, k / width);
            let known = &self.known;
            let unknown = |m: usize| !known[m];
            let now = known[k]
                && !blocked(k)
                && ((i > 0 && unknown(k - 1))
                    || (i + 1 < width && unknown(k + 1))
                    || (j > 0 && unknown(k - width))
                    || (j + 1 < height && unknown(k + width)));
            if now != self.front[k] {
                self.front[k] = now;
                if now {
                    self.cells.insert(k as u32);
                } else {
                    self.cells.remove(&(k as u32));
                }
                changed += 1;
            }
        }
        self.dirty = dirty;
        changed
    }

    /// The frontier regions, as [`FrontierExtractor::extract`] (no distance
    /// field) gives them on the same map: 8-connected, at least `min_size` cells,
    /// in the row-major order of their first cell, cells as map indices. The
    /// centroids are in cells relative to `origin` (i, j) and computed in those
    /// coordinates, so that they are bit for bit what an extraction over a window
    /// starting there gives — a window that holds every frontier cell and its
    /// 4-neighbours (the explored cells and a margin of one).
    pub fn regions(&mut self, min_size: usize, origin: [usize; 2]) -> Vec<FrontierRegion> {
        let width = self.width;
        let mut regions = Vec::new();
        let mut visited = Vec::new();
        for &start in &self.cells {
            if self.seen[start as usize] {
                continue;
            }
            let cells = grow(
                start,
                width,
                self.height,
                &self.front,
                &mut self.seen,
                &mut self.stack,
            );
            if cells.len() < min_size {
                visited.extend_from_slice(&cells);
                continue;
            }
            let (mut si, mut sj) = (0f64, 0f64);
            let (oi, oj) = (origin[0] as i64, origin[1] as i64);
            for &k in &cells {
                si += ((k as usize % width) as i64 - oi) as f64;
                sj += ((k as usize / width) as i64 - oj) as f64;
            }
            let centroid = [
                (si / cells.len() as f64) as f32,
                (sj / cells.len() as f64) as f32,
            ];
            let local = |k: u32| {
                let i = ((k as usize % width) as i64 - oi) as f32;
                let j = ((k as usize / width) as i64 - oj) as f32;
                ((i - centroid[0]).powi(2) + (j - centroid[1]).powi(2), k)
            };
            let target = *cells
                .iter()
                .min_by(|&&a, &&b| {
                    let (da, a) = local(a);
                    let (db, b) = local(b);
                    da.total_cmp(&db).then(a.cmp(&b))
                })
                .expect("non-empty");
            regions.push(FrontierRegion {
                cells,
                centroid,
                target,
                distance: f32::INFINITY,
            });
        }
        for k in visited.iter().chain(regions.iter().flat_map(|r| &r.cells)) {
            self.seen[*k as usize] = false;
        }
        regions
    }
}

/// The 8-connected region of `mask` cells around `start` (unseen, in `mask`),
/// marking them in `seen`; cells in depth-first order, which both extractors
/// share so that their regions list cells alike.
fn grow(
    start: u32,
    width: usize,
    height: usize,
    mask: &[bool],
    seen: &mut [bool],
    stack: &mut Vec<u32>,
) -> Vec<u32> {
    let mut cells = Vec::new();
    seen[start as usize] = true;
    stack.push(start);
    while let Some(k) = stack.pop() {
        cells.push(k);
        let (i, j) = ((k as usize) % width, (k as usize) / width);
        for dj in -1i64..=1 {
            for di in -1i64..=1 {
                let (ni, nj) = (i as i64 + di, j as i64 + dj);
                if ni < 0 || nj < 0 || ni >= width as i64 || nj >= height as i64 {
                    continue;
                }
                let m = nj as usize * width + ni as usize;
                if mask[m] && !seen[m] {
                    seen[m] = true;
                    stack.push(m as u32);
                }
            }
        }
    }
    cells
}

fn dist2(k: u32, width: usize, c: [f32; 2]) -> f32 {
    let (i, j) = ((k as usize % width) as f32, (k as usize / width) as f32);
    (i - c[0]).powi(2) + (j - c[1]).powi(2)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 20×10 map: the left half explored and free, the right half unknown, with a
    /// wall segment on the boundary rows 0..3. The frontier is the explored column
    /// next to the unknown half, minus the wall.
    #[test]
    fn frontier_is_the_free_edge_of_the_known_region() {
        let (w, h) = (20, 10);
        let mut explored = vec![0f32; w * h];
        let mut obstacle = vec![0f32; w * h];
        for j in 0..h {
            for i in 0..10 {
                explored[j * w + i] = 1.0;
            }
        }
        for j in 0..3 {
            obstacle[j * w + 9] = 1.0;
        }
        let mut fx = FrontierExtractor::default();
        let regions = fx.extract(w, h, &obstacle, &explored, 1, None);
        assert_eq!(regions.len(), 1);
        let mut cells = regions[0].cells.clone();
        cells.sort();
        let expected: Vec<u32> = (3..h).map(|j| (j * w + 9) as u32).collect();
        assert_eq!(cells, expected);
        assert_eq!(regions[0].centroid, [9.0, 6.0]);
    }

    #[test]
    fn small_regions_are_dropped_and_distance_picks_target() {
        let (w, h) = (10, 10);
        let mut explored = vec![0f32; w * h];
        let obstacle = vec![0f32; w * h];
        // A single explored cell in the middle: a frontier region of size 1.
        explored[5 * w + 5] = 1.0;
        let mut fx = FrontierExtractor::default();
        assert!(fx.extract(w, h, &obstacle, &explored, 2, None).is_empty());
        // A 3-cell explored row: one region of 3; target is the cell of least distance.
        explored[5 * w + 4] = 1.0;
        explored[5 * w + 6] = 1.0;
        let mut dist = vec![f32::INFINITY; w * h];
        dist[5 * w + 4] = 3.0;
        dist[5 * w + 5] = 2.0;
        dist[5 * w + 6] = 1.0;
        let r = fx.extract(w, h, &obstacle, &explored, 2, Some(&dist));
        assert_eq!(r.len(), 1);
        assert_eq!(r[0].target, (5 * w + 6) as u32);
        assert_eq!(r[0].distance, 1.0);
    }

    proptest::proptest! {
        /// After any sequence of edits — cells explored and un-explored, obstacles
        /// set and cleared under a dilation, windows that grow — the set's regions
        /// equal a fresh extraction of the whole map, field for field.
        #[test]
        fn a_kept_set_equals_a_fresh_extraction(
            w in 1usize..28,
            h in 1usize..28,
            r in 0u32..3,
            min_size in 1usize..5,
            edits in proptest::collection::vec(
                proptest::collection::vec((0usize..784, 0u8..4), 0..60),
                1..8,
            ),
        ) {
            use crate::dilation::IncrementalDilation;
            let n = w * h;
            let mut explored = vec![0f32; n];
            let mut obstacle = vec![false; n];
            let mut dil = IncrementalDilation::with_flips(r);
            let mut set = FrontierSet::default();
            let mut fx = FrontierExtractor::default();
            let mut flips = Vec::new();
            // Two episodes of the same edits: the second starts from a clear,
            // which resets only what the first reached.
            for episode in 0..2 {
                explored.fill(0.0);
                obstacle.fill(false);
                for (step, cells) in edits.iter().enumerate() {
                    for &(k, what) in cells {
                        let k = k % n;
                        match what {
                            0 => explored[k] = 1.0,
                            1 => explored[k] = 0.0,
                            2 => obstacle[k] = true,
                            _ => obstacle[k] = false,
                        }
                    }
                    // The window scanned grows with the steps, as a mapper's bounds do
                    // (cells outside it are neither explored nor obstacles).
                    let win = [0, 0, w.min(4 + 6 * step), h];
                    for k in 0..n {
                        if k % w >= win[2] {
                            explored[k] = 0.0;
                            obstacle[k] = false;
                        }
                    }
                    dil.update(w, h, win, |k| obstacle[k]);
                    dil.take_flips(&mut flips);
                    set.update(w, h, win, &explored, |k| dil.blocked(k), &flips);
                    let blocked: Vec<f32> = (0..n).map(|k| dil.blocked(k) as u8 as f32).collect();
                    let want = fx.extract(w, h, &blocked, &explored, min_size, None);
                    let got = set.regions(min_size, [0, 0]);
                    proptest::prop_assert_eq!(got, want, "episode {} step {}", episode, step);
                }
                // A new episode: everything forgotten.
                set.clear();
                dil.clear();
                proptest::prop_assert!(set.is_empty());
            }
        }
    }

    /// Centroids relative to a window's origin are what an extraction over that
    /// window gives, bit for bit (the frontier policy works on a window).
    #[test]
    fn centroids_relative_to_a_window_origin_match_a_window_extraction() {
        let (w, h) = (30, 20);
        let mut explored = vec![0f32; w * h];
        for j in 5..13 {
            for i in 7..19 {
                explored[j * w + i] = 1.0;
            }
        }
        explored[9 * w + 19] = 1.0;
        let obstacle = vec![0f32; w * h];
        let mut set = FrontierSet::default();
        set.update(w, h, [0, 0, w, h], &explored, |_| false, &[]);
        let [x0, y0, x1, y1] = [3usize, 2, 27, 17];
        let (lw, lh) = (x1 - x0, y1 - y0);
        let sub = |v: &[f32]| -> Vec<f32> {
            (y0..y1)
                .flat_map(|j| v[j * w + x0..j * w + x1].to_vec())
                .collect()
        };
        let want =
            FrontierExtractor::default().extract(lw, lh, &sub(&obstacle), &sub(&explored), 1, None);
        let got = set.regions(1, [x0, y0]);
        assert_eq!(got.len(), want.len());
        for (g, e) in got.iter().zip(&want) {
            assert_eq!(g.centroid.map(f32::to_bits), e.centroid.map(f32::to_bits));
            let local: Vec<u32> = g
                .cells
                .iter()
                .map(|&k| ((k as usize / w - y0) * lw + k as usize % w - x0) as u32)
                .collect();
            assert_eq!(local, e.cells);
        }
        // The rectangle's rim, but the spur's cell instead of the rim cell it
        // shields (that one has no unknown neighbour left).
        assert_eq!(
            set.len(),
            2 * 12 + 2 * 6,
            "the rectangle's rim and the spur"
        );
    }

    #[test]
    fn empty_or_short_inputs_give_nothing() {
        let mut fx = FrontierExtractor::default();
        assert!(fx.extract(0, 0, &[], &[], 1, None).is_empty());
        assert!(fx.extract(4, 4, &[0.0; 3], &[1.0; 16], 1, None).is_empty());
    }
}
