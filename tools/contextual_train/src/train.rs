//! The training loop: rounds of priority-sampled data, Adam, per-epoch logs and
//! checkpoints, held-out evaluation.
//!
//! Round r: every training house's [`HouseStream`] draws `per_house` new
//! configurations from its sampler (houses rendered in parallel), the samples join
//! the in-memory buffer, the network trains `epochs_per_round` epochs over the whole
//! buffer (shuffled, seeded), and then every buffered sample's latest training loss
//! (the per-sample value of the training loss, from its last mini-batch) goes back to
//! its house's sampler with `sampler.update(config, loss)`, so that the next round's
//! draws follow p ∝ L · γ^N. With `--sampling uniform` the samplers ignore losses.
//!
//! The held-out house is sampled once, uniformly, with a seed that does not depend
//! on `--seed` (every run and ablation is scored on the same samples).

use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use candle_core::Tensor;
use candle_nn::{AdamW, Optimizer, ParamsAdamW};
use navlab::dataset::{DatasetConfig, HouseStream, SamplingMode};
use navlab::world::SceneLibrary;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::data::{make_batch, Classes, Sample};
use crate::loss::{loss, LossKind};
use crate::metrics::average_precision;
use crate::model::Net;

/// The held-out samples' dataset seed (fixed: independent of `--seed`).
pub const HELD_OUT_SEED: u64 = 0x4e41_564c_4142;

#[derive(Debug, Clone)]
pub struct TrainConfig {
    pub scenes: PathBuf,
    pub houses: Vec<String>,
    pub held_out: String,
    pub held_out_samples: usize,
    pub rounds: usize,
    /// New samples per house and round.
    pub per_house: usize,
    pub epochs_per_round: usize,
    pub batch: usize,
    pub lr: f64,
    pub loss: LossKind,
    pub beta: f64,
    pub sampling: SamplingMode,
    pub gamma: f64,
    pub seed: u64,
    pub no_context: bool,
    pub rollout_frames: usize,
    pub run_dir: PathBuf,
    pub resume: Option<PathBuf>,
}

impl TrainConfig {
    pub fn dataset_config(&self, seed: u64, sampling: SamplingMode) -> DatasetConfig {
        DatasetConfig {
            seed,
            sampling,
            gamma: self.gamma,
            rollout_frames: self.rollout_frames,
            ..Default::default()
        }
    }
}

/// Held-out (or any) evaluation of a network on samples.
#[derive(Debug, Clone)]
pub struct Eval {
    /// The training loss (its kind and β).
    pub loss: f64,
    /// Plain mean BCE over all cells and classes.
    pub bce: f64,
    pub per_class_loss: Vec<f64>,
    /// Average precision per output class over all cells (`None`: no positive).
    pub ap: Vec<Option<f64>>,
    /// Fraction of positive cells per class (the AP of a random ranking).
    pub base_rate: Vec<f64>,
    /// Mean predicted probability per class over all cells: the model's own base
    /// rate (the card's `map.prior`).
    pub prior: Vec<f64>,
}

pub fn evaluate(
    net: &Net,
    samples: &[Sample],
    kind: LossKind,
    beta: f64,
    zero_context: bool,
    batch: usize,
) -> Result<Eval> {
    let (c_in, c_out) = (net.c_in, net.c_out);
    let mut scores: Vec<Vec<f32>> = vec![Vec::new(); c_out];
    let mut labels: Vec<Vec<u8>> = vec![Vec::new(); c_out];
    let (mut l_sum, mut bce_sum) = (0f64, 0f64);
    let mut pc = vec![0f64; c_out];
    let cells = crate::model::OUT * crate::model::OUT;
    for chunk in samples.chunks(batch.max(1)) {
        let refs: Vec<&Sample> = chunk.iter().collect();
        let (x, y) = make_batch(&refs, c_in, c_out, zero_context)?;
        let logits = net.forward(&x)?.detach();
        let n = chunk.len() as f64;
        let l = loss(&logits, &y, kind, beta)?;
        l_sum += l.total.to_scalar::<f32>()? as f64 * n;
        for (acc, v) in pc.iter_mut().zip(l.per_class.to_vec1::<f32>()?) {
            *acc += v as f64 * n;
        }
        let b = loss(&logits, &y, LossKind::Bce, 1.0)?;
        bce_sum += b.total.to_scalar::<f32>()? as f64 * n;
        let flat = logits.flatten_all()?.to_vec1::<f32>()?;
        for (i, s) in chunk.iter().enumerate() {
            for c in 0..c_out {
                let o = (i * c_out + c) * cells;
                scores[c].extend_from_slice(&flat[o..o + cells]);
                labels[c].extend_from_slice(&s.target[c * cells..(c + 1) * cells]);
            }
        }
    }
    let n = samples.len().max(1) as f64;
    let ap = scores
        .par_iter()
        .zip(&labels)
        .map(|(s, l)| average_precision(s, l))
        .collect();
    let base_rate = labels
        .iter()
        .map(|l| l.iter().filter(|&&v| v != 0).count() as f64 / l.len().max(1) as f64)
        .collect();
    let prior = scores
        .iter()
        .map(|s| {
            let sum: f64 = s.iter().map(|&x| 1.0 / (1.0 + (-(x as f64)).exp())).sum();
            sum / s.len().max(1) as f64
        })
        .collect();
    Ok(Eval {
        loss: l_sum / n,
        bce: bce_sum / n,
        per_class_loss: pc.iter().map(|v| v / n).collect(),
        ap,
        base_rate,
        prior,
    })
}

/// The network and its optimiser.
pub struct Trainer {
    pub net: Net,
    pub opt: AdamW,
    pub kind: LossKind,
    pub beta: f64,
    pub zero_context: bool,
}

/// One optimisation step's results.
pub struct StepOut {
    pub loss: f64,
    pub per_sample: Vec<f32>,
    pub per_class: Vec<f32>,
}

impl Trainer {
    pub fn new(net: Net, lr: f64, kind: LossKind, beta: f64, zero_context: bool) -> Result<Self> {
        let opt = AdamW::new(
            net.vars(),
            ParamsAdamW {
                lr,
                beta1: 0.9,
                beta2: 0.999,
                eps: 1e-8,
                weight_decay: 0.0,
            },
        )?;
        Ok(Trainer {
            net,
            opt,
            kind,
            beta,
            zero_context,
        })
    }

    /// One Adam step on a mini-batch.
    pub fn step(&mut self, samples: &[&Sample]) -> Result<StepOut> {
        let (x, y) = make_batch(samples, self.net.c_in, self.net.c_out, self.zero_context)?;
        let logits = self.net.forward(&x)?;
        let l = loss(&logits, &y, self.kind, self.beta)?;
        self.opt.backward_step(&l.total)?;
        Ok(StepOut {
            loss: l.total.to_scalar::<f32>()? as f64,
            per_sample: l.per_sample.to_vec1()?,
            per_class: l.per_class.to_vec1()?,
        })
    }
}

#[derive(Debug, Clone)]
pub struct EpochLog {
    pub epoch: usize,
    pub round: usize,
    pub buffer: usize,
    pub seconds: f64,
    pub train_loss: f64,
    pub train_per_class: Vec<f64>,
    pub held: Eval,
}

pub struct TrainResult {
    pub net: Net,
    pub classes: Classes,
    pub epochs: Vec<EpochLog>,
    pub held: Eval,
    pub wall_s: f64,
    pub render_s: f64,
    pub train_s: f64,
    /// Training samples processed (forward + backward), repeats counted.
    pub sample_steps: usize,
    /// Distinct samples drawn for training.
    pub samples: usize,
    pub held_out_samples: usize,
}

fn draw_round(
    streams: &mut [HouseStream],
    k: usize,
    classes: &Classes,
    offset: usize,
) -> Vec<Sample> {
    streams
        .par_iter_mut()
        .enumerate()
        .map(|(h, s)| {
            (0..k)
                .map(|_| Sample::from_host(s.draw(), h + offset, classes))
                .collect::<Vec<_>>()
        })
        .flatten()
        .collect()
}

fn csv_header(classes: &Classes) -> String {
    let mut h = vec![
        "epoch".to_string(),
        "round".into(),
        "buffer".into(),
        "seconds".into(),
        "train_loss".into(),
        "heldout_loss".into(),
        "heldout_bce".into(),
    ];
    for p in ["train", "heldout", "ap"] {
        h.extend(classes.output.iter().map(|c| format!("{p}_{c}")));
    }
    h.join(",")
}

fn csv_row(e: &EpochLog) -> String {
    let mut r = vec![
        e.epoch.to_string(),
        e.round.to_string(),
        e.buffer.to_string(),
        format!("{:.1}", e.seconds),
        format!("{:.6}", e.train_loss),
        format!("{:.6}", e.held.loss),
        format!("{:.6}", e.held.bce),
    ];
    r.extend(e.train_per_class.iter().map(|v| format!("{v:.6}")));
    r.extend(e.held.per_class_loss.iter().map(|v| format!("{v:.6}")));
    r.extend(
        e.held
            .ap
            .iter()
            .map(|v| v.map(|a| format!("{a:.4}")).unwrap_or_default()),
    );
    r.join(",")
}

fn mean_ap(e: &Eval, classes: &Classes, small: bool) -> f64 {
    let v: Vec<f64> =
        e.ap.iter()
            .zip(&classes.output_small)
            .filter(|(_, &s)| s == small)
            .filter_map(|(a, _)| *a)
            .collect();
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// The fixed held-out samples: `n` uniform draws of the held-out house's stream
/// (built with [`HELD_OUT_SEED`]), rendered in parallel.
pub fn held_out_samples(s: &mut HouseStream, n: usize, classes: &Classes) -> Vec<Sample> {
    let picks: Vec<(usize, u32)> = (0..n)
        .map(|k| (s.sampler.draw().unwrap(), k as u32 + 1))
        .collect();
    let s = &*s;
    picks
        .par_iter()
        .map(|&(idx, k)| {
            let seed = navlab::sim::detector::step_seed(HELD_OUT_SEED ^ 0x5eed, k);
            Sample::from_host(s.sample_at(idx, seed), usize::MAX, classes)
        })
        .collect()
}

/// The whole run. Logs to stdout and `run_dir/loss.csv`, checkpoints each epoch to
/// `run_dir/epoch_NNN.safetensors` and `run_dir/last.safetensors`.
pub fn train(cfg: &TrainConfig) -> Result<TrainResult> {
    let t0 = Instant::now();
    std::fs::create_dir_all(&cfg.run_dir)
        .with_context(|| format!("creating {}", cfg.run_dir.display()))?;
    let lib = SceneLibrary::open(&cfg.scenes)?;
    let classes = Classes::from_table(&lib.classes)?;
    if cfg.houses.contains(&cfg.held_out) {
        anyhow::bail!(
            "the held-out house {} is also a training house",
            cfg.held_out
        );
    }
    let train_cfg = cfg.dataset_config(cfg.seed, cfg.sampling);
    let mut streams = cfg
        .houses
        .par_iter()
        .map(|h| HouseStream::new(&lib, h, &train_cfg))
        .collect::<Result<Vec<_>>>()?;
    let tr = Instant::now();
    let mut held_stream = HouseStream::new(
        &lib,
        &cfg.held_out,
        &cfg.dataset_config(HELD_OUT_SEED, SamplingMode::Uniform),
    )?;
    let held = held_out_samples(&mut held_stream, cfg.held_out_samples, &classes);
    let mut render_s = tr.elapsed().as_secs_f64();
    println!(
        "held-out {}: {} samples in {:.1}s; training houses: {}",
        cfg.held_out,
        held.len(),
        render_s,
        cfg.houses.join(", ")
    );

    let net = Net::new(classes.c_in(), classes.c_out(), cfg.seed)?;
    if let Some(p) = &cfg.resume {
        let mut vm = net.varmap.clone();
        vm.load(p)
            .with_context(|| format!("loading weights from {}", p.display()))?;
        println!("resumed weights from {}", p.display());
    }
    println!("parameters: {}", net.parameter_count());
    let mut trainer = Trainer::new(net, cfg.lr, cfg.loss, cfg.beta, cfg.no_context)?;
    let mut shuffle_rng = ChaCha8Rng::seed_from_u64(cfg.seed ^ 0x5348_5546);

    let csv_path = cfg.run_dir.join("loss.csv");
    let mut csv = std::fs::File::create(&csv_path)
        .with_context(|| format!("creating {}", csv_path.display()))?;
    writeln!(csv, "{}", csv_header(&classes))?;

    let mut buffer: Vec<Sample> = Vec::new();
    let mut last_loss: Vec<f32> = Vec::new();
    let mut epochs = Vec::new();
    let (mut train_s, mut sample_steps) = (0f64, 0usize);
    for round in 0..cfg.rounds {
        let tr = Instant::now();
        let new = draw_round(&mut streams, cfg.per_house, &classes, 0);
        let dt = tr.elapsed().as_secs_f64();
        render_s += dt;
        println!(
            "round {round}: drew {} samples in {dt:.1}s ({:.1} samples/s)",
            new.len(),
            new.len() as f64 / dt.max(1e-9)
        );
        last_loss.extend(std::iter::repeat_n(f32::NAN, new.len()));
        buffer.extend(new);
        for _ in 0..cfg.epochs_per_round {
            let te = Instant::now();
            let mut order: Vec<usize> = (0..buffer.len()).collect();
            order.shuffle(&mut shuffle_rng);
            let (mut sum, mut n) = (0f64, 0usize);
            let mut pc = vec![0f64; classes.c_out()];
            for chunk in order.chunks(cfg.batch) {
                let refs: Vec<&Sample> = chunk.iter().map(|&i| &buffer[i]).collect();
                let out = trainer.step(&refs)?;
                for (&i, &l) in chunk.iter().zip(&out.per_sample) {
                    last_loss[i] = l;
                }
                sum += out.loss * chunk.len() as f64;
                for (a, &v) in pc.iter_mut().zip(&out.per_class) {
                    *a += v as f64 * chunk.len() as f64;
                }
                n += chunk.len();
            }
            sample_steps += n;
            let secs = te.elapsed().as_secs_f64();
            train_s += secs;
            let held_eval = evaluate(
                &trainer.net,
                &held,
                cfg.loss,
                cfg.beta,
                cfg.no_context,
                cfg.batch,
            )?;
            let e = EpochLog {
                epoch: epochs.len(),
                round,
                buffer: buffer.len(),
                seconds: secs,
                train_loss: sum / n.max(1) as f64,
                train_per_class: pc.iter().map(|v| v / n.max(1) as f64).collect(),
                held: held_eval,
            };
            println!(
                "epoch {:>3} (round {round}, {} samples, {secs:.1}s, {:.1} samples/s): train {:.4}  held-out {:.4}  bce {:.4}  mAP big {:.3} small {:.3}",
                e.epoch,
                buffer.len(),
                n as f64 / secs.max(1e-9),
                e.train_loss,
                e.held.loss,
                e.held.bce,
                mean_ap(&e.held, &classes, false),
                mean_ap(&e.held, &classes, true)
            );
            let per_class: Vec<String> = classes
                .output
                .iter()
                .zip(&e.train_per_class)
                .zip(&e.held.per_class_loss)
                .map(|((c, t), h)| format!("{c} {t:.3}/{h:.3}"))
                .collect();
            println!("  per-class loss train/held-out: {}", per_class.join(", "));
            writeln!(csv, "{}", csv_row(&e))?;
            csv.flush()?;
            let ck = cfg
                .run_dir
                .join(format!("epoch_{:03}.safetensors", e.epoch));
            trainer.net.varmap.save(&ck)?;
            // `last` is the same weights: copy the file rather than serialise twice.
            let last = cfg.run_dir.join("last.safetensors");
            std::fs::copy(&ck, &last)
                .with_context(|| format!("copying {} to {}", ck.display(), last.display()))?;
            epochs.push(e);
        }
        for (s, &l) in buffer.iter().zip(&last_loss) {
            if l.is_finite() {
                streams[s.house].sampler.update(s.config as usize, l as f64);
            }
        }
    }
    let held_eval = match epochs.last() {
        Some(e) => e.held.clone(),
        None => evaluate(
            &trainer.net,
            &held,
            cfg.loss,
            cfg.beta,
            cfg.no_context,
            cfg.batch,
        )?,
    };
    println!("held-out average precision (base rate):");
    for ((c, ap), br) in classes
        .output
        .iter()
        .zip(&held_eval.ap)
        .zip(&held_eval.base_rate)
    {
        match ap {
            Some(a) => println!("  {c:>12}: {a:.4} ({br:.5})"),
            None => println!("  {c:>12}: no positive cell"),
        }
    }
    Ok(TrainResult {
        net: trainer.net,
        classes,
        epochs,
        held: held_eval,
        wall_s: t0.elapsed().as_secs_f64(),
        render_s,
        train_s,
        sample_steps,
        samples: buffer.len(),
        held_out_samples: held.len(),
    })
}

/// The logits of one sample as a flat vector (for tests and tools).
pub fn logits_of(net: &Net, s: &Sample, zero_context: bool) -> Result<Tensor> {
    let (x, _) = make_batch(&[s], net.c_in, net.c_out, zero_context)?;
    Ok(net.forward(&x)?)
}
