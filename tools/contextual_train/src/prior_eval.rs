//! Measuring a prior on held-out samples, not only through episodes: per-class
//! average precision and calibration of every shipped model (run through ONNX
//! Runtime, exactly as the `contextual_mapper` plugin runs it) and of the
//! `commonsense_mapper`'s count-based prior, on the same held-out samples.
//!
//! Scores per output cell:
//! * a model: σ(logit) of its output for the class;
//! * the commonsense prior: what the `commonsense_mapper` would hold there after
//!   seeing the context map — 1.0 where the context shows the goal class itself
//!   (a detection), else σ(logit p0 + Σ_R (logit p(g on R) − logit p0)) over the
//!   receptacle classes R the context shows at the cell (clamped to ±l_max), p0
//!   and l_max the plugin's defaults. It has beliefs for small classes only.
//!
//! The output square's cell (r, c) is the context crop's cell (r, 32 + c) (the
//! frames of `nav_common::egocentric`; the model's skip uses the same slice).
//!
//! Calibration: cells binned by predicted probability on fixed, log-spaced edges
//! (positives are rare: 0.01–0.1 % of cells for a small class), mean prediction vs
//! observed frequency per bin, pooled over the classes of a group; the expected
//! calibration error (ECE) is Σ_bins (n_bin / n) · |mean − observed|.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use contextual_mapper::card::ContextInput;
use contextual_mapper::Model;
use nav_common::belief::{logit, sigmoid};
use nav_common::prior::CommonsensePrior;
use ort::value::TensorRef;
use rayon::prelude::*;

use crate::data::{Classes, Sample};
use crate::metrics::average_precision;
use crate::model::{CTX, OUT, RGB_H, RGB_W, SKIP_COL};

/// Bin edges of the calibration curves.
pub const BIN_EDGES: [f64; 12] = [
    0.0, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3, 0.5, 0.8, 1.0000001,
];

/// One scorer's figures.
#[derive(Debug, Clone)]
pub struct Scored {
    pub name: String,
    /// Per output class: AP (`None`: no positive cell, or no score for the class).
    pub ap: Vec<Option<f64>>,
    /// Per group (big, small): per bin (count, mean prediction, observed frequency).
    pub bins: [Vec<(usize, f64, f64)>; 2],
    /// Per group: expected calibration error.
    pub ece: [f64; 2],
}

/// Scores of one scorer: per output class, per sample and cell (None: no score
/// for that class).
pub type Scores = Vec<Option<Vec<f32>>>;

/// Runs the model of `card` over the samples: probabilities per class.
pub fn model_scores(card: &Path, samples: &[Sample], classes: &Classes) -> Result<Scores> {
    let mut model = Model::open(card, 2).map_err(anyhow::Error::msg)?;
    if model.card.map.output_classes != classes.output
        || model.card.map.input_classes != classes.input
    {
        bail!(
            "{}: the card's class lists differ from the scenes' class table",
            card.display()
        );
    }
    let zeros = model.card.context_input == ContextInput::Zeros;
    let (c_in, c_out) = (classes.c_in(), classes.c_out());
    let cells = OUT * OUT;
    let mut out: Vec<Vec<f32>> = vec![Vec::with_capacity(samples.len() * cells); c_out];
    let (mut rgb, mut depth, mut ctx) = (Vec::new(), Vec::new(), Vec::new());
    for s in samples {
        rgb.clear();
        rgb.extend(s.rgb.iter().map(|&v| v as f32 / 255.0));
        depth.clear();
        depth.extend_from_slice(&s.depth);
        ctx.clear();
        if zeros {
            ctx.resize(c_in * CTX * CTX, 0.0);
        } else {
            s.context.extend_f32(&mut ctx);
        }
        let card_ = &model.card;
        let (ri, di, ci, lo) = (
            card_.inputs.rgb.name.clone(),
            card_.inputs.depth.name.clone(),
            card_.inputs.context.name.clone(),
            card_.outputs.logits.name.clone(),
        );
        let outputs = model.session.run(ort::inputs![
            ri.as_str() => TensorRef::from_array_view(([1usize, 3, RGB_H, RGB_W], &rgb[..]))?,
            di.as_str() => TensorRef::from_array_view(([1usize, 1, RGB_H, RGB_W], &depth[..]))?,
            ci.as_str() => TensorRef::from_array_view(([1usize, c_in, CTX, CTX], &ctx[..]))?,
        ])?;
        let (_, logits) = outputs[lo.as_str()].try_extract_tensor::<f32>()?;
        for (c, o) in out.iter_mut().enumerate() {
            o.extend(
                logits[c * cells..(c + 1) * cells]
                    .iter()
                    .map(|&l| sigmoid(l)),
            );
        }
    }
    Ok(out.into_iter().map(Some).collect())
}

/// The commonsense prior's beliefs (see the module doc).
pub fn commonsense_scores(
    prior: &CommonsensePrior,
    samples: &[Sample],
    classes: &Classes,
    p0: f64,
    l_max: f64,
) -> Result<Scores> {
    let names: Vec<&str> = classes.input.iter().map(String::as_str).collect();
    prior.check_classes(&names).map_err(anyhow::Error::msg)?;
    let lp0 = logit(p0);
    let cells = OUT * OUT;
    Ok(classes
        .output
        .iter()
        .zip(&classes.output_ids)
        .map(|(goal, &gid)| {
            // (receptacle channel, logit p − logit p0) of this goal.
            let terms: Vec<(usize, f64)> = classes
                .input
                .iter()
                .enumerate()
                .filter_map(|(r, name)| prior.p(goal, name).map(|p| (r, logit(p) - lp0)))
                .collect();
            if terms.is_empty() {
                return None;
            }
            let mut v = Vec::with_capacity(samples.len() * cells);
            for s in samples {
                for r in 0..OUT {
                    for c in 0..OUT {
                        let at = |ch: usize| s.context.get((ch * CTX + r) * CTX + SKIP_COL + c);
                        if at(gid) {
                            v.push(1.0);
                            continue;
                        }
                        let l: f64 =
                            lp0 + terms.iter().filter(|t| at(t.0)).map(|t| t.1).sum::<f64>();
                        v.push(sigmoid(l.clamp(-l_max, l_max) as f32));
                    }
                }
            }
            Some(v)
        })
        .collect())
}

/// AP and calibration of `scores` against the samples' targets.
pub fn score(name: &str, scores: &Scores, samples: &[Sample], classes: &Classes) -> Scored {
    let cells = OUT * OUT;
    let labels: Vec<Vec<u8>> = (0..classes.c_out())
        .map(|c| {
            samples
                .iter()
                .flat_map(|s| s.target[c * cells..(c + 1) * cells].iter().copied())
                .collect()
        })
        .collect();
    let ap = scores
        .par_iter()
        .zip(&labels)
        .map(|(s, l)| s.as_ref().and_then(|s| average_precision(s, l)))
        .collect();
    let mut bins: [Vec<(usize, f64, f64)>; 2] = Default::default();
    let mut ece = [f64::NAN; 2];
    for (g, small) in [false, true].into_iter().enumerate() {
        let nb = BIN_EDGES.len() - 1;
        let (mut n, mut sp, mut sy) = (vec![0usize; nb], vec![0f64; nb], vec![0f64; nb]);
        for (c, s) in scores.iter().enumerate() {
            let Some(s) = s else { continue };
            if classes.output_small[c] != small {
                continue;
            }
            for (&p, &y) in s.iter().zip(&labels[c]) {
                let b = BIN_EDGES[1..]
                    .iter()
                    .position(|&e| (p as f64) < e)
                    .unwrap_or(nb - 1);
                n[b] += 1;
                sp[b] += p as f64;
                sy[b] += (y != 0) as u8 as f64;
            }
        }
        let total: usize = n.iter().sum();
        bins[g] = (0..nb)
            .map(|b| {
                let k = n[b].max(1) as f64;
                (n[b], sp[b] / k, sy[b] / k)
            })
            .collect();
        if total > 0 {
            ece[g] = bins[g]
                .iter()
                .map(|&(k, m, o)| k as f64 / total as f64 * (m - o).abs())
                .sum();
        }
    }
    Scored {
        name: name.to_string(),
        ap,
        bins,
        ece,
    }
}

/// `prior_eval.md`: the AP table (per class, with the base rate) and the ECE.
pub fn markdown(
    rows: &[Scored],
    classes: &Classes,
    samples: &[Sample],
    held_out: &str,
    command: &str,
) -> String {
    let cells = OUT * OUT;
    let base: Vec<f64> = (0..classes.c_out())
        .map(|c| {
            let pos: usize = samples
                .iter()
                .map(|s| {
                    s.target[c * cells..(c + 1) * cells]
                        .iter()
                        .filter(|&&v| v != 0)
                        .count()
                })
                .sum();
            pos as f64 / (samples.len() * cells).max(1) as f64
        })
        .collect();
    let mut s = format!(
        "# Held-out prior figures\n\n{} uniform samples of the held-out training house `{held_out}` (never trained on); per-class average precision over all cells of the 64 × 64 output squares; `base` is the positive-cell rate (the AP of a random ranking). Command: `{command}`.\n\n",
        samples.len()
    );
    s += "| scorer |";
    for c in &classes.output {
        s += &format!(" {c} |");
    }
    s += " mAP big | mAP small | ECE big | ECE small |\n|---|";
    s += &"---:|".repeat(classes.c_out() + 4);
    s += "\n| base |";
    for b in &base {
        s += &format!(" {b:.5} |");
    }
    s += " | | | |\n";
    let fmt = |v: Option<f64>| v.map_or("–".to_string(), |a| format!("{a:.3}"));
    for r in rows {
        s += &format!("| {} |", r.name);
        for a in &r.ap {
            s += &format!(" {} |", fmt(*a));
        }
        for small in [false, true] {
            let v: Vec<f64> =
                r.ap.iter()
                    .zip(&classes.output_small)
                    .filter(|(_, &sm)| sm == small)
                    .filter_map(|(a, _)| *a)
                    .collect();
            s += &format!(
                " {} |",
                if v.is_empty() {
                    "–".into()
                } else {
                    format!("{:.3}", v.iter().sum::<f64>() / v.len() as f64)
                }
            );
        }
        for e in r.ece {
            s += &format!(
                " {} |",
                if e.is_nan() {
                    "–".into()
                } else {
                    format!("{e:.4}")
                }
            );
        }
        s += "\n";
    }
    s
}

/// Where the default prior file is (the workspace's `scenes/prior.toml`).
pub fn default_prior() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/prior.toml")
}

/// Reads a prior file.
pub fn read_prior(path: &Path) -> Result<CommonsensePrior> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    CommonsensePrior::parse(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}
