//! The exported ONNX graph computes what the candle network computes: random
//! (seeded) weights, one random input, candle vs ONNX Runtime, max |Δ| ≤ 1e-4.
//! Needs ONNX Runtime 1.32 (`pip install onnxruntime==1.32.0`, or `ORT_DYLIB_PATH`),
//! found by the plugin's `contextual_mapper::ort_runtime`; without it the test
//! fails with the install command.

use std::time::Instant;

use contextual_train::model::{Batch, Net, CTX, OUT, RGB_H, RGB_W};
use ort::session::Session;
use ort::value::Tensor as OrtTensor;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_inputs(c_in: usize, seed: u64) -> (Vec<f32>, Vec<f32>, Vec<f32>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let px = RGB_H * RGB_W;
    let rgb: Vec<f32> = (0..3 * px).map(|_| rng.random::<f32>()).collect();
    let depth: Vec<f32> = (0..px).map(|_| rng.random_range(0.1f32..6.0)).collect();
    let context: Vec<f32> = (0..c_in * CTX * CTX)
        .map(|_| if rng.random::<f32>() < 0.05 { 1.0 } else { 0.0 })
        .collect();
    (rgb, depth, context)
}

fn max_abs_diff(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max)
}

#[test]
fn onnx_runtime_matches_candle() {
    let (c_in, c_out) = (26, 12);
    let net = Net::new(c_in, c_out, 11).unwrap();
    let (rgb, depth, context) = random_inputs(c_in, 5);
    let batch = Batch::new(rgb.clone(), depth.clone(), context.clone(), c_in).unwrap();
    let fast = net.forward(&batch).unwrap();
    assert_eq!(fast.dims(), &[1, c_out, OUT, OUT]);
    let fast = fast.flatten_all().unwrap().to_vec1::<f32>().unwrap();
    let reference = net
        .forward_reference(&batch)
        .unwrap()
        .flatten_all()
        .unwrap()
        .to_vec1::<f32>()
        .unwrap();
    let scale = reference.iter().map(|v| v.abs()).fold(0.0, f32::max);
    assert!(scale > 1e-3, "degenerate output (max |logit| {scale})");
    let d = max_abs_diff(&fast, &reference);
    assert!(
        d <= 1e-4,
        "im2col path vs plain convolutions: max |diff| {d}"
    );

    let dir = std::env::temp_dir().join(format!("contextual_parity_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("parity.onnx");
    contextual_train::export::save(&net, &path, &[("navlab.test", "parity")]).unwrap();

    let mut session: Session =
        contextual_mapper::ort_runtime::session(&path, 1).unwrap_or_else(|e| panic!("{e}"));
    let names: Vec<String> = session
        .inputs()
        .iter()
        .map(|i| i.name().to_string())
        .collect();
    assert_eq!(names, ["rgb", "depth", "context"]);
    let run = |session: &mut Session| -> Vec<f32> {
        let inputs = ort::inputs![
            "rgb" => OrtTensor::from_array(([1usize, 3, RGB_H, RGB_W], rgb.clone())).unwrap(),
            "depth" => OrtTensor::from_array(([1usize, 1, RGB_H, RGB_W], depth.clone())).unwrap(),
            "context" => OrtTensor::from_array(([1usize, c_in, CTX, CTX], context.clone())).unwrap(),
        ];
        let out = session.run(inputs).unwrap();
        let (shape, data) = out["logits"].try_extract_tensor::<f32>().unwrap();
        assert_eq!(&shape[..], &[1, c_out as i64, OUT as i64, OUT as i64]);
        data.to_vec()
    };
    let onnx = run(&mut session);
    let d = max_abs_diff(&onnx, &reference);
    println!("max |logit| {scale:.3}, candle vs ONNX Runtime max |diff| {d:.2e}");
    assert!(d <= 1e-4, "candle vs ONNX Runtime: max |diff| {d}");

    // One-thread latency, for the record (median of 15 runs).
    let mut times: Vec<f64> = (0..15)
        .map(|_| {
            let t = Instant::now();
            run(&mut session);
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    times.sort_by(|a, b| a.partial_cmp(b).unwrap());
    println!(
        "ONNX Runtime, 1 thread: median {:.2} ms per frame",
        times[7]
    );
    std::fs::remove_dir_all(&dir).ok();
}
