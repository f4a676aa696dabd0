//! `navlab episode`: one episode of one baseline, traced, with a picture of the
//! final maps, the true goal instances, the trajectory, the frontiers and the
//! goals (`map.png`), the decisions in words (`decisions.txt`) and, with `--gif`,
//! a replay of the agent's view beside the map so far (`episode.gif`) — for
//! debugging.

use std::path::{Path, PathBuf};

use crate::eval::EpisodeRecord;
use crate::imaging::{self, episode_map};
use crate::runtime::episode::{Snapshots, Trace};
use crate::runtime::run::{prepare, RunOptions};
use anyhow::{Context, Result};

/// Most frames of `episode.gif` (evenly spaced steps, plus the last).
const GIF_FRAMES: usize = 60;
/// Pixels per camera pixel in `episode.gif`, and the box its map is fitted in.
const GIF_VIEW_SCALE: u32 = 2;
const GIF_MAP_BOX: u32 = 360;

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
    /// Also write episode.gif: the agent's view and the map so far, every few
    /// steps (at most 60 frames).
    #[arg(long)]
    pub gif: bool,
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
    let mut trace = Trace {
        snapshots: a.gif.then(|| Snapshots::new(GIF_FRAMES)),
        ..Trace::default()
    };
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
    let no_map = match episode_map::picture(&trace, &rec) {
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
    std::fs::write(a.out.join("decisions.txt"), decisions_text(&trace, &rec))?;
    wrote.push("decisions.txt");
    if a.gif {
        let gif = a.out.join("episode.gif");
        if write_gif(&gif, &trace, &rec)? {
            wrote.push("episode.gif");
        } else if gif.exists() {
            std::fs::remove_file(&gif)
                .with_context(|| format!("cannot remove the stale {}", gif.display()))?;
        }
    }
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

/// `decisions.txt`: one line per decision in words, then the outcome.
pub fn decisions_text(t: &Trace, rec: &EpisodeRecord) -> String {
    let mut log = String::new();
    for (k, (step, ..)) in t.goals.iter().enumerate() {
        log.push_str(&format!(
            "step {step:>3}: {}\n",
            episode_map::decision_words(t, k, &rec.goal)
        ));
    }
    log.push_str(&format!(
        "step {:>3}: end: {}; {}\n",
        rec.steps,
        episode_map::outcome_words(rec),
        episode_map::measures(rec)
    ));
    log
}

/// Writes the replay of a trace with snapshots; `false` (nothing written) without
/// snapshots or a final map.
fn write_gif(path: &Path, t: &Trace, rec: &EpisodeRecord) -> Result<bool> {
    use image::codecs::gif::{GifEncoder, Repeat};
    use image::{Delay, Frame};
    let Some(snaps) = t.snapshots.as_ref().filter(|s| !s.frames.is_empty()) else {
        return Ok(false);
    };
    if t.final_map.is_none() {
        return Ok(false);
    }
    let file =
        std::fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
    let mut enc = GifEncoder::new_with_speed(std::io::BufWriter::new(file), 10);
    enc.set_repeat(Repeat::Infinite)?;
    let last = snaps.frames.len() - 1;
    for (n, s) in snaps.frames.iter().enumerate() {
        // The decision in force at this step.
        let doing = t
            .goals
            .iter()
            .rposition(|g| g.0 <= s.step)
            .map(|k| episode_map::decision_words(t, k, &rec.goal))
            .unwrap_or_default();
        let caption = if n == last {
            format!("step {}: end: {}", s.step, episode_map::outcome_words(rec))
        } else {
            format!("step {}: {doing}", s.step)
        };
        let Some(img) = episode_map::replay_frame(t, s, GIF_VIEW_SCALE, GIF_MAP_BOX, &caption)
        else {
            return Ok(false);
        };
        let rgba = image::DynamicImage::ImageRgb8(img).into_rgba8();
        let ms = if n == last { 3000 } else { 400 };
        enc.encode_frame(Frame::from_parts(
            rgba,
            0,
            0,
            Delay::from_numer_denom_ms(ms, 1),
        ))
        .with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(true)
}
