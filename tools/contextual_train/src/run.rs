//! The command line: train, then write `OUT/NAME.onnx`, `OUT/NAME.toml` (the card)
//! and `OUT/NAME_loss.png`.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Parser;
use navlab::dataset::SamplingMode;

use crate::card::{Card, TrainingInfo};
use crate::loss::LossKind;
use crate::train::{train, TrainConfig};

fn default_scenes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

#[derive(Debug, Clone, Parser)]
#[command(
    name = "contextual-train",
    about = "Train the contextual probabilistic mapper and export it as ONNX with its model card"
)]
pub struct Args {
    /// Where the model files go (NAME.onnx, NAME.toml, NAME_loss.png); none: only the run dir.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Model name (file stem and the card's `name`).
    #[arg(long, default_value = "contextual")]
    pub name: String,
    /// Logs and checkpoints [default: out/train/NAME].
    #[arg(long)]
    pub run_dir: Option<PathBuf>,
    /// The scenes folder [default: the workspace's scenes/].
    #[arg(long)]
    pub scenes: Option<PathBuf>,
    /// Training houses.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "train_00,train_01,train_02,train_03,train_04,train_05,train_06"
    )]
    pub houses: Vec<String>,
    /// Held-out house (validation; never trained on).
    #[arg(long, default_value = "train_07")]
    pub held_out: String,
    /// Held-out samples (uniform, fixed seed).
    #[arg(long, default_value_t = 150)]
    pub held_out_samples: usize,
    /// Data rounds.
    #[arg(long, default_value_t = 5)]
    pub rounds: usize,
    /// New samples per house per round.
    #[arg(long, default_value_t = 100)]
    pub per_house: usize,
    /// Epochs over the whole buffer per round.
    #[arg(long, default_value_t = 1)]
    pub epochs_per_round: usize,
    #[arg(long, default_value_t = 16)]
    pub batch: usize,
    #[arg(long, default_value_t = 1e-3)]
    pub lr: f64,
    #[arg(long, value_enum, default_value_t = LossKind::SizeNormalisedBce)]
    pub loss: LossKind,
    /// Weight of the negative term of the size-normalised BCE (see `loss`).
    #[arg(long, default_value_t = 1.0)]
    pub beta: f64,
    #[arg(long, value_enum, default_value_t = SamplingMode::Priority)]
    pub sampling: SamplingMode,
    /// Visit decay γ of priority sampling.
    #[arg(long, default_value_t = 0.9)]
    pub gamma: f64,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Train with the context input zeroed (ablation; card context_input = "zeros").
    #[arg(long)]
    pub no_context: bool,
    /// Frames of the rollout each context map is built from.
    #[arg(long, default_value_t = 16)]
    pub rollout_frames: usize,
    /// Start from these weights (a checkpoint of an earlier run).
    #[arg(long)]
    pub resume: Option<PathBuf>,
    /// Instead of training: load `--resume` weights, evaluate them on the held-out
    /// samples and set this card's `map.prior` (re-exporting its ONNX file with the
    /// updated card; the weights must be the ones the card describes).
    #[arg(long, requires = "resume")]
    pub recard: Option<PathBuf>,
    /// Worker threads (rendering and candle).
    #[arg(long, default_value_t = 2)]
    pub threads: usize,
}

fn command_line() -> String {
    let mut v: Vec<String> = std::env::args().collect();
    if let Some(first) = v.first_mut() {
        *first = "contextual-train".into();
    }
    v.iter()
        .map(|a| {
            if a.is_empty() || a.contains(|c: char| c.is_whitespace() || c == '"') {
                format!("'{a}'")
            } else {
                a.clone()
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

pub fn run(args: &Args) -> Result<()> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.max(1))
        .build_global()
        .ok();
    let run_dir = args
        .run_dir
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/train").join(&args.name));
    if let Some(card) = &args.recard {
        return recard(args, card);
    }
    let cfg = TrainConfig {
        scenes: args.scenes.clone().unwrap_or_else(default_scenes),
        houses: args.houses.clone(),
        held_out: args.held_out.clone(),
        held_out_samples: args.held_out_samples,
        rounds: args.rounds,
        per_house: args.per_house,
        epochs_per_round: args.epochs_per_round,
        batch: args.batch.max(1),
        lr: args.lr,
        loss: args.loss,
        beta: args.beta,
        sampling: args.sampling,
        gamma: args.gamma,
        seed: args.seed,
        no_context: args.no_context,
        rollout_frames: args.rollout_frames,
        run_dir: run_dir.clone(),
        resume: args.resume.clone(),
    };
    let r = train(&cfg)?;
    let samples_per_s = r.sample_steps as f64 / r.train_s.max(1e-9);
    println!(
        "done: {} samples ({} training sample-steps), wall {:.1}s (rendering {:.1}s, training {:.1}s, {:.1} samples/s), held-out bce {:.5}",
        r.samples, r.sample_steps, r.wall_s, r.render_s, r.train_s, samples_per_s, r.held.bce
    );
    let out = args.out.clone().unwrap_or_else(|| run_dir.clone());
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let png = format!("{}_loss.png", args.name);
    let train_curve: Vec<f64> = r.epochs.iter().map(|e| e.train_loss).collect();
    let held_curve: Vec<f64> = r.epochs.iter().map(|e| e.held.loss).collect();
    crate::plot::loss_curve(
        &out.join(&png),
        &format!("{}: {} loss", args.name, args.loss.card_name()),
        &[
            ("train", [31, 119, 180], train_curve),
            ("held-out", [255, 127, 14], held_curve),
        ],
    )?;
    let mut notes = vec![
        format!(
            "{} rounds x {} new samples per house, {} epoch(s) over the buffer per round, batch {}, Adam lr {}, gamma {}, rollout {} frames",
            args.rounds, args.per_house, args.epochs_per_round, cfg.batch, args.lr, args.gamma, args.rollout_frames
        ),
        format!(
            "wall time: rendering {:.1} s, training {:.1} s; samples_per_s = training samples (forward + backward) per second of training, {} threads",
            r.render_s, r.train_s, args.threads
        ),
        format!(
            "held-out: {} uniform samples of {} (fixed seed); bce = plain mean BCE over all cells; final held-out {} loss = {:.5}",
            r.held_out_samples, args.held_out, args.loss.card_name(), r.held.loss
        ),
    ];
    let rates: Vec<String> = r
        .classes
        .output
        .iter()
        .zip(&r.held.base_rate)
        .map(|(c, b)| format!("{c} {b:.5}"))
        .collect();
    notes.push(format!(
        "held-out positive-cell rate per class (the AP of a random ranking): {}",
        rates.join(", ")
    ));
    let context_input = if args.no_context { "zeros" } else { "map" };
    let card = Card {
        name: args.name.clone(),
        onnx: format!("{}.onnx", args.name),
        description: format!(
            "Contextual probabilistic mapper (navlab, trained from scratch): RGB + depth encoders, a context-map encoder, an MLP and a transposed-conv decoder to per-goal-class logits on the 64 x 64 egocentric square; plus an aligned skip of the context crop into the last two 3x3 convs (our addition). Loss {}{}, {} sampling{}.",
            args.loss.card_name(),
            if args.loss == LossKind::SizeNormalisedBce { format!(" (beta {})", args.beta) } else { String::new() },
            args.sampling.name(),
            if args.no_context { ", context input zeroed (ablation)" } else { "" }
        ),
        context_input: context_input.into(),
        classes: r.classes.clone(),
        context_res: 0.05,
        map_res: 0.05,
        prior: Some(r.held.prior.clone()),
        training: TrainingInfo {
            command: command_line(),
            seed: args.seed,
            loss: args.loss.card_name().into(),
            beta: args.beta,
            sampling: args.sampling.name().into(),
            samples: r.samples,
            epochs: r.epochs.len(),
            houses: args.houses.clone(),
            held_out_house: args.held_out.clone(),
            wall_time_s: r.wall_s,
            samples_per_s,
            parameters: r.net.parameter_count(),
            loss_curve: png.clone(),
            held_out_bce: r.held.bce,
            per_class_ap: r
                .classes
                .output
                .iter()
                .cloned()
                .zip(r.held.ap.iter().copied())
                .collect(),
            notes,
        },
    };
    let toml_text = card.to_toml();
    let onnx_path = out.join(&card.onnx);
    crate::export::save(&r.net, &onnx_path, &[("navlab.card", &toml_text)])?;
    let card_path = out.join(format!("{}.toml", args.name));
    std::fs::write(&card_path, &toml_text)
        .with_context(|| format!("writing {}", card_path.display()))?;
    println!(
        "wrote {}, {}, {}",
        onnx_path.display(),
        card_path.display(),
        out.join(&png).display()
    );
    Ok(())
}

/// `--recard`: see [`Args::recard`].
fn recard(args: &Args, card_path: &Path) -> Result<()> {
    use crate::data::Classes;
    use crate::train::{evaluate, held_out_samples, HELD_OUT_SEED};
    use navlab::dataset::{DatasetConfig, HouseStream};
    use navlab::world::SceneLibrary;

    let text = std::fs::read_to_string(card_path)
        .with_context(|| format!("reading {}", card_path.display()))?;
    let v: toml::Value =
        toml::from_str(&text).with_context(|| format!("parsing {}", card_path.display()))?;
    let get = |k: &str| {
        v.get(k)
            .and_then(|x| x.as_str())
            .unwrap_or_default()
            .to_string()
    };
    let zero_context = get("context_input") == "zeros";
    let t = v
        .get("training")
        .cloned()
        .unwrap_or(toml::Value::Table(Default::default()));
    let loss = if t.get("loss").and_then(|x| x.as_str()) == Some("bce") {
        LossKind::Bce
    } else {
        LossKind::SizeNormalisedBce
    };
    let beta = t
        .get("beta")
        .and_then(|x| x.as_float())
        .unwrap_or(args.beta);
    let held_out = t
        .get("held_out_house")
        .and_then(|x| x.as_str())
        .unwrap_or(&args.held_out)
        .to_string();
    let lib = SceneLibrary::open(&args.scenes.clone().unwrap_or_else(default_scenes))?;
    let classes = Classes::from_table(&lib.classes)?;
    let dcfg = DatasetConfig {
        seed: HELD_OUT_SEED,
        sampling: SamplingMode::Uniform,
        gamma: args.gamma,
        rollout_frames: args.rollout_frames,
        ..Default::default()
    };
    let mut stream = HouseStream::new(&lib, &held_out, &dcfg)?;
    let held = held_out_samples(&mut stream, args.held_out_samples, &classes);
    let net = crate::model::Net::new(classes.c_in(), classes.c_out(), 0)?;
    let weights = args.resume.as_ref().expect("clap requires --resume");
    let mut vm = net.varmap.clone();
    vm.load(weights)
        .with_context(|| format!("loading weights from {}", weights.display()))?;
    let e = evaluate(&net, &held, loss, beta, zero_context, args.batch.max(1))?;
    let card_ap = t
        .get("held_out")
        .and_then(|h| h.get("per_class_ap"))
        .and_then(|a| a.as_table())
        .cloned()
        .unwrap_or_default();
    for ((c, ap), p) in classes.output.iter().zip(&e.ap).zip(&e.prior) {
        let was = card_ap.get(c).and_then(|x| x.as_float());
        println!(
            "  {c:>12}: AP {:.4} (card {:?}), prior {p:.6}",
            ap.unwrap_or(f64::NAN),
            was
        );
        if let (Some(a), Some(w)) = (ap, was) {
            if (a - w).abs() > 1e-3 {
                anyhow::bail!(
                    "{}: AP of class {c} is {a:.4} with these weights but {w} in the card: not the card's weights",
                    weights.display()
                );
            }
        }
    }
    let new_text = crate::card::with_prior(&text, &e.prior);
    let dir = card_path.parent().unwrap_or(Path::new("."));
    let onnx = dir.join(get("onnx"));
    crate::export::save(&net, &onnx, &[("navlab.card", &new_text)])?;
    std::fs::write(card_path, &new_text)
        .with_context(|| format!("writing {}", card_path.display()))?;
    println!("updated {} and {}", card_path.display(), onnx.display());
    Ok(())
}
