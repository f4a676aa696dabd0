//! The training loop: priority-sampled rounds over the cached samples, Adam,
//! per-round logs, held-out evaluation, and a checkpoint after every round from
//! which an interrupted run resumes exactly.
//!
//! Data: every training house's first `pool_per_house` samples are rendered once
//! into the cache ([`crate::cache`], in parallel) and read into memory. Round r:
//! every house's [`PrioritySampler`] over its pool draws `draws_per_round` samples
//! (p ∝ L · γ^N, the paper's priority sampling; `--sampling uniform` ignores L),
//! the drawn samples are shuffled (seeded) and trained on in mini-batches, and
//! each one's per-sample training loss goes back to its sampler with
//! `sampler.update(index, loss)`, so the next round draws more of what the network
//! gets wrong. `rounds × draws_per_round / pool_per_house` is the number of epochs.
//!
//! Resuming: after every round `run_dir/checkpoint/` holds the weights, Adam's
//! moments and step count, every sampler's state (losses, visits, the position of
//! its random stream), the shuffle generator's position and the logs so far. A run
//! started with the same settings and run folder continues from it: its result is
//! the uninterrupted run's bit for bit (`tests/resume.rs`) at the same thread count.
//!
//! The held-out house is sampled once, uniformly, with a seed that does not depend
//! on `--seed` (every run and ablation is scored on the same samples).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use candle_core::Tensor;
use navlab::dataset::sampling::{PrioritySampler, SamplerState};
use navlab::dataset::SamplingMode;
use navlab::sim::detector::step_seed;
use navlab::world::SceneLibrary;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::adam::Adam;
use crate::cache::{pool_config, Pool};
use crate::data::{make_batch, Classes, Sample};
use crate::loss::{loss, LossKind};
use crate::metrics::average_precision;
use crate::model::Net;

/// The held-out samples' dataset seed (fixed: independent of `--seed`).
pub const HELD_OUT_SEED: u64 = 0x4e41_564c_4142;

#[derive(Debug, Clone, Serialize)]
pub struct TrainConfig {
    pub scenes: PathBuf,
    pub houses: Vec<String>,
    pub held_out: String,
    pub held_out_samples: usize,
    /// The sample cache folder ([`crate::cache`]).
    pub cache: PathBuf,
    /// Samples per training house in the pool.
    pub pool_per_house: usize,
    /// Seed of the pools' draws and rollouts.
    pub data_seed: u64,
    pub shard_size: usize,
    pub rounds: usize,
    /// Samples each house's sampler draws per round.
    pub draws_per_round: usize,
    pub batch: usize,
    pub lr: f64,
    pub loss: LossKind,
    pub beta: f64,
    pub sampling: SamplingMode,
    pub gamma: f64,
    pub seed: u64,
    pub no_context: bool,
    pub rollout_frames: usize,
    #[serde(skip)]
    pub run_dir: PathBuf,
    /// Start from these weights (not a resume: fresh optimiser and samplers).
    pub init: Option<PathBuf>,
    /// Ignore an existing checkpoint in `run_dir` and start over.
    #[serde(skip)]
    pub restart: bool,
    /// Stop after this many rounds of this invocation (time-boxing; tests of
    /// resuming). The checkpoint lets a later run continue.
    #[serde(skip)]
    pub stop_after: Option<usize>,
}

impl TrainConfig {
    /// Everything that must match for a checkpoint to be resumed by this run.
    fn fingerprint(&self) -> String {
        serde_json::to_string(self).expect("plain data")
    }
}

/// Whether a checkpoint's fingerprint fits this run: equal settings except the
/// number of rounds (nothing in a round depends on how many follow, so a run can
/// be resumed with more rounds, or stopped at fewer).
fn resumable(saved: &str, now: &str) -> bool {
    let strip = |s: &str| {
        let mut v: serde_json::Value = serde_json::from_str(s).unwrap_or_default();
        if let Some(m) = v.as_object_mut() {
            m.remove("rounds");
        }
        v
    };
    strip(saved) == strip(now)
}

/// Held-out (or any) evaluation of a network on samples.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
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
    pub opt: Adam,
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
        let opt = Adam::new(net.named_vars(), lr)?;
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

/// One round's log line (also `loss.csv`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct EpochLog {
    /// The round (the log's index).
    pub epoch: usize,
    pub round: usize,
    /// Distinct samples drawn so far.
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
    /// Rendering the missing cache shards (this invocation).
    pub render_s: f64,
    /// Samples rendered into the cache by this invocation.
    pub rendered: usize,
    pub train_s: f64,
    /// Training samples processed (forward + backward), repeats counted, over the
    /// whole run (resumed rounds included).
    pub sample_steps: usize,
    /// Samples in the training pools.
    pub samples: usize,
    /// Distinct pool samples drawn at least once.
    pub distinct: usize,
    pub held_out_samples: usize,
    /// Whether every round ran (false: stopped by `stop_after`).
    pub finished: bool,
    /// The round this invocation started at (0 unless resumed).
    pub resumed_at: usize,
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

pub fn mean_ap(e: &Eval, classes: &Classes, small: bool) -> f64 {
    let v: Vec<f64> =
        e.ap.iter()
            .zip(&classes.output_small)
            .filter(|(_, &s)| s == small)
            .filter_map(|(a, _)| *a)
            .collect();
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// The held-out samples: the first `n` of the held-out house's pool (uniform
/// draws with [`HELD_OUT_SEED`]), rendered into the cache if missing.
pub fn held_out_samples(
    cache: &Path,
    lib: &SceneLibrary,
    house: &str,
    n: usize,
    rollout_frames: usize,
    classes: &Classes,
) -> Result<Vec<Sample>> {
    let pool = Pool::open(
        cache,
        lib,
        house,
        classes,
        &pool_config(HELD_OUT_SEED, rollout_frames),
        50,
    )?;
    pool.render(lib, classes, n)?;
    pool.load(n, usize::MAX, classes)
}

/// What `run_dir/checkpoint/state.json` holds.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct CheckpointState {
    fingerprint: String,
    /// Rounds done.
    rounds_done: usize,
    adam_t: usize,
    samplers: Vec<SamplerState>,
    shuffle_seed: u64,
    shuffle_word_pos: String,
    sample_steps: usize,
    train_s: f64,
    drawn: Vec<Vec<bool>>,
    logs: Vec<EpochLog>,
}

fn checkpoint_dir(run_dir: &Path) -> PathBuf {
    run_dir.join("checkpoint")
}

/// Writes the checkpoint as a whole: into `checkpoint.tmp`, then swapped in, so an
/// interruption leaves the previous checkpoint or the new one, never half of one.
fn save_checkpoint(run_dir: &Path, t: &Trainer, st: &CheckpointState) -> Result<()> {
    let tmp = run_dir.join("checkpoint.tmp");
    std::fs::remove_dir_all(&tmp).ok();
    std::fs::create_dir_all(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
    t.net.varmap.save(tmp.join("weights.safetensors"))?;
    t.opt.save(&tmp.join("adam.safetensors"))?;
    std::fs::write(tmp.join("state.json"), serde_json::to_string(st)?)
        .with_context(|| format!("writing {}", tmp.join("state.json").display()))?;
    let dir = checkpoint_dir(run_dir);
    let old = run_dir.join("checkpoint.old");
    std::fs::remove_dir_all(&old).ok();
    if dir.exists() {
        std::fs::rename(&dir, &old)?;
    }
    std::fs::rename(&tmp, &dir)?;
    std::fs::remove_dir_all(&old).ok();
    Ok(())
}

fn load_checkpoint(run_dir: &Path) -> Result<Option<(PathBuf, CheckpointState)>> {
    // An interruption between the two renames of `save_checkpoint` leaves `.old`.
    let dir = [checkpoint_dir(run_dir), run_dir.join("checkpoint.old")]
        .into_iter()
        .find(|d| d.join("state.json").exists());
    let Some(dir) = dir else { return Ok(None) };
    let p = dir.join("state.json");
    let text = std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))?;
    let st: CheckpointState = serde_json::from_str(&text)
        .with_context(|| format!("{}: not a checkpoint", p.display()))?;
    Ok(Some((dir, st)))
}

/// The whole run. Logs to stdout and `run_dir/loss.csv`; checkpoints every round
/// to `run_dir/checkpoint/` (see the module doc), and keeps the final weights in
/// `run_dir/last.safetensors`.
pub fn train(cfg: &TrainConfig) -> Result<TrainResult> {
    let t0 = Instant::now();
    std::fs::create_dir_all(&cfg.run_dir)
        .with_context(|| format!("creating {}", cfg.run_dir.display()))?;
    let lib = SceneLibrary::open(&cfg.scenes)?;
    let classes = Classes::from_table(&lib.classes)?;
    if cfg.houses.contains(&cfg.held_out) {
        bail!(
            "the held-out house {} is also a training house",
            cfg.held_out
        );
    }
    if cfg.houses.is_empty() || cfg.pool_per_house == 0 || cfg.draws_per_round == 0 {
        bail!("no training data: give houses, a pool size and draws per round above 0");
    }
    // The cache: render what is missing (houses in parallel, samples in parallel).
    let tr = Instant::now();
    let dcfg = pool_config(cfg.data_seed, cfg.rollout_frames);
    let pools = cfg
        .houses
        .iter()
        .map(|h| Pool::open(&cfg.cache, &lib, h, &classes, &dcfg, cfg.shard_size))
        .collect::<Result<Vec<_>>>()?;
    let rendered: usize = pools
        .par_iter()
        .map(|p| p.render(&lib, &classes, cfg.pool_per_house))
        .collect::<Result<Vec<_>>>()?
        .iter()
        .sum();
    let held = held_out_samples(
        &cfg.cache,
        &lib,
        &cfg.held_out,
        cfg.held_out_samples,
        cfg.rollout_frames,
        &classes,
    )?;
    // The held-out evaluation is the same after every round and at the end.
    let evaluate_held =
        |net: &Net| evaluate(net, &held, cfg.loss, cfg.beta, cfg.no_context, cfg.batch);
    let render_s = tr.elapsed().as_secs_f64();
    if rendered > 0 {
        println!(
            "cache {}: rendered {rendered} samples in {render_s:.1}s ({:.1} samples/s)",
            cfg.cache.display(),
            rendered as f64 / render_s.max(1e-9)
        );
    }
    let tl = Instant::now();
    let data: Vec<Vec<Sample>> = pools
        .iter()
        .enumerate()
        .map(|(h, p)| p.load(cfg.pool_per_house, h, &classes))
        .collect::<Result<_>>()?;
    let total: usize = data.iter().map(Vec::len).sum();
    println!(
        "{total} training samples from {} loaded in {:.1}s; held-out {}: {} samples",
        cfg.houses.join(", "),
        tl.elapsed().as_secs_f64(),
        cfg.held_out,
        held.len()
    );

    let net = Net::new(classes.c_in(), classes.c_out(), cfg.seed)?;
    if let Some(p) = &cfg.init {
        let mut vm = net.varmap.clone();
        vm.load(p)
            .with_context(|| format!("loading weights from {}", p.display()))?;
        println!("initial weights from {}", p.display());
    }
    println!("parameters: {}", net.parameter_count());
    let mut trainer = Trainer::new(net, cfg.lr, cfg.loss, cfg.beta, cfg.no_context)?;
    let shuffle_seed = cfg.seed ^ 0x5348_5546;
    let mut shuffle_rng = ChaCha8Rng::seed_from_u64(shuffle_seed);
    let mut samplers: Vec<PrioritySampler> = data
        .iter()
        .enumerate()
        .map(|(h, d)| {
            PrioritySampler::new(
                d.len(),
                cfg.sampling,
                cfg.gamma,
                step_seed(cfg.seed, h as u32),
            )
        })
        .collect();
    let mut drawn: Vec<Vec<bool>> = data.iter().map(|d| vec![false; d.len()]).collect();
    let mut epochs: Vec<EpochLog> = Vec::new();
    let (mut train_s, mut sample_steps, mut start) = (0f64, 0usize, 0usize);

    let fingerprint = cfg.fingerprint();
    if !cfg.restart {
        if let Some((dir, st)) = load_checkpoint(&cfg.run_dir)? {
            if !resumable(&st.fingerprint, &fingerprint) {
                bail!(
                    "{}: a checkpoint of a run with other settings; use another --run-dir, or --restart to start this one over (it deletes the checkpoint)",
                    dir.display()
                );
            }
            let mut vm = trainer.net.varmap.clone();
            vm.load(dir.join("weights.safetensors"))?;
            trainer.opt.load(&dir.join("adam.safetensors"), st.adam_t)?;
            samplers = st
                .samplers
                .iter()
                .map(PrioritySampler::from_state)
                .collect::<std::result::Result<_, _>>()
                .map_err(anyhow::Error::msg)?;
            shuffle_rng = ChaCha8Rng::seed_from_u64(st.shuffle_seed);
            shuffle_rng.set_word_pos(st.shuffle_word_pos.parse().context("shuffle_word_pos")?);
            drawn = st.drawn;
            epochs = st.logs;
            train_s = st.train_s;
            sample_steps = st.sample_steps;
            start = st.rounds_done;
            println!("resuming {} after round {start}", dir.display());
        }
    }

    let csv_path = cfg.run_dir.join("loss.csv");
    let write_csv = |epochs: &[EpochLog]| -> Result<()> {
        let mut csv = std::fs::File::create(&csv_path)
            .with_context(|| format!("creating {}", csv_path.display()))?;
        writeln!(csv, "{}", csv_header(&classes))?;
        for e in epochs {
            writeln!(csv, "{}", csv_row(e))?;
        }
        Ok(())
    };
    let mut finished = true;
    for round in start..cfg.rounds {
        if cfg.stop_after.is_some_and(|n| round >= start + n) {
            finished = false;
            break;
        }
        let te = Instant::now();
        let mut picks: Vec<(usize, usize)> = Vec::new();
        for (h, s) in samplers.iter_mut().enumerate() {
            for _ in 0..cfg.draws_per_round {
                let k = s.draw().expect("non-empty pool");
                drawn[h][k] = true;
                picks.push((h, k));
            }
        }
        picks.shuffle(&mut shuffle_rng);
        let (mut sum, mut n) = (0f64, 0usize);
        let mut pc = vec![0f64; classes.c_out()];
        let mut losses = Vec::with_capacity(picks.len());
        for chunk in picks.chunks(cfg.batch.max(1)) {
            let refs: Vec<&Sample> = chunk.iter().map(|&(h, k)| &data[h][k]).collect();
            let out = trainer.step(&refs)?;
            losses.extend(chunk.iter().copied().zip(out.per_sample.iter().copied()));
            sum += out.loss * chunk.len() as f64;
            for (a, &v) in pc.iter_mut().zip(&out.per_class) {
                *a += v as f64 * chunk.len() as f64;
            }
            n += chunk.len();
        }
        // The losses go back to the samplers: the next round's priorities.
        for ((h, k), l) in losses {
            samplers[h].update(k, l as f64);
        }
        sample_steps += n;
        let secs = te.elapsed().as_secs_f64();
        train_s += secs;
        let held_eval = evaluate_held(&trainer.net)?;
        let distinct: usize = drawn.iter().map(|d| d.iter().filter(|&&x| x).count()).sum();
        let e = EpochLog {
            epoch: epochs.len(),
            round,
            buffer: distinct,
            seconds: secs,
            train_loss: sum / n.max(1) as f64,
            train_per_class: pc.iter().map(|v| v / n.max(1) as f64).collect(),
            held: held_eval,
        };
        println!(
            "round {round:>3} ({n} draws, {distinct} distinct so far, {secs:.1}s, {:.1} samples/s): train {:.4}  held-out {:.4}  bce {:.4}  mAP big {:.3} small {:.3}",
            n as f64 / secs.max(1e-9),
            e.train_loss,
            e.held.loss,
            e.held.bce,
            mean_ap(&e.held, &classes, false),
            mean_ap(&e.held, &classes, true)
        );
        epochs.push(e);
        write_csv(&epochs)?;
        let (seed_, pos) = (shuffle_seed, shuffle_rng.get_word_pos());
        save_checkpoint(
            &cfg.run_dir,
            &trainer,
            &CheckpointState {
                fingerprint: fingerprint.clone(),
                rounds_done: round + 1,
                adam_t: trainer.opt.t,
                samplers: samplers.iter().map(PrioritySampler::state).collect(),
                shuffle_seed: seed_,
                shuffle_word_pos: pos.to_string(),
                sample_steps,
                train_s,
                drawn: drawn.clone(),
                logs: epochs.clone(),
            },
        )?;
    }
    if finished {
        trainer
            .net
            .varmap
            .save(cfg.run_dir.join("last.safetensors"))?;
    }
    let held_eval = match epochs.last() {
        Some(e) => e.held.clone(),
        None => evaluate_held(&trainer.net)?,
    };
    if finished {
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
    }
    let distinct = drawn.iter().map(|d| d.iter().filter(|&&x| x).count()).sum();
    Ok(TrainResult {
        net: trainer.net,
        classes,
        epochs,
        held: held_eval,
        wall_s: t0.elapsed().as_secs_f64(),
        render_s,
        rendered,
        train_s,
        sample_steps,
        samples: total,
        distinct,
        held_out_samples: held.len(),
        finished,
        resumed_at: start,
    })
}

/// The logits of one sample as a flat vector (for tests and tools).
pub fn logits_of(net: &Net, s: &Sample, zero_context: bool) -> Result<Tensor> {
    let (x, _) = make_batch(&[s], net.c_in, net.c_out, zero_context)?;
    Ok(net.forward(&x)?)
}
