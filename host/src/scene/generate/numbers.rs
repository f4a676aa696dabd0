//! The numeric helpers every stage shares: random draws from a range, rounding to the
//! steps the files hold (so they read 1.23, not 1.2300000000000002), the 5 cm layout
//! lattice in integer centimetres, and rotating offsets.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::scene::classes::ClassDef;

pub(super) fn uniform(rng: &mut ChaCha8Rng, r: [f64; 2]) -> f64 {
    if r[1] > r[0] {
        rng.random_range(r[0]..r[1])
    } else {
        r[0]
    }
}

pub(super) fn round_to(v: f64, step: f64) -> f64 {
    let r = (v / step).round() * step;
    // Strip the noise of the multiplication so files hold 1.23, not 1.2300000000000002.
    (r * 1e6).round() / 1e6
}

/// Metres to centimetres on the 5 cm layout lattice.
pub(super) fn lattice(m: f64) -> i64 {
    (m * 20.0).round() as i64 * 5
}

pub(super) fn cm(v: i64) -> f64 {
    v as f64 / 100.0
}

pub(super) fn normalize_deg(d: f64) -> f64 {
    let r = round_to(d.rem_euclid(360.0), 0.1);
    if r >= 360.0 {
        0.0
    } else {
        r
    }
}

/// A size within the class's range, on a centimetre step.
pub(super) fn draw_size(rng: &mut ChaCha8Rng, def: &ClassDef) -> [f64; 3] {
    std::array::from_fn(|k| {
        let (lo, hi) = (def.size_min[k], def.size_max[k]);
        round_to(uniform(rng, [lo, hi]), 0.01).clamp(lo, hi)
    })
}

/// Rotates local offset `l` by `deg` degrees.
pub(super) fn rotate(l: [f64; 2], deg: f64) -> [f64; 2] {
    let (s, c) = deg.to_radians().sin_cos();
    [c * l[0] - s * l[1], s * l[0] + c * l[1]]
}
