//! The losses, computed stably from logits.
//!
//! With `−log σ(x) = relu(−x) + log(1 + e^{−|x|})` and
//! `−log(1 − σ(x)) = relu(x) + log(1 + e^{−|x|})`, per sample b and class c over the
//! M × M cells:
//!
//! * **size-normalised BCE** (the paper's):
//!   `L_bc = (1 / N⁺) Σ_pos −log σ(x) + β · (1 / N⁻) Σ_neg −log(1 − σ(x))`;
//!   the positive term is left out when the
//!   class has no positive cell (N⁺ = 0). A mug covering two cells weighs as
//!   much as a bed covering four hundred, and neither is drowned by the empty
//!   cells.
//! * **plain BCE** (the ablation): the mean of the per-cell BCE over all cells.
//!
//! The loss is the mean of `L_bc` over classes and batch. [`LossOut`] also gives
//! the per-sample values (mean over classes), which feed the priority sampler, and
//! the per-class values (mean over the batch), which are logged.
//!
//! **β = 1 by default.** At the optimum of the size-normalised loss the predicted
//! odds of a cell are its true odds times `N⁻ / (β N⁺)`: the normalisation already
//! inflates positives by the inverse base rate (hundreds to thousands for small
//! objects), so recall is taken care of by the normalisation itself and β < 1 would
//! only inflate it further (more false positives, probabilities even further from
//! calibrated). β = 1 makes the loss the symmetric, class-balanced BCE: finding the
//! object's cells and keeping the rest of the square empty weigh the same.
//! Rankings (and so average precision) do not depend on β at the optimum; only
//! the calibration does.

use candle_core::{Result, Tensor};

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, clap::ValueEnum)]
pub enum LossKind {
    /// The paper's size-normalised BCE.
    #[value(name = "size-normalised-bce", alias = "snbce")]
    SizeNormalisedBce,
    /// Plain mean BCE over all cells.
    #[value(name = "bce")]
    Bce,
}

impl LossKind {
    /// The name the model card uses.
    pub fn card_name(self) -> &'static str {
        match self {
            LossKind::SizeNormalisedBce => "size_normalised_bce",
            LossKind::Bce => "bce",
        }
    }
}

pub struct LossOut {
    /// Scalar: mean over batch and classes.
    pub total: Tensor,
    /// `[B]`: mean over classes.
    pub per_sample: Tensor,
    /// `[C]`: mean over the batch.
    pub per_class: Tensor,
}

/// `(−log σ(x), −log(1 − σ(x)))`, elementwise.
fn log_terms(x: &Tensor) -> Result<(Tensor, Tensor)> {
    let sp = x.abs()?.neg()?.exp()?.affine(1.0, 1.0)?.log()?;
    let pos = (x.neg()?.relu()? + &sp)?;
    let neg = (x.relu()? + &sp)?;
    Ok((pos, neg))
}

/// The loss of `logits` against `target` (both `[B, C, H, W]`, target 0/1).
pub fn loss(logits: &Tensor, target: &Tensor, kind: LossKind, beta: f64) -> Result<LossOut> {
    let (_, _, h, w) = logits.dims4()?;
    let cells = (h * w) as f64;
    let (pos_l, neg_l) = log_terms(logits)?;
    let not_t = target.affine(-1.0, 1.0)?;
    let pos_sum = (target * &pos_l)?.sum((2, 3))?;
    let neg_sum = (&not_t * &neg_l)?.sum((2, 3))?;
    let per_bc = match kind {
        LossKind::Bce => ((pos_sum + neg_sum)? / cells)?,
        LossKind::SizeNormalisedBce => {
            let n_pos = target.sum((2, 3))?;
            let n_neg = n_pos.affine(-1.0, cells)?;
            // max(n, 1): with no positive the positive sum is 0, so the term drops out.
            let pos_term = (pos_sum / n_pos.maximum(1.0)?)?;
            let neg_term = (neg_sum / n_neg.maximum(1.0)?)?;
            (pos_term + (neg_term * beta)?)?
        }
    };
    let per_sample = per_bc.mean(1)?;
    let per_class = per_bc.mean(0)?;
    let total = per_sample.mean(0)?;
    Ok(LossOut {
        total,
        per_sample,
        per_class,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::Device;

    fn t(v: &[f32], shape: (usize, usize, usize, usize)) -> Tensor {
        Tensor::from_slice(v, shape, &Device::Cpu).unwrap()
    }

    /// One class, 2 × 2 cells: logits [0, ln 3, −ln 3, 2], targets [1, 0, 0, 1].
    /// Positives: −log σ(0) = ln 2, −log σ(2) = ln(1 + e^−2); mean 0.410038.
    /// Negatives: −log(1 − σ(ln 3)) = ln 4, −log(1 − σ(−ln 3)) = ln(4/3); mean 0.836988.
    #[test]
    fn the_loss_matches_a_hand_worked_case() {
        let l3 = 3f32.ln();
        let x = t(&[0.0, l3, -l3, 2.0], (1, 1, 2, 2));
        let y = t(&[1.0, 0.0, 0.0, 1.0], (1, 1, 2, 2));
        let pos = (2f64.ln() + (1.0 + (-2f64).exp()).ln()) / 2.0;
        let neg = (4f64.ln() + (4.0f64 / 3.0).ln()) / 2.0;
        assert!((pos - 0.410038).abs() < 1e-6 && (neg - 0.836988).abs() < 1e-6);
        let v = |k, b| {
            loss(&x, &y, k, b)
                .unwrap()
                .total
                .to_scalar::<f32>()
                .unwrap() as f64
        };
        assert!((v(LossKind::SizeNormalisedBce, 0.5) - (pos + 0.5 * neg)).abs() < 1e-5);
        assert!((v(LossKind::SizeNormalisedBce, 1.0) - (pos + neg)).abs() < 1e-5);
        // Plain BCE: the mean of all four cell terms, (2 pos + 2 neg) / 4 = 0.623513.
        assert!((v(LossKind::Bce, 0.5) - (pos + neg) / 2.0).abs() < 1e-5);
        assert!((v(LossKind::Bce, 0.5) - 0.623513).abs() < 1e-5);
    }

    #[test]
    fn a_class_without_positives_keeps_only_the_negative_term_and_means_are_per_class() {
        // Two classes; class 1 has no positive. Batch of one.
        let x = t(&[0.0, 0.0, 0.0, 0.0, 1.0, -1.0, 1.0, -1.0], (1, 2, 2, 2));
        let y = t(&[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], (1, 2, 2, 2));
        let out = loss(&x, &y, LossKind::SizeNormalisedBce, 1.0).unwrap();
        let ln2 = 2f64.ln();
        let c0 = ln2 + ln2; // one positive at logit 0, three negatives at logit 0
        let c1 = ((1.0 + 1f64.exp()).ln() + (1.0 + (-1f64).exp()).ln()) / 2.0;
        let pc = out.per_class.to_vec1::<f32>().unwrap();
        assert!((pc[0] as f64 - c0).abs() < 1e-5 && (pc[1] as f64 - c1).abs() < 1e-5);
        let tot = out.total.to_scalar::<f32>().unwrap() as f64;
        assert!((tot - (c0 + c1) / 2.0).abs() < 1e-5);
    }

    #[test]
    fn large_logits_stay_finite() {
        let x = t(&[80.0, -80.0, 80.0, -80.0], (1, 1, 2, 2));
        let y = t(&[1.0, 0.0, 0.0, 1.0], (1, 1, 2, 2));
        let v = loss(&x, &y, LossKind::SizeNormalisedBce, 1.0)
            .unwrap()
            .total
            .to_scalar::<f32>()
            .unwrap();
        assert!((v - 80.0).abs() < 1e-3, "{v}");
    }
}
