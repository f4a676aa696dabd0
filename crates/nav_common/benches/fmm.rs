//! Fast marching on planner-sized obstacle maps: 480×480 and 240×240 cells, about
//! 30 % covered by random rectangles (fixed seed), one goal, 5 cm cells.
//!
//! Reference: scikit-fmm `travel_time`/`distance` with order 2 on this kind of
//! machine takes 38.1 ms at 480×480 and 8.5 ms at 240×240.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use nav_common::{Fmm, Order};

/// SplitMix64: a tiny deterministic generator so the bench needs no rand crate.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// Random rectangles (2..n/12 cells a side) until ~30 % of the map is blocked; the
/// goal is the free cell nearest the centre.
fn map(n: usize, seed: u64) -> (Vec<bool>, usize) {
    let mut rng = SplitMix(seed);
    let mut pass = vec![true; n * n];
    let mut blocked = 0usize;
    let max_side = (n / 12).max(3);
    while blocked * 10 < n * n * 3 {
        let (w, h) = (2 + rng.below(max_side - 1), 2 + rng.below(max_side - 1));
        let (x, y) = (rng.below(n - w), rng.below(n - h));
        for j in y..y + h {
            for i in x..x + w {
                if pass[j * n + i] {
                    pass[j * n + i] = false;
                    blocked += 1;
                }
            }
        }
    }
    let c = n / 2;
    let goal = (0..n * n)
        .filter(|&k| pass[k])
        .min_by_key(|&k| (k % n).abs_diff(c).pow(2) + (k / n).abs_diff(c).pow(2))
        .expect("some free cell");
    (pass, goal)
}

fn bench(c: &mut Criterion) {
    for n in [480usize, 240] {
        let (pass, goal) = map(n, 7);
        for order in [Order::Second, Order::First] {
            let mut fmm = Fmm::with_order(order);
            // Say what is being measured: how much of the map the front sweeps.
            let d = fmm
                .solve(&pass, n, n, 0.05, &[(goal, 0.0)])
                .expect("valid grid");
            let reached = d.iter().filter(|v| v.is_finite()).count();
            let free = pass.iter().filter(|&&p| p).count();
            eprintln!(
                "{n}x{n}: {:.1} % blocked, front reaches {reached} of {free} free cells",
                100.0 * (n * n - free) as f64 / (n * n) as f64
            );
            let name = format!("fmm {order:?} {n}x{n}");
            c.bench_function(&name, |b| {
                b.iter(|| {
                    let d = fmm
                        .solve(black_box(&pass), n, n, 0.05, &[(goal, 0.0)])
                        .expect("valid grid");
                    black_box(d[0]);
                })
            });
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
