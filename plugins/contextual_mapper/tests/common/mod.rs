//! Fixture models, cards, episodes and observations for the plugin's tests.
//!
//! A fixture model ignores its inputs numerically (they pass through zero weights,
//! so ONNX Runtime still needs all three with the right shapes) and outputs a fixed
//! `logits` pattern: `logits = pattern + 0 · (Conv(context) + mean(rgb) + mean(depth))`.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

use contextual_mapper::{ContextualMapper, ContextualParams};
use navlab_plugin_api::abi_stable::std_types::{RSlice, RString, RVec};
use navlab_plugin_api::{CameraInfo, Component, EpisodeInfo, Observation, Pose2};
use onnx_graph::{Attr, Graph};

/// The shapes of a fixture.
#[derive(Debug, Clone)]
pub struct Spec {
    pub classes: Vec<&'static str>,
    /// 0 big, 1 small, 2 context.
    pub groups: Vec<u8>,
    pub height: usize,
    pub width: usize,
    /// Context side (twice the output side: the Conv has stride 2).
    pub out_size: usize,
    pub res: f64,
}

impl Spec {
    /// Four classes (two goal classes), a 16 × 12 camera, 8 × 8 outputs at 5 cm.
    pub fn small() -> Spec {
        Spec {
            classes: vec!["chair", "table", "mug", "sink"],
            groups: vec![0, 2, 1, 2],
            height: 12,
            width: 16,
            out_size: 8,
            res: 0.05,
        }
    }

    pub fn goals(&self) -> Vec<&'static str> {
        let mut g: Vec<&str> = Vec::new();
        for want in [0u8, 1] {
            for (c, &k) in self.classes.iter().zip(&self.groups) {
                if k == want {
                    g.push(c);
                }
            }
        }
        g
    }

    pub fn context_size(&self) -> usize {
        self.out_size * 2
    }
}

/// The ONNX bytes of a fixture whose output is `pattern` (`goals × M × M`).
/// `context_size` overrides the context input's declared side (to make a model that
/// disagrees with its card).
pub fn model_bytes(spec: &Spec, pattern: &[f32], context_size: Option<usize>) -> Vec<u8> {
    model_bytes_with(spec, pattern, context_size, None)
}

/// [`model_bytes`] with the context Conv's weights given (`goals × classes × k × k`,
/// k = context side / output side) instead of zeros.
pub fn model_bytes_with(
    spec: &Spec,
    pattern: &[f32],
    context_size: Option<usize>,
    conv_w: Option<&[f32]>,
) -> Vec<u8> {
    let (h, w) = (spec.height as i64, spec.width as i64);
    let c_in = spec.classes.len() as i64;
    let c_out = spec.goals().len() as i64;
    let m = spec.out_size as i64;
    assert_eq!(pattern.len() as i64, c_out * m * m);
    let s = context_size.unwrap_or(spec.context_size()) as i64;
    let mut g = Graph::new("fixture");
    let rgb = g.input("rgb", &[1, 3, h, w]);
    let depth = g.input("depth", &[1, 1, h, w]);
    let ctx = g.input("context", &[1, c_in, s, s]);
    // Kernel = stride = context side / output side.
    let st = s / m;
    let zeros = vec![0.0; (c_out * c_in * st * st) as usize];
    let cw = g.init_f32("conv.w", &[c_out, c_in, st, st], conv_w.unwrap_or(&zeros));
    let cb = g.init_f32("conv.b", &[c_out], &vec![0.0; c_out as usize]);
    let conv = g.op(
        "Conv",
        &[&ctx, &cw, &cb],
        &[
            Attr::ints("strides", &[st, st]),
            Attr::ints("kernel_shape", &[st, st]),
        ],
    );
    let mr = g.op("ReduceMean", &[&rgb], &[]);
    let md = g.op("ReduceMean", &[&depth], &[]);
    let sum = g.op("Add", &[&mr, &md], &[]);
    let zero = g.init_f32("zero", &[1], &[0.0]);
    let z = g.op("Mul", &[&sum, &zero], &[]);
    let y = g.op("Add", &[&conv, &z], &[]);
    let p = g.init_f32("pattern", &[1, c_out, m, m], pattern);
    g.node("Add", &[&y, &p], &["logits"], &[]);
    g.output("logits", &[1, c_out, m, m]);
    g.to_bytes().expect("the fixture graph is well formed")
}

/// A card for `spec` pointing at `onnx` (relative to the card).
pub fn card_text(spec: &Spec, onnx: &str, context_input: &str) -> String {
    let q = |v: &[&str]| {
        v.iter()
            .map(|c| format!("\"{c}\""))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let (h, w, m, s) = (spec.height, spec.width, spec.out_size, spec.context_size());
    format!(
        r#"format = 1
name = "fixture"
onnx = "{onnx}"
description = "a test fixture"
pretrained = false
context_input = "{context_input}"

[inputs]
rgb = {{ name = "rgb", shape = [1, 3, {h}, {w}] }}
depth = {{ name = "depth", shape = [1, 1, {h}, {w}] }}
context = {{ name = "context", shape = [1, {c_in}, {s}, {s}] }}

[outputs]
logits = {{ name = "logits", shape = [1, {c_out}, {m}, {m}] }}

[map]
input_classes = [{classes}]
output_classes = [{goals}]
context_res = {res}
map_res = {res}

[training]
command = "none"
seed = 0
[training.held_out]
bce = 0.0
"#,
        c_in = spec.classes.len(),
        c_out = spec.goals().len(),
        classes = q(&spec.classes),
        goals = q(&spec.goals()),
        res = spec.res,
    )
}

/// A fresh folder for one test.
pub fn scratch(test: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("contextual_mapper")
        .join(test);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("can create a scratch folder");
    d
}

/// Writes a fixture model and its card into `dir`; returns the card's path.
pub fn write_fixture(dir: &Path, spec: &Spec, pattern: &[f32]) -> PathBuf {
    std::fs::write(dir.join("fixture.onnx"), model_bytes(spec, pattern, None)).unwrap();
    let card = dir.join("fixture.toml");
    std::fs::write(&card, card_text(spec, "fixture.onnx", "map")).unwrap();
    card
}

/// A pattern of one constant per output channel.
pub fn constant_pattern(spec: &Spec, per_channel: &[f32]) -> Vec<f32> {
    let m2 = spec.out_size * spec.out_size;
    per_channel
        .iter()
        .flat_map(|&v| std::iter::repeat_n(v, m2))
        .collect()
}

/// Parameters for a fixture: its card, a small map.
pub fn params(card: &Path) -> ContextualParams {
    let mut p = ContextualParams {
        model: card.display().to_string(),
        ..ContextualParams::default()
    };
    p.detector.map_size = 128;
    p.detector.resolution = 0.05;
    p
}

pub fn mapper(params: ContextualParams) -> ContextualMapper {
    match ContextualMapper::new(params) {
        Ok(m) => m,
        Err(e) => panic!("the mapper could not be built: {e}"),
    }
}

pub fn episode(spec: &Spec) -> EpisodeInfo {
    EpisodeInfo {
        classes: spec.classes.iter().map(|c| RString::from(*c)).collect(),
        class_groups: RVec::from(spec.groups.clone()),
        goal_class: 0,
        camera: CameraInfo {
            width: spec.width as u32,
            height: spec.height as u32,
            hfov_deg: 79.0,
            height_m: 0.88,
            min_depth: 0.5,
            max_depth: 5.0,
        },
        forward_step: 0.25,
        turn_deg: 30.0,
        agent_radius: 0.18,
        max_steps: 500,
        seed: 0,
    }
}

/// One frame's sensors; depth at the far clip everywhere (nothing seen, so the
/// detector map stays empty).
pub struct Frame {
    pub rgb: Vec<u8>,
    pub depth: Vec<f32>,
    pub labels: Vec<u16>,
}

impl Frame {
    pub fn blank(spec: &Spec) -> Frame {
        let n = spec.width * spec.height;
        Frame {
            rgb: vec![0; 3 * n],
            depth: vec![5.0; n],
            labels: vec![0; n],
        }
    }

    pub fn obs(&self, spec: &Spec, pose: Pose2, step: u32) -> Observation<'_> {
        Observation {
            width: spec.width as u32,
            height: spec.height as u32,
            rgb: RSlice::from_slice(&self.rgb),
            depth: RSlice::from_slice(&self.depth),
            labels: RSlice::from_slice(&self.labels),
            detections: RSlice::from_slice(&[]),
            pose,
            goal_class: 0,
            step,
        }
    }
}
