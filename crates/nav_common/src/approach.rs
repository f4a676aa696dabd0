//! Approaching goal cells: where an agent can stand to see a goal cell on a 2-D
//! top-down map, for planners to seed their distance fields with.
//!
//! **Line of sight** from a cell `a` to a goal cell `b`: the straight segment between
//! the two cell centres crosses only non-obstacle cells, then at most one contiguous
//! run of obstacle cells that ends at `b` — the furniture the object stands on,
//! which is lower than the camera. Once the segment has entered an obstacle cell,
//! every later cell up to `b` must be obstacle too: obstacle, free, obstacle (a wall
//! between the agent and a table, or a wall with free cells behind it) blocks, as a
//! 2-D map cannot tell a wall from furniture. A free `b` is seen only across free
//! cells. What counts as obstacle is the caller's predicate; unknown cells should
//! count as free (as SemExp does).
//!
//! The segment visits every cell it passes through (a supercover); where it passes
//! exactly through a cell corner, the two cells beside the corner are visited as one
//! step that is an obstacle if either is, so a diagonal wall of cells touching only
//! at their corners still blocks.
//!
//! **Approach cells** of a set of goal cells and a radius: every non-obstacle cell
//! within the radius of some goal cell with a line of sight to it, carrying its
//! least straight-line distance to such a goal cell ([`approach_distances`]).

/// Whether cell `a` sees cell `b` (see the module doc); `obstacle(i, j)` says
/// whether a cell is an obstacle. Only cells of the segment's bounding box are asked.
pub fn line_of_sight(a: [u32; 2], b: [u32; 2], mut obstacle: impl FnMut(u32, u32) -> bool) -> bool {
    let mut in_run = false;
    let mut ok = true;
    // The rule over the sequence of visited cells: no free cell after an obstacle.
    let mut visit = |blocked: bool| {
        if blocked {
            in_run = true;
        } else if in_run {
            ok = false;
        }
        ok
    };
    let (ai, aj) = (a[0] as i64, a[1] as i64);
    let (bi, bj) = (b[0] as i64, b[1] as i64);
    let (dx, dy) = ((bi - ai).abs(), (bj - aj).abs());
    let (sx, sy) = ((bi - ai).signum(), (bj - aj).signum());
    let (mut i, mut j) = (ai, aj);
    let (mut ix, mut iy) = (0i64, 0i64);
    let mut cell = |i: i64, j: i64| obstacle(i as u32, j as u32);
    if !visit(cell(i, j)) {
        return false;
    }
    while ix < dx || iy < dy {
        // Which cell boundary the segment crosses next: the vertical one at
        // parameter (ix + 0.5) / dx or the horizontal one at (iy + 0.5) / dy.
        let d = (1 + 2 * ix) * dy - (1 + 2 * iy) * dx;
        if d == 0 {
            // Exactly through a corner: the two cells beside it as one step.
            let side = cell(i + sx, j) || cell(i, j + sy);
            if !visit(side) {
                return false;
            }
            i += sx;
            j += sy;
            ix += 1;
            iy += 1;
        } else if d < 0 {
            i += sx;
            ix += 1;
        } else {
            j += sy;
            iy += 1;
        }
        if !visit(cell(i, j)) {
            return false;
        }
    }
    true
}

/// For every cell of `window` = [i0, j0, i1, j1) (exclusive ends) that is not an
/// obstacle, lies within `radius` cells (centre to centre) of one of `goals` and has
/// a line of sight to it: the least such distance, in cells, written to `out`
/// (window-local, row-major, `(i1 - i0) × (j1 - j0)`); every other cell gets
/// `f32::INFINITY`. Goal cells outside the window are skipped; `obstacle` is asked
/// in map coordinates, only inside the window (a segment between two of its cells
/// stays in it). `scratch` keeps what depends on the goals alone from call to call.
pub fn approach_distances(
    goals: &[[u32; 2]],
    radius: f32,
    window: [usize; 4],
    obstacle: impl FnMut(u32, u32) -> bool,
    out: &mut Vec<f32>,
    scratch: &mut ApproachScratch,
) {
    let [i0, j0, i1, j1] = window;
    out.clear();
    out.resize(i1.saturating_sub(i0) * j1.saturating_sub(j0), f32::INFINITY);
    if radius.is_nan() || radius < 0.0 {
        return;
    }
    scratch.prepare(goals, radius, window);
    scratch.fill(None, obstacle, out);
}

/// `out` as [`approach_distances`] wrote it for the same goals, radius and window,
/// brought up to date after the obstacle state of the cells `changed` (map
/// coordinates, inside the window) flipped; the result is a fresh call's, bit for
/// bit. Every cell a cell's value depends on — itself and the sight lines to goal
/// cells within the radius — lies in the box spanned by it and such a goal cell,
/// so a flipped cell `x` can move only itself and the cells `c` with `x` in the
/// box of `c` and a goal cell `g` within `floor(radius)` cells of `c` along both
/// axes (then `g` is that near `x` too). For each such `g`, those `c` form a box:
/// along each axis from `x` away from `g` (both ways when level with it) to
/// `floor(radius)` cells past `g`. Those boxes are computed again; with more
/// goal cells near a flipped cell than [`TIGHT_MASK_GOALS`], the whole box of
/// `floor(radius)` cells around it (their union is about that box anyway).
pub fn approach_distances_after(
    goals: &[[u32; 2]],
    radius: f32,
    window: [usize; 4],
    changed: &[[u32; 2]],
    obstacle: impl FnMut(u32, u32) -> bool,
    out: &mut [f32],
    scratch: &mut ApproachScratch,
) {
    let [i0, j0, i1, j1] = window;
    let ww = i1.saturating_sub(i0);
    let wh = j1.saturating_sub(j0);
    assert_eq!(
        out.len(),
        ww * wh,
        "approach_distances_after: out is not the window's"
    );
    if changed.is_empty() || radius.is_nan() || radius < 0.0 {
        return;
    }
    scratch.prepare(goals, radius, window);
    let r = radius.floor() as usize;
    let mask = &mut scratch.mask;
    mask.clear();
    mask.resize(ww * wh, false);
    let mut any = false;
    let mut boxes: Vec<[usize; 4]> = Vec::new();
    let tight = scratch.goal_cells.len() <= TIGHT_MASK_GOALS && !scratch.whole_boxes;
    for &[ci, cj] in changed {
        let (ci, cj) = (ci as usize, cj as usize);
        if ci < i0 || cj < j0 || ci >= i1 || cj >= j1 {
            continue;
        }
        let (li, lj) = (ci - i0, cj - j0);
        any = true;
        boxes.clear();
        // The cell itself.
        boxes.push([li, lj, li + 1, lj + 1]);
        if tight {
            // Per goal cell within reach: along each axis, from x away from g to
            // r past g (both ways when level).
            let span = |x: usize, g: usize, n: usize| -> (usize, usize) {
                match g.cmp(&x) {
                    std::cmp::Ordering::Greater => (g.saturating_sub(r), x + 1),
                    std::cmp::Ordering::Less => (x, (g + r + 1).min(n)),
                    std::cmp::Ordering::Equal => (g.saturating_sub(r), (g + r + 1).min(n)),
                }
            };
            for &(gi, gj) in &scratch.goal_cells {
                let (gi, gj) = (gi as usize, gj as usize);
                if gi.abs_diff(li) > r || gj.abs_diff(lj) > r {
                    continue;
                }
                let (a0, a1) = span(li, gi, ww);
                let (b0, b1) = span(lj, gj, wh);
                boxes.push([a0, b0, a1, b1]);
            }
        } else {
            boxes.push([
                li.saturating_sub(r),
                lj.saturating_sub(r),
                (li + r + 1).min(ww),
                (lj + r + 1).min(wh),
            ]);
        }
        for &[a0, b0, a1, b1] in &boxes {
            for j in b0..b1 {
                mask[j * ww + a0..j * ww + a1].fill(true);
            }
        }
    }
    if !any {
        return;
    }
    let mask = std::mem::take(&mut scratch.mask);
    scratch.fill(Some(&mask), obstacle, out);
    scratch.mask = mask;
}

/// At most this many goal cells in a window for [`approach_distances_after`] to
/// recompute, around a flipped cell, only the boxes its sight lines can pass
/// through; with more it recomputes the whole box around the cell.
pub const TIGHT_MASK_GOALS: usize = 256;

/// What the approach distances of a set of goal cells depend on apart from the
/// obstacles, kept between calls for the same goals: which cells are goal cells,
/// every cell's squared distance to the nearest one, and the disc's offsets in
/// order of distance.
#[derive(Debug, Default, Clone)]
pub struct ApproachScratch {
    goals: Vec<[u32; 2]>,
    radius: u32,
    window: [usize; 4],
    valid: bool,
    /// Window-local: whether a cell is a goal cell.
    is_goal: Vec<bool>,
    /// The goal cells in the window, window-local `(i, j)`, each once.
    goal_cells: Vec<(i32, i32)>,
    /// The disc's reach along an axis, `floor(radius)` cells.
    reach: i32,
    /// Window-local: squared distance (cells²) to the nearest goal cell, capped
    /// just above the disc's reach.
    nearest: Vec<u32>,
    /// (di, dj, di² + dj²) of every offset inside the disc, by distance.
    offsets: Vec<(i32, i32, u32)>,
    mask: Vec<bool>,
    /// `prepare`'s scratch: each cell's distance to the nearest goal cell of its row.
    row_near: Vec<usize>,
    /// Tests only: recompute the whole box around every flipped cell, whatever
    /// the goal cells (the rule for many of them).
    whole_boxes: bool,
}

impl ApproachScratch {
    /// Sets the goal-only parts up for these inputs unless they are already.
    fn prepare(&mut self, goals: &[[u32; 2]], radius: f32, window: [usize; 4]) {
        if self.valid
            && self.radius == radius.to_bits()
            && self.window == window
            && self.goals == goals
        {
            return;
        }
        self.valid = true;
        self.goals.clear();
        self.goals.extend_from_slice(goals);
        self.radius = radius.to_bits();
        self.window = window;
        // A hair of slack so that a radius of exactly k cells (1.0 m / 0.05 m)
        // keeps the cells at distance k whatever the rounding of the division.
        let r2 = radius * radius + 1e-3;
        let r = radius.floor() as i32;
        self.offsets.clear();
        for dj in -r..=r {
            for di in -r..=r {
                let d2 = (di * di + dj * dj) as u32;
                if (d2 as f32) <= r2 {
                    self.offsets.push((di, dj, d2));
                }
            }
        }
        self.offsets.sort_by_key(|o| o.2);
        let [i0, j0, i1, j1] = window;
        let (ww, wh) = (i1.saturating_sub(i0), j1.saturating_sub(j0));
        self.reach = r;
        self.is_goal.clear();
        self.is_goal.resize(ww * wh, false);
        self.goal_cells.clear();
        for g in goals {
            let (gi, gj) = (g[0] as usize, g[1] as usize);
            if gi >= i0 && gj >= j0 && gi < i1 && gj < j1 {
                let k = (gj - j0) * ww + (gi - i0);
                if !self.is_goal[k] {
                    self.is_goal[k] = true;
                    self.goal_cells.push(((gi - i0) as i32, (gj - j0) as i32));
                }
            }
        }
        // Squared distance to the nearest goal cell, exact up to the cap: the
        // nearest goal cell of each row (a scan each way), then the least over the
        // rows within reach.
        let cap = (r as u32 + 1) * (r as u32 + 1) * 2;
        let far = r as usize + 1;
        let row_near = &mut self.row_near;
        row_near.clear();
        row_near.resize(ww * wh, far);
        for j in 0..wh {
            let row = &self.is_goal[j * ww..(j + 1) * ww];
            let near = &mut row_near[j * ww..(j + 1) * ww];
            let mut last: Option<usize> = None;
            for i in 0..ww {
                if row[i] {
                    last = Some(i);
                }
                if let Some(l) = last {
                    near[i] = (i - l).min(far);
                }
            }
            last = None;
            for i in (0..ww).rev() {
                if row[i] {
                    last = Some(i);
                }
                if let Some(l) = last {
                    near[i] = near[i].min(l - i);
                }
            }
        }
        self.nearest.clear();
        self.nearest.resize(ww * wh, cap);
        for j in 0..wh {
            for dj in j.saturating_sub(far)..(j + far + 1).min(wh) {
                let dy = j.abs_diff(dj) as u32;
                let (src, dst) = (&row_near[dj * ww..(dj + 1) * ww], j * ww);
                for (i, &dx) in src.iter().enumerate() {
                    if dx < far {
                        let d = (dx as u32) * (dx as u32) + dy * dy;
                        let v = &mut self.nearest[dst + i];
                        *v = (*v).min(d);
                    }
                }
            }
        }
    }

    /// The distances of the module doc into `out` (the window's cells, set to
    /// infinity beforehand wherever they are to be computed): of every cell, or
    /// only of those of `mask`. Cell by cell, the disc's goal cells nearest first
    /// from the nearest goal cell's distance on, until one is seen: by walking
    /// the disc's offsets, or — when the goal has far fewer cells than the disc
    /// (an object of a few cells, a 1 m disc of 1,257) — by sorting the goal
    /// cells within reach. The value is the least distance of a goal cell in
    /// sight either way (sight is a function of the two cells), so both give
    /// the same bits.
    fn fill(
        &self,
        mask: Option<&[bool]>,
        mut obstacle: impl FnMut(u32, u32) -> bool,
        out: &mut [f32],
    ) {
        let [i0, j0, i1, j1] = self.window;
        let (ww, wh) = (i1.saturating_sub(i0), j1.saturating_sub(j0));
        let Some(&(_, _, max_d2)) = self.offsets.last() else {
            return;
        };
        let by_goal_cells = self.goal_cells.len() * 4 < self.offsets.len();
        let mut within: Vec<(u32, i32, i32)> = Vec::new();
        for lj in 0..wh {
            for li in 0..ww {
                let k = lj * ww + li;
                if let Some(m) = mask {
                    if !m[k] {
                        continue;
                    }
                    out[k] = f32::INFINITY;
                }
                let near = self.nearest[k];
                if near > max_d2 {
                    continue;
                }
                let (i, j) = ((i0 + li) as u32, (j0 + lj) as u32);
                if obstacle(i, j) {
                    continue;
                }
                if by_goal_cells {
                    // The goal cells inside the disc's offsets (the same box and
                    // bound), nearest first.
                    within.clear();
                    let (li, lj) = (li as i32, lj as i32);
                    let r = self.reach;
                    for &(gi, gj) in &self.goal_cells {
                        let (di, dj) = (gi - li, gj - lj);
                        if di.abs() > r || dj.abs() > r {
                            continue;
                        }
                        let d2 = (di * di + dj * dj) as u32;
                        if d2 <= max_d2 {
                            within.push((d2, gi, gj));
                        }
                    }
                    within.sort_unstable_by_key(|c| c.0);
                    for &(d2, gi, gj) in &within {
                        let g = [(i0 as i32 + gi) as u32, (j0 as i32 + gj) as u32];
                        if line_of_sight([i, j], g, &mut obstacle) {
                            out[k] = (d2 as f32).sqrt();
                            break;
                        }
                    }
                    continue;
                }
                let from = self.offsets.partition_point(|o| o.2 < near);
                for &(di, dj, d2) in &self.offsets[from..] {
                    let (gi, gj) = (li as i64 + di as i64, lj as i64 + dj as i64);
                    if gi < 0 || gj < 0 || gi >= ww as i64 || gj >= wh as i64 {
                        continue;
                    }
                    if !self.is_goal[gj as usize * ww + gi as usize] {
                        continue;
                    }
                    let g = [(i0 as i64 + gi) as u32, (j0 as i64 + gj) as u32];
                    if line_of_sight([i, j], g, &mut obstacle) {
                        out[k] = (d2 as f32).sqrt();
                        break;
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A grid from rows of text, row j = line j: `#` obstacle, anything else free.
    fn grid<'a>(rows: &'a [&'a str]) -> impl Fn(u32, u32) -> bool + 'a {
        move |i, j| rows[j as usize].as_bytes()[i as usize] == b'#'
    }

    #[test]
    fn free_segments_see_and_a_table_under_the_goal_does_not_block() {
        let g = grid(&[
            "..........", //
            "......###.",
            "......###.",
            "..........",
        ]);
        // Across free cells to a free cell.
        assert!(line_of_sight([0, 0], [5, 3], &g));
        assert!(line_of_sight([9, 3], [0, 3], &g));
        assert!(line_of_sight([3, 3], [3, 3], &g));
        // Over the table's edge to a goal cell on the table.
        assert!(line_of_sight([2, 1], [7, 1], &g));
        assert!(line_of_sight([7, 3], [7, 1], &g));
        assert!(line_of_sight([4, 3], [8, 1], &g));
        // To a free cell on the far side of the table: obstacle, then free.
        assert!(!line_of_sight([2, 1], [9, 1], &g));
    }

    #[test]
    fn a_wall_in_between_blocks() {
        let g = grid(&[
            "...#......", //
            "...#..##..",
            "...#..##..",
            "...#......",
        ]);
        // A wall, then free cells, then the table: obstacle, free, obstacle.
        assert!(!line_of_sight([0, 1], [6, 1], &g));
        // A wall with the goal cell right behind it.
        assert!(!line_of_sight([0, 2], [5, 2], &g));
        // A goal cell in the wall itself is the end of the run: seen.
        assert!(line_of_sight([0, 2], [3, 2], &g));
        // From the near side of the table, no wall in between.
        assert!(line_of_sight([5, 0], [7, 2], &g));
    }

    #[test]
    fn diagonal_walls_touching_at_corners_block() {
        let g = grid(&[
            "#....", //
            ".#...", "..#..", "...#.", "....#",
        ]);
        // Across the diagonal wall at (2, 2), with free cells on both sides.
        assert!(!line_of_sight([0, 4], [4, 0], &g));
        assert!(!line_of_sight([0, 2], [3, 1], &g));
        // Beside the wall on its free side; a segment that only grazes a wall
        // cell's corner counts as crossing it (conservative).
        assert!(line_of_sight([2, 0], [4, 2], &g));
        assert!(!line_of_sight([1, 0], [4, 3], &g));
        // Through the corner point between two wall cells that touch only there.
        let g = grid(&[
            ".#.", //
            "#..", "...",
        ]);
        assert!(!line_of_sight([0, 0], [2, 2], &g));
        assert!(!line_of_sight([2, 2], [0, 0], &g));
        // Grazing a single obstacle's corner counts as crossing it.
        let g = grid(&[
            ".#.", //
            "...", "...",
        ]);
        assert!(!line_of_sight([0, 0], [2, 2], &g));
        assert!(line_of_sight([0, 1], [2, 2], &g));
    }

    #[test]
    fn approach_distances_keep_only_cells_with_a_line_of_sight() {
        // A table (goal on it at (5, 2)) and a wall at column 8 with free cells
        // behind it, all within 4 cells of the goal.
        let rows = [
            "........#..", //
            "........#..",
            "....###.#..",
            "....###.#..",
            "........#..",
            "........#..",
        ];
        let g = grid(&rows);
        let mut out = Vec::new();
        let mut scratch = ApproachScratch::default();
        approach_distances(&[[5, 2]], 4.0, [0, 0, 11, 6], &g, &mut out, &mut scratch);
        let at = |i: usize, j: usize| out[j * 11 + i];
        // Next to the table, over its edge: distance to the goal cell.
        assert_eq!(at(3, 2), 2.0);
        assert_eq!(at(5, 0), 2.0);
        assert!((at(7, 1) - 5f32.sqrt()).abs() < 1e-6);
        // On the table (obstacle), outside the radius, behind the wall: none.
        assert_eq!(at(4, 2), f32::INFINITY);
        assert_eq!(at(0, 0), f32::INFINITY);
        assert_eq!(at(9, 2), f32::INFINITY);
        assert_eq!(at(9, 3), f32::INFINITY);
        // Exactly on the radius counts.
        assert_eq!(at(1, 2), 4.0);
        // Of two goal cells, the nearer one that is seen.
        approach_distances(
            &[[5, 2], [9, 2]],
            4.0,
            [0, 0, 11, 6],
            &g,
            &mut out,
            &mut scratch,
        );
        let at = |i: usize, j: usize| out[j * 11 + i];
        assert_eq!(at(10, 2), 1.0);
        assert_eq!(at(7, 2), 2.0);
        // A window that leaves the goal out gives nothing.
        approach_distances(&[[5, 2]], 4.0, [6, 0, 11, 6], &g, &mut out, &mut scratch);
        assert!(out.iter().all(|d| d.is_infinite()));
    }
}

#[cfg(test)]
mod after_edits {
    use super::*;
    use proptest::prelude::*;

    const W: usize = 26;
    const H: usize = 21;

    /// The module doc's definition, goal cell by goal cell: every cell of a goal
    /// cell's disc that is not an obstacle and sees it takes the distance if less.
    fn reference(goals: &[[u32; 2]], radius: f32, win: [usize; 4], obst: &[bool]) -> Vec<f32> {
        let [i0, j0, i1, j1] = win;
        let ww = i1 - i0;
        let mut out = vec![f32::INFINITY; ww * (j1 - j0)];
        let r2 = radius * radius + 1e-3;
        let r = radius.floor() as i64;
        let ob = |i: u32, j: u32| obst[j as usize * W + i as usize];
        for &g in goals {
            let (gi, gj) = (g[0] as i64, g[1] as i64);
            if gi < i0 as i64 || gj < j0 as i64 || gi >= i1 as i64 || gj >= j1 as i64 {
                continue;
            }
            for j in (gj - r).max(j0 as i64)..(gj + r + 1).min(j1 as i64) {
                for i in (gi - r).max(i0 as i64)..(gi + r + 1).min(i1 as i64) {
                    let d2 = ((i - gi).pow(2) + (j - gj).pow(2)) as f32;
                    let k = (j as usize - j0) * ww + (i as usize - i0);
                    if d2 > r2 || ob(i as u32, j as u32) {
                        continue;
                    }
                    if d2.sqrt() < out[k] && line_of_sight([i as u32, j as u32], g, ob) {
                        out[k] = d2.sqrt();
                    }
                }
            }
        }
        out
    }

    fn fresh(goals: &[[u32; 2]], radius: f32, win: [usize; 4], obst: &[bool]) -> Vec<f32> {
        let mut out = Vec::new();
        let mut scratch = ApproachScratch::default();
        approach_distances(
            goals,
            radius,
            win,
            |i, j| obst[j as usize * W + i as usize],
            &mut out,
            &mut scratch,
        );
        out
    }

    fn bits(v: &[f32]) -> Vec<u32> {
        v.iter().map(|d| d.to_bits()).collect()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(400))]

        /// A fresh call gives the definition's distances, and bringing them up to
        /// date after flipped cells gives a fresh call's, bit for bit: walls and
        /// tables built and torn down near and far from the goal cells, radii
        /// whole and fractional, windows that clip, one scratch for the whole run.
        #[test]
        fn updates_equal_a_fresh_call(
            cells in proptest::collection::vec(0u8..16, W * H),
            density in 1u8..8,
            goals in proptest::collection::vec((0u32..W as u32, 0u32..H as u32), 1..40),
            radius in prop_oneof![Just(4.0f32), Just(6.0f32), 0.0f32..9.0],
            win in (0usize..6, 0usize..6, 18usize..=W, 15usize..=H),
            edits in proptest::collection::vec(
                proptest::collection::vec((0u32..W as u32, 0u32..H as u32), 1..8),
                1..4,
            ),
        ) {
            let win = [win.0, win.1, win.2, win.3];
            let goals: Vec<[u32; 2]> = goals.into_iter().map(|(i, j)| [i, j]).collect();
            // Sparse to dense obstacle maps (density 1: one cell in 16).
            let mut obst: Vec<bool> = cells.iter().map(|&c| c < density).collect();
            let mut out = fresh(&goals, radius, win, &obst);
            prop_assert_eq!(bits(&out), bits(&reference(&goals, radius, win, &obst)));
            let mut scratch = ApproachScratch::default();
            // The same updates recomputing the whole box around each flipped cell.
            let mut out_whole = out.clone();
            let mut scratch_whole = ApproachScratch { whole_boxes: true, ..Default::default() };
            for edit in edits {
                let mut changed = Vec::new();
                for (i, j) in edit {
                    let (iu, ju) = (i as usize, j as usize);
                    // The caller reports cells inside the window.
                    if iu < win[0] || ju < win[1] || iu >= win[2] || ju >= win[3] {
                        continue;
                    }
                    let k = ju * W + iu;
                    obst[k] = !obst[k];
                    if !changed.contains(&[i, j]) {
                        changed.push([i, j]);
                    } else {
                        changed.retain(|c| c != &[i, j]);
                    }
                }
                for (out, scratch) in [(&mut out, &mut scratch), (&mut out_whole, &mut scratch_whole)] {
                    approach_distances_after(
                        &goals,
                        radius,
                        win,
                        &changed,
                        |i, j| obst[j as usize * W + i as usize],
                        out,
                        scratch,
                    );
                    prop_assert_eq!(bits(out), bits(&reference(&goals, radius, win, &obst)));
                }
            }
        }
    }

    #[test]
    fn a_flipped_cell_at_the_radius_changes_what_it_should() {
        // A goal at (10, 5), radius 6: a wall cell put right beside the agent's
        // cell six cells away hides it; one cell short of the reach is recomputed.
        let mut obst = vec![false; W * H];
        let win = [0, 0, W, H];
        let mut out = fresh(&[[10, 5]], 6.0, win, &obst);
        assert_eq!(out[5 * W + 4], 6.0);
        obst[5 * W + 5] = true;
        let mut scratch = ApproachScratch::default();
        approach_distances_after(
            &[[10, 5]],
            6.0,
            win,
            &[[5, 5]],
            |i, j| obst[j as usize * W + i as usize],
            &mut out,
            &mut scratch,
        );
        assert_eq!(out[5 * W + 4], f32::INFINITY);
        assert_eq!(bits(&out), bits(&fresh(&[[10, 5]], 6.0, win, &obst)));
    }
}
