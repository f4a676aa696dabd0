//! The picture of one traced episode (`map.png` of `navlab episode`, the report's
//! thumbnails): the final maps, the trajectory, the goals and the detections.

use image::{Rgb, RgbImage};

use super::{draw_text, fill_rect, put};
use crate::eval::EpisodeRecord;
use crate::runtime::episode::Trace;

/// Final map (explored grey, obstacles black, goal channel red), trajectory in blue,
/// goals in green, the start in orange; north up, cropped to the map's bounds.
pub fn picture(t: &Trace, rec: &EpisodeRecord) -> Option<RgbImage> {
    let goal = &rec.goal;
    let m = t.final_map.as_ref()?;
    let (w, h) = (m.width as usize, m.height as usize);
    // The written window (outside it nothing is explored and the goal channel is
    // its background), so the picture stays readable on a 1632² map.
    let [i0, j0, i1, j1] = m.bounds.map(|v| v as usize);
    let mut b = [i0.min(w), j0.min(h), i1.min(w), j1.min(h)];
    if b[0] >= b[2] || b[1] >= b[3] {
        b = [0, 0, w, h];
    }
    let pad = 10;
    let b = [
        b[0].saturating_sub(pad),
        b[1].saturating_sub(pad),
        (b[2] + pad).min(w),
        (b[3] + pad).min(h),
    ];
    let s = 3u32;
    let (iw, ih) = ((b[2] - b[0]) as u32 * s, (b[3] - b[1]) as u32 * s + 14);
    let mut img = RgbImage::from_pixel(iw, ih, Rgb([255, 255, 255]));
    let px = |i: f32, j: f32| -> (i64, i64) {
        (
            ((i - b[0] as f32) * s as f32) as i64,
            14 + (((b[3] as f32 - j) * s as f32) as i64),
        )
    };
    for j in b[1]..b[3] {
        for i in b[0]..b[2] {
            let k = j * w + i;
            let c = if m.obstacle[k] >= 0.5 {
                [0, 0, 0]
            } else if m.explored[k] >= 0.5 {
                [215, 215, 215]
            } else {
                [250, 250, 250]
            };
            let g = m
                .goal_channel
                .get(k)
                .copied()
                .unwrap_or(0.0)
                .clamp(0.0, 1.0);
            let c = if g > 0.0 {
                [255, (255.0 * (1.0 - g)) as u8, (255.0 * (1.0 - g)) as u8]
            } else {
                c
            };
            let (x, y) = px(i as f32, j as f32 + 1.0);
            fill_rect(&mut img, x, y, x + s as i64, y + s as i64, c);
        }
    }
    let cell = |x: f32, y: f32| {
        (
            (x - m.origin[0]) / m.resolution,
            (y - m.origin[1]) / m.resolution,
        )
    };
    for (_, _, cells) in &t.goals {
        for c in cells {
            let (x, y) = px(c[0] as f32 + 0.5, c[1] as f32 + 0.5);
            fill_rect(&mut img, x - 1, y - 1, x + 2, y + 2, [0, 170, 0]);
        }
    }
    for p in t.poses.windows(2) {
        let (a, bb) = (cell(p[0].x, p[0].y), cell(p[1].x, p[1].y));
        let (xa, ya) = px(a.0, a.1);
        let (xb, yb) = px(bb.0, bb.1);
        let n = (xa - xb).abs().max((ya - yb).abs()).max(1);
        for k in 0..=n {
            let x = xa + (xb - xa) * k / n;
            let y = ya + (yb - ya) * k / n;
            put(&mut img, x, y, [30, 60, 230]);
        }
    }
    if let Some(p0) = t.poses.first() {
        let (x, y) = cell(p0.x, p0.y);
        let (x, y) = px(x, y);
        fill_rect(&mut img, x - 3, y - 3, x + 4, y + 4, [255, 140, 0]);
    }
    draw_text(
        &mut img,
        2,
        3,
        &format!("goal {goal}: {} detections", t.detections.len()),
        [0, 0, 0],
        1,
    );
    Some(img)
}
