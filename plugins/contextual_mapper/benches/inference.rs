//! ONNX inference per frame on one core: the shipped model (or the card given as
//! the first argument) through ONNX Runtime with one intra-op thread, exactly the
//! call the mapper makes each predicted frame (three input tensors in, the logits
//! out). Inputs are a fixed pseudo-random frame: convolution cost does not depend
//! on the values.
//!
//! Not a criterion bench: `cargo bench -p contextual_mapper --bench inference
//! --no-run`, then run the printed executable with `--bench [CARD]`. Without
//! `--bench` (as under `cargo test --benches`) it runs 3 inferences as a smoke test.
//! Reported: median and range of 5 rounds of 100 inferences, ms per inference.

use std::path::PathBuf;
use std::time::Instant;

use contextual_mapper::Model;
use ort::value::TensorRef;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let full = args.iter().any(|a| a == "--bench");
    let card = args
        .iter()
        .find(|a| !a.starts_with("--"))
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("model/contextual.toml"));
    let mut model = Model::open(&card, 1).unwrap_or_else(|e| panic!("{e}"));
    let d = model.dims;
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 40) as f32 / (1u64 << 24) as f32
    };
    let rgb: Vec<f32> = (0..3 * d.height * d.width).map(|_| next()).collect();
    let depth: Vec<f32> = (0..d.height * d.width)
        .map(|_| 0.5 + 4.5 * next())
        .collect();
    let s = d.context_size;
    let ctx: Vec<f32> = (0..d.context_channels * s * s)
        .map(|_| (next() < 0.05) as u8 as f32)
        .collect();
    let names = (
        model.card.inputs.rgb.name.clone(),
        model.card.inputs.depth.name.clone(),
        model.card.inputs.context.name.clone(),
        model.card.outputs.logits.name.clone(),
    );
    let mut once = || {
        let out = model
            .session
            .run(ort::inputs![
                names.0.as_str() => TensorRef::from_array_view(([1usize, 3, d.height, d.width], &rgb[..])).unwrap(),
                names.1.as_str() => TensorRef::from_array_view(([1usize, 1, d.height, d.width], &depth[..])).unwrap(),
                names.2.as_str() => TensorRef::from_array_view(([1usize, d.context_channels, s, s], &ctx[..])).unwrap(),
            ])
            .unwrap();
        let (_, v) = out[names.3.as_str()].try_extract_tensor::<f32>().unwrap();
        std::hint::black_box(v[0]);
    };
    let (rounds, per) = if full { (5, 100) } else { (1, 3) };
    for _ in 0..10.min(per) {
        once();
    }
    let mut ms = Vec::new();
    for _ in 0..rounds {
        let t = Instant::now();
        for _ in 0..per {
            once();
        }
        ms.push(t.elapsed().as_secs_f64() * 1e3 / per as f64);
    }
    ms.sort_by(f64::total_cmp);
    println!(
        "{}: {:.2} ms per inference (median of {rounds} rounds of {per}; range {:.2} – {:.2}), 1 intra-op thread",
        card.display(),
        ms[ms.len() / 2],
        ms[0],
        ms[ms.len() - 1]
    );
}
