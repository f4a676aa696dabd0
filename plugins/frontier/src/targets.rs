//! The proposal's target search: from the agent's cell, march geodesic distance
//! over the passable cells until the nearest `want` regions have a target.
//!
//! A region's target is its first cell the march accepts (in increasing
//! distance) that is at least `min_distance` away and not blacklisted. The march
//! used to stop only once `want` regions had one, and fewer regions than that are
//! usually reachable (two proposals in three on the v2 test houses), so it ran
//! through the agent's whole component. It now also stops once every region that
//! can still get a target has one. A region cannot when none of its usable cells
//! (not blacklisted) lies in the agent's 4-connected component — the march never
//! reaches it — or when all of them have been accepted closer than
//! `min_distance`. Continuing past that point sets no target, so the targets are
//! those of the march run to the end (`the_stop_rule_changes_no_target`).
//!
//! A search may also be asked to settle only the nearest `report` of those
//! targets: it stops once that many have been found and the march has passed
//! the last one's distance. Every region whose target lies at or below that
//! distance has its target then, and every later one lies further away, so the
//! `report` nearest targets are those of the whole search whatever the order
//! ties are broken in (`settling_fewer_keeps_the_nearest_targets`); the others
//! may be left without one. A policy that reads only the nearest proposal
//! marches a fifth of the cells (BENCHMARKS.md).
//!
//! A search whose inputs equal the last one's returns the last targets without
//! marching: an agent that stays put on an unchanged map (a stuck episode
//! re-proposes every step) asks the same question again and again.

use nav_common::component::Flood;
use nav_common::fmm::{Fmm, FmmError, Order};

/// A region cell's mark: its region's index, with this bit set when the cell is
/// blacklisted (it may not be a target).
const BLACKLISTED: u32 = 1 << 31;
/// Not a region cell.
const NONE: u32 = u32::MAX;

/// One frontier cell of a search: window cell, region index, usable (not
/// blacklisted).
pub(crate) type Candidate = (u32, u32, bool);

/// A region's target: window cell and geodesic distance, metres.
pub(crate) type Target = Option<(u32, f32)>;

/// What a search is asked (everything its targets depend on).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Query<'a> {
    /// The window's cells the body can stand on.
    pub passable: &'a [bool],
    pub width: usize,
    pub height: usize,
    pub cell_size: f32,
    /// The agent's window cell.
    pub start: usize,
    /// Every region's cells, in the order the regions are indexed.
    pub candidates: &'a [Candidate],
    pub regions: usize,
    /// At most this many regions get a target.
    pub want: usize,
    /// Only the nearest this many of those must be settled (0, or `want` and
    /// more: all of them).
    pub report: usize,
    pub min_distance: f32,
}

/// The last search's inputs and result.
#[derive(Debug, Clone, Default)]
struct Last {
    passable: Vec<bool>,
    candidates: Vec<Candidate>,
    /// width, height, start, regions, want, report, and the bits of cell size
    /// and minimum distance.
    scalars: [usize; 8],
    targets: Vec<Target>,
}

#[derive(Debug, Clone)]
pub(crate) struct TargetSearch {
    fmm: Fmm,
    /// Window-sized: each region cell's mark, [`NONE`] elsewhere (reset after
    /// each search).
    marks: Vec<u32>,
    /// The agent's component (filled each search).
    flood: Flood,
    /// Per region: its usable cells the march can still accept.
    live: Vec<u32>,
    last: Option<Last>,
}

impl Default for TargetSearch {
    fn default() -> Self {
        TargetSearch {
            // First order: frontier ranking needs no sub-cell accuracy, and it is
            // about twice as cheap per cell. The stop callback takes the distances
            // it needs; the field itself is never read, so no solve copies it out.
            fmm: Fmm::with_order(Order::First).without_field_copy(),
            marks: Vec::new(),
            flood: Flood::default(),
            live: Vec::new(),
            last: None,
        }
    }
}

impl Query<'_> {
    fn scalars(&self) -> [usize; 8] {
        [
            self.width,
            self.height,
            self.start,
            self.regions,
            self.want,
            self.report,
            self.cell_size.to_bits() as usize,
            self.min_distance.to_bits() as usize,
        ]
    }
}

impl TargetSearch {
    /// Forgets the last search (a new episode).
    pub(crate) fn clear(&mut self) {
        self.last = None;
        // All NONE after a search; one cut short by a panic (which the plugin
        // guard survives) must not leave its marks to the next episode.
        self.marks.clear();
    }

    /// Each region's target (`None`: not among the `want` nearest, unreachable,
    /// or no usable cell far enough; or, when the `report` nearest were settled
    /// first, further than they are).
    pub(crate) fn targets(&mut self, q: &Query<'_>) -> Result<Vec<Target>, FmmError> {
        if let Some(last) = &self.last {
            if last.scalars == q.scalars()
                && last.passable == q.passable
                && last.candidates == q.candidates
            {
                return Ok(last.targets.clone());
            }
        }
        let targets = self.search(q)?;
        let last = self.last.get_or_insert_with(Last::default);
        last.scalars = q.scalars();
        last.passable.clear();
        last.passable.extend_from_slice(q.passable);
        last.candidates.clear();
        last.candidates.extend_from_slice(q.candidates);
        last.targets.clone_from(&targets);
        Ok(targets)
    }

    fn search(&mut self, q: &Query<'_>) -> Result<Vec<Target>, FmmError> {
        let mut target: Vec<Target> = vec![None; q.regions];
        if q.want == 0 {
            return Ok(target);
        }
        // The march's own errors for a mask that does not fit the grid, checked
        // here because the fill and the marks index the mask first.
        let (width, height) = (q.width, q.height);
        let n = width
            .checked_mul(height)
            .ok_or(FmmError::TooLarge { width, height })?;
        if q.passable.len() != n {
            let len = q.passable.len();
            return Err(FmmError::SizeMismatch { len, width, height });
        }
        // The agent's 4-connected component: the cells the march accepts when it
        // runs to the end.
        self.flood.fill(q.passable, q.width, [q.start], None);
        // Mark the region cells; count each region's usable cells the march can
        // reach, and the regions that have any.
        self.marks.resize(n, NONE);
        self.live.clear();
        self.live.resize(q.regions, 0);
        for &(k, r, usable) in q.candidates {
            let k = k as usize;
            self.marks[k] = if usable { r } else { r | BLACKLISTED };
            if usable && self.flood.reached(q.passable, k) {
                self.live[r as usize] += 1;
            }
        }
        // Regions that can still get a target (a region keeps counting once it
        // has one).
        let mut open = self.live.iter().filter(|&&l| l > 0).count();
        let mut reached = 0usize;
        // The distance of the `report`-th target found (targets are found in
        // increasing distance): past it, the nearest `report` are settled.
        let report = q.report.min(q.want);
        let mut settled_at = f32::INFINITY;
        let (marks, live, want, min_d) = (&self.marks, &mut self.live, q.want, q.min_distance);
        let marched = self.fmm.solve_until(
            q.passable,
            q.width,
            q.height,
            q.cell_size,
            &[(q.start, 0.0)],
            &mut |k, d| {
                if reached >= want || reached >= open || d > settled_at {
                    return true;
                }
                let m = marks[k];
                if m == NONE || m & BLACKLISTED != 0 {
                    return false;
                }
                let r = m as usize;
                if target[r].is_some() {
                    return false;
                }
                if d >= min_d {
                    target[r] = Some((k as u32, d));
                    reached += 1;
                    if reached == report {
                        settled_at = d;
                    }
                } else {
                    live[r] -= 1;
                    if live[r] == 0 {
                        open -= 1;
                    }
                }
                false
            },
        );
        for &(k, _, _) in q.candidates {
            self.marks[k as usize] = NONE;
        }
        marched?;
        Ok(target)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The search as it was: march until `want` regions have a target (or to
    /// the end), checking each accepted cell.
    fn full_march(q: &Query<'_>) -> Vec<Target> {
        let mut fmm = Fmm::with_order(Order::First).without_field_copy();
        let mut region_of = vec![NONE; q.width * q.height];
        let mut usable = vec![false; q.width * q.height];
        for &(k, r, u) in q.candidates {
            region_of[k as usize] = r;
            usable[k as usize] = u;
        }
        let mut target: Vec<Target> = vec![None; q.regions];
        let mut reached = 0;
        let want = q.want.min(q.regions);
        if want > 0 {
            fmm.solve_until(
                q.passable,
                q.width,
                q.height,
                q.cell_size,
                &[(q.start, 0.0)],
                &mut |k, d| {
                    if reached >= want {
                        return true;
                    }
                    let r = region_of[k];
                    if r != NONE && d >= q.min_distance && target[r as usize].is_none() && usable[k]
                    {
                        target[r as usize] = Some((k as u32, d));
                        reached += 1;
                    }
                    false
                },
            )
            .unwrap();
        }
        target
    }

    fn rng(seed: u64) -> impl FnMut() -> u64 {
        let mut s = seed | 1;
        move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        }
    }

    /// A random search's inputs: a map with a wall that has a gap or none (so
    /// regions on its far side may be cut off), and regions of random cells.
    struct Parts {
        w: usize,
        h: usize,
        passable: Vec<bool>,
        candidates: Vec<Candidate>,
        regions: usize,
        start: usize,
        want: usize,
    }

    impl Parts {
        fn random(seed: u64) -> Parts {
            let mut next = rng(seed);
            let (w, h) = (8 + (next() % 30) as usize, 8 + (next() % 30) as usize);
            let fill = next() % 40;
            let mut passable: Vec<bool> = (0..w * h).map(|_| next() % 100 >= fill).collect();
            let wall = (next() % w as u64) as usize;
            let gap = next().is_multiple_of(3);
            for j in 0..h {
                passable[j * w + wall] = gap && j == h / 2;
            }
            let regions = (next() % 12) as usize;
            let mut taken = vec![false; w * h];
            let mut candidates = Vec::new();
            for r in 0..regions {
                for _ in 0..1 + next() % 6 {
                    let k = (next() % (w * h) as u64) as usize;
                    if passable[k] && !taken[k] {
                        taken[k] = true;
                        candidates.push((k as u32, r as u32, !next().is_multiple_of(5)));
                    }
                }
            }
            let start = (next() % (w * h) as u64) as usize;
            let want = 1 + (next() % 9) as usize;
            Parts {
                w,
                h,
                passable,
                candidates,
                regions,
                start,
                want,
            }
        }

        /// The query of these parts on 5 cm cells, at most as many wanted as
        /// there are regions (as the policy asks), no minimum distance.
        fn query(&self) -> Query<'_> {
            Query {
                passable: &self.passable,
                width: self.w,
                height: self.h,
                cell_size: 0.05,
                start: self.start,
                candidates: &self.candidates,
                regions: self.regions,
                want: self.want.min(self.regions),
                report: 0,
                min_distance: 0.0,
            }
        }

        /// [`Parts::query`] with a minimum distance of 0, 0.15 or 0.5 m by seed.
        fn query_varied(&self, seed: u64) -> Query<'_> {
            Query {
                min_distance: [0.0, 0.15, 0.5][seed as usize % 3],
                ..self.query()
            }
        }
    }

    /// The `n` nearest targets of a search's result: by distance, ties by
    /// descending cell, the opposite of the order the march meets them in (the
    /// policy breaks ties by column first; the nearest few must not depend on
    /// the order).
    fn nearest(targets: &[Target], n: usize) -> Vec<(u32, f32)> {
        let mut t: Vec<(u32, f32)> = targets.iter().flatten().copied().collect();
        t.sort_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)));
        t.truncate(n);
        t
    }

    #[test]
    fn settling_fewer_keeps_the_nearest_targets() {
        let mut search = TargetSearch::default();
        let (mut shorter, mut ties) = (0, 0);
        for seed in 0..3000u64 {
            let parts = Parts::random(seed);
            let full = parts.query_varied(seed);
            let all = full_march(&full);
            let mut d: Vec<f32> = all.iter().flatten().map(|t| t.1).collect();
            d.sort_by(f32::total_cmp);
            ties += d.windows(2).filter(|w| w[0] == w[1]).count();
            for report in 1..=full.want {
                let q = Query {
                    report,
                    ..full.clone()
                };
                let got = search.targets(&q).unwrap();
                assert_eq!(
                    nearest(&got, report),
                    nearest(&all, report),
                    "seed {seed}, report {report}"
                );
                if got.iter().flatten().count() < all.iter().flatten().count() {
                    shorter += 1;
                }
            }
        }
        // The cases the rule is for, and the ties it must not break.
        assert!(shorter > 1000, "only {shorter} searches stopped sooner");
        assert!(ties > 50, "only {ties} tied distances");
    }

    /// Four one-cell regions at the same distance (the grid is symmetric about
    /// the start): settling one, two or three of them finds all four.
    #[test]
    fn settling_fewer_keeps_every_target_tied_with_the_last() {
        let (w, h) = (21usize, 21usize);
        let passable = vec![true; w * h];
        let c = 10 * w + 10;
        let candidates: Vec<Candidate> = [c - 5, c + 5, c - 5 * w, c + 5 * w]
            .iter()
            .enumerate()
            .map(|(r, &k)| (k as u32, r as u32, true))
            .collect();
        let full = Query {
            passable: &passable,
            width: w,
            height: h,
            cell_size: 0.05,
            start: c,
            candidates: &candidates,
            regions: 4,
            want: 4,
            report: 0,
            min_distance: 0.0,
        };
        let all = full_march(&full);
        assert!(all.iter().all(|t| t.map(|t| t.1) == all[0].map(|t| t.1)));
        for report in 1..=3 {
            let q = Query {
                report,
                ..full.clone()
            };
            let got = TargetSearch::default().targets(&q).unwrap();
            assert_eq!(got, all, "report {report}");
        }
    }

    #[test]
    fn the_stop_rule_changes_no_target() {
        let mut search = TargetSearch::default();
        let mut stopped_early = 0;
        for seed in 0..3000u64 {
            let parts = Parts::random(seed);
            let q = parts.query_varied(seed);
            let expected = full_march(&q);
            let got = search.targets(&q).unwrap();
            assert_eq!(got, expected, "seed {seed}");
            let found = got.iter().flatten().count();
            if found < q.want {
                stopped_early += 1;
            }
        }
        // The cases the rule is for: fewer regions reachable than wanted.
        assert!(stopped_early > 300, "only {stopped_early} such cases");
    }

    #[test]
    fn a_repeated_query_is_answered_again_and_a_changed_one_afresh() {
        let parts = Parts::random(7);
        let (passable, candidates) = (&parts.passable, &parts.candidates);
        let mut search = TargetSearch::default();
        let q = parts.query();
        let first = search.targets(&q).unwrap();
        assert_eq!(search.targets(&q).unwrap(), first);
        // Every input changed alone gives what a fresh search gives.
        let mut other = passable.clone();
        other.iter_mut().step_by(3).for_each(|p| *p = !*p);
        let fewer = &candidates[..candidates.len() / 2];
        let variants = [
            Query {
                passable: &other,
                ..q.clone()
            },
            Query {
                start: (parts.start + 1) % (parts.w * parts.h),
                ..q.clone()
            },
            Query {
                candidates: fewer,
                ..q.clone()
            },
            Query {
                want: 1,
                ..q.clone()
            },
            Query {
                report: 1,
                ..q.clone()
            },
            Query {
                min_distance: 0.3,
                ..q.clone()
            },
            Query {
                cell_size: 0.1,
                ..q.clone()
            },
            q.clone(),
        ];
        for (i, v) in variants.iter().enumerate() {
            let fresh = TargetSearch::default().targets(v).unwrap();
            assert_eq!(search.targets(v).unwrap(), fresh, "variant {i}");
            if v.report == 0 {
                assert_eq!(fresh, full_march(v), "variant {i}");
            } else {
                let all = full_march(v);
                assert_eq!(nearest(&fresh, v.report), nearest(&all, v.report));
            }
        }
    }

    #[test]
    fn a_mask_of_the_wrong_size_is_the_marchs_error() {
        let passable = vec![true; 10];
        let q = Query {
            passable: &passable,
            width: 4,
            height: 4,
            cell_size: 0.05,
            start: 0,
            candidates: &[],
            regions: 1,
            want: 1,
            report: 0,
            min_distance: 0.0,
        };
        let err = TargetSearch::default().targets(&q).unwrap_err();
        assert!(
            matches!(err, FmmError::SizeMismatch { len: 10, .. }),
            "{err}"
        );
    }
}
