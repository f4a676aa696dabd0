//! The loss curve PNG: training and held-out loss per training round, with axes, ticks and
//! a legend (8 × 8 bitmap font).

use std::path::Path;

use anyhow::{Context, Result};
use font8x8::legacy::BASIC_LEGACY;
use image::{Rgb, RgbImage};

const W: u32 = 640;
const H: u32 = 400;
const LEFT: i64 = 70;
const RIGHT: i64 = 20;
const TOP: i64 = 30;
const BOTTOM: i64 = 50;

fn put(img: &mut RgbImage, x: i64, y: i64, c: Rgb<u8>) {
    if x >= 0 && y >= 0 && (x as u32) < img.width() && (y as u32) < img.height() {
        img.put_pixel(x as u32, y as u32, c);
    }
}

fn line(img: &mut RgbImage, (x0, y0): (f64, f64), (x1, y1): (f64, f64), c: Rgb<u8>, thick: i64) {
    let n = ((x1 - x0).abs().max((y1 - y0).abs()).ceil() as usize).max(1);
    for i in 0..=n {
        let t = i as f64 / n as f64;
        let (x, y) = (x0 + (x1 - x0) * t, y0 + (y1 - y0) * t);
        for dx in -(thick / 2)..=(thick / 2) {
            for dy in -(thick / 2)..=(thick / 2) {
                put(img, x.round() as i64 + dx, y.round() as i64 + dy, c);
            }
        }
    }
}

fn text(img: &mut RgbImage, x: i64, y: i64, s: &str, c: Rgb<u8>) {
    for (k, ch) in s.chars().enumerate() {
        if let Some(g) = BASIC_LEGACY.get(ch as usize) {
            for (row, bits) in g.iter().enumerate() {
                for col in 0..8 {
                    if bits & (1 << col) != 0 {
                        put(img, x + k as i64 * 8 + col, y + row as i64, c);
                    }
                }
            }
        }
    }
}

/// One legend row at (x, y): a sample stroke `len` pixels long and `thick`
/// wide in the series colour, then its label in black.
fn legend_entry(
    img: &mut RgbImage,
    (x, y): (i64, i64),
    len: i64,
    thick: i64,
    c: Rgb<u8>,
    label: &str,
) {
    let mid = y as f64 + 4.0;
    line(img, (x as f64, mid), ((x + len) as f64, mid), c, thick);
    text(img, x + len + 4, y, label, Rgb([0, 0, 0]));
}

/// Draws `series` (label, colour, one value per round) against the round number.
pub fn loss_curve(path: &Path, title: &str, series: &[(&str, [u8; 3], Vec<f64>)]) -> Result<()> {
    let mut img = RgbImage::from_pixel(W, H, Rgb([255, 255, 255]));
    let black = Rgb([0, 0, 0]);
    let grey = Rgb([215, 215, 215]);
    let n = series.iter().map(|s| s.2.len()).max().unwrap_or(0).max(1);
    let vals: Vec<f64> = series
        .iter()
        .flat_map(|s| s.2.iter().copied())
        .filter(|v| v.is_finite())
        .collect();
    let (mut lo, mut hi) = vals
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    lo = lo.min(0.0);
    if hi <= lo {
        hi = lo + 1.0;
    }
    hi *= 1.05;
    let (x0, x1) = (LEFT as f64, (W as i64 - RIGHT) as f64);
    let (y0, y1) = ((H as i64 - BOTTOM) as f64, TOP as f64);
    let px = |e: f64| {
        if n == 1 {
            (x0 + x1) / 2.0
        } else {
            x0 + (x1 - x0) * e / (n - 1) as f64
        }
    };
    let py = |v: f64| y0 + (y1 - y0) * (v - lo) / (hi - lo);
    // Grid and y ticks.
    for k in 0..=5 {
        let v = lo + (hi - lo) * k as f64 / 5.0;
        let y = py(v);
        line(&mut img, (x0, y), (x1, y), grey, 1);
        line(&mut img, (x0 - 4.0, y), (x0, y), black, 1);
        text(&mut img, 4, y as i64 - 4, &format!("{v:7.3}"), black);
    }
    // X ticks: at most 10 labels.
    let step = n.div_ceil(10).max(1);
    for e in (0..n).step_by(step) {
        let x = px(e as f64);
        line(&mut img, (x, y0), (x, y0 + 4.0), black, 1);
        let s = e.to_string();
        text(
            &mut img,
            x as i64 - 4 * s.len() as i64,
            y0 as i64 + 8,
            &s,
            black,
        );
    }
    line(&mut img, (x0, y0), (x1, y0), black, 1);
    line(&mut img, (x0, y0), (x0, y1), black, 1);
    text(&mut img, (W as i64) / 2 - 20, H as i64 - 18, "round", black);
    text(&mut img, LEFT, 10, title, black);
    for (k, (label, col, v)) in series.iter().enumerate() {
        let c = Rgb(*col);
        let pts: Vec<(f64, f64)> = v
            .iter()
            .enumerate()
            .filter(|(_, v)| v.is_finite())
            .map(|(e, &v)| (px(e as f64), py(v)))
            .collect();
        for w in pts.windows(2) {
            line(&mut img, w[0], w[1], c, 2);
        }
        for &p in &pts {
            line(&mut img, (p.0 - 2.0, p.1), (p.0 + 2.0, p.1), c, 3);
        }
        let (lx, ly) = (W as i64 - RIGHT - 150, TOP + 8 + 14 * k as i64);
        legend_entry(&mut img, (lx, ly), 20, 2, c, label);
    }
    img.save(path)
        .with_context(|| format!("writing {}", path.display()))
}

/// One curve of a reliability diagram: its name, colour and (mean prediction,
/// observed frequency) points.
pub type Series<'a> = (&'a str, [u8; 3], Vec<(f64, f64)>);

/// A reliability diagram on log-log axes (10⁻⁵ … 1): per series, points (mean
/// prediction, observed frequency) joined by lines, and the diagonal of perfect
/// calibration. An observed frequency of 0 is drawn on the bottom edge.
pub fn calibration(path: &Path, title: &str, series: &[Series<'_>]) -> Result<()> {
    const W2: u32 = 640;
    const H2: u32 = 520;
    let mut img = RgbImage::from_pixel(W2, H2, Rgb([255, 255, 255]));
    let black = Rgb([0, 0, 0]);
    let grey = Rgb([215, 215, 215]);
    let (lo, hi) = (-5.0f64, 0.0f64);
    let (x0, x1) = (LEFT as f64, (W2 as i64 - 190) as f64);
    let (y0, y1) = ((H2 as i64 - BOTTOM) as f64, TOP as f64);
    let px = |v: f64| x0 + (x1 - x0) * (v.max(1e-5).log10() - lo) / (hi - lo);
    let py = |v: f64| y0 + (y1 - y0) * (v.max(1e-5).log10() - lo) / (hi - lo);
    for k in 0..=5 {
        let v = 10f64.powi(-k);
        let (x, y) = (px(v), py(v));
        line(&mut img, (x0, y), (x1, y), grey, 1);
        line(&mut img, (x, y0), (x, y1), grey, 1);
        let s = format!("1e-{k}");
        text(&mut img, 14, y as i64 - 4, &s, black);
        text(&mut img, x as i64 - 16, y0 as i64 + 8, &s, black);
    }
    line(
        &mut img,
        (px(1e-5), py(1e-5)),
        (px(1.0), py(1.0)),
        Rgb([150, 150, 150]),
        1,
    );
    line(&mut img, (x0, y0), (x1, y0), black, 1);
    line(&mut img, (x0, y0), (x0, y1), black, 1);
    text(
        &mut img,
        x0 as i64 + 60,
        H2 as i64 - 18,
        "mean predicted probability",
        black,
    );
    text(&mut img, LEFT, 10, title, black);
    text(
        &mut img,
        x1 as i64 + 10,
        TOP - 6,
        "observed frequency",
        black,
    );
    for (k, (label, col, pts)) in series.iter().enumerate() {
        let c = Rgb(*col);
        let pts: Vec<(f64, f64)> = pts.iter().map(|&(m, o)| (px(m), py(o))).collect();
        for w in pts.windows(2) {
            line(&mut img, w[0], w[1], c, 2);
        }
        for &p in &pts {
            line(&mut img, (p.0 - 3.0, p.1), (p.0 + 3.0, p.1), c, 5);
        }
        let (lx, ly) = (x1 as i64 + 10, TOP + 14 + 14 * k as i64);
        legend_entry(&mut img, (lx, ly), 16, 3, c, label);
    }
    img.save(path)
        .with_context(|| format!("writing {}", path.display()))
}
