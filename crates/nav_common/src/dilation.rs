//! Obstacle dilation kept up to date incrementally, for the planner and the
//! frontier policy.
//!
//! Both grow the mapper's obstacles by the agent's body (a disc of `radius` cells)
//! every call. A mapper's update touches a small wedge of the map per frame, so
//! instead of dilating every obstacle cell again, [`IncrementalDilation`] keeps,
//! per cell, how many obstacle cells' discs cover it: a cell that becomes an
//! obstacle adds one to its disc, one that stops being an obstacle takes one away,
//! and a cell is blocked while its count is above zero. Finding the changed cells
//! costs one comparison per cell of the mapper's written window (`MapView::bounds`:
//! outside it nothing is an obstacle, and it only grows), against a disc per
//! obstacle cell for a fresh dilation. The result is exactly
//! [`crate::morph::dilate_into`] of the current mask over the whole map.

use crate::morph::{disc_offsets, union_window};

/// The dilation of an obstacle mask, updated from the cells that changed.
#[derive(Debug, Clone, Default)]
pub struct IncrementalDilation {
    width: usize,
    height: usize,
    offsets: Vec<(i32, i32)>,
    /// The disc as rows: `(dj, half)` for the offsets `(-half..=half, dj)`, in
    /// the offsets' order.
    runs: Vec<(i32, i32)>,
    /// The mask as of the last update, map-sized.
    raw: Vec<bool>,
    /// Per cell, the obstacle cells of `raw` whose disc covers it.
    cover: Vec<u32>,
    /// Per cell, `cover == 0`, kept as a byte beside the count: the planner copies
    /// a window of it every call, and a byte per cell is a quarter of the memory
    /// traffic of reading the counts (which is what that copy was bound by).
    free: Vec<bool>,
    /// Cells of `raw` set (so that a reset clears only them).
    set: usize,
    /// The box `[i0, j0, i1, j1)` of every cell of `raw` set since the last
    /// clear (updates and [`IncrementalDilation::set`] alike): what a clear
    /// resets, with the disc's reach around it.
    marked: Option<[usize; 4]>,
    /// The union of the windows updated so far: every cell of `raw` set by an
    /// update lies in it, so a later update scans it too, and a window that
    /// shrank (which a mapper's bounds never do) still clears what left it.
    span: Option<[usize; 4]>,
    /// Scratch: one row of the mask being compared.
    row: Vec<bool>,
    /// With [`IncrementalDilation::with_flips`]: the cells whose dilated state
    /// (blocked or not) changed since the last [`IncrementalDilation::take_flips`],
    /// for a consumer that keeps something derived from it (the frontier set).
    flips: Option<Vec<u32>>,
}

impl IncrementalDilation {
    /// A dilation by a disc of `radius` cells (`morph::disc_offsets`), empty until
    /// the first update.
    pub fn new(radius: u32) -> Self {
        let offsets = disc_offsets(radius as i32);
        let runs = disc_runs(&offsets);
        IncrementalDilation {
            offsets,
            runs,
            ..Default::default()
        }
    }

    /// Like [`IncrementalDilation::new`], also logging the cells whose dilated
    /// state changes (drain them with [`IncrementalDilation::take_flips`]). A
    /// cell may appear more than once; a clear or a new map size is not logged
    /// (whoever derives from the dilation starts afresh then too).
    pub fn with_flips(radius: u32) -> Self {
        IncrementalDilation {
            flips: Some(Vec::new()),
            ..Self::new(radius)
        }
    }

    /// Moves the logged cells into `out` (cleared first); empty without
    /// [`IncrementalDilation::with_flips`].
    pub fn take_flips(&mut self, out: &mut Vec<u32>) {
        out.clear();
        if let Some(f) = &mut self.flips {
            std::mem::swap(f, out);
        }
    }

    /// Forgets every obstacle (a new episode), keeping the allocations.
    pub fn clear(&mut self) {
        if self.set > 0 {
            // Only the rows the marks reached: every cover count lies within the
            // disc's reach of a cell set. (A whole-map fill was 13 MB of stores
            // per episode on a 1632² map.)
            if let Some([i0, j0, i1, j1]) = self.marked {
                let r = self
                    .offsets
                    .iter()
                    .map(|&(di, dj)| di.unsigned_abs().max(dj.unsigned_abs()) as usize)
                    .max()
                    .unwrap_or(0);
                let (i0, i1) = (i0.saturating_sub(r), (i1 + r).min(self.width));
                let (j0, j1) = (j0.saturating_sub(r), (j1 + r).min(self.height));
                for j in j0..j1 {
                    let row = j * self.width;
                    self.raw[row + i0..row + i1].fill(false);
                    self.cover[row + i0..row + i1].fill(0);
                    self.free[row + i0..row + i1].fill(true);
                }
            }
            self.set = 0;
        }
        self.marked = None;
        self.span = None;
        if let Some(f) = &mut self.flips {
            f.clear();
        }
    }

    /// Sizes the maps for a `width × height` grid; a different size starts empty.
    fn fit(&mut self, width: usize, height: usize) {
        if self.width != width || self.height != height || self.raw.len() != width * height {
            self.width = width;
            self.height = height;
            self.raw = vec![false; width * height];
            self.cover = vec![0; width * height];
            self.free = vec![true; width * height];
            self.set = 0;
            self.marked = None;
            self.span = None;
            if let Some(f) = &mut self.flips {
                f.clear();
            }
        }
    }

    /// Brings the dilation up to date with `is_obstacle`, scanning the window
    /// `[i0, j0, i1, j1)` of a `width × height` grid (the mapper's bounds) and
    /// every window scanned before (so a window that shrank still clears what
    /// left it). `is_obstacle` must hold for the whole grid; cells outside the
    /// scanned windows are taken as unchanged since they were last seen (outside
    /// a mapper's bounds nothing is an obstacle). Returns how many cells changed.
    pub fn update(
        &mut self,
        width: usize,
        height: usize,
        window: [usize; 4],
        mut is_obstacle: impl FnMut(usize) -> bool,
    ) -> usize {
        self.update_rows(width, height, window, |cells, row| {
            row.extend(cells.map(&mut is_obstacle))
        })
    }

    /// [`IncrementalDilation::update`] with the mask given a row at a time:
    /// `fill_row(cells, row)` pushes onto `row` (empty) whether each cell of
    /// `cells` (row-major indices, one row's run of the window) is an obstacle.
    /// A caller that reads slices can write that loop without a branch per cell,
    /// which the compiler vectorises: this scan runs over the whole window every
    /// call. Panics if `fill_row` pushes another number of cells than `cells` holds.
    pub fn update_rows(
        &mut self,
        width: usize,
        height: usize,
        window: [usize; 4],
        mut fill_row: impl FnMut(std::ops::Range<usize>, &mut Vec<bool>),
    ) -> usize {
        self.fit(width, height);
        let (i1, j1) = (window[2].min(width), window[3].min(height));
        if window[0] >= i1 || window[1] >= j1 {
            return 0;
        }
        let [i0, j0, i1, j1] = union_window(self.span, [window[0], window[1], i1, j1]);
        self.span = Some([i0, j0, i1, j1]);
        // Row by row: the row's mask into a scratch row first (a loop without
        // branches), then one slice comparison; only a row that differs is walked
        // cell by cell. Most rows of most updates do not differ.
        let mut changed = 0;
        let mut row = std::mem::take(&mut self.row);
        for j in j0..j1 {
            let k0 = j * width;
            row.clear();
            fill_row(k0 + i0..k0 + i1, &mut row);
            assert_eq!(row.len(), i1 - i0, "fill_row must push one value per cell");
            if row[..] == self.raw[k0 + i0..k0 + i1] {
                continue;
            }
            for (i, &now) in (i0..i1).zip(&row) {
                if now != self.raw[k0 + i] {
                    self.set_cell(i, j, now);
                    changed += 1;
                }
            }
        }
        self.row = row;
        changed
    }

    /// Sets or clears one cell of the mask at once (a collision mark, say); the
    /// caller's `is_obstacle` must agree at the next update.
    pub fn set(&mut self, width: usize, height: usize, k: usize, on: bool) {
        self.fit(width, height);
        if k < self.raw.len() && self.raw[k] != on {
            self.set_cell(k % width, k / width, on);
        }
    }

    fn set_cell(&mut self, i: usize, j: usize, on: bool) {
        let w = self.width;
        self.raw[j * w + i] = on;
        if on {
            self.set += 1;
            self.marked = Some(match self.marked {
                None => [i, j, i + 1, j + 1],
                Some([i0, j0, i1, j1]) => [i0.min(i), j0.min(j), i1.max(i + 1), j1.max(j + 1)],
            });
        } else {
            self.set -= 1;
        }
        // The disc row by row, each row clipped to the map once: a run of
        // counts side by side instead of a bounds check per offset. The cells
        // come in the offsets' order, so the flips are logged in it too.
        for &(dj, half) in &self.runs {
            let nj = j as i64 + dj as i64;
            if nj < 0 || nj >= self.height as i64 {
                continue;
            }
            let a = (i as i64 - half as i64).max(0) as usize;
            let b = ((i as i64 + half as i64 + 1).min(w as i64)) as usize;
            let row = nj as usize * w;
            let cover = &mut self.cover[row + a..row + b];
            let free = &mut self.free[row + a..row + b];
            for (x, (c, f)) in cover.iter_mut().zip(free).enumerate() {
                // At most one count per cell of the disc: no overflow, and a
                // cell is only cleared after it was set, so no underflow.
                *c = if on { *c + 1 } else { *c - 1 };
                // 0 → 1 or 1 → 0: the cell's dilated state flipped.
                if *c == on as u32 {
                    *f = !on;
                    if let Some(fl) = &mut self.flips {
                        fl.push((row + a + x) as u32);
                    }
                }
            }
        }
    }

    /// Whether cell `k` (row-major) lies within the disc of an obstacle cell.
    #[inline]
    pub fn blocked(&self, k: usize) -> bool {
        self.free.get(k).is_some_and(|&f| !f)
    }

    /// Whether cell `k` is itself an obstacle of the mask.
    #[inline]
    pub fn obstacle(&self, k: usize) -> bool {
        self.raw.get(k).copied().unwrap_or(false)
    }

    /// The window `[i0, j0, i1, j1)` as a local row-major array (cleared first) of
    /// the cells that are explored (`explored`, map-sized, at least 0.5) and not
    /// within the disc of an obstacle: where a body can stand on the known map.
    /// `width` is the map's; a dilation never updated on a map of that size has
    /// no obstacles.
    pub fn free_into(
        &self,
        width: usize,
        window: [usize; 4],
        explored: &[f32],
        out: &mut Vec<bool>,
    ) {
        let [i0, j0, i1, j1] = window;
        out.clear();
        let fitted = self.width == width && self.free.len() == explored.len();
        for j in j0..j1 {
            let row = j * width;
            let e = &explored[row + i0..row + i1];
            if !fitted {
                out.extend(e.iter().map(|&v| v >= 0.5));
            } else {
                let f = &self.free[row + i0..row + i1];
                out.extend(e.iter().zip(f).map(|(&v, &f)| (v >= 0.5) & f));
            }
        }
    }

    /// Whether cell (i, j) is itself an obstacle of the mask (false outside the
    /// map the dilation was last updated on).
    #[inline]
    pub fn obstacle_at(&self, i: usize, j: usize) -> bool {
        i < self.width && self.obstacle(j * self.width + i)
    }

    /// The window `[i0, j0, i1, j1)` as a local row-major array (cleared first) of
    /// the cells not within the disc of an obstacle: the planner's passable cells
    /// before its own additions, in one pass over the window.
    pub fn passable_into(&self, window: [usize; 4], out: &mut Vec<bool>) {
        let [i0, j0, i1, j1] = window;
        out.clear();
        if self.free.is_empty() {
            out.resize((i1 - i0) * (j1 - j0), true);
            return;
        }
        for j in j0..j1 {
            let row = j * self.width;
            out.extend_from_slice(&self.free[row + i0..row + i1]);
        }
    }
}

/// A disc's offsets (`morph::disc_offsets`: row by row, each row a run
/// symmetric about 0) as `(dj, half)` runs.
fn disc_runs(offsets: &[(i32, i32)]) -> Vec<(i32, i32)> {
    let mut runs: Vec<(i32, i32)> = Vec::new();
    for &(di, dj) in offsets {
        match runs.last_mut() {
            Some((j, half)) if *j == dj => *half = (*half).max(di),
            _ => runs.push((dj, di.abs())),
        }
    }
    debug_assert!(runs.iter().map(|&(_, h)| 2 * h as usize + 1).sum::<usize>() == offsets.len());
    runs
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::morph::dilate_into;
    use proptest::prelude::*;

    fn fresh(mask: &[bool], w: usize, h: usize, r: u32) -> Vec<bool> {
        let mut out = vec![false; w * h];
        dilate_into(mask, w, [0, 0, w, h], &disc_offsets(r as i32), &mut out);
        out
    }

    proptest! {
        /// After any sequence of edits — cells set and cleared, by window update
        /// and one by one — the dilation equals a fresh one of the current mask.
        #[test]
        fn equals_a_fresh_dilation_after_random_edits(
            w in 1usize..24,
            h in 1usize..24,
            r in 0u32..5,
            edits in prop::collection::vec(
                (
                    prop::collection::vec((0usize..576, any::<bool>()), 0..40),
                    any::<bool>(),
                    prop::bool::weighted(0.2),
                ),
                1..8,
            ),
        ) {
            let mut d = IncrementalDilation::with_flips(r);
            let mut mask = vec![false; w * h];
            let mut before = vec![false; w * h];
            let mut flips = Vec::new();
            for (cells, one_by_one, clear_first) in edits {
                if clear_first {
                    // A new episode: nothing left anywhere (a clear resets only
                    // the rows its marks reached), and nothing logged.
                    d.clear();
                    mask.fill(false);
                    before.fill(false);
                    prop_assert!((0..w * h).all(|k| !d.blocked(k) && !d.obstacle(k)));
                    d.take_flips(&mut flips);
                }
                for (k, on) in cells {
                    let k = k % (w * h);
                    mask[k] = on;
                    if one_by_one {
                        d.set(w, h, k, on);
                    }
                }
                if !one_by_one {
                    // The row form, as the plugins call it (`update` is its
                    // cell-by-cell wrapper, tested below).
                    d.update_rows(w, h, [0, 0, w, h], |cells, row| {
                        row.extend_from_slice(&mask[cells])
                    });
                }
                let want = fresh(&mask, w, h, r);
                for k in 0..w * h {
                    prop_assert_eq!(d.blocked(k), want[k], "cell {}", k);
                    prop_assert_eq!(d.obstacle(k), mask[k]);
                }
                // The planner's copy of the free cells (a window, row by row).
                let win = [w / 3, h / 4, w, h];
                let mut passable = Vec::new();
                d.passable_into(win, &mut passable);
                let rows = (win[1]..win[3]).flat_map(|j| (win[0]..win[2]).map(move |i| j * w + i));
                prop_assert!(rows.zip(&passable).all(|(k, &p)| p != want[k]));
                prop_assert_eq!(passable.len(), (win[2] - win[0]) * (win[3] - win[1]));
                // The log holds every cell whose dilated state changed.
                d.take_flips(&mut flips);
                for k in 0..w * h {
                    if want[k] != before[k] {
                        prop_assert!(flips.contains(&(k as u32)), "cell {} not logged", k);
                    }
                }
                before = want;
            }
        }
    }

    /// The rows a cell's disc is updated by are the disc's offsets, in their
    /// order (the order the flips are logged in).
    #[test]
    fn the_discs_rows_are_its_offsets_in_order() {
        for r in 0..=20 {
            let offsets = disc_offsets(r);
            let rows: Vec<(i32, i32)> = disc_runs(&offsets)
                .into_iter()
                .flat_map(|(dj, half)| (-half..=half).map(move |di| (di, dj)))
                .collect();
            assert_eq!(rows, offsets, "radius {r}");
        }
    }

    #[test]
    #[should_panic(expected = "one value per cell")]
    fn a_row_fill_of_the_wrong_length_is_refused() {
        let mut d = IncrementalDilation::new(1);
        d.update_rows(6, 6, [1, 1, 5, 5], |cells, row| {
            row.extend(cells.skip(1).map(|_| true))
        });
    }

    #[test]
    fn a_window_update_sees_only_its_window_and_clear_forgets_everything() {
        let (w, h) = (12, 10);
        let mut d = IncrementalDilation::new(2);
        let mut mask = vec![false; w * h];
        mask[5 * w + 5] = true;
        assert_eq!(d.update(w, h, [3, 3, 8, 8], |k| mask[k]), 1);
        assert_eq!(
            d.update(w, h, [3, 3, 8, 8], |k| mask[k]),
            0,
            "nothing changed"
        );
        let want = fresh(&mask, w, h, 2);
        assert!((0..w * h).all(|k| d.blocked(k) == want[k]));
        let mut passable = Vec::new();
        d.passable_into([4, 4, 7, 7], &mut passable);
        assert_eq!(passable, [false; 9], "the 3×3 around the obstacle");
        d.passable_into([2, 5, 5, 6], &mut passable);
        assert_eq!(passable, [true, false, false]);
        assert!(d.obstacle_at(5, 5) && !d.obstacle_at(4, 5) && !d.obstacle_at(w + 5, 0));
        // A window that shrank still clears the obstacle that left it.
        mask[5 * w + 5] = false;
        assert_eq!(d.update(w, h, [0, 0, 2, 2], |k| mask[k]), 1);
        assert!((0..w * h).all(|k| !d.blocked(k)));
        mask[5 * w + 5] = true;
        d.set(w, h, 2, true);
        d.update(w, h, [3, 3, 8, 8], |k| mask[k] || k == 2);
        assert!(d.obstacle(2) && d.blocked(5 * w + 5));
        d.clear();
        assert!((0..w * h).all(|k| !d.blocked(k) && !d.obstacle(k)));
        // Another map size starts empty.
        d.update(w, h, [0, 0, w, h], |k| mask[k]);
        d.update(5, 5, [0, 0, 5, 5], |_| false);
        assert!((0..25).all(|k| !d.blocked(k)));
    }
}
