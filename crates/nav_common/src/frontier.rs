//! Frontier extraction (Yamauchi 1997, "A frontier-based approach for autonomous
//! exploration"): frontier cells are known-free cells next to unknown ones; they are
//! grouped into 8-connected regions, and regions smaller than a threshold dropped.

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
            let mut cells = Vec::new();
            self.seen[start] = true;
            self.stack.push(start as u32);
            while let Some(k) = self.stack.pop() {
                cells.push(k);
                let (i, j) = ((k as usize) % width, (k as usize) / width);
                for dj in -1i64..=1 {
                    for di in -1i64..=1 {
                        let (ni, nj) = (i as i64 + di, j as i64 + dj);
                        if ni < 0 || nj < 0 || ni >= width as i64 || nj >= height as i64 {
                            continue;
                        }
                        let m = nj as usize * width + ni as usize;
                        if self.mask[m] && !self.seen[m] {
                            self.seen[m] = true;
                            self.stack.push(m as u32);
                        }
                    }
                }
            }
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

    #[test]
    fn empty_or_short_inputs_give_nothing() {
        let mut fx = FrontierExtractor::default();
        assert!(fx.extract(0, 0, &[], &[], 1, None).is_empty());
        assert!(fx.extract(4, 4, &[0.0; 3], &[1.0; 16], 1, None).is_empty());
    }
}
