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
/// stays in it).
pub fn approach_distances(
    goals: &[[u32; 2]],
    radius: f32,
    window: [usize; 4],
    mut obstacle: impl FnMut(u32, u32) -> bool,
    out: &mut Vec<f32>,
) {
    let [i0, j0, i1, j1] = window;
    let ww = i1.saturating_sub(i0);
    let wh = j1.saturating_sub(j0);
    out.clear();
    out.resize(ww * wh, f32::INFINITY);
    if radius.is_nan() || radius < 0.0 {
        return;
    }
    // A hair of slack so that a radius of exactly k cells (1.0 m / 0.05 m) keeps
    // the cells at distance k whatever the rounding of the division.
    let r2 = radius * radius + 1e-3;
    let r = radius.floor() as i64;
    for &g in goals {
        let (gi, gj) = (g[0] as usize, g[1] as usize);
        if gi < i0 || gj < j0 || gi >= i1 || gj >= j1 {
            continue;
        }
        for dj in -r..=r {
            let j = gj as i64 + dj;
            if j < j0 as i64 || j >= j1 as i64 {
                continue;
            }
            for di in -r..=r {
                let i = gi as i64 + di;
                if i < i0 as i64 || i >= i1 as i64 {
                    continue;
                }
                let d2 = (di * di + dj * dj) as f32;
                if d2 > r2 {
                    continue;
                }
                let k = (j as usize - j0) * ww + (i as usize - i0);
                let e = d2.sqrt();
                // The cheap test first: only a nearer goal cell can improve a cell.
                if e >= out[k] || obstacle(i as u32, j as u32) {
                    continue;
                }
                if line_of_sight([i as u32, j as u32], g, &mut obstacle) {
                    out[k] = e;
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
        approach_distances(&[[5, 2]], 4.0, [0, 0, 11, 6], &g, &mut out);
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
        approach_distances(&[[5, 2], [9, 2]], 4.0, [0, 0, 11, 6], &g, &mut out);
        let at = |i: usize, j: usize| out[j * 11 + i];
        assert_eq!(at(10, 2), 1.0);
        assert_eq!(at(7, 2), 2.0);
        // A window that leaves the goal out gives nothing.
        approach_distances(&[[5, 2]], 4.0, [6, 0, 11, 6], &g, &mut out);
        assert!(out.iter().all(|d| d.is_infinite()));
    }
}
