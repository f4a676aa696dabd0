//! The traversability grid: a cell is free when its centre is inside the house and the
//! agent's disc (radius [`AGENT_RADIUS`]) centred there touches no solid that reaches
//! below the agent's height.
//!
//! Pure house geometry, so it lives with the house: validation and the generator need
//! it, and `truth` (goal distances, metrics) builds on it — the dependency runs
//! truth → scene only. `truth` re-exports it for its callers.

use nav_common::GridGeom;

use super::house::{point_in_polygon, House};
use super::solids::Solids;

/// Agent radius, metres (SemExp / habitat ObjectNav).
pub const AGENT_RADIUS: f64 = 0.18;
/// Agent body height, metres: solids whose bottom is above this do not block it
/// (lintels over doorways at 2 m, say).
pub const AGENT_HEIGHT: f64 = 0.88;
/// Ground-truth grid resolution, metres.
pub const GRID_RES: f64 = 0.05;

#[derive(Debug, Clone)]
pub struct Traversability {
    pub geom: GridGeom,
    /// Row-major, `true` where the agent's centre may be.
    pub free: Vec<bool>,
    /// Row-major, `true` where the cell centre is inside some room outline.
    pub inside: Vec<bool>,
}

impl Traversability {
    pub fn build(house: &House, solids: &Solids) -> Self {
        Self::build_with(house, solids, GRID_RES, AGENT_RADIUS)
    }

    pub fn build_with(house: &House, solids: &Solids, res: f64, radius: f64) -> Self {
        let geom = GridGeom::covering(solids.bounds, res, 4);
        let mut inside = vec![false; geom.len()];
        for room in &house.rooms {
            let mut b = [f64::MAX, f64::MAX, f64::MIN, f64::MIN];
            for p in &room.outline {
                b = [
                    b[0].min(p[0]),
                    b[1].min(p[1]),
                    b[2].max(p[0]),
                    b[3].max(p[1]),
                ];
            }
            let (is, js) = geom.cells_in(b);
            for j in js {
                for i in is.clone() {
                    if point_in_polygon(geom.center(i, j), &room.outline) {
                        inside[geom.index(i, j)] = true;
                    }
                }
            }
        }
        let mut free = inside.clone();
        for s in &solids.solids {
            if s.z0 >= AGENT_HEIGHT {
                continue;
            }
            let b = s.bounds();
            let (is, js) =
                geom.cells_in([b[0] - radius, b[1] - radius, b[2] + radius, b[3] + radius]);
            for j in js {
                for i in is.clone() {
                    let k = geom.index(i, j);
                    if free[k] && s.footprint_distance(geom.center(i, j)) <= radius {
                        free[k] = false;
                    }
                }
            }
        }
        Traversability { geom, free, inside }
    }

    /// Whether the agent's centre may be at world point `p`.
    pub fn is_free(&self, p: [f64; 2]) -> bool {
        self.geom
            .cell(p)
            .is_some_and(|(i, j)| self.free[self.geom.index(i, j)])
    }

    /// Free area in square metres.
    pub fn free_area(&self) -> f64 {
        self.free.iter().filter(|&&f| f).count() as f64 * self.geom.res * self.geom.res
    }

    /// Labels the 8-connected components of free cells; returns (labels, count) with
    /// `u32::MAX` on blocked cells and labels ordered by size, largest = 0.
    pub fn components(&self) -> (Vec<u32>, usize) {
        let g = &self.geom;
        let mut label = vec![u32::MAX; g.len()];
        let mut sizes = Vec::new();
        let mut stack = Vec::new();
        for start in 0..g.len() {
            if !self.free[start] || label[start] != u32::MAX {
                continue;
            }
            let id = sizes.len() as u32;
            let mut size = 0usize;
            label[start] = id;
            stack.push(start);
            while let Some(k) = stack.pop() {
                size += 1;
                let (i, j) = g.cell_of_index(k);
                for dj in -1i64..=1 {
                    for di in -1i64..=1 {
                        let (ni, nj) = (i as i64 + di, j as i64 + dj);
                        if ni < 0 || nj < 0 || ni >= g.width as i64 || nj >= g.height as i64 {
                            continue;
                        }
                        let n = g.index(ni as usize, nj as usize);
                        if self.free[n] && label[n] == u32::MAX {
                            label[n] = id;
                            stack.push(n);
                        }
                    }
                }
            }
            sizes.push(size);
        }
        // Renumber so that 0 is the largest component.
        let mut order: Vec<usize> = (0..sizes.len()).collect();
        order.sort_by(|&a, &b| sizes[b].cmp(&sizes[a]).then(a.cmp(&b)));
        let mut rank = vec![0u32; sizes.len()];
        for (r, &o) in order.iter().enumerate() {
            rank[o] = r as u32;
        }
        for l in label.iter_mut().filter(|l| **l != u32::MAX) {
            *l = rank[*l as usize];
        }
        (label, sizes.len())
    }
}
