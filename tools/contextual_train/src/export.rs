//! ONNX export of [`Net`] with `onnx_graph`: the same function as
//! [`Net::forward_reference`], batch 1, input names `rgb`, `depth`, `context` and
//! output `logits` (the contract's).

use std::path::Path;

use anyhow::{anyhow, Result};
use onnx_graph::{Attr, Graph};

use crate::model::{LayerKind, LayerSpec, NamedParam, Net, CTX, OUT, RGB_H, RGB_W, SKIP_COL};

fn layer(g: &mut Graph, spec: &LayerSpec, params: &Params, x: &str) -> String {
    let w = params.init(g, &format!("{}.weight", spec.name));
    let b = params.init(g, &format!("{}.bias", spec.name));
    let (k, s, p) = (spec.k as i64, spec.stride as i64, spec.pad as i64);
    let e = spec.extra_bottom as i64;
    match spec.kind {
        LayerKind::Conv => g.op(
            "Conv",
            &[x, &w, &b],
            &[
                Attr::ints("kernel_shape", &[k, k]),
                Attr::ints("strides", &[s, s]),
                Attr::ints("pads", &[p, p, p + e, p]),
            ],
        ),
        LayerKind::ConvTranspose => g.op(
            "ConvTranspose",
            &[x, &w, &b],
            &[
                Attr::ints("kernel_shape", &[k, k]),
                Attr::ints("strides", &[s, s]),
                Attr::ints("pads", &[p, p, p, p]),
            ],
        ),
        LayerKind::Linear => g.op("Gemm", &[x, &w, &b], &[Attr::int("transB", 1)]),
    }
}

struct Params(Vec<NamedParam>);

impl Params {
    fn init(&self, g: &mut Graph, name: &str) -> String {
        let (_, dims, data) = self
            .0
            .iter()
            .find(|(n, _, _)| n == name)
            .unwrap_or_else(|| panic!("no parameter {name}"));
        let dims: Vec<i64> = dims.iter().map(|&d| d as i64).collect();
        g.init_f32(name, &dims, data)
    }
}

/// The ONNX graph of `net`; `metadata` goes into the model's metadata_props.
pub fn graph(net: &Net, metadata: &[(&str, &str)]) -> Result<Graph> {
    let params = Params(net.named_params()?);
    let specs = net.specs();
    let spec = |n: &str| specs.iter().find(|s| s.name == n).unwrap().clone();
    let mut g = Graph::new("contextual");
    let rgb = g.input("rgb", &[1, 3, RGB_H as i64, RGB_W as i64]);
    let depth = g.input("depth", &[1, 1, RGB_H as i64, RGB_W as i64]);
    let ctx = g.input("context", &[1, net.c_in as i64, CTX as i64, CTX as i64]);
    let chain = |g: &mut Graph, names: &[&str], mut x: String| -> String {
        for n in names {
            let y = layer(g, &spec(n), &params, &x);
            x = g.op("Relu", &[&y], &[]);
        }
        x
    };
    let r = chain(
        &mut g,
        &["rgb.conv1", "rgb.conv2", "rgb.conv3", "rgb.conv4"],
        rgb,
    );
    let d = chain(
        &mut g,
        &["depth.conv1", "depth.conv2", "depth.conv3", "depth.conv4"],
        depth,
    );
    let o = g.op("Concat", &[&r, &d], &[Attr::int("axis", 1)]);
    let o = chain(&mut g, &["obs.conv"], o);
    let o = g.op("Flatten", &[&o], &[Attr::int("axis", 1)]);
    let o = chain(&mut g, &["obs.fc"], o);
    let c = chain(
        &mut g,
        &[
            "ctx.conv1",
            "ctx.conv2",
            "ctx.conv3",
            "ctx.conv4",
            "ctx.conv5",
        ],
        ctx.clone(),
    );
    let c = g.op("Flatten", &[&c], &[Attr::int("axis", 1)]);
    let z = chain(&mut g, &["ctx.fc"], c);
    let m = g.op("Concat", &[&o, &z], &[Attr::int("axis", 1)]);
    let m = chain(&mut g, &["mix.fc1", "mix.fc2"], m);
    let shape = g.init_i64("dec.shape", &[4], &[-1, 32, 4, 4]);
    let u = g.op("Reshape", &[&m, &shape], &[]);
    let u = chain(&mut g, &["dec.up1", "dec.up2", "dec.up3", "dec.up4"], u);
    let starts = g.init_i64("skip.starts", &[2], &[0, SKIP_COL as i64]);
    let ends = g.init_i64("skip.ends", &[2], &[OUT as i64, (SKIP_COL + OUT) as i64]);
    let axes = g.init_i64("skip.axes", &[2], &[2, 3]);
    let slice = g.op("Slice", &[&ctx, &starts, &ends, &axes], &[]);
    let h = g.op("Concat", &[&u, &slice], &[Attr::int("axis", 1)]);
    let h = chain(&mut g, &["head.conv1"], h);
    let s2 = spec("head.conv2");
    let w = params.init(&mut g, "head.conv2.weight");
    let b = params.init(&mut g, "head.conv2.bias");
    let p = s2.pad as i64;
    g.node(
        "Conv",
        &[&h, &w, &b],
        &["logits"],
        &[
            Attr::ints("kernel_shape", &[s2.k as i64, s2.k as i64]),
            Attr::ints("strides", &[1, 1]),
            Attr::ints("pads", &[p, p, p, p]),
        ],
    );
    g.output("logits", &[1, net.c_out as i64, OUT as i64, OUT as i64]);
    for (k, v) in metadata {
        g.metadata(k, v);
    }
    if g.parameter_count() != net.parameter_count() {
        return Err(anyhow!(
            "export wrote {} parameters, the network has {}",
            g.parameter_count(),
            net.parameter_count()
        ));
    }
    Ok(g)
}

pub fn save(net: &Net, path: &Path, metadata: &[(&str, &str)]) -> Result<()> {
    graph(net, metadata)?
        .save(path)
        .map_err(|e| anyhow!("writing {}: {e}", path.display()))
}
