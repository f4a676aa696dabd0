//! `contextual-eval`: the held-out prior figures (per-class AP, calibration) of
//! model cards and of the commonsense prior, on the same samples. See
//! [`contextual_train::prior_eval`].

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Parser;
use contextual_train::data::Classes;
use contextual_train::plot;
use contextual_train::prior_eval::{self, score, Scored};
use contextual_train::train::held_out_samples;
use navlab::world::SceneLibrary;

#[derive(Debug, Parser)]
#[command(
    name = "contextual-eval",
    about = "Per-class AP and calibration on held-out samples: model cards (ONNX Runtime) and the commonsense prior"
)]
struct Args {
    /// Model cards to score, `NAME=CARD.toml` or `CARD.toml` (the name is then the card's stem).
    #[arg(long, value_delimiter = ',')]
    models: Vec<String>,
    /// The commonsense prior file [default: the workspace's scenes/prior.toml]; `none` to skip.
    #[arg(long)]
    commonsense: Option<String>,
    /// p0 and l_max of the commonsense mapper (its defaults).
    #[arg(long, default_value_t = 0.01)]
    p0: f64,
    #[arg(long, default_value_t = 4.6)]
    l_max: f64,
    #[arg(long)]
    scenes: Option<PathBuf>,
    #[arg(long, default_value = "train_07")]
    held_out: String,
    #[arg(long, default_value_t = 600)]
    samples: usize,
    #[arg(long, default_value_t = 16)]
    rollout_frames: usize,
    #[arg(long, default_value = "out/cache")]
    cache: PathBuf,
    /// Output folder: prior_eval.md, calibration_small.png, calibration_big.png.
    #[arg(long)]
    out: PathBuf,
    #[arg(long, default_value_t = 2)]
    threads: usize,
}

const COLOURS: [[u8; 3]; 8] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [127, 127, 127],
];

fn main() -> Result<()> {
    let args = Args::parse();
    rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.max(1))
        .build_global()
        .ok();
    let scenes = args
        .scenes
        .clone()
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenes"));
    let lib = SceneLibrary::open(&scenes)?;
    let classes = Classes::from_table(&lib.classes)?;
    let samples = held_out_samples(
        &args.cache,
        &lib,
        &args.held_out,
        args.samples,
        args.rollout_frames,
        &classes,
    )?;
    let mut rows: Vec<Scored> = Vec::new();
    for m in &args.models {
        let (name, card) = match m.split_once('=') {
            Some((n, c)) => (n.to_string(), PathBuf::from(c)),
            None => {
                let p = PathBuf::from(m);
                let stem = p
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default();
                (stem, p)
            }
        };
        let s = prior_eval::model_scores(&card, &samples, &classes)
            .with_context(|| format!("scoring {}", card.display()))?;
        rows.push(score(&name, &s, &samples, &classes));
        println!("scored {name}");
    }
    if args.commonsense.as_deref() != Some("none") {
        let path = args
            .commonsense
            .as_ref()
            .map(PathBuf::from)
            .unwrap_or_else(prior_eval::default_prior);
        let prior = prior_eval::read_prior(&path)?;
        let s = prior_eval::commonsense_scores(&prior, &samples, &classes, args.p0, args.l_max)?;
        rows.push(score("commonsense prior", &s, &samples, &classes));
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let command: Vec<String> = std::env::args().collect();
    let md = prior_eval::markdown(
        &rows,
        &classes,
        &samples,
        &args.held_out,
        &command[1..].join(" "),
    );
    let md_path = args.out.join("prior_eval.md");
    std::fs::write(&md_path, &md).with_context(|| format!("writing {}", md_path.display()))?;
    print!("{md}");
    for (g, group) in ["big", "small"].iter().enumerate() {
        let series: Vec<plot::Series<'_>> = rows
            .iter()
            .enumerate()
            .filter(|(_, r)| r.bins[g].iter().any(|b| b.0 > 0))
            .map(|(k, r)| {
                (
                    r.name.as_str(),
                    COLOURS[k % COLOURS.len()],
                    r.bins[g]
                        .iter()
                        .filter(|b| b.0 > 0)
                        .map(|b| (b.1, b.2))
                        .collect(),
                )
            })
            .collect();
        let p = args.out.join(format!("calibration_{group}.png"));
        plot::calibration(
            &p,
            &format!(
                "calibration, {group} goal classes (held-out {})",
                args.held_out
            ),
            &series,
        )?;
        println!("wrote {}", p.display());
    }
    Ok(())
}
