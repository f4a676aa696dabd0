//! Geometry of a 2-D grid laid over the floor plane: origin, resolution, size.
//!
//! Cell (i, j) covers x in [ox + i·res, ox + (i+1)·res) and y likewise; arrays are
//! row-major with `j` (y) the row: `index = j * width + i`.

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridGeom {
    /// World coordinate of the corner of cell (0, 0), metres.
    pub origin: [f64; 2],
    /// Edge length of a cell, metres.
    pub res: f64,
    pub width: usize,
    pub height: usize,
}

impl GridGeom {
    /// The smallest grid of cell size `res` covering `bounds` = [min_x, min_y, max_x,
    /// max_y] with `margin` cells all round.
    pub fn covering(bounds: [f64; 4], res: f64, margin: usize) -> Self {
        let m = margin as f64 * res;
        let origin = [bounds[0] - m, bounds[1] - m];
        let width = (((bounds[2] - bounds[0]) + 2.0 * m) / res).ceil() as usize + 1;
        let height = (((bounds[3] - bounds[1]) + 2.0 * m) / res).ceil() as usize + 1;
        GridGeom {
            origin,
            res,
            width,
            height,
        }
    }

    pub fn len(&self) -> usize {
        self.width * self.height
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn index(&self, i: usize, j: usize) -> usize {
        j * self.width + i
    }

    pub fn cell_of_index(&self, idx: usize) -> (usize, usize) {
        (idx % self.width, idx / self.width)
    }

    /// Centre of cell (i, j) in world metres.
    pub fn center(&self, i: usize, j: usize) -> [f64; 2] {
        [
            self.origin[0] + (i as f64 + 0.5) * self.res,
            self.origin[1] + (j as f64 + 0.5) * self.res,
        ]
    }

    /// The cell containing world point `p`, if inside the grid.
    pub fn cell(&self, p: [f64; 2]) -> Option<(usize, usize)> {
        let fi = ((p[0] - self.origin[0]) / self.res).floor();
        let fj = ((p[1] - self.origin[1]) / self.res).floor();
        if fi < 0.0 || fj < 0.0 || fi >= self.width as f64 || fj >= self.height as f64 {
            return None;
        }
        Some((fi as usize, fj as usize))
    }

    /// Range of cells whose centres may lie in the box [min_x, min_y, max_x, max_y],
    /// clamped to the grid: (i0..i1, j0..j1).
    pub fn cells_in(&self, b: [f64; 4]) -> (std::ops::Range<usize>, std::ops::Range<usize>) {
        let lo = |v: f64, o: f64, n: usize| {
            (((v - o) / self.res - 0.5).floor().max(0.0) as usize).min(n)
        };
        let hi = |v: f64, o: f64, n: usize| {
            (((v - o) / self.res - 0.5).ceil() + 1.0)
                .max(0.0)
                .min(n as f64) as usize
        };
        (
            lo(b[0], self.origin[0], self.width)..hi(b[2], self.origin[0], self.width),
            lo(b[1], self.origin[1], self.height)..hi(b[3], self.origin[1], self.height),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cell_and_center_round_trip() {
        let g = GridGeom::covering([0.0, 0.0, 1.0, 2.0], 0.05, 2);
        let (i, j) = g.cell([0.32, 1.01]).unwrap();
        let c = g.center(i, j);
        assert!((c[0] - 0.32).abs() <= 0.025 + 1e-9 && (c[1] - 1.01).abs() <= 0.025 + 1e-9);
        assert!(g.cell([-1.0, 0.0]).is_none());
    }
}
