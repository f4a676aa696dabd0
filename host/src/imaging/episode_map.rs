//! The picture of one traced episode (`map.png` of `navlab episode`, the report's
//! thumbnails): the final maps, the goal's true instances, the trajectory with the
//! start and end poses, the frontiers proposed and the goals chosen, a legend, and
//! the outcome in the caption; and the words for the decisions and the outcome
//! (`decisions.txt`, the replay's captions).
//!
//! North (the episode frame's +y) is up. The map is shown over its written window
//! (plus the true goal instances and the trajectory), so a 1632² map stays readable.

use image::{Rgb, RgbImage};

use super::{draw_text, fill_rect, put};
use crate::eval::{EpisodeRecord, Outcome, StopCause};
use crate::runtime::episode::{FinalMap, SnapshotMap, Trace};
use crate::script::Decision;
use crate::truth::SUCCESS_DISTANCE;

pub const UNEXPLORED: [u8; 3] = [250, 250, 250];
pub const EXPLORED: [u8; 3] = [215, 215, 215];
pub const OBSTACLE: [u8; 3] = [40, 40, 40];
/// The goal channel at 1 (lighter below, white at 0).
pub const GOAL_BELIEF: [u8; 3] = [230, 0, 0];
pub const TRAJECTORY: [u8; 3] = [30, 60, 230];
pub const START: [u8; 3] = [255, 140, 0];
pub const END: [u8; 3] = [120, 0, 160];
pub const GOAL_INSTANCE: [u8; 3] = [0, 170, 0];
pub const PROPOSED: [u8; 3] = [230, 0, 230];
pub const FRONTIER_GOAL: [u8; 3] = [0, 150, 160];
pub const TARGET: [u8; 3] = [255, 205, 0];
const TEXT: [u8; 3] = [0, 0, 0];

/// How a legend entry is drawn: as on the map.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    Cell([u8; 3]),
    Line,
    Start,
    End,
    Instance,
    Proposed,
    FrontierGoal,
    Target,
}

/// The legend of [`picture`], top to bottom.
pub const LEGEND: [(&str, Mark); 11] = [
    ("unexplored", Mark::Cell(UNEXPLORED)),
    ("explored", Mark::Cell(EXPLORED)),
    ("obstacle", Mark::Cell(OBSTACLE)),
    ("goal belief / detections", Mark::Cell(GOAL_BELIEF)),
    ("goal instances (truth)", Mark::Instance),
    ("trajectory", Mark::Line),
    ("start pose, heading", Mark::Start),
    ("end pose, heading", Mark::End),
    ("proposed frontiers", Mark::Proposed),
    ("frontier goals (explore)", Mark::FrontierGoal),
    ("target cells (go_to)", Mark::Target),
];

const LEGEND_W: u32 = 236;
const LINE_H: u32 = 11;
/// Cells shown around the written window.
const PAD: i64 = 10;

/// Where the map lies in a picture: the mapper's cells `win` (`[i0, j0, i1, j1)`,
/// possibly beyond the map), `scale` pixels a cell, the map area's top-left pixel.
#[derive(Debug, Clone, Copy)]
pub struct MapFrame {
    pub win: [i64; 4],
    pub scale: f32,
    pub x0: i64,
    pub y0: i64,
    pub resolution: f32,
    /// Episode-frame corner of the mapper's cell (0, 0).
    pub origin: [f32; 2],
}

impl MapFrame {
    /// The pixel of a point in (fractional) mapper cells.
    pub fn cell_px(&self, i: f32, j: f32) -> (i64, i64) {
        (
            self.x0 + ((i - self.win[0] as f32) * self.scale).floor() as i64,
            self.y0 + ((self.win[3] as f32 - j) * self.scale).floor() as i64,
        )
    }

    /// The pixel of an episode-frame point (metres).
    pub fn world_px(&self, p: [f32; 2]) -> (i64, i64) {
        self.cell_px(
            (p[0] - self.origin[0]) / self.resolution,
            (p[1] - self.origin[1]) / self.resolution,
        )
    }

    /// The pixel at the centre of a mapper cell.
    pub fn center_px(&self, c: [u32; 2]) -> (i64, i64) {
        self.cell_px(c[0] as f32 + 0.5, c[1] as f32 + 0.5)
    }

    pub fn size(&self) -> (u32, u32) {
        (
            ((self.win[2] - self.win[0]) as f32 * self.scale).ceil() as u32,
            ((self.win[3] - self.win[1]) as f32 * self.scale).ceil() as u32,
        )
    }
}

/// The mapper's cells shown for a trace: the final map's written window, grown to
/// hold the trajectory and the true goal instances, plus a margin.
pub fn window(t: &Trace, m: &FinalMap) -> [i64; 4] {
    let (w, h) = (m.width as i64, m.height as i64);
    let [i0, j0, i1, j1] = m.bounds.map(|v| v as i64);
    let mut b = [i0.min(w), j0.min(h), i1.min(w), j1.min(h)];
    let cell = |p: [f32; 2]| {
        (
            ((p[0] - m.origin[0]) / m.resolution).floor() as i64,
            ((p[1] - m.origin[1]) / m.resolution).floor() as i64,
        )
    };
    let points = t
        .poses
        .iter()
        .map(|p| [p.x, p.y])
        .chain(t.goal_instances.iter().flat_map(|g| g.corners));
    let mut empty = b[0] >= b[2] || b[1] >= b[3];
    for p in points {
        let (i, j) = cell(p);
        if empty {
            b = [i, j, i + 1, j + 1];
            empty = false;
        }
        b = [b[0].min(i), b[1].min(j), b[2].max(i + 1), b[3].max(j + 1)];
    }
    if empty {
        b = [0, 0, w, h];
    }
    [b[0] - PAD, b[1] - PAD, b[2] + PAD, b[3] + PAD]
}

/// A map's cell as drawn: whether obstacle, whether explored, the goal channel.
trait CellSource {
    fn cell(&self, i: i64, j: i64) -> Option<(bool, bool, f32)>;
}

impl CellSource for FinalMap {
    fn cell(&self, i: i64, j: i64) -> Option<(bool, bool, f32)> {
        if i < 0 || j < 0 || i >= self.width as i64 || j >= self.height as i64 {
            return None;
        }
        let k = j as usize * self.width as usize + i as usize;
        Some((
            self.obstacle.get(k).is_some_and(|&v| v >= 0.5),
            self.explored.get(k).is_some_and(|&v| v >= 0.5),
            self.goal_channel.get(k).copied().unwrap_or(0.0),
        ))
    }
}

impl CellSource for SnapshotMap {
    fn cell(&self, i: i64, j: i64) -> Option<(bool, bool, f32)> {
        let (i, j) = (i - self.offset[0] as i64, j - self.offset[1] as i64);
        if i < 0 || j < 0 || i >= self.width as i64 || j >= self.height as i64 {
            return None;
        }
        let v = self.cells[j as usize * self.width as usize + i as usize];
        Some((
            v & SnapshotMap::OBSTACLE != 0,
            v & SnapshotMap::EXPLORED != 0,
            (v & SnapshotMap::GOAL) as f32 / SnapshotMap::GOAL as f32,
        ))
    }
}

fn belief(g: f32) -> [u8; 3] {
    let g = g.clamp(0.0, 1.0);
    let mix = |a: u8, b: u8| (a as f32 + (b as f32 - a as f32) * g).round() as u8;
    [
        mix(255, GOAL_BELIEF[0]),
        mix(255, GOAL_BELIEF[1]),
        mix(255, GOAL_BELIEF[2]),
    ]
}

fn draw_cells(img: &mut RgbImage, f: &MapFrame, m: &dyn CellSource) {
    let (w, h) = f.size();
    for py in 0..h as i64 {
        // Pixel row py shows cell row j (north up).
        let j = f.win[3] - 1 - (py as f32 / f.scale).floor() as i64;
        for px in 0..w as i64 {
            let i = f.win[0] + (px as f32 / f.scale).floor() as i64;
            let c = match m.cell(i, j) {
                None => UNEXPLORED,
                Some((_, _, g)) if g > 0.0 => belief(g),
                Some((true, _, _)) => OBSTACLE,
                Some((_, true, _)) => EXPLORED,
                Some(_) => UNEXPLORED,
            };
            put(img, f.x0 + px, f.y0 + py, c);
        }
    }
}

/// A line `w` pixels thick.
fn line(img: &mut RgbImage, a: (i64, i64), b: (i64, i64), w: i64, c: [u8; 3]) {
    let n = (a.0 - b.0).abs().max((a.1 - b.1).abs()).max(1);
    for k in 0..=n {
        let x = a.0 + (b.0 - a.0) * k / n;
        let y = a.1 + (b.1 - a.1) * k / n;
        fill_rect(img, x - w / 2, y - w / 2, x - w / 2 + w, y - w / 2 + w, c);
    }
}

fn ring(img: &mut RgbImage, (x, y): (i64, i64), r: i64, w: i64, c: [u8; 3]) {
    for dy in -r - w..=r + w {
        for dx in -r - w..=r + w {
            let d = ((dx * dx + dy * dy) as f32).sqrt();
            if d >= r as f32 - 0.5 && d <= (r + w) as f32 - 0.5 {
                put(img, x + dx, y + dy, c);
            }
        }
    }
}

fn disk(img: &mut RgbImage, (x, y): (i64, i64), r: i64, c: [u8; 3]) {
    for dy in -r..=r {
        for dx in -r..=r {
            if dx * dx + dy * dy <= r * r {
                put(img, x + dx, y + dy, c);
            }
        }
    }
}

fn square(img: &mut RgbImage, (x, y): (i64, i64), r: i64, c: [u8; 3]) {
    fill_rect(img, x - r, y - r, x + r + 1, y + r + 1, c);
}

fn hollow_square(img: &mut RgbImage, (x, y): (i64, i64), r: i64, c: [u8; 3]) {
    for k in -r..=r {
        for (px, py) in [
            (x + k, y - r),
            (x + k, y + r),
            (x - r, y + k),
            (x + r, y + k),
        ] {
            fill_rect(img, px, py, px + 1, py + 1, c);
        }
    }
    // Two pixels thick, inside.
    let r = r - 1;
    for k in -r..=r {
        for (px, py) in [
            (x + k, y - r),
            (x + k, y + r),
            (x - r, y + k),
            (x + r, y + k),
        ] {
            put(img, px, py, c);
        }
    }
}

/// An arrow from `at` along `yaw` (radians, counter-clockwise from +x; the
/// picture's y grows down).
fn arrow(img: &mut RgbImage, at: (i64, i64), yaw: f32, len: f32, c: [u8; 3]) {
    let tip = (
        at.0 + (len * yaw.cos()).round() as i64,
        at.1 - (len * yaw.sin()).round() as i64,
    );
    line(img, at, tip, 2, c);
    for side in [-1.0f32, 1.0] {
        let a = yaw + std::f32::consts::PI + side * 0.5;
        let end = (
            tip.0 + (len * 0.45 * a.cos()).round() as i64,
            tip.1 - (len * 0.45 * a.sin()).round() as i64,
        );
        line(img, tip, end, 2, c);
    }
}

fn start_mark(img: &mut RgbImage, at: (i64, i64), yaw: f32) {
    arrow(img, at, yaw, 14.0, START);
    square(img, at, 4, START);
    hollow_square(img, at, 5, TEXT);
}

fn end_mark(img: &mut RgbImage, at: (i64, i64), yaw: f32) {
    arrow(img, at, yaw, 14.0, END);
    disk(img, at, 5, END);
    ring(img, at, 5, 1, [255, 255, 255]);
}

fn instance_mark(img: &mut RgbImage, at: (i64, i64)) {
    ring(img, at, 7, 2, GOAL_INSTANCE);
}

fn frontier_goal_mark(img: &mut RgbImage, at: (i64, i64)) {
    square(img, at, 3, FRONTIER_GOAL);
}

/// A go_to target cell: a yellow square with a dark edge (the edges of
/// neighbouring cells' squares are drawn over by the next square).
fn target_mark(img: &mut RgbImage, at: (i64, i64)) {
    square(img, at, 3, [90, 70, 0]);
    square(img, at, 2, TARGET);
}

/// Whether `p` lies inside the convex polygon `poly` (either orientation).
fn in_convex(p: (f32, f32), poly: &[(f32, f32)]) -> bool {
    let mut sign = 0.0f32;
    for k in 0..poly.len() {
        let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
        let cross = (b.0 - a.0) * (p.1 - a.1) - (b.1 - a.1) * (p.0 - a.0);
        if cross != 0.0 {
            if sign == 0.0 {
                sign = cross.signum();
            } else if cross.signum() != sign {
                return false;
            }
        }
    }
    true
}

/// Everything of the trace up to step `upto` (all of it for `None`) over a map
/// already drawn in `f`: the true goal instances (footprint outline and a ring,
/// so that the goal channel inside stays visible), the last proposal's frontiers,
/// the chosen frontier goals, the go_to target cells, the trajectory, the start
/// and the end (or current) pose.
fn draw_overlays(img: &mut RgbImage, f: &MapFrame, t: &Trace, upto: Option<u32>) {
    let due = |step: u32| upto.is_none_or(|u| step <= u);
    for g in &t.goal_instances {
        let poly: Vec<(f32, f32)> = g
            .corners
            .iter()
            .map(|&c| {
                let (x, y) = f.world_px(c);
                (x as f32, y as f32)
            })
            .collect();
        let (x0, x1) = poly
            .iter()
            .fold((f32::MAX, f32::MIN), |(a, b), p| (a.min(p.0), b.max(p.0)));
        let (y0, y1) = poly
            .iter()
            .fold((f32::MAX, f32::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
        // The footprint's edge: its pixels with a neighbour outside it.
        for y in y0.floor() as i64 - 1..=y1.ceil() as i64 + 1 {
            for x in x0.floor() as i64 - 1..=x1.ceil() as i64 + 1 {
                let inside = |x: i64, y: i64| in_convex((x as f32, y as f32), &poly);
                if inside(x, y)
                    && !(inside(x - 1, y)
                        && inside(x + 1, y)
                        && inside(x, y - 1)
                        && inside(x, y + 1))
                {
                    put(img, x, y, GOAL_INSTANCE);
                }
            }
        }
        instance_mark(img, f.world_px(g.center));
    }
    if let Some(n) = t.notes.iter().rev().find(|n| due(n.step)) {
        for p in &n.proposed {
            hollow_square(img, f.center_px(p.target), 4, PROPOSED);
        }
    }
    for (step, d, cells) in &t.goals {
        if due(*step) && matches!(d, Decision::Explore { .. }) {
            for &c in cells {
                frontier_goal_mark(img, f.center_px(c));
            }
        }
    }
    for (step, d, cells) in &t.goals {
        if due(*step) && matches!(d, Decision::GoTo { .. }) {
            for &c in cells {
                target_mark(img, f.center_px(c));
            }
        }
    }
    let n = upto.map_or(t.poses.len(), |u| (u as usize + 1).min(t.poses.len()));
    let poses = &t.poses[..n];
    for p in poses.windows(2) {
        line(
            img,
            f.world_px([p[0].x, p[0].y]),
            f.world_px([p[1].x, p[1].y]),
            2,
            TRAJECTORY,
        );
    }
    if let Some(p) = poses.first() {
        start_mark(img, f.world_px([p.x, p.y]), p.yaw);
    }
    if let (Some(p), true) = (poses.last(), poses.len() > 1) {
        end_mark(img, f.world_px([p.x, p.y]), p.yaw);
    }
}

/// Draws a legend entry's mark in a 14×10 box at (x, y).
fn legend_mark(img: &mut RgbImage, x: i64, y: i64, m: Mark) {
    let c = (x + 7, y + 4);
    match m {
        Mark::Cell(col) => {
            fill_rect(img, x, y, x + 14, y + 9, col);
            if col == UNEXPLORED {
                hollow_square(img, c, 4, EXPLORED);
            }
        }
        Mark::Line => line(img, (x, y + 6), (x + 14, y + 2), 2, TRAJECTORY),
        Mark::Start => {
            square(img, (x + 4, c.1), 3, START);
            arrow(img, (x + 4, c.1), 0.0, 10.0, START);
        }
        Mark::End => {
            disk(img, (x + 4, c.1), 4, END);
            arrow(img, (x + 4, c.1), 0.0, 10.0, END);
        }
        Mark::Instance => {
            ring(img, c, 3, 2, GOAL_INSTANCE);
        }
        Mark::Proposed => hollow_square(img, c, 4, PROPOSED),
        Mark::FrontierGoal => frontier_goal_mark(img, c),
        Mark::Target => target_mark(img, c),
    }
}

/// Splits `text` into lines of at most `width` characters at spaces.
pub fn wrap(text: &str, width: usize) -> Vec<String> {
    let width = width.max(8);
    let mut lines = Vec::new();
    for para in text.split('\n') {
        let mut cur = String::new();
        for word in para.split(' ') {
            let mut word = word.to_string();
            while word.chars().count() > width {
                let head: String = word.chars().take(width).collect();
                if !cur.is_empty() {
                    lines.push(std::mem::take(&mut cur));
                }
                lines.push(head);
                word = word.chars().skip(width).collect();
            }
            if cur.is_empty() {
                cur = word;
            } else if cur.chars().count() + 1 + word.chars().count() <= width {
                cur.push(' ');
                cur.push_str(&word);
            } else {
                lines.push(std::mem::replace(&mut cur, word));
            }
        }
        lines.push(cur);
    }
    lines
}

/// Pixels a cell for a window of `cells` cells across at most: 3, fewer for big
/// windows.
fn scale_for(cells: i64) -> f32 {
    (900 / cells.max(1)).clamp(1, 3) as f32
}

/// The caption of [`picture`]: the goal, the outcome and the measures.
pub fn caption(t: &Trace, rec: &EpisodeRecord) -> String {
    format!(
        "{} / {}: {}\n{}; goal detected in {} frames",
        rec.baseline,
        rec.episode,
        outcome_words(rec),
        measures(rec),
        t.detections
            .iter()
            .map(|d| d.0)
            .collect::<std::collections::BTreeSet<_>>()
            .len()
    )
}

/// Final map (explored grey, obstacles black, goal channel red), the true goal
/// instances in green, the trajectory in blue with the start (orange) and end
/// (purple) poses and headings, the last proposal's frontiers (magenta), the
/// chosen frontier goals (teal) and go_to target cells (yellow); a legend on the
/// right, the outcome above. `None` without a final map.
pub fn picture(t: &Trace, rec: &EpisodeRecord) -> Option<RgbImage> {
    picture_with_frame(t, rec).map(|(img, _)| img)
}

/// [`picture`] and where its map lies in it.
pub fn picture_with_frame(t: &Trace, rec: &EpisodeRecord) -> Option<(RgbImage, MapFrame)> {
    let m = t.final_map.as_ref()?;
    let win = window(t, m);
    let scale = scale_for((win[2] - win[0]).max(win[3] - win[1]));
    let mut f = MapFrame {
        win,
        scale,
        x0: 0,
        y0: 0,
        resolution: m.resolution,
        origin: m.origin,
    };
    let (mw, mh) = f.size();
    let iw = mw + LEGEND_W;
    let lines = wrap(&caption(t, rec), (iw as usize - 8) / 8);
    let top = 4 + LINE_H * lines.len() as u32 + 4;
    let legend_h = 8 + 16 * LEGEND.len() as u32;
    let ih = top + mh.max(legend_h);
    let mut img = RgbImage::from_pixel(iw, ih, Rgb([255, 255, 255]));
    for (k, l) in lines.iter().enumerate() {
        draw_text(&mut img, 4, 4 + (LINE_H * k as u32) as i64, l, TEXT, 1);
    }
    f.y0 = top as i64;
    draw_cells(&mut img, &f, m);
    draw_overlays(&mut img, &f, t, None);
    // The legend, right of the map.
    let lx = mw as i64 + 10;
    for (k, (label, mark)) in LEGEND.iter().enumerate() {
        let y = top as i64 + 6 + 16 * k as i64;
        legend_mark(&mut img, lx, y, *mark);
        draw_text(&mut img, lx + 22, y + 1, label, TEXT, 1);
    }
    Some((img, f))
}

/// One frame of a replay: the agent's view (scaled by `view_scale`) left, the map
/// then with the trace up to its step right, over the final picture's window
/// scaled to fit `map_box` pixels, and `caption` above.
pub fn replay_frame(
    t: &Trace,
    snap: &crate::runtime::episode::Snapshot,
    view_scale: u32,
    map_box: u32,
    caption: &str,
) -> Option<RgbImage> {
    let m = t.final_map.as_ref()?;
    let win = window(t, m);
    let cells = (win[2] - win[0]).max(win[3] - win[1]).max(1);
    let scale = (map_box as f32 / cells as f32).min(3.0);
    let (vw, vh) = (snap.width * view_scale, snap.height * view_scale);
    let mut f = MapFrame {
        win,
        scale,
        x0: vw as i64 + 8,
        y0: 0,
        resolution: m.resolution,
        origin: m.origin,
    };
    let (mw, mh) = f.size();
    let iw = f.x0 as u32 + mw;
    let lines: Vec<String> = wrap(caption, (iw as usize - 8) / 8)
        .into_iter()
        .take(2)
        .collect();
    let top = 4 + LINE_H * 2 + 4;
    let mut img = RgbImage::from_pixel(iw, top + vh.max(mh), Rgb([255, 255, 255]));
    for (k, l) in lines.iter().enumerate() {
        draw_text(&mut img, 4, 4 + (LINE_H * k as u32) as i64, l, TEXT, 1);
    }
    for y in 0..vh {
        for x in 0..vw {
            let k = 3 * ((y / view_scale) * snap.width + x / view_scale) as usize;
            if let Some(p) = snap.rgb.get(k..k + 3) {
                img.put_pixel(x, top + y, Rgb([p[0], p[1], p[2]]));
            }
        }
    }
    f.y0 = top as i64;
    draw_cells(&mut img, &f, &snap.map);
    draw_overlays(&mut img, &f, t, Some(snap.step));
    Some(img)
}

/// How the episode ended, in words.
pub fn outcome_words(rec: &EpisodeRecord) -> String {
    let goal = &rec.goal;
    match rec.outcome {
        Outcome::Success => format!("success, stopped within {SUCCESS_DISTANCE:.1} m of a {goal}"),
        Outcome::WrongStop => {
            let at = match rec.stop_cause {
                Some(StopCause::NearGoal) => {
                    format!("near a {goal}, but not within {SUCCESS_DISTANCE:.1} m")
                }
                Some(StopCause::FalsePositive) => format!("at a false detection of {goal}"),
                Some(StopCause::ConfusedLabel) => {
                    format!("at another object the detector labelled {goal}")
                }
                Some(StopCause::Nothing) => format!("with no {goal} and no {goal} label there"),
                None => String::new(),
            };
            format!("wrong stop: the planner stopped {at}")
                .trim()
                .into()
        }
        Outcome::Timeout => "timeout: the step limit came before a stop".into(),
        Outcome::GaveUp => format!("gave up: the policy stopped away from any {goal}"),
        Outcome::Errored => match &rec.error {
            Some(e) => format!("errored: {e}"),
            None => "errored".into(),
        },
    }
}

/// The episode's measures, in words.
pub fn measures(rec: &EpisodeRecord) -> String {
    format!(
        "{} steps, path {:.2} m, SPL {:.2}, distance to success {}, {} collision{}",
        rec.steps,
        rec.path_length,
        rec.spl,
        rec.dts.map_or("unknown".into(), |d| format!("{d:.2} m")),
        rec.collisions,
        if rec.collisions == 1 { "" } else { "s" }
    )
}

/// Why the runtime asked for a decision, in words.
pub fn reason_words(reason: &str) -> String {
    match reason {
        "start" => "the episode's first decision".into(),
        "periodic" => "the periodic re-decision".into(),
        "reached" => "the previous goal was reached".into(),
        "unreachable" => "the planner could not reach the previous goal".into(),
        "faced" => "the look_at point is in view".into(),
        "unverified" => "the stop rule looked and did not see the goal again".into(),
        other => other.replace('_', " "),
    }
}

fn ordinal(n: usize) -> String {
    let suffix = match (n % 10, n % 100) {
        (_, 11..=13) => "th",
        (1, _) => "st",
        (2, _) => "nd",
        (3, _) => "rd",
        _ => "th",
    };
    format!("{n}{suffix}")
}

/// The `k`-th decision of the trace in words, with why it was taken when known.
pub fn decision_words(t: &Trace, k: usize, goal: &str) -> String {
    let Some((_, d, cells)) = t.goals.get(k) else {
        return String::new();
    };
    let note = t.notes.get(k);
    let from = |p: [f32; 2]| note.map(|n| (p[0] - n.pose.x).hypot(p[1] - n.pose.y));
    let what = match d {
        Decision::Explore { frontier } => match note.and_then(|n| n.frontier) {
            Some(f) => {
                let away = if f.distance.is_finite() {
                    format!("{:.1} m away", f.distance)
                } else {
                    "with no known path".into()
                };
                let of = note.map_or(0, |n| n.proposed.len());
                format!(
                    "explore the frontier at ({:.2}, {:.2}) m ({} cells, the nearest {away}; \
                     the {} of {of} proposed)",
                    f.centroid[0],
                    f.centroid[1],
                    f.size,
                    ordinal(frontier + 1)
                )
            }
            None => format!("explore the {} frontier proposed", ordinal(frontier + 1)),
        },
        Decision::GoTo { stop, .. } => {
            let n = cells.len();
            let s = if n == 1 { "" } else { "s" };
            let ch = note.map(|n| n.goal_channel_cells);
            let which = match ch {
                Some(c) if c == n && n > 0 => {
                    format!(
                        "the {n} cell{s} of \"{goal}\" in the goal channel (detected or believed)"
                    )
                }
                Some(0) => format!("{n} cell{s}, none in the \"{goal}\" goal channel"),
                Some(c) => format!("{n} cell{s}, {c} of them in the \"{goal}\" goal channel"),
                None => format!("{n} cell{s}"),
            };
            let nearest = match note.and_then(|n| n.nearest) {
                Some(p) => format!(
                    ", the nearest at ({:.2}, {:.2}) m, {:.1} m away,",
                    p[0],
                    p[1],
                    from(p).unwrap_or(0.0)
                ),
                None => String::new(),
            };
            let how = match note.map(|n| n.approach_radius) {
                Some(r) if r > 0.0 => format!(" (within {r:.1} m, line of sight)"),
                Some(_) => " (the cells themselves)".into(),
                None => String::new(),
            };
            let then = if *stop {
                "and stop there"
            } else {
                "without stopping"
            };
            format!("go to {which}{nearest} {then}{how}")
        }
        Decision::Stop => "stop".into(),
        Decision::LookAround => "look around (turn in place)".into(),
        Decision::LookAt { x, y } => match from([*x, *y]) {
            Some(dist) => format!("turn to look at ({x:.2}, {y:.2}) m, {dist:.1} m away"),
            None => format!("turn to look at ({x:.2}, {y:.2}) m"),
        },
    };
    match note {
        Some(n) => format!("{what}; why: {}", reason_words(&n.reason)),
        None => what,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::runtime::episode::{DecisionNote, GoalInstance};
    use crate::scene::Group;
    use navlab_plugin_api as api;

    fn record(outcome: Outcome) -> EpisodeRecord {
        EpisodeRecord {
            baseline: "NSLAM+FBE".into(),
            episode: "val_00_mug_000".into(),
            scene: "house_00".into(),
            goal: "mug".into(),
            group: Group::Small,
            success: outcome == Outcome::Success,
            spl: 0.5,
            dts: Some(0.0),
            steps: 40,
            path_length: 3.25,
            collisions: 1,
            error: None,
            seed: 1,
            outcome,
            stop_cause: None,
            first_in_view: None,
            first_detected: None,
            first_mapped: None,
            rejected_stops: 0,
            goal_steps: None,
        }
    }

    fn frontier(target: [u32; 2]) -> api::Frontier {
        api::Frontier {
            centroid: [target[0] as f32 * 0.05 - 2.0, target[1] as f32 * 0.05 - 2.0],
            target,
            size: 12,
            distance: 4.1,
        }
    }

    /// A 80×80 map at 5 cm with its origin at (−2, −2) m, explored on [10, 70)²,
    /// a wall row at j = 50, a mug instance around (1, 1) m, a walk east from the
    /// origin, one explore decision and one go_to decision.
    fn trace() -> Trace {
        let (w, h) = (80usize, 80usize);
        let mut explored = vec![0.0; w * h];
        let mut obstacle = vec![0.0; w * h];
        for j in 10..70 {
            for i in 10..70 {
                explored[j * w + i] = 1.0;
            }
        }
        for i in 10..70 {
            obstacle[50 * w + i] = 1.0;
        }
        // The mug's cells in the goal channel.
        let mut goal_channel = vec![0.0; w * h];
        for j in 59..61 {
            for i in 59..61 {
                goal_channel[j * w + i] = 1.0;
            }
        }
        let poses: Vec<api::Pose2> = (0..20)
            .map(|k| api::Pose2 {
                x: k as f32 * 0.05,
                y: 0.0,
                yaw: 0.0,
            })
            .collect();
        let note = |step: u32, reason: &str, f: Option<api::Frontier>| DecisionNote {
            step,
            reason: reason.into(),
            pose: poses[step as usize],
            proposed: vec![frontier([20, 20]), frontier([60, 30])],
            frontier: f,
            approach_radius: if f.is_some() { 0.0 } else { 1.0 },
            goal_channel_cells: if f.is_some() { 0 } else { 2 },
            nearest: f.is_none().then_some([1.325, 1.025]),
        };
        let notes = vec![
            note(0, "start", Some(frontier([60, 30]))),
            note(10, "periodic", None),
        ];
        Trace {
            poses,
            notes,
            goals: vec![
                (0, Decision::Explore { frontier: 1 }, vec![[60, 30]]),
                (
                    10,
                    Decision::GoTo {
                        cells: vec![[66, 60], [67, 60]],
                        stop: true,
                        radius: None,
                    },
                    vec![[66, 60], [67, 60]],
                ),
            ],
            goal_instances: vec![GoalInstance {
                center: [1.0, 1.0],
                corners: [[0.95, 0.95], [1.05, 0.95], [1.05, 1.05], [0.95, 1.05]],
            }],
            final_map: Some(FinalMap {
                width: w as u32,
                height: h as u32,
                resolution: 0.05,
                origin: [-2.0, -2.0],
                obstacle,
                explored,
                goal_channel,
                bounds: [10, 10, 70, 70],
            }),
            ..Trace::default()
        }
    }

    fn px(img: &RgbImage, p: (i64, i64)) -> [u8; 3] {
        img.get_pixel(p.0 as u32, p.1 as u32).0
    }

    #[test]
    fn the_picture_places_the_marks_where_the_map_has_them_and_names_them() {
        let t = trace();
        let (img, f) = picture_with_frame(&t, &record(Outcome::Success)).unwrap();
        // The map's origin/resolution make (1, 1) m the mapper's cell (60, 60)
        // corner: the instance centre is drawn there, in its colour.
        let m = t.final_map.as_ref().unwrap();
        assert_eq!(f.world_px([1.0, 1.0]), f.cell_px(60.0, 60.0));
        // Its footprint's edge in its colour, the goal channel inside visible, a
        // ring around it (8 pixels right of the centre).
        let (cx, cy) = f.world_px([1.0, 1.0]);
        assert_eq!(px(&img, f.world_px([0.95, 1.0])), GOAL_INSTANCE);
        assert_eq!(px(&img, (cx, cy)), GOAL_BELIEF);
        assert_eq!(px(&img, (cx + 8, cy)), GOAL_INSTANCE);
        // The wall row is black, an explored cell grey, outside the window white.
        assert_eq!(px(&img, f.center_px([30, 50])), OBSTACLE);
        assert_eq!(px(&img, f.center_px([30, 40])), EXPLORED);
        assert_eq!(px(&img, f.center_px([5, 5])), UNEXPLORED);
        // The window: the bounds plus the margin.
        assert_eq!(f.win, [0, 0, 80, 80]);
        assert_eq!(m.bounds, [10, 10, 70, 70]);
        // The chosen frontier and the go_to target in their own colours.
        assert_eq!(px(&img, f.center_px([60, 30])), FRONTIER_GOAL);
        assert_eq!(px(&img, f.center_px([67, 60])), TARGET);
        assert_ne!(FRONTIER_GOAL, TARGET);
        // The other proposed frontier: a hollow square around its target.
        let (x, y) = f.center_px([20, 20]);
        assert_eq!(px(&img, (x + 4, y)), PROPOSED);
        assert_eq!(px(&img, (x, y)), EXPLORED, "hollow");
        // Start and end poses: the end at (0.95, 0) m, heading east (its arrow
        // to the right).
        assert_eq!(px(&img, f.world_px([0.0, 0.0])), START);
        let (ex, ey) = f.world_px([0.95, 0.0]);
        assert_eq!(px(&img, (ex, ey)), END);
        assert_eq!(px(&img, (ex + 12, ey)), END);
        // The trajectory between them.
        assert_eq!(px(&img, f.world_px([0.5, 0.0])), TRAJECTORY);
        // The legend right of the map: a mark of every colour in its column.
        let (mw, _) = f.size();
        let legend: Vec<[u8; 3]> = (mw..img.width())
            .flat_map(|x| (0..img.height()).map(move |y| (x, y)))
            .map(|(x, y)| img.get_pixel(x, y).0)
            .collect();
        for c in [
            EXPLORED,
            OBSTACLE,
            GOAL_BELIEF,
            TRAJECTORY,
            START,
            END,
            GOAL_INSTANCE,
            PROPOSED,
            FRONTIER_GOAL,
            TARGET,
        ] {
            assert!(legend.contains(&c), "no {c:?} in the legend");
        }
        // All the colours differ.
        let mut all: Vec<[u8; 3]> = LEGEND
            .iter()
            .map(|(_, m)| match m {
                Mark::Cell(c) => *c,
                Mark::Line => TRAJECTORY,
                Mark::Start => START,
                Mark::End => END,
                Mark::Instance => GOAL_INSTANCE,
                Mark::Proposed => PROPOSED,
                Mark::FrontierGoal => FRONTIER_GOAL,
                Mark::Target => TARGET,
            })
            .collect();
        all.sort();
        all.dedup();
        assert_eq!(all.len(), LEGEND.len());
        // The labels and caption use the font's characters (printable ASCII).
        let cap = caption(&t, &record(Outcome::Success));
        assert!(cap.contains("success") && cap.contains("40 steps"), "{cap}");
        for text in LEGEND.iter().map(|(l, _)| *l).chain([cap.as_str()]) {
            assert!(
                text.chars().all(|c| c == '\n' || (' '..='~').contains(&c)),
                "{text}"
            );
        }
    }

    #[test]
    fn a_picture_includes_goal_instances_outside_the_written_window() {
        let mut t = trace();
        t.goal_instances[0].center = [5.0, 1.0];
        t.goal_instances[0].corners = [[4.9, 0.9], [5.1, 0.9], [5.1, 1.1], [4.9, 1.1]];
        let (img, f) = picture_with_frame(&t, &record(Outcome::Timeout)).unwrap();
        // (5, 1) m is cell 140: beyond the 80-cell map, inside the window.
        assert!(f.win[2] > 140, "{:?}", f.win);
        assert_eq!(px(&img, f.world_px([4.9, 1.0])), GOAL_INSTANCE);
        let (cx, cy) = f.world_px([5.0, 1.0]);
        assert_eq!(px(&img, (cx - 8, cy)), GOAL_INSTANCE);
    }

    #[test]
    fn no_final_map_no_picture() {
        let t = Trace::default();
        assert!(picture(&t, &record(Outcome::Errored)).is_none());
    }

    #[test]
    fn decisions_read_as_words_with_metres_and_reasons() {
        let t = trace();
        let e = decision_words(&t, 0, "mug");
        assert_eq!(
            e,
            "explore the frontier at (1.00, -0.50) m (12 cells, the nearest 4.1 m away; \
             the 2nd of 2 proposed); why: the episode's first decision"
        );
        let g = decision_words(&t, 1, "mug");
        assert!(
            g.starts_with(
                "go to the 2 cells of \"mug\" in the goal channel (detected or believed), \
                 the nearest at (1.33, 1.02) m,"
            ) && g.contains("and stop there (within 1.0 m, line of sight)")
                && g.ends_with("why: the periodic re-decision"),
            "{g}"
        );
        for s in [e, g] {
            assert!(!s.contains("Some(") && !s.contains('['), "{s}");
        }
    }

    #[test]
    fn outcomes_read_as_words() {
        let mut r = record(Outcome::WrongStop);
        r.stop_cause = Some(StopCause::ConfusedLabel);
        assert_eq!(
            outcome_words(&r),
            "wrong stop: the planner stopped at another object the detector labelled mug"
        );
        assert!(outcome_words(&record(Outcome::Timeout)).starts_with("timeout"));
        let m = measures(&record(Outcome::Success));
        assert_eq!(
            m,
            "40 steps, path 3.25 m, SPL 0.50, distance to success 0.00 m, 1 collision"
        );
    }

    #[test]
    fn wrap_keeps_lines_within_the_width() {
        let l = wrap("aaa bbb ccc dddddddddddd e", 8);
        assert_eq!(l, ["aaa bbb", "ccc", "dddddddd", "dddd e"]);
    }
}
