//! The repair's replay: the march above the level, with the heap only for the
//! cells whose updates read a change.
//!
//! Above the level a repair used to march every cell again, though most of them
//! come out with the same bits (a planner's repairs, measured: two thirds of
//! the cells they marched again). The replay walks the last march's accepted
//! cells in their old key order (the stream) and merges them with a heap of the
//! dirty cells, the ones whose value may differ:
//!
//! * A cell's value is the minimum, over its neighbours' acceptances before its
//!   own, of the upwind update from the cells accepted by then. An update at `x`
//!   reads `x`'s four neighbours and, in the second-order scheme, the cells two
//!   steps away along each axis: its stencil.
//! * A cell is changed when it is accepted with another key than before, or not
//!   accepted at all (newly blocked, or beyond the new stop), or accepted where
//!   it was not before (newly passable). A change is known at the smaller of its
//!   two keys: at its new one when it comes out of the heap, at its old one when
//!   the stream reaches it and it has not come out.
//! * Every cell whose stencil holds a changed cell and that is not accepted by
//!   then becomes dirty: its tentative value is computed afresh from its seed
//!   and its accepted neighbours, in key order, and it goes into the heap. Cells
//!   accepted earlier did not read the change (an update reads accepted cells
//!   only, and they were accepted before it); clean cells read nothing that
//!   differs, so each of their updates is the old one and they come out of the
//!   stream with their old keys, in the order the fresh march takes them.
//! * The next cell to accept is the smaller of the stream's next clean cell and
//!   the heap's top: the fresh march's heap holds the clean cells with their old
//!   tentative values, none below the stream's next cell (it was the minimum
//!   when the old march took it), and the dirty ones with theirs.
//!
//! The replay ends at the stop, or where the stream ends (past it the old march
//! knows nothing): the repair then rebuilds the heap the fresh march holds there
//! and marches on.

use super::{key, update_by, update_first, Fmm, BLOCKED, FAR, KNOWN, PAD, TRIAL};

/// Replay marks (`Fmm::mark`): a cell that reads no change, one recomputed and
/// in the heap or waiting for an update, one recomputed and accepted.
pub(super) const CLEAN: u8 = 0;
const PENDING: u8 = 1;
const ACCEPTED: u8 = 2;

/// What an update needs to know of the grid.
pub(super) struct Stencil {
    /// Padded row length.
    pub(super) pw: usize,
    /// Unpadded row length.
    pub(super) width: usize,
    pub(super) h: f64,
    pub(super) second: bool,
}

impl Stencil {
    /// The march's update of cell `k` (the same function, so the same bits).
    #[inline]
    fn update(&self, known: impl Fn(usize) -> f64, k: usize) -> f32 {
        if self.second {
            update_by(known, k, self.pw, self.h, true)
        } else {
            update_first(known, k, self.pw, self.h)
        }
    }

    fn unpadded(&self, pk: usize) -> usize {
        (pk / self.pw - PAD) * self.width + (pk % self.pw - PAD)
    }
}

/// The values an update reads once every cell of key `bound` or less is
/// accepted: a cell's `accepted_dist` if its key is that low, infinity otherwise
/// (the stream's clean cells not yet replayed hold their old values there, at
/// keys above `bound`).
#[inline]
fn accepted_by(ad: &[f32], bound: u64) -> impl Fn(usize) -> f64 + '_ {
    move |i| {
        let v = ad[i];
        if key(v, i) <= bound {
            v as f64
        } else {
            f64::INFINITY
        }
    }
}

/// A seed's value at padded cell `pk`, infinity when it is not a seed.
fn seed_value(seeds: &[(usize, f32)], ctx: &Stencil, pk: usize) -> f32 {
    let k = ctx.unpadded(pk);
    seeds
        .binary_search_by_key(&k, |s| s.0)
        .map_or(f32::INFINITY, |i| seeds[i].1)
}

impl Fmm {
    /// Cell `x`'s tentative value once every cell of key `bound` or less is
    /// accepted (`accepted_dist` finite for accepted cells only, or for the
    /// stream's clean cells, whose keys lie above `bound`): `start` (its seed's
    /// value), lowered by the update at each accepted neighbour's acceptance, in
    /// key order, from the cells accepted by then — what the fresh march holds.
    pub(super) fn tentative_at(&self, x: usize, bound: u64, start: f32, ctx: &Stencil) -> f32 {
        let ad = &self.accepted_dist;
        let pw = ctx.pw;
        let mut up = [0u64; 4];
        let mut n = 0;
        for m in [x - 1, x + 1, x - pw, x + pw] {
            // An infinite value's key is above every finite one's.
            let km = key(ad[m], m);
            if km <= bound && ad[m] < f32::INFINITY {
                up[n] = km;
                n += 1;
            }
        }
        up[..n].sort_unstable();
        let mut t = start;
        for &km in &up[..n] {
            let u = ctx.update(accepted_by(ad, km), x);
            if u < t {
                t = u;
            }
        }
        t
    }

    /// Makes cell `x` dirty at time `bound` (every cell of key `bound` or less
    /// accepted): unless it is blocked, already dirty or accepted by then, its
    /// old value is put aside and its tentative value recomputed.
    #[inline]
    pub(super) fn make_dirty(
        &mut self,
        x: usize,
        bound: u64,
        ctx: &Stencil,
        seeds: &[(usize, f32)],
    ) {
        // Most calls end here (a cell next to several changed ones is asked
        // once for each): no call for them.
        if self.mark[x] != CLEAN || self.state[x] == BLOCKED {
            return;
        }
        self.dirty_clean_cell(x, bound, ctx, seeds);
    }

    /// [`Fmm::make_dirty`] past its first check.
    #[inline(never)]
    fn dirty_clean_cell(&mut self, x: usize, bound: u64, ctx: &Stencil, seeds: &[(usize, f32)]) {
        let old = if self.state[x] == KNOWN {
            self.accepted_dist[x]
        } else {
            f32::INFINITY
        };
        if old < f32::INFINITY && key(old, x) <= bound {
            return;
        }
        self.old_value[x] = old;
        self.mark[x] = PENDING;
        self.dirty.push(x as u32);
        self.accepted_dist[x] = f32::INFINITY;
        let t = self.tentative_at(x, bound, seed_value(seeds, ctx, x), ctx);
        self.dist[x] = t;
        if t < f32::INFINITY {
            self.state[x] = TRIAL;
            self.heap.push_or_decrease(key(t, x));
        } else {
            self.state[x] = FAR;
        }
    }

    /// Makes dirty every cell whose stencil holds `x`, a changed cell, at time
    /// `bound`.
    fn dirty_readers(&mut self, x: usize, bound: u64, ctx: &Stencil, seeds: &[(usize, f32)]) {
        let pw = ctx.pw;
        for m in [x - 1, x + 1, x - pw, x + pw] {
            self.make_dirty(m, bound, ctx, seeds);
        }
        if ctx.second {
            // The padding is two cells wide: these are in the grid.
            for m in [x - 2, x + 2, x - 2 * pw, x + 2 * pw] {
                self.make_dirty(m, bound, ctx, seeds);
            }
        }
    }

    /// Replays the march from the kept cells along `stream` (the old keys of the
    /// cells accepted after them), the dirty cells in the heap, until `stop`
    /// says so or the stream ends. Returns the stream's position reached, the
    /// clean cells accepted and the dirty ones.
    pub(super) fn replay(
        &mut self,
        stream: &[u64],
        ctx: &Stencil,
        seeds: &[(usize, f32)],
        stop: &mut dyn FnMut(usize, f32) -> bool,
    ) -> (usize, usize, usize) {
        let pw = ctx.pw;
        let (mut si, mut clean, mut redone) = (0, 0, 0);
        while let Some(&sk) = stream.get(si) {
            let (from_stream, k) = match self.heap.peek() {
                Some(d) if d <= sk => (false, d),
                _ => (true, sk),
            };
            let c = (k & 0xffff_ffff) as usize;
            if from_stream && (self.mark[c] != CLEAN || self.state[c] == BLOCKED) {
                si += 1;
                if self.mark[c] != ACCEPTED {
                    // Not accepted at its old key: whatever read it then
                    // reads something else now.
                    self.dirty_readers(c, k, ctx, seeds);
                }
                continue;
            }
            let v = self.dist[c];
            if stop(ctx.unpadded(c), v) {
                break;
            }
            if from_stream {
                si += 1;
                clean += 1;
            } else {
                self.heap.pop();
                self.state[c] = KNOWN;
                self.accepted_dist[c] = v;
                self.mark[c] = ACCEPTED;
                redone += 1;
                if self.old_value[c].to_bits() != v.to_bits() {
                    self.dirty_readers(c, k, ctx, seeds);
                }
            }
            self.accepted.push(c as u32);
            // This acceptance's update of the dirty cells next to it.
            for m in [c - 1, c + 1, c - pw, c + pw] {
                if self.mark[m] != PENDING {
                    continue;
                }
                let t = ctx.update(accepted_by(&self.accepted_dist, k), m);
                if t < self.dist[m] {
                    self.dist[m] = t;
                    self.state[m] = TRIAL;
                    self.heap.push_or_decrease(key(t, m));
                }
            }
        }
        (si, clean, redone)
    }
}
