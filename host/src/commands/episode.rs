//! `navlab episode`: one episode of one baseline, traced, with a picture of the
//! final maps, the trajectory, the goals and the detections — for debugging.

use std::path::{Path, PathBuf};

use crate::imaging::{self, episode_map};
use crate::runtime::episode::Trace;
use crate::runtime::run::{prepare, RunOptions};
use crate::script::Decision;
use anyhow::{Context, Result};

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
