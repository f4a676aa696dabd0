//! Fast marching: geodesic distance fields on a grid.
//!
//! Solves the Eikonal equation |∇T| = 1 over the passable cells of a row-major grid
//! (`index = j * width + i`, cells `cell_size` metres wide) with the fast marching
//! method (Sethian 1996): cells are accepted in increasing order of T from a binary
//! heap, and each tentative value is the upwind solution of the discretised equation
//! using only already-accepted 4-neighbours.
//!
//! # Definition of the output
//!
//! * Seeds `(index, value)` fix `T = value` at their cell (several seeds = multiple
//!   sources with offsets, so the result approximates `min_s geo(p, s) + value_s`). A
//!   seed may end up lower than its given value when another seed plus the path
//!   between them is cheaper. Seeds on blocked or out-of-range cells and seeds whose
//!   value is not finite are ignored; duplicate seeds keep the smallest value.
//! * Passable cells not reachable from a seed through 4-connected passable cells, and
//!   every blocked cell, are `f32::INFINITY`. Fronts do not pass between two cells
//!   that only touch at a corner.
//!
//! # Accuracy
//!
//! [`Order::First`] is the classic first-order upwind scheme. Along a grid axis it is
//! exact; elsewhere it overestimates, worst near 45°, and the error accumulates with
//! range roughly like `0.3·h·ln(r/h)`. Measured from a single seed cell on an open
//! grid (h = cell size): at 45° the excess is 0.8 h at r = 10 h (5.8 %), 1.3 h at
//! 50 h (1.9 %), 1.8 h at 200 h (0.6 %), 2.0 h at 400 h. On a 5 cm grid that is
//! 4–10 cm over a house-sized distance.
//!
//! [`Order::Second`] uses the second-order one-sided difference `(3T − 4T₁ + T₂)/2h`
//! wherever two accepted cells line up upwind (and falls back to first order
//! elsewhere) — the scheme of scikit-fmm's `order=2`. Its error does not accumulate:
//! from a single seed cell the excess stays between 0.21 h and 0.31 h at every range
//! and angle from r = 5 h out (it is the first-order start near the seed).
//!
//! Dense seeds carrying exact Euclidean offsets (as the ground truth uses) start the
//! front with the right shape and remove most of the start-up error.
//!
//! Both are monotone in the sense that matters here: values only grow away from the
//! seeds, and a longer detour never gives a smaller value.
//!
//! # Cost
//!
//! `O(n log n)` for `n` passable cells. A [`Fmm`] keeps its buffers between calls,
//! so repeated solves on same-sized grids allocate nothing.

mod heap;
mod repair;
mod replay;
use heap::CellHeap;
pub use repair::RepairStats;
use repair::{normalized_seeds, LastSolve};

/// The difference scheme (see the module documentation for the error of each).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Order {
    First,
    #[default]
    Second,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FmmError {
    #[error("passable mask has {len} cells but the grid is {width}x{height}")]
    SizeMismatch {
        len: usize,
        width: usize,
        height: usize,
    },
    #[error("grid {width}x{height} is too large for the solver (at most 2^32 cells with padding)")]
    TooLarge { width: usize, height: usize },
    #[error("cell size must be finite and positive, got {0}")]
    BadCellSize(f32),
}

// Cell states in the padded grid. `BLOCKED` also marks the padding ring, which lets
// the inner loop read neighbours without bounds checks.
const FAR: u8 = 0;
const TRIAL: u8 = 1;
const KNOWN: u8 = 2;
const BLOCKED: u8 = 3;
/// Padding cells on each side: the second-order stencil looks two cells away.
const PAD: usize = 2;

/// A reusable fast-marching workspace. Buffers grow to the largest grid solved and
/// are reused afterwards.
#[derive(Debug, Clone, Default)]
pub struct Fmm {
    order: Order,
    /// Padded `(width + 2·PAD) × (height + 2·PAD)` distances.
    dist: Vec<f32>,
    /// Padded cell states.
    state: Vec<u8>,
    /// Padded: an accepted cell's value, infinity for every other cell. The
    /// upwind update reads its neighbours from here: one load instead of a
    /// branch on the state and a load.
    accepted_dist: Vec<f32>,
    /// Min-heap of `(ordered value bits << 32) | padded index`, one entry per
    /// TRIAL cell: what the march accepts from.
    heap: CellHeap,
    /// Unpadded result, what [`Fmm::solve`] returns (empty when the copy is off).
    out: Vec<f32>,
    /// Solves leave `out` empty ([`Fmm::set_copy_field`] off); false by default.
    skip_copy: bool,
    /// What a repair needs to know of the last solve.
    last: LastSolve,
    seed_scratch: Vec<(usize, f32)>,
    /// Padded indices of the accepted cells, in acceptance (= key) order.
    accepted: Vec<u32>,
    /// A repair's scratch: cells whose passability changed, cells next to kept ones.
    changed: Vec<u32>,
    front: Vec<u32>,
    /// A repair's scratch: the seeds that changed (padded cells), the old keys
    /// of the cells it replays, the cells it recomputed.
    reseeded: Vec<u32>,
    stream: Vec<u64>,
    dirty: Vec<u32>,
    /// Padded, the replay's mark of each cell (all clean between calls) and a
    /// recomputed cell's old value.
    mark: Vec<u8>,
    old_value: Vec<f32>,
}

impl Fmm {
    /// A workspace using [`Order::Second`].
    pub fn new() -> Self {
        Self::with_order(Order::Second)
    }

    pub fn with_order(order: Order) -> Self {
        Fmm {
            order,
            ..Default::default()
        }
    }

    pub fn order(&self) -> Order {
        self.order
    }

    pub fn set_order(&mut self, order: Order) {
        self.order = order;
    }

    /// Solves on a `width × height` grid and returns the row-major distance field
    /// (metres, same units as `cell_size` and the seed values). `seeds` are
    /// `(row-major index, initial value)`. See the module documentation for the exact
    /// semantics.
    pub fn solve(
        &mut self,
        passable: &[bool],
        width: usize,
        height: usize,
        cell_size: f32,
        seeds: &[(usize, f32)],
    ) -> Result<&[f32], FmmError> {
        self.solve_impl(passable, width, height, cell_size, seeds, &mut |_, _| false)
    }

    /// Like [`Fmm::solve`], but stops marching once every cell closer than
    /// `T(target) + margin` is accepted: what a planner needs to pick a step from
    /// `target` (the agent's cell), at a cost that grows with the distance to the
    /// goal rather than with the map. Cells within that bound are exact (as
    /// `solve` would give them); farther cells hold an upper bound or infinity.
    #[allow(clippy::too_many_arguments)] // solve's arguments plus the stop rule
    pub fn solve_near(
        &mut self,
        passable: &[bool],
        width: usize,
        height: usize,
        cell_size: f32,
        seeds: &[(usize, f32)],
        target: usize,
        margin: f32,
    ) -> Result<&[f32], FmmError> {
        let mut limit = f32::INFINITY;
        let mut stop = stop_near(target, margin, &mut limit);
        self.solve_impl(passable, width, height, cell_size, seeds, &mut stop)
    }

    /// Like [`Fmm::solve`], but calls `stop(index, value)` for every cell as it is
    /// accepted (in increasing value) and stops marching when it returns true. Cells
    /// accepted before that are exact; the others hold an upper bound or infinity.
    pub fn solve_until(
        &mut self,
        passable: &[bool],
        width: usize,
        height: usize,
        cell_size: f32,
        seeds: &[(usize, f32)],
        stop: &mut dyn FnMut(usize, f32) -> bool,
    ) -> Result<&[f32], FmmError> {
        self.solve_impl(passable, width, height, cell_size, seeds, stop)
    }

    fn solve_impl(
        &mut self,
        passable: &[bool],
        width: usize,
        height: usize,
        cell_size: f32,
        seeds: &[(usize, f32)],
        stop: &mut dyn FnMut(usize, f32) -> bool,
    ) -> Result<&[f32], FmmError> {
        self.last.valid = false;
        if self.start(passable, width, height, cell_size, seeds)? {
            let h = cell_size as f64;
            let second = self.order == Order::Second;
            self.march(width, height, h, second, stop);
            self.last.valid = true;
        }
        Ok(&self.out)
    }

    /// Checks the input and sets the workspace up for a fresh march: every
    /// passable cell FAR at infinity, the seeds TRIAL in the heap. Returns whether
    /// there is anything to march (false for an empty grid, whose result is set).
    fn start(
        &mut self,
        passable: &[bool],
        width: usize,
        height: usize,
        cell_size: f32,
        seeds: &[(usize, f32)],
    ) -> Result<bool, FmmError> {
        let n = width
            .checked_mul(height)
            .ok_or(FmmError::TooLarge { width, height })?;
        if passable.len() != n {
            return Err(FmmError::SizeMismatch {
                len: passable.len(),
                width,
                height,
            });
        }
        if !(cell_size.is_finite() && cell_size > 0.0) {
            return Err(FmmError::BadCellSize(cell_size));
        }
        let pw = width + 2 * PAD;
        let ph = height + 2 * PAD;
        let pn = pw
            .checked_mul(ph)
            .filter(|&v| v <= u32::MAX as usize)
            .ok_or(FmmError::TooLarge { width, height })?;

        self.out.clear();
        if !self.skip_copy {
            self.out.resize(n, f32::INFINITY);
        }
        // Set before the early return: `value` checks indices against them.
        self.last.width = width;
        self.last.height = height;
        if n == 0 {
            return Ok(false);
        }

        // Reset the padded buffers: padding and blocked cells BLOCKED, others FAR.
        self.dist.clear();
        self.dist.resize(pn, f32::INFINITY);
        self.state.clear();
        self.state.resize(pn, BLOCKED);
        self.accepted_dist.clear();
        self.accepted_dist.resize(pn, f32::INFINITY);
        for j in 0..height {
            let row = &passable[j * width..(j + 1) * width];
            let base = (j + PAD) * pw + PAD;
            for (s, &p) in self.state[base..base + width].iter_mut().zip(row) {
                *s = if p { FAR } else { BLOCKED };
            }
        }
        self.heap.reset(pn);
        self.accepted.clear();

        // One seed per cell, its smallest value (what `solve` documents); the
        // list is also what a later repair compares against.
        normalized_seeds(seeds, passable, &mut self.last.seeds);
        for &(k, v) in &self.last.seeds {
            let pk = (k / width + PAD) * pw + (k % width + PAD);
            self.dist[pk] = v;
            self.state[pk] = TRIAL;
            self.heap.push_or_decrease(key(v, pk));
        }
        self.last.cell_size = cell_size;
        self.last.order = self.order;
        Ok(true)
    }

    /// Marches from the heap until it is empty or `stop(index, value)` returns
    /// true for the cell about to be accepted, then writes the unpadded result.
    /// Returns the number of cells accepted.
    fn march(
        &mut self,
        width: usize,
        height: usize,
        h: f64,
        second: bool,
        stop: &mut dyn FnMut(usize, f32) -> bool,
    ) -> usize {
        let pw = width + 2 * PAD;
        let mut accepted = 0;
        while let Some(item) = self.heap.peek() {
            let k = (item & 0xffff_ffff) as usize;
            // Unpadded index of the cell, for the caller's stop rule.
            let (pj, pi) = (k / pw, k % pw);
            if stop((pj - PAD) * width + (pi - PAD), self.dist[k]) {
                // Left in the heap: a repair resets every cell left there.
                break;
            }
            self.heap.pop();
            self.state[k] = KNOWN;
            self.accepted_dist[k] = self.dist[k];
            self.accepted.push(k as u32);
            accepted += 1;
            for nk in [k - 1, k + 1, k - pw, k + pw] {
                let s = self.state[nk];
                if s == KNOWN || s == BLOCKED {
                    continue;
                }
                let ad = &self.accepted_dist;
                let known = |i: usize| ad[i] as f64;
                let t = if second {
                    update_by(known, nk, pw, h, true)
                } else {
                    update_first(known, nk, pw, h)
                };
                if t < self.dist[nk] {
                    self.dist[nk] = t;
                    self.state[nk] = TRIAL;
                    self.heap.push_or_decrease(key(t, nk));
                }
            }
        }

        self.out.clear();
        if !self.skip_copy {
            self.out.resize(width * height, f32::INFINITY);
            for j in 0..height {
                let base = (j + PAD) * pw + PAD;
                self.out[j * width..(j + 1) * width]
                    .copy_from_slice(&self.dist[base..base + width]);
            }
        }
        accepted
    }

    /// The result of the last successful [`Fmm::solve`] (empty with
    /// [`Fmm::set_copy_field`] off: read [`Fmm::value`] then).
    pub fn field(&self) -> &[f32] {
        &self.out
    }

    /// Whether solves write the whole field that [`Fmm::field`] and the solve
    /// functions return (on by default). A caller that reads a few values per
    /// solve ([`Fmm::value`], [`Fmm::values`]) turns it off: the march touches
    /// what lies below its stop, but the copy costs the whole grid every solve
    /// (the planner's window is about 25 times the cells it marches). Off, the
    /// returned slices are empty.
    pub fn set_copy_field(&mut self, on: bool) {
        self.skip_copy = !on;
        if !on {
            self.out.clear();
        }
    }

    /// This workspace with [`Fmm::set_copy_field`] off.
    pub fn without_field_copy(mut self) -> Self {
        self.set_copy_field(false);
        self
    }

    /// The last solve's value at (unpadded) index `k` of its grid: what
    /// [`Fmm::field`]`[k]` holds when the field is copied. Panics when `k` is
    /// outside the grid.
    #[inline]
    pub fn value(&self, k: usize) -> f32 {
        let (w, h) = (self.last.width, self.last.height);
        assert!(k < w * h, "cell {k} outside the {w}x{h} grid");
        self.dist[(k / w + PAD) * (w + 2 * PAD) + k % w + PAD]
    }

    /// The last solve's field, row by row, as [`Fmm::field`] holds it when copied.
    pub fn values(&self) -> impl Iterator<Item = f32> + '_ {
        let (w, h) = (self.last.width, self.last.height);
        let pw = w + 2 * PAD;
        (0..h).flat_map(move |j| {
            let base = (j + PAD) * pw + PAD;
            self.dist[base..base + w].iter().copied()
        })
    }
}

/// The stop rule of [`Fmm::solve_near`]: once `target` is accepted, stop at the
/// first cell beyond its value plus `margin`. `limit` holds that bound (infinite
/// until the target is reached; a repair that kept the target sets it first).
fn stop_near(target: usize, margin: f32, limit: &mut f32) -> impl FnMut(usize, f32) -> bool + '_ {
    move |k, v| {
        if k == target {
            *limit = v + margin.max(0.0);
        }
        v > *limit
    }
}

/// One-shot convenience wrapper around [`Fmm::solve`] with [`Order::Second`].
pub fn distance_field(
    passable: &[bool],
    width: usize,
    height: usize,
    cell_size: f32,
    seeds: &[(usize, f32)],
) -> Result<Vec<f32>, FmmError> {
    let mut fmm = Fmm::new();
    fmm.solve(passable, width, height, cell_size, seeds)?;
    Ok(std::mem::take(&mut fmm.out))
}

/// Heap key: f32 mapped to u32 so that integer order is numeric order (for every
/// finite value, negative ones included), with the index in the low bits.
#[inline]
fn key(v: f32, idx: usize) -> u64 {
    let b = v.to_bits();
    let ord = if b >> 31 == 1 { !b } else { b | 0x8000_0000 };
    ((ord as u64) << 32) | idx as u64
}

/// The upwind value along one axis: `(coefficient, value)` such that the axis term
/// of the discretised equation is `coef · (T − value)²`, or `None` if no accepted
/// neighbour lies on this axis. `known(i)` is cell `i`'s value if it counts as
/// accepted, infinity otherwise.
#[inline]
fn axis(known: &impl Fn(usize) -> f64, k: usize, step: usize, second: bool) -> Option<(f64, f64)> {
    let (a, b) = (known(k - step), known(k + step));
    let (t1, far) = if a <= b {
        (a, k - 2 * step)
    } else {
        (b, k + 2 * step)
    };
    if !t1.is_finite() {
        return None;
    }
    if second {
        // Second-order one-sided difference (3T − 4T₁ + T₂) / 2h, valid when the cell
        // two steps upwind is accepted and no larger than T₁ (monotone along the ray).
        let t2 = known(far);
        if t2 <= t1 {
            return Some((2.25, (4.0 * t1 - t2) / 3.0));
        }
    }
    Some((1.0, t1))
}

/// Tentative value of cell `k` from its neighbours that count as accepted:
/// `known(i)` is cell `i`'s value if it does, infinity otherwise (the march: the
/// cells accepted so far).
#[inline]
fn update_by(known: impl Fn(usize) -> f64, k: usize, pw: usize, h: f64, second: bool) -> f32 {
    let x = axis(&known, k, 1, second);
    let y = axis(&known, k, pw, second);
    let t = match (x, y) {
        (Some(a), Some(b)) => solve2(a, b, h).unwrap_or_else(|| {
            // The second-order quadratic can lose its root near fronts that meet at
            // a sharp angle; first order (or one axis) is always well defined.
            let a1 = axis(&known, k, 1, false).unwrap_or(a);
            let b1 = axis(&known, k, pw, false).unwrap_or(b);
            solve2(a1, b1, h).unwrap_or_else(|| solve1(a1, h).min(solve1(b1, h)))
        }),
        (Some(a), None) | (None, Some(a)) => solve1(a, h),
        (None, None) => f64::INFINITY,
    };
    t as f32
}

/// [`update_by`] for [`Order::First`], written out: every coefficient is 1, so the products by it and the square
/// roots of it drop out of the arithmetic. The operations left are the same ones
/// in the same order (a product by 1.0 is exact), so the value is the same bit
/// for bit (`update_first_is_update_by_bit_for_bit`); a march spends most of its
/// time here.
#[inline]
fn update_first(known: impl Fn(usize) -> f64, k: usize, pw: usize, h: f64) -> f32 {
    // `axis`'s upwind value: the smaller accepted neighbour (a ≤ b ? a : b).
    let upwind = |a: f64, b: f64| if a <= b { a } else { b };
    let x = upwind(known(k - 1), known(k + 1));
    let y = upwind(known(k - pw), known(k + pw));
    let t = match (x.is_finite(), y.is_finite()) {
        (true, true) => {
            // `solve2` with ca = cb = 1: qa = 2, 4·qa = 8, 2·qa = 4.
            let m = x.min(y);
            let (ua, ub) = (x - m, y - m);
            let qb = -2.0 * (ua + ub);
            let qc = ua * ua + ub * ub - h * h;
            let disc = qb * qb - 8.0 * qc;
            let s = if disc < 0.0 {
                None
            } else {
                Some((-qb + disc.sqrt()) / 4.0).filter(|&s| s >= ua.max(ub))
            };
            match s {
                Some(s) => m + s,
                None => (x + h).min(y + h),
            }
        }
        (true, false) => x + h,
        (false, true) => y + h,
        (false, false) => f64::INFINITY,
    };
    t as f32
}

#[inline]
fn solve1((c, v): (f64, f64), h: f64) -> f64 {
    v + h / c.sqrt()
}

/// Solves `ca·(T − va)² + cb·(T − vb)² = h²` for the root with `T ≥ max(va, vb)`
/// (upwind: both neighbours must be accepted earlier than the cell itself), or
/// `None` when there is none — then the one-axis update is the right one.
#[inline]
fn solve2((ca, va): (f64, f64), (cb, vb): (f64, f64), h: f64) -> Option<f64> {
    // Shift by the smaller value to keep the numbers small (no cancellation).
    let m = va.min(vb);
    let (ua, ub) = (va - m, vb - m);
    let qa = ca + cb;
    let qb = -2.0 * (ca * ua + cb * ub);
    let qc = ca * ua * ua + cb * ub * ub - h * h;
    let disc = qb * qb - 4.0 * qa * qc;
    if disc < 0.0 {
        return None;
    }
    let s = (-qb + disc.sqrt()) / (2.0 * qa);
    if s >= ua.max(ub) {
        Some(m + s)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    proptest::proptest! {
        /// The written-out first-order update equals the general one on any
        /// neighbourhood: accepted or not, equal values, one axis, far apart.
        #[test]
        fn update_first_is_update_by_bit_for_bit(
            vals in proptest::collection::vec(0.0f32..3.0, 25),
            known in proptest::collection::vec(proptest::bool::ANY, 25),
            ties in proptest::bool::ANY,
            h in 0.01f64..0.2,
        ) {
            // A 5×5 neighbourhood around cell 12 (pw = 5): `axis` reads two cells
            // away, as the march's padding of two allows.
            let mut dist = vals.clone();
            if ties {
                dist[11] = dist[7];
                dist[13] = dist[7];
            }
            let state: Vec<u8> = known.iter().map(|&k| if k { KNOWN } else { TRIAL }).collect();
            let known = |i: usize| if state[i] == KNOWN { dist[i] as f64 } else { f64::INFINITY };
            let a = update_by(known, 12, 5, h, false);
            let b = update_first(known, 12, 5, h);
            proptest::prop_assert_eq!(a.to_bits(), b.to_bits());
        }
    }

    /// The march as first written: a heap without decrease-key (stale entries
    /// skipped when popped) and the upwind update reading each neighbour's state.
    /// Unpadded, with explicit bounds checks; first or second order.
    fn reference_march(
        passable: &[bool],
        w: usize,
        h: usize,
        cell: f32,
        seeds: &[(usize, f32)],
        order: Order,
    ) -> Vec<f32> {
        use std::cmp::Reverse;
        use std::collections::BinaryHeap;
        // Padded as the solver pads, so that `update_by` reads the same stencil.
        let pw = w + 2 * PAD;
        let pad = |k: usize| (k / w + PAD) * pw + k % w + PAD;
        let mut dist = vec![f32::INFINITY; pw * (h + 2 * PAD)];
        let mut state = vec![BLOCKED; dist.len()];
        for k in 0..w * h {
            if passable[k] {
                state[pad(k)] = FAR;
            }
        }
        let mut heap = BinaryHeap::new();
        let mut norm = Vec::new();
        repair::normalized_seeds(seeds, passable, &mut norm);
        for &(k, v) in &norm {
            dist[pad(k)] = v;
            state[pad(k)] = TRIAL;
            heap.push(Reverse(key(v, pad(k))));
        }
        while let Some(Reverse(item)) = heap.pop() {
            let k = (item & 0xffff_ffff) as usize;
            if state[k] == KNOWN {
                continue;
            }
            state[k] = KNOWN;
            for nk in [k - 1, k + 1, k - pw, k + pw] {
                if state[nk] == KNOWN || state[nk] == BLOCKED {
                    continue;
                }
                let known = |i: usize| {
                    if state[i] == KNOWN {
                        dist[i] as f64
                    } else {
                        f64::INFINITY
                    }
                };
                let t = update_by(known, nk, pw, cell as f64, order == Order::Second);
                if t < dist[nk] {
                    dist[nk] = t;
                    state[nk] = TRIAL;
                    heap.push(Reverse(key(t, nk)));
                }
            }
        }
        (0..w * h).map(|k| dist[pad(k)]).collect()
    }

    proptest::proptest! {
        /// The solver's march (one heap entry per cell, accepted values read
        /// without a branch, the written-out first-order update) gives the
        /// reference march's field bit for bit: clutter, several seeds with
        /// offsets, both orders.
        #[test]
        fn the_march_is_the_reference_march_bit_for_bit(
            w in 1usize..40,
            h in 1usize..40,
            blocked in proptest::collection::vec(0usize..1600, 0..400),
            seeds in proptest::collection::vec((0usize..1600, 0.0f32..2.0), 1..5),
            second in proptest::bool::ANY,
        ) {
            let mut passable = vec![true; w * h];
            for b in blocked {
                passable[b % (w * h)] = false;
            }
            let seeds: Vec<(usize, f32)> = seeds.iter().map(|&(k, v)| (k % (w * h), v)).collect();
            let order = if second { Order::Second } else { Order::First };
            let want = reference_march(&passable, w, h, 0.05, &seeds, order);
            let got = Fmm::with_order(order).solve(&passable, w, h, 0.05, &seeds).unwrap().to_vec();
            let bits = |f: &[f32]| f.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            proptest::prop_assert_eq!(bits(&got), bits(&want));
        }
    }

    fn open(w: usize, h: usize) -> Vec<bool> {
        vec![true; w * h]
    }

    fn euclid(a: (usize, usize), b: (usize, usize), h: f32) -> f32 {
        let dx = a.0 as f32 - b.0 as f32;
        let dy = a.1 as f32 - b.1 as f32;
        (dx * dx + dy * dy).sqrt() * h
    }

    #[test]
    fn axis_distances_are_exact() {
        let (w, hh) = (101, 101);
        for order in [Order::First, Order::Second] {
            let mut f = Fmm::with_order(order);
            let d = f
                .solve(&open(w, hh), w, hh, 0.05, &[(50 * w + 50, 0.0)])
                .unwrap();
            for k in 1..=50 {
                let want = k as f32 * 0.05;
                assert!((d[50 * w + 50 + k] - want).abs() < 1e-4, "{order:?} +x {k}");
                assert!(
                    (d[(50 - k) * w + 50] - want).abs() < 1e-4,
                    "{order:?} -y {k}"
                );
            }
        }
    }

    #[test]
    fn diagonal_error_is_as_documented() {
        let (w, hh) = (201, 201);
        let seeds = [(0, 0.0)];
        let d1 = distance_with(Order::First, w, hh, &seeds);
        let d2 = distance_with(Order::Second, w, hh, &seeds);
        // The figures quoted in the module documentation, at 45°.
        for (r, lo, hi) in [(10usize, 0.7, 0.9), (50, 1.2, 1.4), (200, 1.7, 1.9)] {
            let e = euclid((0, 0), (r, r), 1.0);
            let excess = d1[r * w + r] - e;
            assert!(excess >= lo && excess <= hi, "first r {r}: {excess}");
        }
        // Everywhere in the quadrant beyond 5 cells: both orders overestimate, first
        // order by at most ~0.35·ln(r) + 0.2 cells, second order by at most 0.31 cells.
        for j in 0..hh {
            for i in 0..w {
                let e = euclid((0, 0), (i, j), 1.0);
                if e < 5.0 {
                    continue;
                }
                let k = j * w + i;
                let (x1, x2) = (d1[k] - e, d2[k] - e);
                assert!(
                    x1 >= -1e-3 && x1 <= 0.35 * e.ln() + 0.2,
                    "first ({i},{j}): {x1}"
                );
                assert!((-1e-3..=0.31).contains(&x2), "second ({i},{j}): {x2}");
            }
        }
    }

    fn distance_with(order: Order, w: usize, h: usize, seeds: &[(usize, f32)]) -> Vec<f32> {
        let mut f = Fmm::with_order(order);
        f.solve(&open(w, h), w, h, 1.0, seeds).unwrap().to_vec()
    }

    #[test]
    fn wall_with_gap_goes_round_the_gap_end() {
        // 100 x 100 cells of 1 m; a wall at column 50 spanning rows 0..=79, gap at
        // rows 80..=99. Seed at (20, 20), target (80, 20): the path bends round the
        // wall end, the corner the front sees being near cell (50, 80).
        let (w, h) = (100, 100);
        let mut pass = open(w, h);
        for j in 0..80 {
            pass[j * w + 50] = false;
        }
        for order in [Order::First, Order::Second] {
            let mut f = Fmm::with_order(order);
            let d = f.solve(&pass, w, h, 1.0, &[(20 * w + 20, 0.0)]).unwrap();
            // Taut string round the wall's end: the free cells hugging the end are
            // (49, 80) and (51, 80); the string runs through both.
            let want = euclid((20, 20), (49, 80), 1.0) + 2.0 + euclid((51, 80), (80, 20), 1.0);
            let got = d[20 * w + 80];
            assert!(
                (got - want).abs() <= 0.03 * want,
                "{order:?}: {got} vs {want}"
            );
            assert!(got >= euclid((20, 20), (80, 20), 1.0) + 10.0);
            assert!(d[50].is_infinite(), "blocked cells are infinite");
        }
    }

    #[test]
    fn multi_source_offsets_take_the_minimum() {
        let (w, h) = (60, 1);
        let d = distance_field(&open(w, h), w, h, 1.0, &[(0, 5.0), (59, 0.0), (0, 7.0)]).unwrap();
        // From the right seed: 59 − i; from the left: 5 + i. Equal at i = 27.
        for (i, &v) in d.iter().enumerate() {
            let want = (5.0 + i as f32).min(59.0 - i as f32);
            assert!((v - want).abs() < 1e-4, "{i}: {v} vs {want}");
        }
        // A seed whose offset exceeds the path from another seed is lowered.
        let d = distance_field(&open(w, h), w, h, 1.0, &[(0, 0.0), (10, 100.0)]).unwrap();
        assert!((d[10] - 10.0).abs() < 1e-4);
    }

    #[test]
    fn enclosed_region_stays_infinite() {
        let (w, h) = (30, 30);
        let mut pass = open(w, h);
        // A closed ring of blocked cells around (20..25, 20..25).
        for j in 19..=25 {
            for i in 19..=25 {
                if i == 19 || i == 25 || j == 19 || j == 25 {
                    pass[j * w + i] = false;
                }
            }
        }
        let d = distance_field(&pass, w, h, 0.05, &[(0, 0.0)]).unwrap();
        for j in 20..25 {
            for i in 20..25 {
                assert!(d[j * w + i].is_infinite());
            }
        }
        assert!(d[w * h - 1].is_finite());
    }

    #[test]
    fn diagonal_only_contact_does_not_leak() {
        // Two cells touching at a corner only.
        let pass = vec![true, false, false, true];
        let d = distance_field(&pass, 2, 2, 1.0, &[(0, 0.0)]).unwrap();
        assert_eq!(d[0], 0.0);
        assert!(d[3].is_infinite());
    }

    #[test]
    fn odd_input_does_not_panic() {
        let mut f = Fmm::new();
        assert!(f.solve(&[], 0, 0, 1.0, &[(0, 0.0)]).unwrap().is_empty());
        assert!(f.solve(&[], 0, 7, 1.0, &[]).unwrap().is_empty());
        let d = f.solve(&open(4, 3), 4, 3, 1.0, &[]).unwrap();
        assert!(d.iter().all(|v| v.is_infinite()));
        // Out-of-range, blocked and non-finite seeds are ignored.
        let mut pass = open(4, 3);
        pass[1] = false;
        let d = f
            .solve(
                &pass,
                4,
                3,
                1.0,
                &[(99, 0.0), (1, 0.0), (2, f32::NAN), (3, f32::INFINITY)],
            )
            .unwrap();
        assert!(d.iter().all(|v| v.is_infinite()));
        assert!(matches!(
            f.solve(&open(4, 3), 4, 4, 1.0, &[]),
            Err(FmmError::SizeMismatch { .. })
        ));
        assert!(matches!(
            f.solve(&open(4, 3), 4, 3, 0.0, &[]),
            Err(FmmError::BadCellSize(_))
        ));
        assert!(matches!(
            f.solve(&open(4, 3), 4, 3, f32::NAN, &[]),
            Err(FmmError::BadCellSize(_))
        ));
        assert!(matches!(
            f.solve(&[], usize::MAX, 2, 1.0, &[]),
            Err(FmmError::TooLarge { .. })
        ));
        // Negative offsets are allowed and order correctly.
        let d = f.solve(&open(3, 1), 3, 1, 1.0, &[(0, -2.0)]).unwrap();
        assert_eq!(d, &[-2.0, -1.0, 0.0]);
    }

    #[test]
    fn workspace_reuse_matches_fresh_solves() {
        let mut f = Fmm::new();
        let a = f
            .solve(&open(50, 40), 50, 40, 0.1, &[(7, 0.0)])
            .unwrap()
            .to_vec();
        let _ = f.solve(&open(9, 90), 9, 90, 0.3, &[(100, 1.0)]).unwrap();
        let b = f
            .solve(&open(50, 40), 50, 40, 0.1, &[(7, 0.0)])
            .unwrap()
            .to_vec();
        assert_eq!(a, b);
        assert_eq!(
            a,
            distance_field(&open(50, 40), 50, 40, 0.1, &[(7, 0.0)]).unwrap()
        );
    }

    #[test]
    fn heap_key_orders_like_floats() {
        let vals = [-3.5f32, -0.0, 0.0, 1e-30, 0.5, 2.0, 1e30];
        for w in vals.windows(2) {
            assert!(key(w[0], 5) <= key(w[1], 5), "{} {}", w[0], w[1]);
        }
    }

    /// `solve_near` agrees with `solve` on every cell within the bound.
    #[test]
    fn solve_near_is_exact_within_its_bound() {
        let (w, h) = (60usize, 40usize);
        let mut passable = vec![true; w * h];
        for j in 5..35 {
            passable[j * w + 30] = false; // a wall with gaps at both ends
        }
        let seeds = [(20 * w + 50, 0.0f32)];
        let full = distance_field(&passable, w, h, 0.05, &seeds).unwrap();
        let target = 20 * w + 5;
        let mut fmm = Fmm::new();
        let near = fmm
            .solve_near(&passable, w, h, 0.05, &seeds, target, 0.3)
            .unwrap();
        let bound = full[target] + 0.3;
        let mut exact = 0;
        for k in 0..w * h {
            if full[k] <= bound {
                assert_eq!(near[k], full[k], "cell {k}");
                exact += 1;
            } else {
                assert!(near[k] >= full[k] || near[k].is_infinite(), "cell {k}");
            }
        }
        assert!(exact > 100);
    }

    /// Without the copy, `value` and `values` read what `field` holds with it,
    /// bit for bit, after fresh solves, stopped solves and repairs; the field
    /// itself is then empty.
    #[test]
    fn values_without_the_copy_are_the_copied_field() {
        let (w, h) = (37usize, 23usize);
        let mut passable = vec![true; w * h];
        for j in 3..20 {
            passable[j * w + 18] = false;
        }
        let (mut with, mut without) = (Fmm::new(), Fmm::new());
        without.set_copy_field(false);
        let bits = |v: &mut dyn Iterator<Item = f32>| v.map(f32::to_bits).collect::<Vec<_>>();
        for step in 0..6 {
            // The wall grows and the seed moves: repairs keep part of the field.
            passable[(3 + step) * w + 10] = false;
            let seeds = [((11 + step) * w + 30, 0.0f32)];
            let target = 11 * w + 2;
            let want = with
                .repair_near(&passable, w, h, 0.05, &seeds, target, 0.2)
                .unwrap()
                .0
                .to_vec();
            let (got, _) = without
                .repair_near(&passable, w, h, 0.05, &seeds, target, 0.2)
                .unwrap();
            assert!(got.is_empty());
            assert_eq!(bits(&mut without.values()), bits(&mut want.iter().copied()));
            for k in [0, target, seeds[0].0, w * h - 1] {
                assert_eq!(without.value(k).to_bits(), want[k].to_bits(), "cell {k}");
            }
        }
        let want = with
            .solve(&passable, w, h, 0.05, &[(5, 0.0)])
            .unwrap()
            .to_vec();
        assert!(without
            .solve(&passable, w, h, 0.05, &[(5, 0.0)])
            .unwrap()
            .is_empty());
        assert_eq!(bits(&mut without.values()), bits(&mut want.iter().copied()));
        without.set_copy_field(true);
        let again = without.solve(&passable, w, h, 0.05, &[(5, 0.0)]).unwrap();
        assert_eq!(
            bits(&mut again.iter().copied()),
            bits(&mut want.iter().copied())
        );
    }
}
