//! candle's gradients of this network are right: for every layer's weight, the
//! directional derivative along a random direction from central differences
//! matches the autograd gradient (this covers the strided convolutions, the
//! padded odd-row convolution, the transposed convolutions, the im2col layers and
//! the split head).

use candle_core::{Device, Tensor};
use contextual_train::loss::{loss, LossKind};
use contextual_train::model::{Batch, Net, CTX, OUT, RGB_H, RGB_W};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[test]
fn autograd_matches_finite_differences_for_every_layer() {
    let (c_in, c_out, b) = (5, 3, 2);
    let net = Net::new(c_in, c_out, 21).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let px = RGB_H * RGB_W;
    let rgb: Vec<f32> = (0..b * 3 * px).map(|_| rng.random()).collect();
    let depth: Vec<f32> = (0..b * px).map(|_| rng.random_range(0.2f32..5.0)).collect();
    let ctx: Vec<f32> = (0..b * c_in * CTX * CTX)
        .map(|_| (rng.random::<f32>() < 0.1) as u8 as f32)
        .collect();
    let tgt: Vec<f32> = (0..b * c_out * OUT * OUT)
        .map(|_| (rng.random::<f32>() < 0.02) as u8 as f32)
        .collect();
    let x = Batch::new(rgb, depth, ctx, c_in).unwrap();
    let y = Tensor::from_vec(tgt, (b, c_out, OUT, OUT), &Device::Cpu).unwrap();
    let f = |net: &Net| -> f64 {
        let l = loss(
            &net.forward(&x).unwrap(),
            &y,
            LossKind::SizeNormalisedBce,
            1.0,
        )
        .unwrap();
        l.total.to_scalar::<f32>().unwrap() as f64
    };
    let l = loss(
        &net.forward(&x).unwrap(),
        &y,
        LossKind::SizeNormalisedBce,
        1.0,
    )
    .unwrap();
    let grads = l.total.backward().unwrap();
    let vars = net.vars();
    let mut bad = Vec::new();
    // Weights only (even indices), each on its own.
    for (k, v) in vars.iter().enumerate().step_by(2) {
        let g = grads.get(v).expect("no gradient").clone();
        let w0 = v.as_tensor().copy().unwrap();
        let n = w0.elem_count();
        let d: Vec<f32> = (0..n).map(|_| rng.random_range(-1.0f32..1.0)).collect();
        let d = Tensor::from_vec(d, w0.shape(), &Device::Cpu).unwrap();
        let analytic = (g * &d)
            .unwrap()
            .sum_all()
            .unwrap()
            .to_scalar::<f32>()
            .unwrap() as f64;
        let eps = 1e-3
            * w0.abs()
                .unwrap()
                .mean_all()
                .unwrap()
                .to_scalar::<f32>()
                .unwrap() as f64;
        let eps = eps.max(1e-5);
        v.set(&(&w0 + (&d * eps).unwrap()).unwrap()).unwrap();
        let lp = f(&net);
        v.set(&(&w0 - (&d * eps).unwrap()).unwrap()).unwrap();
        let lm = f(&net);
        v.set(&w0).unwrap();
        let numeric = (lp - lm) / (2.0 * eps);
        let err = (numeric - analytic).abs();
        // f32 central differences through ReLU kinks are good to about 0.01 here
        // (the plain Linear layers, whose autograd is a matmul, show the same
        // scatter); a wrong gradient is off by far more.
        let ok = err <= 0.05 * analytic.abs().max(numeric.abs()) + 1e-2;
        println!(
            "var {k}: analytic {analytic:.6} numeric {numeric:.6}{}",
            if ok { "" } else { "  <-- BAD" }
        );
        if !ok {
            bad.push(k);
        }
    }
    assert!(bad.is_empty(), "gradient mismatch for variables {bad:?}");
}
