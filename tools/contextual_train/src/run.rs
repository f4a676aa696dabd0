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
    #[arg(long, default_value_t = 300)]
    pub held_out_samples: usize,
    /// The sample cache: rendered once, shared by runs with the same data settings.
    #[arg(long, default_value = "out/cache")]
    pub cache: PathBuf,
    /// Samples per training house in the cached pool.
    #[arg(long, default_value_t = 3000)]
    pub pool_per_house: usize,
    /// Seed of the pool's draws and rollouts.
    #[arg(long, default_value_t = 0)]
    pub data_seed: u64,
    /// Samples per cache shard.
    #[arg(long, default_value_t = 250)]
    pub shard_size: usize,
    /// Priority-sampling rounds.
    #[arg(long, default_value_t = 21)]
    pub rounds: usize,
    /// Samples each house's sampler draws per round (rounds × draws / pool = epochs).
    #[arg(long, default_value_t = 430)]
    pub draws_per_round: usize,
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
    /// Start from these weights (fresh optimiser and samplers; to continue an
    /// interrupted run, run the same command again instead: it resumes from the run
    /// folder's checkpoint).
    #[arg(long)]
    pub init: Option<PathBuf>,
    /// Start over even if the run folder has a checkpoint of these settings.
    #[arg(long)]
    pub restart: bool,
    /// Run at most this many rounds now (the checkpoint lets the same command continue).
    #[arg(long)]
    pub stop_after: Option<usize>,
    /// Instead of training: load `--init` weights, evaluate them on the held-out
    /// samples and set this card's `map.prior` (re-exporting its ONNX file with the
    /// updated card; the weights must be the ones the card describes).
    #[arg(long, requires = "init")]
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
        cache: args.cache.clone(),
        pool_per_house: args.pool_per_house,
        data_seed: args.data_seed,
        shard_size: args.shard_size,
        rounds: args.rounds,
        draws_per_round: args.draws_per_round,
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
        init: args.init.clone(),
        restart: args.restart,
        stop_after: args.stop_after,
    };
    let r = train(&cfg)?;
    if !r.finished {
        println!(
            "stopped after round {} of {} (--stop-after); run the same command again to continue",
            r.epochs.len(),
            args.rounds
        );
        return Ok(());
    }
    let samples_per_s = r.sample_steps as f64 / r.train_s.max(1e-9);
    println!(
        "done: {} pool samples ({} drawn), {} training sample-steps, wall {:.1}s (rendering {:.1}s, training {:.1}s, {:.1} samples/s), held-out bce {:.5}",
        r.samples, r.distinct, r.sample_steps, r.wall_s, r.render_s, r.train_s, samples_per_s, r.held.bce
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
            "{} samples per house cached ({} houses, data seed {}); {} rounds x {} draws per house ({:.2} epochs; {} distinct samples drawn), batch {}, Adam lr {}, gamma {}, rollout {} frames",
            args.pool_per_house, args.houses.len(), args.data_seed, args.rounds, args.draws_per_round,
            (args.rounds * args.draws_per_round) as f64 / args.pool_per_house.max(1) as f64,
            r.distinct, cfg.batch, args.lr, args.gamma, args.rollout_frames
        ),
        format!(
            "wall time of the last invocation {:.1} s (rendering {:.1} s for {} new samples{}); training {:.1} s over the whole run; samples_per_s = training samples (forward + backward) per second of training, {} threads",
            r.wall_s, r.render_s, r.rendered,
            if r.resumed_at > 0 { format!(", resumed after round {}", r.resumed_at) } else { String::new() },
            r.train_s, args.threads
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
            rounds: r.epochs.len(),
            epochs: (r.epochs.len() * args.draws_per_round) as f64 / args.pool_per_house.max(1) as f64,
            houses: args.houses.clone(),
            held_out_house: args.held_out.clone(),
            // Rendering of this invocation + training over every invocation of the run.
            wall_time_s: r.render_s + r.train_s,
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
    use crate::train::{evaluate, held_out_samples};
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
    let held = held_out_samples(
        &args.cache,
        &lib,
        &held_out,
        args.held_out_samples,
        args.rollout_frames,
        &classes,
    )?;
    let net = crate::model::Net::new(classes.c_in(), classes.c_out(), 0)?;
    let weights = args.init.as_ref().expect("clap requires --init");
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
