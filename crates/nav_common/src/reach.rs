//! Geodesic reach from one cell of a top-down map: how far the agent has to drive to
//! get within view of a set of goal cells.
//!
//! [`Reach::solve`] marches one geodesic distance field ([`Fmm`], second order) from
//! the start cell over a window of the map, once; [`Reach::approach_distance`]
//! then answers, for any set of goal cells, the path length to the nearest cell from
//! which a planner's approach goal (`nav_common::approach`) would count as reached:
//!
//! * the **approach cells** of the goals — non-obstacle cells within the radius of a
//!   goal cell with a line of sight to it (as `approach::approach_distances` finds
//!   them) — and the least field value over them;
//! * when none of them is reachable, every non-obstacle cell within the radius (the
//!   same fallback as the `fmm_planner`'s: a viewpoint in a pocket between the
//!   furniture and a wall);
//! * `None` when neither is reachable.
//!
//! The field runs over cells for which `obstacle` is false (unknown cells should
//! count as free, as the planner does) and 4-connected moves; the start cell is
//! passable whatever the map says (the agent stands there), and the cells within two
//! of it that it sees start with their straight-line distance (no start-up error).
//! The result is a path length in metres from the start cell's centre to the
//! approach cell's centre, with the fast-marching error of [`crate::fmm`]: a tenth
//! of a cell in the open, about a cell more for each wall corner the path rounds
//! (a corner restarts the front).
//!
//! **Coarsening.** With `factor` > 1 the field is marched on blocks of `factor ×
//! factor` cells, a block blocked when any of its cells is an obstacle (so walls
//! stay closed), which divides the cost by about `factor²`; a cell then reads the
//! value of its block, within `factor · cell_size · √2 / 2` of the fine value, and
//! cells in a block touching an obstacle read infinity (the approach cells further
//! out carry the answer). `factor` 1 is the plain field.

use crate::approach::line_of_sight;
use crate::fmm::{Fmm, FmmError};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Blocks around the start seeded with their straight-line distance.
const START_SEEDS: i64 = 2;

/// A geodesic distance field from one start cell over a window of the map.
#[derive(Debug, Clone)]
pub struct Reach {
    /// The window in map cells, `[i0, j0, i1, j1)`.
    window: [usize; 4],
    factor: usize,
    /// Blocks per row.
    bw: usize,
    /// Metres, one value per block, row-major.
    field: Vec<f32>,
}

impl Reach {
    /// Marches the field from `start` over `window` (clipped to the
    /// `map_w × map_h` map and grown to hold `start`), `resolution` metres a cell,
    /// on blocks of `factor` cells (at least 1). `obstacle(i, j)` is asked in map
    /// coordinates, inside the window only.
    #[allow(clippy::too_many_arguments)] // the map's geometry, the window, the rule
    pub fn solve(
        fmm: &mut Fmm,
        map_w: usize,
        map_h: usize,
        resolution: f32,
        window: [usize; 4],
        factor: usize,
        start: [u32; 2],
        mut obstacle: impl FnMut(u32, u32) -> bool,
    ) -> Result<Reach, FmmError> {
        let f = factor.max(1);
        let (si, sj) = (start[0] as usize, start[1] as usize);
        let i0 = window[0].min(si).min(map_w);
        let j0 = window[1].min(sj).min(map_h);
        let i1 = window[2].max(si + 1).min(map_w);
        let j1 = window[3].max(sj + 1).min(map_h);
        let (ww, wh) = (i1.saturating_sub(i0), j1.saturating_sub(j0));
        let (bw, bh) = (ww.div_ceil(f), wh.div_ceil(f));
        let mut passable = vec![true; bw * bh];
        for j in j0..j1 {
            let brow = (j - j0) / f * bw;
            for i in i0..i1 {
                let b = brow + (i - i0) / f;
                if passable[b] && obstacle(i as u32, j as u32) {
                    passable[b] = false;
                }
            }
        }
        let mut reach = Reach {
            window: [i0, j0, i1, j1],
            factor: f,
            bw,
            field: vec![f32::INFINITY; bw * bh],
        };
        let Some(sb) = reach.block(start) else {
            return Ok(reach);
        };
        passable[sb] = true;
        // The start's neighbourhood carries its exact straight-line distances (where
        // the line is clear), which removes the march's start-up error.
        let (bi, bj) = ((sb % bw) as i64, (sb / bw) as i64);
        let mut seeds = Vec::new();
        for dj in -START_SEEDS..=START_SEEDS {
            for di in -START_SEEDS..=START_SEEDS {
                let (i, j) = (bi + di, bj + dj);
                let d2 = di * di + dj * dj;
                if i < 0 || j < 0 || i >= bw as i64 || j >= bh as i64 || d2 > START_SEEDS.pow(2) {
                    continue;
                }
                let k = j as usize * bw + i as usize;
                let clear = line_of_sight([bi as u32, bj as u32], [i as u32, j as u32], |a, b| {
                    !passable[b as usize * bw + a as usize]
                });
                if passable[k] && clear {
                    seeds.push((k, (d2 as f32).sqrt() * resolution * f as f32));
                }
            }
        }
        let field = fmm.solve(&passable, bw, bh, resolution * f as f32, &seeds)?;
        reach.field.copy_from_slice(field);
        Ok(reach)
    }

    /// The window the field covers, map cells `[i0, j0, i1, j1)`.
    pub fn window(&self) -> [usize; 4] {
        self.window
    }

    fn block(&self, c: [u32; 2]) -> Option<usize> {
        let [i0, j0, i1, j1] = self.window;
        let (i, j) = (c[0] as usize, c[1] as usize);
        if i < i0 || j < j0 || i >= i1 || j >= j1 {
            return None;
        }
        Some((j - j0) / self.factor * self.bw + (i - i0) / self.factor)
    }

    /// Path length from the start to cell `c`, metres; infinity when `c` is an
    /// obstacle, unreachable or outside the window.
    pub fn at(&self, c: [u32; 2]) -> f32 {
        self.block(c).map_or(f32::INFINITY, |b| self.field[b])
    }

    /// The path length from the start to the nearest cell within view of one of
    /// `goals` (`radius` in cells; see the module doc), or `None` if no such cell is
    /// reachable. `obstacle` is the rule the field was solved with.
    ///
    /// The cells around the goals are tried in increasing path length, and the
    /// first that qualifies is the answer, so that a goal in plain view costs a
    /// sort of the cells within its radius and a few line-of-sight tests.
    pub fn approach_distance(
        &self,
        goals: &[[u32; 2]],
        radius: f32,
        mut obstacle: impl FnMut(u32, u32) -> bool,
    ) -> Option<f32> {
        if goals.is_empty() || radius.is_nan() || radius < 0.0 {
            return None;
        }
        let [wi0, wj0, wi1, wj1] = self.window;
        let r = radius.ceil() as usize;
        // The goals' bounding box grown by the radius, inside the field's window.
        let (mut i0, mut j0, mut i1, mut j1) = (usize::MAX, usize::MAX, 0, 0);
        for g in goals {
            i0 = i0.min(g[0] as usize);
            j0 = j0.min(g[1] as usize);
            i1 = i1.max(g[0] as usize + 1);
            j1 = j1.max(g[1] as usize + 1);
        }
        let win = [
            i0.saturating_sub(r).max(wi0),
            j0.saturating_sub(r).max(wj0),
            i1.saturating_add(r).min(wi1),
            j1.saturating_add(r).min(wj1),
        ];
        if win[0] >= win[2] || win[1] >= win[3] {
            return None;
        }
        // A hair of slack, as in `approach_distances`.
        let r2 = radius * radius + 1e-3;
        let within = |c: [u32; 2], g: [u32; 2]| {
            let (di, dj) = (c[0] as f32 - g[0] as f32, c[1] as f32 - g[1] as f32);
            di * di + dj * dj <= r2
        };
        // Which cells of the box lie within the radius of some goal: per goal and
        // row, an interval of the row, summed as a difference array. It is what
        // `within` says cell by cell (the same f32 test, exact while the squared
        // distances are below 2^24), at a cost of the goals times the rows of a
        // disc instead of the goals times the box. Beyond that radius (over 200 m
        // on a 5 cm grid) every cell is tested against every goal, as before.
        let bw = win[2] - win[0];
        let bh = win[3] - win[1];
        let masked = r <= MASK_RADIUS;
        let mut near = vec![0i32; if masked { (bw + 1) * bh } else { 0 }];
        // A disc row's half width depends only on its offset from the goal's row:
        // worked out once per offset, not once per goal and row.
        let widths: Vec<Option<i64>> = (0..if masked { r + 1 } else { 0 })
            .map(|d| {
                let dj = d as f32;
                half_width(r2 - dj * dj, r as i64)
            })
            .collect();
        for g in goals.iter().filter(|_| masked) {
            let (gi, gj) = (g[0] as i64, g[1] as i64);
            for j in (gj - r as i64).max(win[1] as i64)..(gj + r as i64 + 1).min(win[3] as i64) {
                let Some(w) = widths[(j - gj).unsigned_abs() as usize] else {
                    continue;
                };
                let a = (gi - w).max(win[0] as i64);
                let b = (gi + w + 1).min(win[2] as i64);
                if a < b {
                    let row = (j as usize - win[1]) * (bw + 1);
                    near[row + a as usize - win[0]] += 1;
                    near[row + b as usize - win[0]] -= 1;
                }
            }
        }
        // Reachable free cells of the box within the radius, nearest first: the
        // answer is the least path length of a qualifying cell, so only these
        // need sorting.
        let mut cand: Vec<(f32, [u32; 2])> = Vec::new();
        for j in win[1]..win[3] {
            let row = (j - win[1]) * (bw + 1);
            let mut cover = 0;
            for i in win[0]..win[2] {
                let c = [i as u32, j as u32];
                if masked {
                    cover += near[row + i - win[0]];
                    if cover == 0 {
                        continue;
                    }
                } else if !goals.iter().any(|&g| within(c, g)) {
                    continue;
                }
                let v = self.at(c);
                if v.is_finite() && !obstacle(c[0], c[1]) {
                    cand.push((v, c));
                }
            }
        }
        // Nearest first, lazily: most regions are in plain view of their nearest
        // candidates, so a heap (built in linear time, popped a few times) does
        // what a sort of every candidate did. The answer is a value, so the order
        // among equal values does not matter. Path lengths are >= 0, whose bits
        // order like the numbers.
        let mut order: BinaryHeap<Reverse<u64>> = cand
            .iter()
            .enumerate()
            .map(|(p, &(v, _))| Reverse((u64::from(v.to_bits()) << 32) | p as u64))
            .collect();
        let least = order
            .peek()
            .map(|&Reverse(k)| cand[(k & 0xffff_ffff) as usize].0);
        // A viewpoint: within the radius of a goal cell, with a line of sight.
        while let Some(Reverse(k)) = order.pop() {
            let (v, c) = cand[(k & 0xffff_ffff) as usize];
            if goals
                .iter()
                .any(|&g| within(c, g) && line_of_sight(c, g, &mut obstacle))
            {
                return Some(v);
            }
        }
        // None reachable: any free cell within the radius.
        least
    }
}

/// Radii (cells) up to which `approach_distance` uses its interval mask: the
/// squared distances it compares stay below 2^24, exact in f32.
const MASK_RADIUS: usize = 2048;

/// The largest `w` in `0..=max` with `w² <= room` (the f32 test of `within`, whose
/// operands are integers below 2^24 for `max` ≤ [`MASK_RADIUS`], so exact), or
/// `None` if even 0 fails.
fn half_width(room: f32, max: i64) -> Option<i64> {
    if room.is_nan() || room < 0.0 {
        return None;
    }
    let mut w = (room.sqrt() as i64).min(max);
    while w > 0 && (w * w) as f32 > room {
        w -= 1;
    }
    while w < max && ((w + 1) * (w + 1)) as f32 <= room {
        w += 1;
    }
    Some(w)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A grid from rows of text, row j = line j: `#` obstacle, anything else free.
    fn grid<'a>(rows: &'a [&'static str]) -> impl Fn(u32, u32) -> bool + Clone + 'a {
        move |i, j| rows[j as usize].as_bytes()[i as usize] == b'#'
    }

    fn solve(rows: &[&'static str], start: [u32; 2], factor: usize) -> Reach {
        let (w, h) = (rows[0].len(), rows.len());
        Reach::solve(
            &mut Fmm::new(),
            w,
            h,
            0.1,
            [0, 0, w, h],
            factor,
            start,
            grid(rows),
        )
        .unwrap()
    }

    /// A wall across the map with one gap at its end: the path goes round it.
    const WALL: [&str; 9] = [
        "....................",
        "....................",
        "....................",
        "....................",
        "###################.",
        "....................",
        "....................",
        "....................",
        "....................",
    ];

    #[test]
    fn the_distance_goes_round_a_wall_not_through_it() {
        let r = solve(&WALL, [2, 2], 1);
        // Straight along a row: exact.
        assert!((r.at([12, 2]) - 1.0).abs() < 1e-4, "{}", r.at([12, 2]));
        // Through the wall the goal (2, 6) is 0.4 m away; round the gap at column
        // 19 it is the taut string (2,2) → (19,4) corner region → (2,6).
        let around = 2.0 * ((17f32.powi(2) + 2f32.powi(2)).sqrt() * 0.1);
        let d = r.at([2, 6]);
        assert!(d > 3.0, "{d} went through the wall");
        assert!((d - around).abs() < 0.25, "{d} vs {around}");
        // The wall itself is not passable.
        assert_eq!(r.at([5, 4]), f32::INFINITY);
    }

    #[test]
    fn approach_distance_is_the_path_to_the_nearest_viewpoint() {
        // A table (obstacle) south of the wall; the goal stands on it.
        let mut rows = WALL;
        rows[7] = "......###...........";
        let r = solve(&rows, [2, 2], 1);
        let g = grid(&rows);
        // Radius 1 cell: the viewpoints are the free cells next to the table cell
        // (7, 7): (7, 6), (7, 8); (6, 7) and (8, 7) are table. The nearest from the
        // start goes round the wall's end to (7, 6).
        let d = r.approach_distance(&[[7, 7]], 1.0, &g).unwrap();
        assert!((d - r.at([7, 6])).abs() < 1e-6, "{d}");
        assert!(
            d > 2.0 * (12f32.powi(2) + 2f32.powi(2)).sqrt() * 0.1 - 0.2,
            "{d}"
        );
        // The same goal from north of the wall with a radius that reaches over it:
        // the wall blocks the line of sight, so the cells north of the wall do not
        // count and the answer is still south of it.
        let d3 = r.approach_distance(&[[7, 7]], 4.0, &g).unwrap();
        assert!(d3 > 2.0, "{d3}: a viewpoint behind the wall was taken");
        assert!(d3 <= d + 1e-6);
    }

    #[test]
    fn an_enclosed_goal_is_unreachable() {
        let rows = [
            "..........",
            "..#####...",
            "..#...#...",
            "..#...#...",
            "..#####...",
            "..........",
        ];
        let r = solve(&rows, [0, 0], 1);
        assert_eq!(r.at([4, 3]), f32::INFINITY);
        assert_eq!(r.approach_distance(&[[4, 3]], 1.0, grid(&rows)), None);
        // A radius reaching out of the box finds the outside (unsighted fallback:
        // no line of sight crosses the box's wall), so it is reachable.
        let d = r.approach_distance(&[[4, 3]], 3.0, grid(&rows));
        assert!(d.is_some_and(|d| d.is_finite()), "{d:?}");
        // Goals outside the window: nothing.
        assert_eq!(r.approach_distance(&[[40, 40]], 2.0, grid(&rows)), None);
    }

    /// The rule before the interval mask: every reachable free cell of the box,
    /// sorted, each tested against every goal.
    fn reference(
        r: &Reach,
        goals: &[[u32; 2]],
        radius: f32,
        mut obstacle: impl FnMut(u32, u32) -> bool,
    ) -> Option<f32> {
        let [wi0, wj0, wi1, wj1] = r.window;
        let rc = radius.ceil() as usize;
        let i0 = goals.iter().map(|g| g[0] as usize).min()?;
        let j0 = goals.iter().map(|g| g[1] as usize).min()?;
        let i1 = goals.iter().map(|g| g[0] as usize + 1).max()?;
        let j1 = goals.iter().map(|g| g[1] as usize + 1).max()?;
        let mut cand = Vec::new();
        for j in j0.saturating_sub(rc).max(wj0)..j1.saturating_add(rc).min(wj1) {
            for i in i0.saturating_sub(rc).max(wi0)..i1.saturating_add(rc).min(wi1) {
                let c = [i as u32, j as u32];
                let v = r.at(c);
                if v.is_finite() && !obstacle(c[0], c[1]) {
                    cand.push((v, c));
                }
            }
        }
        cand.sort_by(|a, b| a.0.total_cmp(&b.0));
        let r2 = radius * radius + 1e-3;
        let within = |c: [u32; 2], g: [u32; 2]| {
            let (di, dj) = (c[0] as f32 - g[0] as f32, c[1] as f32 - g[1] as f32);
            di * di + dj * dj <= r2
        };
        for &(v, c) in &cand {
            if goals
                .iter()
                .any(|&g| within(c, g) && line_of_sight(c, g, &mut obstacle))
            {
                return Some(v);
            }
        }
        cand.iter()
            .find(|(_, c)| goals.iter().any(|&g| within(*c, g)))
            .map(|e| e.0)
    }

    use proptest::prelude::{prop_oneof, Just};

    proptest::proptest! {
        /// Random clutter, goals and radii (fractional ones too, as metres over a
        /// resolution give): the interval mask answers what testing every cell of
        /// the box against every goal answers, bit for bit.
        #[test]
        fn approach_distance_equals_the_cell_by_cell_rule(
            seed in 0u64..u64::MAX,
            density in 0.0f64..0.45,
            n_goals in 1usize..12,
            radius in prop_oneof![0.0f32..9.0, Just(3000.0f32), Just(1e12f32), Just(f32::INFINITY)],
            factor in 1usize..3,
        ) {
            let (w, h) = (40usize, 32usize);
            let mut x = seed | 1;
            let mut next = move || {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                x
            };
            let blocked: Vec<bool> = (0..w * h)
                .map(|_| (next() % 10_000) as f64 / 10_000.0 < density)
                .collect();
            let obstacle = |i: u32, j: u32| blocked[j as usize * w + i as usize];
            let start = [(next() % w as u64) as u32, (next() % h as u64) as u32];
            // Goals clustered like a region's outline, some off the field's window.
            let (ci, cj) = (next() % w as u64, next() % h as u64);
            let goals: Vec<[u32; 2]> = (0..n_goals)
                .map(|_| {
                    let i = (ci + next() % 7).min(w as u64 - 1);
                    let j = (cj + next() % 5).min(h as u64 - 1);
                    [i as u32, j as u32]
                })
                .collect();
            let window = [3, 2, w - 4, h - 3];
            let r = Reach::solve(&mut Fmm::new(), w, h, 0.05, window, factor, start, obstacle)
                .unwrap();
            let got = r.approach_distance(&goals, radius, obstacle);
            let want = reference(&r, &goals, radius, obstacle);
            proptest::prop_assert_eq!(got.map(f32::to_bits), want.map(f32::to_bits));
        }
    }

    #[test]
    fn a_coarse_field_keeps_walls_and_stays_close() {
        // The wall with a gap four cells wide.
        let mut rows = WALL;
        rows[4] = "################....";
        let fine = solve(&rows, [2, 2], 1);
        let coarse = solve(&rows, [2, 2], 2);
        assert_eq!(coarse.at([5, 4]), f32::INFINITY);
        // Cells in blocks clear of the wall: within a block's half diagonal plus
        // the march error.
        for c in [[12, 2], [2, 7], [16, 8], [18, 0]] {
            let (a, b) = (fine.at(c), coarse.at(c));
            assert!((a - b).abs() < 0.25, "{c:?}: {a} vs {b}");
        }
        // The start inside an obstacle block is still a start.
        let r = solve(&rows, [3, 4], 2);
        assert_eq!(r.at([3, 4]), 0.0);
    }
}
