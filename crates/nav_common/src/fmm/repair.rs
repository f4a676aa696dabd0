//! Repairing the last distance field after its grid or seeds changed.
//!
//! A planner solves a field to the same goal every step while the map changes a
//! little: a few cells become obstacles where the camera looks, the seeds of an
//! approach goal move with a line of sight. [`Fmm::repair_near`] returns exactly
//! what [`Fmm::solve_near`] would return on the new input — the same bits in every
//! cell — and marches only the cells at or above the lowest value a change can
//! reach.
//!
//! # Why the kept part is exact
//!
//! Fast marching accepts cells in increasing order of the heap key (value, then
//! padded index), and a cell's value is computed from cells accepted before it.
//! Take a level `τ`. The accepted cells of value below `τ`, and the order they are
//! accepted in, are the same for the old and the new input if
//!
//! * every cell that became blocked had an old value of at least `τ` (or was never
//!   accepted),
//! * every cell that became passable has no accepted 4-neighbour below `τ` (its own
//!   value is larger than its neighbours'),
//! * every seed that was added, removed or changed has a new value of at least `τ`
//!   and sat on a cell whose old value was at least `τ`.
//!
//! The repair takes the largest such `τ` (the minimum over the changes), keeps the
//! accepted cells below it, and rebuilds the heap the fresh march would hold at
//! that moment: each not-kept cell's tentative value is the minimum of its seed and
//! of the upwind update computed at each kept neighbour's acceptance, in key order,
//! from the cells accepted by then — what the fresh march computed, in the same
//! order, from the same values. From there the march is the fresh one.
//!
//! Above the level most cells still come out with their old bits: a change's
//! influence runs downstream from it, not through the whole field. So the march
//! above the level is replayed (`replay`): the old accepted cells are taken in
//! their old order at their old values, and only the cells whose updates read a
//! changed cell go through the heap again. Where the replay ends (at the stop,
//! or at the end of the old march) the heap is rebuilt as above, from the cells
//! accepted by then, and the march goes on.

use super::replay::{Stencil, CLEAN};
use super::{key, stop_near, Fmm, FmmError, Order, BLOCKED, FAR, KNOWN, PAD, TRIAL};

/// What the last solve left in a workspace, for a repair to start from.
#[derive(Debug, Clone, Default)]
pub(super) struct LastSolve {
    pub(super) width: usize,
    pub(super) height: usize,
    pub(super) cell_size: f32,
    pub(super) order: Order,
    /// The seeds that took part, `(index, value)` sorted by index, one per cell
    /// (the smallest value given for it).
    pub(super) seeds: Vec<(usize, f32)>,
    pub(super) valid: bool,
}

/// How much of the last field a repair kept.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RepairStats {
    /// The last field could not be used (first solve, other grid, cell size or
    /// scheme): solved afresh.
    pub fresh: bool,
    /// The level `τ` below which the last field was kept (infinite when nothing
    /// changed, the lowest seed value or less when everything did; minus
    /// infinity when solved afresh).
    pub level: f32,
    /// Cells kept from the last field.
    pub kept: usize,
    /// Cells above the level that the replay accepted at their old values,
    /// without the heap (their updates read no changed cell).
    pub replayed: usize,
    /// Cells accepted by the march after the repair.
    pub marched: usize,
}

/// The seeds as a solve uses them: in range, finite, on passable cells, one per
/// cell with its smallest value, sorted by index.
pub(super) fn normalized_seeds(
    seeds: &[(usize, f32)],
    passable: &[bool],
    out: &mut Vec<(usize, f32)>,
) {
    out.clear();
    out.extend(
        seeds
            .iter()
            .copied()
            .filter(|&(k, v)| k < passable.len() && v.is_finite() && passable[k]),
    );
    out.sort_unstable_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
    out.dedup_by_key(|s| s.0);
}

impl Fmm {
    /// Forgets the last solve: the next [`Fmm::repair_near`] solves afresh (a
    /// component's reset, so that no state crosses episodes).
    pub fn forget(&mut self) {
        self.last.valid = false;
    }

    /// [`Fmm::solve_near`] on the new input, starting from what the last solve of
    /// this workspace left (see the module documentation): the result is the one
    /// `solve_near` returns, bit for bit, in every cell. Solves afresh when the last
    /// solve was on another grid size, cell size or scheme, or failed.
    #[allow(clippy::too_many_arguments)] // solve_near's arguments
    pub fn repair_near(
        &mut self,
        passable: &[bool],
        width: usize,
        height: usize,
        cell_size: f32,
        seeds: &[(usize, f32)],
        target: usize,
        margin: f32,
    ) -> Result<(&[f32], RepairStats), FmmError> {
        let last = &self.last;
        let compatible = last.valid
            && last.width == width
            && last.height == height
            && last.cell_size.to_bits() == cell_size.to_bits()
            && last.order == self.order
            && passable.len() == width * height;
        let h = cell_size as f64;
        let second = self.order == Order::Second;
        if !compatible {
            self.last.valid = false;
            let mut marched = 0;
            if self.start(passable, width, height, cell_size, seeds)? {
                let mut limit = f32::INFINITY;
                let mut stop = stop_near(target, margin, &mut limit);
                marched = self.march(width, height, h, second, &mut stop);
                self.last.valid = true;
            }
            let stats = RepairStats {
                fresh: true,
                level: f32::NEG_INFINITY,
                kept: 0,
                replayed: 0,
                marched,
            };
            return Ok((&self.out, stats));
        }
        let pw = width + 2 * PAD;
        let pad = |k: usize| (k / width + PAD) * pw + (k % width + PAD);
        let mut new_seeds = std::mem::take(&mut self.seed_scratch);
        normalized_seeds(seeds, passable, &mut new_seeds);

        // The cells whose passability changed (one streaming pass; everything
        // after it costs what the march kept and redoes, not the grid).
        // Chunks of 32 cells are compared without a branch per cell (the fold
        // vectorises); only a chunk that differs is walked cell by cell. Most
        // chunks of most steps do not differ.
        const CHUNK: usize = 32;
        self.changed.clear();
        for j in 0..height {
            let base = (j + PAD) * pw + PAD;
            let row = &passable[j * width..(j + 1) * width];
            let states = &self.state[base..base + width];
            for (c, (now, st)) in row.chunks(CHUNK).zip(states.chunks(CHUNK)).enumerate() {
                let differs = now
                    .iter()
                    .zip(st)
                    .fold(false, |d, (&p, &s)| d | (p != (s != BLOCKED)));
                if !differs {
                    continue;
                }
                for (i, (&p, &s)) in now.iter().zip(st).enumerate() {
                    if p != (s != BLOCKED) {
                        self.changed.push((base + c * CHUNK + i) as u32);
                    }
                }
            }
        }
        // The level: the lowest value a change can reach.
        let known = |s: &[u8], d: &[f32], pk: usize| {
            if s[pk] == KNOWN {
                d[pk]
            } else {
                f32::INFINITY
            }
        };
        let mut level = f32::INFINITY;
        for &pk in &self.changed {
            let pk = pk as usize;
            if self.state[pk] != BLOCKED {
                // Newly blocked.
                level = level.min(known(&self.state, &self.dist, pk));
            } else {
                // Newly passable: its value exceeds its accepted neighbours'.
                for m in [pk - 1, pk + 1, pk - pw, pk + pw] {
                    level = level.min(known(&self.state, &self.dist, m));
                }
            }
        }
        // Seeds that stay as they were: with none, every cell's value changes
        // and the replay would only send the whole stream through the heap.
        let mut seeds_kept = 0usize;
        {
            let (old, new) = (&self.last.seeds, &new_seeds);
            let (mut a, mut b) = (0, 0);
            let reseeded = &mut self.reseeded;
            reseeded.clear();
            let mut changed = |k: usize, v_new: f32, level: &mut f32| {
                *level = level.min(v_new).min(known(&self.state, &self.dist, pad(k)));
                reseeded.push(pad(k) as u32);
            };
            while a < old.len() || b < new.len() {
                match (old.get(a), new.get(b)) {
                    (Some(&(ka, va)), Some(&(kb, vb))) if ka == kb => {
                        if va.to_bits() != vb.to_bits() {
                            changed(ka, vb.min(va), &mut level);
                        } else {
                            seeds_kept += 1;
                        }
                        a += 1;
                        b += 1;
                    }
                    (Some(&(ka, _)), Some(&(kb, vb))) if kb < ka => {
                        changed(kb, vb, &mut level);
                        b += 1;
                    }
                    (Some(&(ka, _)), _) => {
                        changed(ka, f32::INFINITY, &mut level);
                        a += 1;
                    }
                    (None, Some(&(kb, vb))) => {
                        changed(kb, vb, &mut level);
                        b += 1;
                    }
                    (None, None) => unreachable!("the loop runs while one list has seeds"),
                }
            }
        }
        // With the target kept, the fresh march stops at the first cell above its
        // value plus the margin: keep no more than that.
        let mut limit = f32::INFINITY;
        if target < width * height {
            let pt = pad(target);
            if self.state[pt] == KNOWN && self.dist[pt] < level {
                limit = self.dist[pt] + margin.max(0.0);
            }
        }

        // Keep the accepted cells below the level: a prefix of the acceptance
        // order, which is increasing in value. The rest start over: the cells
        // accepted later, the ones left in the heap, the ones that changed.
        // A binary search: the predicate holds on a prefix.
        let kept = self.accepted.partition_point(|&pk| {
            let d = self.dist[pk as usize];
            d < level && d <= limit
        });
        // The cells accepted after the kept ones, by their old keys: the replay's
        // stream (see the module documentation). Taken before any cell changes.
        let mut stream = std::mem::take(&mut self.stream);
        stream.clear();
        stream.extend(
            self.accepted[kept..]
                .iter()
                .map(|&pk| key(self.accepted_dist[pk as usize], pk as usize)),
        );
        self.accepted.truncate(kept);
        // The cells the last march left in its heap: candidates for the heap
        // the march goes on from.
        self.front.clear();
        self.front
            .extend(self.heap.keys().iter().map(|&item| item as u32));
        self.heap.clear();
        for &pk in &self.changed {
            let pk = pk as usize;
            // Newly blocked cells keep their place in the stream (their old
            // key), where the cells that read them are recomputed.
            self.state[pk] = if self.state[pk] == BLOCKED {
                FAR
            } else {
                BLOCKED
            };
            self.dist[pk] = f32::INFINITY;
            self.accepted_dist[pk] = f32::INFINITY;
        }
        let pn = self.state.len();
        if self.mark.len() != pn {
            self.mark.clear();
            self.mark.resize(pn, CLEAN);
        }
        if self.old_value.len() < pn {
            self.old_value.resize(pn, f32::INFINITY);
        }
        self.dirty.clear();
        let ctx = Stencil {
            pw,
            width,
            h,
            second,
        };
        // Cells that became passable and seeds that changed are recomputed from
        // the start; everything else follows from the stream.
        let bound = self.accepted.last().map_or(0, |&c| {
            let c = c as usize;
            key(self.accepted_dist[c], c)
        });
        let changed = std::mem::take(&mut self.changed);
        let reseeded = std::mem::take(&mut self.reseeded);
        let replaying = seeds_kept > 0;
        if replaying {
            for &pk in changed.iter().chain(&reseeded) {
                self.make_dirty(pk as usize, bound, &ctx, &new_seeds);
            }
        }
        self.changed = changed;
        self.reseeded = reseeded;

        let mut stop = stop_near(target, margin, &mut limit);
        let (si, replayed, redone) = if replaying {
            self.replay(&stream, &ctx, &new_seeds, &mut stop)
        } else {
            (0, 0, 0)
        };

        // Hand over to the march: every cell not accepted now starts over, and
        // the heap is rebuilt from the accepted cells' updates, as the fresh march
        // holds it at this point.
        let last = self.accepted.last().map(|&c| {
            let c = c as usize;
            key(self.accepted_dist[c], c)
        });
        self.front
            .extend(stream[si..].iter().map(|&item| item as u32));
        self.front.extend_from_slice(&self.dirty);
        self.heap.clear();
        for &x in &self.front {
            let x = x as usize;
            let accepted =
                self.state[x] == KNOWN && last.is_some_and(|b| key(self.accepted_dist[x], x) <= b);
            if self.state[x] != BLOCKED && !accepted {
                self.state[x] = FAR;
                self.dist[x] = f32::INFINITY;
                self.accepted_dist[x] = f32::INFINITY;
            }
        }
        for &x in &self.dirty {
            self.mark[x as usize] = CLEAN;
        }
        self.stream = stream;
        // The heap the fresh march holds at this point: the seeds, and each cell
        // next to an accepted one with the updates of its accepted neighbours'
        // acceptances. (At the end of any march a passable neighbour of an
        // accepted cell is accepted or in the heap, so the candidates above —
        // the last heap, the old stream past the replay, the recomputed cells —
        // hold every such cell. A cell that became passable is among the
        // recomputed ones when the replay ran; without it, its neighbours lie
        // at or above the level, so none of them is accepted.)
        for &(k, v) in &new_seeds {
            let pk = pad(k);
            if self.state[pk] != KNOWN && v < self.dist[pk] {
                self.dist[pk] = v;
                self.state[pk] = TRIAL;
            }
        }
        // Of those, the ones next to an accepted cell that are not blocked now.
        let state = &self.state;
        self.front.retain(|&x| {
            let x = x as usize;
            let s = state[x];
            s != KNOWN
                && s != BLOCKED
                && [x - 1, x + 1, x - pw, x + pw]
                    .iter()
                    .any(|&m| state[m] == KNOWN)
        });
        self.front.sort_unstable();
        self.front.dedup();
        for i in 0..self.front.len() {
            let x = self.front[i] as usize;
            let t = self.tentative_at(x, u64::MAX, self.dist[x], &ctx);
            if t < f32::INFINITY {
                self.dist[x] = t;
                self.state[x] = TRIAL;
            }
        }
        for &x in &self.front {
            let x = x as usize;
            if self.state[x] == TRIAL {
                self.heap.push_or_decrease(key(self.dist[x], x));
            }
        }
        for &(k, _) in &new_seeds {
            let pk = pad(k);
            if self.state[pk] == TRIAL {
                self.heap.push_or_decrease(key(self.dist[pk], pk));
            }
        }
        self.last.seeds.clear();
        self.last.seeds.extend_from_slice(&new_seeds);
        self.seed_scratch = new_seeds;

        let marched = redone + self.march(width, height, h, second, &mut stop);
        Ok((
            &self.out,
            RepairStats {
                fresh: false,
                level,
                kept,
                replayed,
                marched,
            },
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// One edit of a planner's input between two steps.
    #[derive(Debug, Clone)]
    enum Edit {
        /// Toggle a cell's passability.
        Toggle(usize),
        /// Block a square of side `s` at a cell (a wall coming into view).
        Block(usize, usize),
        /// Add a seed, or change the value of one.
        Seed(usize, u8),
        /// Remove the seed with this position in the list.
        Unseed(usize),
        /// Move the target (the agent) to a cell.
        Target(usize),
    }

    fn edit() -> impl Strategy<Value = Edit> {
        prop_oneof![
            4 => (0usize..1024).prop_map(Edit::Toggle),
            2 => (0usize..1024, 1usize..5).prop_map(|(k, s)| Edit::Block(k, s)),
            1 => (0usize..1024, 0u8..40).prop_map(|(k, v)| Edit::Seed(k, v)),
            1 => (0usize..8).prop_map(Edit::Unseed),
            2 => (0usize..1024).prop_map(Edit::Target),
        ]
    }

    fn bits(f: &[f32]) -> Vec<u32> {
        f.iter().map(|v| v.to_bits()).collect()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(1000))]
        /// After any sequence of edits — cells blocked and freed, seeds added,
        /// moved and removed, the target moved — the repaired field equals a fresh
        /// `solve_near` of the current input in every cell, bit for bit.
        #[test]
        fn a_repair_equals_a_fresh_solve_after_random_edits(
            // Wider than the change scan's 32-cell chunks, so that a row holds
            // several and a last one cut short.
            w in 1usize..80,
            h in 1usize..32,
            first_order in any::<bool>(),
            walls in prop::collection::vec(0usize..4096, 0..300),
            seed in (0usize..4096, 0u8..10),
            target in 0usize..4096,
            margin in 0u8..20,
            steps in prop::collection::vec(prop::collection::vec(edit(), 0..6), 1..8),
        ) {
            let n = w * h;
            let order = if first_order { Order::First } else { Order::Second };
            let mut passable = vec![true; n];
            for k in walls {
                passable[k % n] = false;
            }
            let mut seeds = vec![(seed.0 % n, seed.1 as f32 * 0.05)];
            let mut target = target % n;
            let margin = margin as f32 * 0.05;
            let mut repairing = Fmm::with_order(order);
            let mut fresh = Fmm::with_order(order);
            for (s, edits) in steps.iter().enumerate() {
                for e in edits {
                    match *e {
                        Edit::Toggle(k) => passable[k % n] = !passable[k % n],
                        Edit::Block(k, side) => {
                            let (i0, j0) = ((k % n) % w, (k % n) / w);
                            for j in j0..(j0 + side).min(h) {
                                for i in i0..(i0 + side).min(w) {
                                    passable[j * w + i] = false;
                                }
                            }
                        }
                        Edit::Seed(k, v) => seeds.push((k % n, v as f32 * 0.05)),
                        Edit::Unseed(i) => {
                            if !seeds.is_empty() {
                                seeds.remove(i % seeds.len());
                            }
                        }
                        Edit::Target(k) => target = k % n,
                    }
                }
                let want = bits(
                    fresh.solve_near(&passable, w, h, 0.05, &seeds, target, margin).unwrap(),
                );
                let (got, stats) = repairing
                    .repair_near(&passable, w, h, 0.05, &seeds, target, margin)
                    .unwrap();
                prop_assert_eq!(stats.fresh, s == 0);
                let got = bits(got);
                for k in 0..n {
                    prop_assert_eq!(
                        got[k], want[k],
                        "step {} cell {} ({}, {}): repaired {} fresh {} (level {})",
                        s, k, k % w, k / w, f32::from_bits(got[k]), f32::from_bits(want[k]),
                        stats.level
                    );
                }
            }
        }
    }

    /// An obstacle that appears next to the goal, away from the target, sets the
    /// level near zero; the cells on the far side of the goal from it read
    /// nothing it changed, and the replay takes them at their old values
    /// instead of marching them through the heap. The field is the fresh one.
    #[test]
    fn a_repair_replays_the_cells_a_change_does_not_reach() {
        let (w, h) = (80usize, 60usize);
        let mut passable = vec![true; w * h];
        let seeds = [(30 * w + 10, 0.0f32)];
        let target = 30 * w + 70;
        for order in [Order::First, Order::Second] {
            let mut fmm = Fmm::with_order(order);
            fmm.repair_near(&passable, w, h, 0.05, &seeds, target, 0.0)
                .unwrap();
            // A box 3 cells behind the goal.
            for j in 27..34 {
                for i in 4..7 {
                    passable[j * w + i] = false;
                }
            }
            let (field, s) = fmm
                .repair_near(&passable, w, h, 0.05, &seeds, target, 0.0)
                .unwrap();
            let field = field.to_vec();
            assert!(s.level <= 0.2, "{s:?}");
            assert!(s.replayed > 4 * s.marched, "{order:?}: {s:?}");
            let want = Fmm::with_order(order)
                .solve_near(&passable, w, h, 0.05, &seeds, target, 0.0)
                .unwrap()
                .to_vec();
            assert_eq!(bits(&field), bits(&want));
            for j in 27..34 {
                for i in 4..7 {
                    passable[j * w + i] = true;
                }
            }
        }
    }

    /// A wall that comes into view far from the goal keeps the field up to it;
    /// nothing changed keeps all of it; another grid solves afresh.
    #[test]
    fn a_repair_keeps_what_a_change_cannot_reach() {
        let (w, h) = (80usize, 60usize);
        let mut passable = vec![true; w * h];
        let seeds = [(30 * w + 5, 0.0f32)];
        let target = 30 * w + 70;
        let mut fmm = Fmm::new();
        let (_, s0) = fmm
            .repair_near(&passable, w, h, 0.05, &seeds, target, 0.3)
            .unwrap();
        assert!(s0.fresh && s0.kept == 0);
        let full = s0.marched;
        let (_, s1) = fmm
            .repair_near(&passable, w, h, 0.05, &seeds, target, 0.3)
            .unwrap();
        assert!(!s1.fresh);
        assert_eq!(s1.level, f32::INFINITY, "nothing changed");
        assert_eq!((s1.kept, s1.marched), (full, 0));
        // A wall between the goal and the target, 2.75 m from the goal.
        for j in 20..40 {
            passable[j * w + 60] = false;
        }
        let (field, s2) = fmm
            .repair_near(&passable, w, h, 0.05, &seeds, target, 0.3)
            .unwrap();
        let field = field.to_vec();
        assert!(s2.level > 2.7 && s2.level < 2.8, "level {}", s2.level);
        assert!(s2.kept > s2.marched, "{s2:?}");
        let mut fresh = Fmm::new();
        let want = fresh
            .solve_near(&passable, w, h, 0.05, &seeds, target, 0.3)
            .unwrap();
        assert_eq!(bits(&field), bits(want));
        // Another grid size: solved afresh.
        let (_, s3) = fmm
            .repair_near(
                &passable[..w * (h - 1)],
                w,
                h - 1,
                0.05,
                &seeds,
                target,
                0.3,
            )
            .unwrap();
        assert!(s3.fresh);
    }
}
