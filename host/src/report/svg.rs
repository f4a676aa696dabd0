//! The report's charts as inline SVG text: grouped success bars per goal class and
//! the success-within-t-steps lines. Plain SVG elements with fixed sizes, so the
//! page needs no script or font to draw them; text goes through
//! [`super::html::escape`] like everything else put into the page.

use std::fmt::Write as _;

use super::figures::{rate, ClassSuccess, SuccessCurve};
use super::html::escape;

/// One colour per baseline, cycled; distinct enough side by side and in print.
const PALETTE: [&str; 8] = [
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf",
];

pub fn colour(i: usize) -> &'static str {
    PALETTE[i % PALETTE.len()]
}

/// Plot area margins: left (the y labels), right, top, bottom (the x labels).
const LEFT: f64 = 48.0;
const RIGHT: f64 = 16.0;
const TOP: f64 = 12.0;
const BOTTOM: f64 = 56.0;

/// The y axis from 0 to 1 with grid lines every 0.25, and the axis title.
fn y_axis(out: &mut String, width: f64, height: f64, title: &str) {
    let plot_h = height - TOP - BOTTOM;
    for k in 0..=4 {
        let v = k as f64 / 4.0;
        let y = TOP + plot_h * (1.0 - v);
        let _ = write!(
            out,
            r##"<line x1="{LEFT}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#ddd"/><text x="{:.1}" y="{:.1}" text-anchor="end" font-size="11">{v:.2}</text>"##,
            width - RIGHT,
            LEFT - 6.0,
            y + 4.0
        );
    }
    let _ = write!(
        out,
        r##"<text transform="translate(12,{:.1}) rotate(-90)" text-anchor="middle" font-size="12">{}</text>"##,
        TOP + plot_h / 2.0,
        escape(title)
    );
}

/// A legend row under the plot: a swatch and the name of each baseline.
fn legend(out: &mut String, names: &[&str], y: f64) {
    let mut x = LEFT;
    for (i, name) in names.iter().enumerate() {
        let _ = write!(
            out,
            r##"<rect x="{x:.1}" y="{:.1}" width="12" height="12" fill="{}"/><text x="{:.1}" y="{:.1}" font-size="12">{}</text>"##,
            y - 10.0,
            colour(i),
            x + 16.0,
            y,
            escape(name)
        );
        // Wide enough for the name at about 7 px a character.
        x += 28.0 + 7.0 * name.chars().count() as f64;
    }
}

fn open(out: &mut String, width: f64, height: f64, label: &str) {
    let _ = write!(
        out,
        r##"<svg width="{width}" height="{height}" viewBox="0 0 {width} {height}" role="img" aria-label="{}" font-family="sans-serif">"##,
        escape(label)
    );
}

// No `xmlns`: SVG inline in HTML does not need it, and the page names no address.

/// Grouped bars: one group per goal class, one bar per baseline, the success
/// rate as its height and `successes/episodes` in its tooltip.
pub fn class_bars(cs: &ClassSuccess) -> String {
    let baselines = cs.counts.len().max(1);
    let bar = 14.0_f64;
    let group_w = bar * baselines as f64 + 14.0;
    let width = (LEFT + RIGHT + group_w * cs.classes.len() as f64).max(360.0);
    let height = 260.0;
    let plot_h = height - TOP - BOTTOM;
    let mut out = String::new();
    open(
        &mut out,
        width,
        height,
        "success rate per goal class and baseline",
    );
    y_axis(&mut out, width, height, "success rate");
    for (c, class) in cs.classes.iter().enumerate() {
        let x0 = LEFT + group_w * c as f64 + 7.0;
        for (b, (name, counts)) in cs.counts.iter().enumerate() {
            let Some(r) = rate(counts[c]) else { continue };
            // A zero rate still shows as a hairline, so that "ran and failed"
            // differs from "never ran this class" (no bar at all).
            let h = (plot_h * r).max(1.0);
            let _ = write!(
                out,
                r##"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{h:.1}" fill="{}"><title>{}: {} {}/{} ({r:.2})</title></rect>"##,
                x0 + bar * b as f64,
                TOP + plot_h - h,
                bar - 2.0,
                colour(b),
                escape(name),
                escape(class),
                counts[c].0,
                counts[c].1
            );
        }
        let _ = write!(
            out,
            r##"<text transform="translate({:.1},{:.1}) rotate(-35)" text-anchor="end" font-size="11">{}</text>"##,
            x0 + bar * baselines as f64 / 2.0,
            TOP + plot_h + 14.0,
            escape(class)
        );
    }
    let names: Vec<&str> = cs.counts.iter().map(|(n, _)| n.as_str()).collect();
    // At the very bottom, below the rotated class names.
    legend(&mut out, &names, height - 4.0);
    out.push_str("</svg>");
    out
}

/// One step line per baseline: the fraction of its episodes that succeeded
/// within `t` steps against `t`, with a legend.
pub fn success_lines(curves: &[SuccessCurve]) -> String {
    let width = 720.0;
    let height = 300.0;
    let plot_w = width - LEFT - RIGHT;
    let plot_h = height - TOP - BOTTOM;
    let max_t = curves
        .iter()
        .map(|c| c.within.len().saturating_sub(1))
        .max()
        .unwrap_or(0)
        .max(1) as f64;
    let x = |t: usize| LEFT + plot_w * t as f64 / max_t;
    let y = |f: f64| TOP + plot_h * (1.0 - f);
    let mut out = String::new();
    open(
        &mut out,
        width,
        height,
        "success within t steps per baseline",
    );
    y_axis(&mut out, width, height, "succeeded within t");
    // x ticks at five even steps of the range.
    for k in 0..=5 {
        let t = (max_t * k as f64 / 5.0).round() as usize;
        let _ = write!(
            out,
            r##"<line x1="{0:.1}" y1="{1:.1}" x2="{0:.1}" y2="{2:.1}" stroke="#999"/><text x="{0:.1}" y="{3:.1}" text-anchor="middle" font-size="11">{t}</text>"##,
            x(t),
            TOP + plot_h,
            TOP + plot_h + 4.0,
            TOP + plot_h + 16.0
        );
    }
    let _ = write!(
        out,
        r##"<text x="{:.1}" y="{:.1}" text-anchor="middle" font-size="12">t (steps)</text>"##,
        LEFT + plot_w / 2.0,
        TOP + plot_h + 32.0
    );
    for (i, c) in curves.iter().enumerate() {
        // A step function: a corner wherever the fraction changes.
        let mut points = String::new();
        let mut last = None;
        for (t, f) in c.within.iter().enumerate() {
            if let Some(prev) = last {
                if prev != *f {
                    let _ = write!(points, "{:.1},{:.1} ", x(t), y(prev));
                }
            }
            if last != Some(*f) || t + 1 == c.within.len() {
                let _ = write!(points, "{:.1},{:.1} ", x(t), y(*f));
            }
            last = Some(*f);
        }
        let _ = write!(
            out,
            r##"<polyline fill="none" stroke="{}" stroke-width="2" points="{}"><title>{}: {} episodes</title></polyline>"##,
            colour(i),
            points.trim_end(),
            escape(&c.baseline),
            c.episodes
        );
    }
    let names: Vec<&str> = curves.iter().map(|c| c.baseline.as_str()).collect();
    legend(&mut out, &names, height - 6.0);
    out.push_str("</svg>");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn charts_escape_names_and_draw_one_mark_per_value() {
        let cs = ClassSuccess {
            classes: vec!["bed".into(), "<mug>".into()],
            counts: vec![
                ("a&b".into(), vec![(1, 2), (0, 0)]),
                ("c".into(), vec![(2, 2), (0, 1)]),
            ],
        };
        let svg = class_bars(&cs);
        assert!(svg.starts_with("<svg") && svg.ends_with("</svg>"));
        assert!(svg.contains("&lt;mug&gt;") && svg.contains("a&amp;b"));
        assert!(!svg.contains("<mug>") && !svg.contains("a&b"));
        // Three bars: a never saw `<mug>`. Plus two legend swatches.
        assert_eq!(svg.matches("<rect").count(), 3 + 2, "{svg}");
        let curves = vec![SuccessCurve {
            baseline: "a".into(),
            episodes: 2,
            within: vec![0.0, 0.0, 0.5, 0.5, 1.0],
        }];
        let svg = success_lines(&curves);
        assert_eq!(svg.matches("<polyline").count(), 1);
        // The start, then two corners for each of the two rises.
        let points = svg
            .split("points=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap();
        assert_eq!(points.split(' ').count(), 5, "{points}");
        // Inline SVG in HTML needs no namespace: the page names no address.
        assert!(!svg.contains("http"));
    }
}
