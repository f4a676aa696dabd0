//! `navlab episode`: one episode of one baseline, traced, with a picture of the
//! final maps, the trajectory, the goals and the detections — for debugging.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use image::{Rgb, RgbImage};

use crate::imaging::{self, draw_text};
use crate::runtime::episode::Trace;
use crate::runtime::run::{prepare, RunOptions};
use crate::script::Decision;

#[derive(clap::Args, Debug)]
pub struct EpisodeArgs {
    /// The experiment script that declares the baseline.
    pub experiment: PathBuf,
    #[arg(long)]
    pub baseline: String,
    /// Episode id (see `navlab episodes show`).
    #[arg(long)]
    pub episode: String,
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long)]
    pub seed: Option<u64>,
}

pub fn episode(
    root: &Path,
    a: &EpisodeArgs,
    plugin_dirs: &[PathBuf],
    script_dirs: &[PathBuf],
) -> Result<()> {
    let opts = RunOptions {
        seed: a.seed,
        plugin_dirs: plugin_dirs.to_vec(),
        script_dirs: script_dirs.to_vec(),
        ..RunOptions::default()
    };
    let prep = prepare(root, &a.experiment, opts)?;
    for w in prep.registry.warnings() {
        eprintln!("warning: {w}");
    }
    let b = prep
        .exp
        .baselines
        .iter()
        .position(|b| b.name == a.baseline)
        .ok_or_else(|| anyhow::anyhow!(prep.exp.baseline(&a.baseline).unwrap_err()))?;
    let e = prep
        .episodes
        .iter()
        .find(|e| e.id == a.episode)
        .ok_or_else(|| {
            anyhow::anyhow!(
                "no episode `{}` in the set `{}`",
                a.episode,
                prep.exp.episodes
            )
        })?
        .clone();
    let mut trace = Trace::default();
    let rec = prep.run_one(b, &e, Some(&mut trace));
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    std::fs::write(
        a.out.join("record.json"),
        serde_json::to_string_pretty(&rec)? + "\n",
    )?;
    let mut wrote = vec!["record.json"];
    // An episode that errored before the mapper's first map has no picture. A
    // map.png left by an earlier call in the same folder would now be a lie.
    let map_png = a.out.join("map.png");
    let no_map = match picture(&trace, &rec.goal) {
        Some(img) => {
            imaging::save_image(&map_png, &img)?;
            wrote.insert(0, "map.png");
            false
        }
        None => {
            if map_png.exists() {
                std::fs::remove_file(&map_png)
                    .with_context(|| format!("cannot remove the stale {}", map_png.display()))?;
            }
            true
        }
    };
    let mut log = String::new();
    for (step, d, cells) in &trace.goals {
        let what = match d {
            Decision::GoTo { stop, radius, .. } => match radius {
                Some(r) => format!("go_to {} cells (stop: {stop}, radius: {r} m)", cells.len()),
                None => format!("go_to {} cells (stop: {stop})", cells.len()),
            },
            Decision::Explore { frontier } => {
                format!("explore frontier {frontier} at cell {:?}", cells.first())
            }
            Decision::Stop => "stop".into(),
            Decision::LookAround => "look around".into(),
            Decision::LookAt { x, y } => format!("look at ({x:.2}, {y:.2})"),
        };
        log.push_str(&format!("step {step:>3}: {what}\n"));
    }
    std::fs::write(a.out.join("decisions.txt"), &log)?;
    wrote.push("decisions.txt");
    println!(
        "{} / {}: success {} spl {:.3} dts {} steps {} path {:.2} m collisions {}{}",
        rec.baseline,
        rec.episode,
        rec.success,
        rec.spl,
        rec.dts.map_or("-".into(), |d| format!("{d:.2}")),
        rec.steps,
        rec.path_length,
        rec.collisions,
        rec.error
            .as_ref()
            .map(|e| format!("\nerror: {e}"))
            .unwrap_or_default()
    );
    println!("{}", wrote_line(&wrote, no_map, &a.out));
    Ok(())
}

/// What the command says it wrote: exactly the files it wrote.
fn wrote_line(wrote: &[&str], no_map: bool, out: &Path) -> String {
    format!(
        "wrote {} to {}{}",
        wrote.join(", "),
        out.display(),
        if no_map {
            " (no map.png: the episode ended before the mapper produced a map)"
        } else {
            ""
        }
    )
}

/// Final map (explored grey, obstacles black, goal channel red), trajectory in blue,
/// goals in green, the start in orange; north up, cropped to the map's bounds.
fn picture(t: &Trace, goal: &str) -> Option<RgbImage> {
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
            imaging::fill_rect(&mut img, x, y, x + s as i64, y + s as i64, c);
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
            imaging::fill_rect(&mut img, x - 1, y - 1, x + 2, y + 2, [0, 170, 0]);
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
            imaging::put(&mut img, x, y, [30, 60, 230]);
        }
    }
    if let Some(p0) = t.poses.first() {
        let (x, y) = cell(p0.x, p0.y);
        let (x, y) = px(x, y);
        imaging::fill_rect(&mut img, x - 3, y - 3, x + 4, y + 4, [255, 140, 0]);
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
