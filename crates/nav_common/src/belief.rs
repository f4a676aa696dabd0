//! Bayesian fusion of evidence into a global belief map, in log-odds: shared by the
//! `contextual_mapper` (egocentric network predictions, [`BeliefMap::fuse`]) and the
//! `commonsense_mapper` (one observation per cell, [`BeliefMap::observe`]).
//!
//! The global map keeps, per output class and cell, a log-odds `L`, starting at
//! `L_prior = logit(p0)` (one p0 per class). Every observation `L_obs` of a cell
//! updates it by [`update`]:
//!
//! ```text
//! L ← clamp(L_obs + L_old − L_prior, −l_max, l_max)
//! ```
//!
//! (the occupancy-grid log-odds update, clamped so that the map can change its mind).
//!
//! A prediction (`C × M × M` logits in the
//! [`Anchor::BottomCentre`] frame of the pose it was made at) updates every global
//! cell whose centre lies inside the prediction's square: the cell's centre is
//! mapped into the egocentric frame ([`world_to_ego_cell`]) and updated with the
//! prediction's logit there. Iterating global cells, not egocentric ones, leaves no holes however the square
//! is rotated (at an oblique heading and equal resolutions, some egocentric cells are
//! then read twice and some not at all: nearest-cell resampling).

use crate::egocentric::{world_to_ego_cell, Anchor};
use crate::projection::{CellWindow, MapGeom};

/// `logit(p)`.
pub fn logit(p: f64) -> f64 {
    (p / (1.0 - p)).ln()
}

/// `σ(l)`.
#[inline]
pub fn sigmoid(l: f32) -> f32 {
    1.0 / (1.0 + (-l).exp())
}

/// The log-odds update of one cell: `clamp(l_obs + l_old − l_prior, −l_max, l_max)`.
#[inline]
pub fn update(l_old: f32, l_obs: f32, l_prior: f32, l_max: f32) -> f32 {
    (l_obs + l_old - l_prior).clamp(-l_max, l_max)
}

/// The log-odds of `channels` classes over a global grid.
#[derive(Debug, Clone)]
pub struct BeliefMap {
    pub geom: MapGeom,
    pub channels: usize,
    /// Per channel.
    pub l_prior: Vec<f32>,
    pub l_max: f32,
    /// `channels × geom.len()`, channel-major.
    pub logits: Vec<f32>,
    /// The cells fused since the last reset: outside it every logit is the prior.
    pub written: CellWindow,
    /// Scratch of [`BeliefMap::fuse`]: the global cells the square covers, each
    /// with its egocentric cell.
    covered: Vec<(usize, usize)>,
}

impl BeliefMap {
    /// `l_prior` holds one log-odds per channel.
    pub fn new(geom: MapGeom, l_prior: Vec<f32>, l_max: f32) -> Self {
        let channels = l_prior.len();
        let mut b = BeliefMap {
            geom,
            channels,
            l_prior,
            l_max,
            logits: vec![0.0; channels * geom.len()],
            written: CellWindow::EMPTY,
            covered: Vec::new(),
        };
        b.reset();
        b
    }

    /// Back to the prior everywhere (same shape): a full pass over the logits.
    pub fn reset(&mut self) {
        let n = self.geom.len();
        for (ch, &lp) in self.l_prior.iter().enumerate() {
            self.logits[ch * n..(ch + 1) * n].fill(lp);
        }
        self.written = CellWindow::EMPTY;
    }

    /// Back to the prior, rewriting only the fused window: valid when the prior
    /// (and shape) is the one the map was last reset to.
    pub fn reset_written(&mut self) {
        let n = self.geom.len();
        let w = self.geom.width;
        for (ch, &lp) in self.l_prior.iter().enumerate() {
            self.written
                .fill(&mut self.logits[ch * n..(ch + 1) * n], w, lp);
        }
        self.written = CellWindow::EMPTY;
    }

    /// Fuses one prediction `pred` (`channels × size × size`, the
    /// [`Anchor::BottomCentre`] frame of `pose` = [x, y, yaw], `res` metres per
    /// cell) and calls `changed(k, channel, L)` with the new log-odds of every
    /// global cell k and channel it updated: channel by channel, the cells of a
    /// channel in row-major order.
    ///
    /// Channel by channel because the maps are channel-major: a cell's channels
    /// lie a whole map apart, and walking them per cell missed the cache once per
    /// channel (the loads were most of the fusion's time). Each (cell, channel)
    /// is updated once from its own values, so the order changes no value; a
    /// caller sees the calls of each cell still in channel order.
    pub fn fuse(
        &mut self,
        pred: &[f32],
        size: usize,
        res: f64,
        pose: [f64; 3],
        mut changed: impl FnMut(usize, usize, f32),
    ) {
        debug_assert_eq!(pred.len(), self.channels * size * size);
        let g = self.geom;
        let n = g.len();
        let Some((i0, i1, j0, j1)) = self.cell_box(size, res, pose) else {
            return;
        };
        let m2 = size * size;
        let lm = self.l_max;
        self.written.include(i0 as u32, j0 as u32);
        self.written.include(i1 as u32, j1 as u32);
        // Where each covered cell reads the prediction: once, not per channel.
        self.covered.clear();
        for j in j0..=j1 {
            for i in i0..=i1 {
                let c = g.center([i as u32, j as u32]);
                if let Some((r, col)) = world_to_ego_cell(
                    pose,
                    [c[0] as f64, c[1] as f64],
                    size,
                    res,
                    Anchor::BottomCentre,
                ) {
                    self.covered.push((j * g.width + i, r * size + col));
                }
            }
        }
        for ch in 0..self.channels {
            let logits = &mut self.logits[ch * n..(ch + 1) * n];
            let pred = &pred[ch * m2..(ch + 1) * m2];
            let lp = self.l_prior[ch];
            for &(k, e) in &self.covered {
                let l = &mut logits[k];
                *l = update(*l, pred[e], lp, lm);
                changed(k, ch, *l);
            }
        }
    }

    /// Fuses one observation `l_obs` (log-odds) of global cell `k` in `channel`
    /// and returns the cell's new log-odds.
    #[inline]
    pub fn observe(&mut self, channel: usize, k: usize, l_obs: f32) -> f32 {
        let n = self.geom.len();
        let w = self.geom.width;
        self.written.include((k % w) as u32, (k / w) as u32);
        let l = &mut self.logits[channel * n + k];
        *l = update(*l, l_obs, self.l_prior[channel], self.l_max);
        *l
    }

    /// The log-odds of global cell `k` in `channel`.
    #[inline]
    pub fn get(&self, channel: usize, k: usize) -> f32 {
        self.logits[channel * self.geom.len() + k]
    }

    /// The global cells (inclusive column and row ranges) of the bounding box of
    /// the square, clipped to the map; `None` if it misses the map.
    fn cell_box(
        &self,
        size: usize,
        res: f64,
        pose: [f64; 3],
    ) -> Option<(usize, usize, usize, usize)> {
        let g = &self.geom;
        // The square spans forward ∈ [0, size·res], right ∈ ±size·res / 2.
        let side = size as f64 * res;
        let (f0, f1, s0, s1) = (0.0, side, -side / 2.0, side / 2.0);
        let (sn, cs) = pose[2].sin_cos();
        let (mut xmin, mut xmax, mut ymin, mut ymax) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for f in [f0, f1] {
            for s in [s0, s1] {
                let x = pose[0] + f * cs + s * sn;
                let y = pose[1] + f * sn - s * cs;
                xmin = xmin.min(x);
                xmax = xmax.max(x);
                ymin = ymin.min(y);
                ymax = ymax.max(y);
            }
        }
        let res_g = g.res as f64;
        let range = |lo: f64, hi: f64, origin: f32, cells: usize| -> Option<(usize, usize)> {
            let a = ((lo - origin as f64) / res_g).floor();
            let b = ((hi - origin as f64) / res_g).floor();
            if b < 0.0 || a >= cells as f64 {
                return None;
            }
            Some((a.max(0.0) as usize, (b as usize).min(cells - 1)))
        };
        let (i0, i1) = range(xmin, xmax, g.origin[0], g.width)?;
        let (j0, j1) = range(ymin, ymax, g.origin[1], g.height)?;
        Some((i0, i1, j0, j1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn logit_and_sigmoid_invert() {
        for p in [0.01, 0.3, 0.5, 0.99] {
            assert!((sigmoid(logit(p) as f32) as f64 - p).abs() < 1e-6);
        }
    }

    /// Every ego cell's centre maps to a global cell the fusion visits.
    #[test]
    fn the_box_covers_the_square() {
        let geom = MapGeom::centered(200, 0.05);
        let mut b = BeliefMap::new(geom, vec![0.0], 4.0);
        let pose = [0.3, -0.2, 0.9];
        let mut seen = vec![false; geom.len()];
        b.fuse(&[1.0; 16 * 16], 16, 0.05, pose, |k, _, _| seen[k] = true);
        for r in 0..16 {
            for c in 0..16 {
                let p = crate::egocentric::ego_cell_to_world(
                    pose,
                    r,
                    c,
                    16,
                    0.05,
                    Anchor::BottomCentre,
                );
                let k = geom.index_of(p[0] as f32, p[1] as f32).unwrap();
                // The cell holding an ego centre has its own centre within half a
                // diagonal; the square's border cells may fall outside.
                if (1..15).contains(&r) && (1..15).contains(&c) {
                    assert!(seen[k], "ego ({r}, {c}) not fused");
                }
            }
        }
        let n = seen.iter().filter(|&&s| s).count();
        // About the square's area in cells.
        assert!((230..=282).contains(&n), "{n}");
    }

    /// The fusion by its definition, cell by cell with every channel of a cell
    /// in turn (how `fuse` walked the maps before it went channel by channel).
    fn fuse_cell_by_cell(
        b: &mut BeliefMap,
        pred: &[f32],
        size: usize,
        res: f64,
        pose: [f64; 3],
        mut changed: impl FnMut(usize, usize, f32),
    ) {
        let g = b.geom;
        let n = g.len();
        let Some((i0, i1, j0, j1)) = b.cell_box(size, res, pose) else {
            return;
        };
        b.written.include(i0 as u32, j0 as u32);
        b.written.include(i1 as u32, j1 as u32);
        for j in j0..=j1 {
            for i in i0..=i1 {
                let c = g.center([i as u32, j as u32]);
                let p = [c[0] as f64, c[1] as f64];
                let Some((r, col)) = world_to_ego_cell(pose, p, size, res, Anchor::BottomCentre)
                else {
                    continue;
                };
                let (k, e) = (j * g.width + i, r * size + col);
                for ch in 0..b.channels {
                    let l = &mut b.logits[ch * n + k];
                    *l = update(*l, pred[ch * size * size + e], b.l_prior[ch], b.l_max);
                    changed(k, ch, *l);
                }
            }
        }
    }

    proptest::proptest! {
        /// Predictions fused one after another, at any pose (on the map, off it,
        /// across its edge) and any logits, give the cell-by-cell fusion's
        /// log-odds bit for bit, the same written window, and the same calls:
        /// each cell's channels in order, each (cell, channel) once.
        #[test]
        fn fusing_channel_by_channel_is_fusing_cell_by_cell(
            preds in proptest::collection::vec(
                (
                    proptest::collection::vec(-8.0f32..8.0, 3 * 12 * 12),
                    -1.5f64..1.5,
                    -1.5f64..1.5,
                    -7.0f64..7.0,
                ),
                1..4,
            ),
        ) {
            let geom = MapGeom::centered(40, 0.05);
            let prior = vec![-4.6, -2.0, 0.5];
            let mut a = BeliefMap::new(geom, prior.clone(), 4.6);
            let mut b = BeliefMap::new(geom, prior, 4.6);
            for (pred, x, y, yaw) in &preds {
                let pose = [*x, *y, *yaw];
                let (mut calls_a, mut calls_b) = (Vec::new(), Vec::new());
                a.fuse(pred, 12, 0.06, pose, |k, ch, l| calls_a.push((k, ch, l.to_bits())));
                fuse_cell_by_cell(&mut b, pred, 12, 0.06, pose, |k, ch, l| {
                    calls_b.push((k, ch, l.to_bits()))
                });
                let bits = |m: &BeliefMap| m.logits.iter().map(|l| l.to_bits()).collect::<Vec<_>>();
                proptest::prop_assert_eq!(bits(&a), bits(&b));
                proptest::prop_assert_eq!(a.written, b.written);
                // The same calls; each cell's in channel order.
                let per_cell = |calls: &[(usize, usize, u32)]| {
                    let mut by: std::collections::BTreeMap<usize, Vec<(usize, u32)>> =
                        Default::default();
                    for &(k, ch, l) in calls {
                        by.entry(k).or_default().push((ch, l));
                    }
                    by
                };
                proptest::prop_assert_eq!(per_cell(&calls_a), per_cell(&calls_b));
            }
        }
    }

    /// One observation from the prior gives the observation's own probability;
    /// a second adds its evidence; the clamp holds.
    #[test]
    fn observe_is_the_log_odds_update() {
        let geom = MapGeom::centered(4, 0.05);
        let lp = logit(0.01) as f32;
        let mut b = BeliefMap::new(geom, vec![lp, lp], 4.6);
        let l1 = b.observe(1, 3, logit(0.3) as f32);
        assert!((sigmoid(l1) - 0.3).abs() < 1e-6);
        assert_eq!(b.get(0, 3), lp);
        let l2 = b.observe(1, 3, logit(0.3) as f32);
        assert!((l2 - (2.0 * logit(0.3) - logit(0.01)) as f32).abs() < 1e-5);
        for _ in 0..10 {
            b.observe(1, 3, 3.0);
        }
        assert_eq!(b.get(1, 3), 4.6);
    }
}
