//! The network: the paper's shape plus an aligned context skip.
//!
//! ```text
//! rgb   [B,3,120,160] ─ conv5 s2 (16) ─ conv3 s2 (32) ─ conv3 s2 (32) ─ conv3 s2 (32) ─┐ [32,8,10]
//! depth [B,1,120,160] ─ conv5 s2 (8)  ─ conv3 s2 (16) ─ conv3 s2 (16) ─ conv3 s2 (16) ─┤ [16,8,10]
//!                                     concat [48,8,10] ─ conv3 s2 (32) [32,4,5] ─ flatten ─ fc 640→128 ─┐
//! context [B,C_in,128,128] ─ 5 × conv3 s2 (32,32,32,32,16) [16,4,4] ─ flatten ─ fc 256→128 (z) ───────┤
//!                            concat 256 ─ fc 256→256 ─ fc 256→512 ─ reshape [32,4,4]
//!                            ─ 4 × convT4 s2 (32,32,16,16) [16,64,64]
//!   skip (our addition): concat with context[:, :, 0:64, 32:96] ─ conv3 (32) ─ conv3 (C_out) = logits
//! ```
//!
//! Every convolution and linear layer but the last is followed by a ReLU. The skip:
//! the output square (agent at its bottom centre, 64 × 5 cm) is exactly rows 0..64,
//! columns 32..96 of the context crop (agent at its centre, same 5 cm cells), so
//! the decoder's 64 × 64 features are concatenated with that slice of the context
//! before two 3 × 3 convolutions. This lets the network place objects on the
//! receptacles it sees in the context map cell-accurately, which a 4 × 4 bottleneck
//! cannot do.
//!
//! Only ops with a 1:1 ONNX counterpart are used (Conv, ConvTranspose, Relu, Gemm
//! with transB = 1, Flatten/Reshape, Concat, Slice); [`crate::export`] writes the
//! same graph. Weights are created from a ChaCha8 generator (He-uniform, zero
//! biases), so a seed fixes the initial network.
//!
//! Training speed: every convolution is an im2col and a matrix product
//! ([`crate::conv`]: candle's own CPU convolution gradients are direct loops). The
//! first layer of each encoder and the context half of the head's first
//! convolution go further: their inputs are constant, so their im2col matrices are
//! built once per batch ([`Batch`]) and need no gradient. Both compute the same
//! function as the ONNX graph's `Conv` / `ConvTranspose`.

use candle_core::{DType, Device, Result, Tensor, Var, D};
use candle_nn::VarMap;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Input and output sizes (fixed by the contract).
pub const RGB_H: usize = 120;
pub const RGB_W: usize = 160;
pub const CTX: usize = 128;
pub const OUT: usize = 64;
/// Column of the context crop where the output square starts.
pub const SKIP_COL: usize = 32;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LayerKind {
    Conv,
    ConvTranspose,
    Linear,
}

/// One layer's description, in forward order (also the export's order).
#[derive(Debug, Clone)]
pub struct LayerSpec {
    pub name: &'static str,
    pub kind: LayerKind,
    pub c_in: usize,
    pub c_out: usize,
    pub k: usize,
    pub stride: usize,
    pub pad: usize,
    /// Extra zero rows padded at the bottom (ONNX `pads` = [p, p, p + extra, p]).
    pub extra_bottom: usize,
}

const fn conv(name: &'static str, c_in: usize, c_out: usize, k: usize, stride: usize) -> LayerSpec {
    LayerSpec {
        name,
        kind: LayerKind::Conv,
        c_in,
        c_out,
        k,
        stride,
        pad: k / 2,
        extra_bottom: 0,
    }
}

/// A stride-2 3 × 3 conv on an input of odd height and even width (15 × 20): one
/// extra zero row at the bottom makes both sides even. (candle's convolution
/// gradient derives the output padding of its transposed convolution from the
/// height alone, so odd × even inputs to a strided conv cannot be trained.)
const fn conv_odd_rows(name: &'static str, c_in: usize, c_out: usize) -> LayerSpec {
    LayerSpec {
        name,
        kind: LayerKind::Conv,
        c_in,
        c_out,
        k: 3,
        stride: 2,
        pad: 1,
        extra_bottom: 1,
    }
}

const fn convt(name: &'static str, c_in: usize, c_out: usize) -> LayerSpec {
    LayerSpec {
        name,
        kind: LayerKind::ConvTranspose,
        c_in,
        c_out,
        k: 4,
        stride: 2,
        pad: 1,
        extra_bottom: 0,
    }
}

const fn fc(name: &'static str, c_in: usize, c_out: usize) -> LayerSpec {
    LayerSpec {
        name,
        kind: LayerKind::Linear,
        c_in,
        c_out,
        k: 1,
        stride: 1,
        pad: 0,
        extra_bottom: 0,
    }
}

/// The layer list for `c_in` context and `c_out` output classes.
pub fn layer_specs(c_in: usize, c_out: usize) -> Vec<LayerSpec> {
    vec![
        conv("rgb.conv1", 3, 16, 5, 2),
        conv("rgb.conv2", 16, 32, 3, 2),
        conv("rgb.conv3", 32, 32, 3, 2),
        conv_odd_rows("rgb.conv4", 32, 32),
        conv("depth.conv1", 1, 8, 5, 2),
        conv("depth.conv2", 8, 16, 3, 2),
        conv("depth.conv3", 16, 16, 3, 2),
        conv_odd_rows("depth.conv4", 16, 16),
        conv("obs.conv", 48, 32, 3, 2),
        fc("obs.fc", 32 * 4 * 5, 128),
        conv("ctx.conv1", c_in, 32, 3, 2),
        conv("ctx.conv2", 32, 32, 3, 2),
        conv("ctx.conv3", 32, 32, 3, 2),
        conv("ctx.conv4", 32, 32, 3, 2),
        conv("ctx.conv5", 32, 16, 3, 2),
        fc("ctx.fc", 16 * 4 * 4, 128),
        fc("mix.fc1", 256, 256),
        fc("mix.fc2", 256, 32 * 4 * 4),
        convt("dec.up1", 32, 32),
        convt("dec.up2", 32, 32),
        convt("dec.up3", 32, 16),
        convt("dec.up4", 16, 16),
        conv("head.conv1", 16 + c_in, 32, 3, 1),
        conv("head.conv2", 32, c_out, 3, 1),
    ]
}

impl LayerSpec {
    pub fn weight_shape(&self) -> Vec<usize> {
        match self.kind {
            LayerKind::Conv => vec![self.c_out, self.c_in, self.k, self.k],
            // ONNX ConvTranspose and candle: [C_in, C_out, kH, kW].
            LayerKind::ConvTranspose => vec![self.c_in, self.c_out, self.k, self.k],
            LayerKind::Linear => vec![self.c_out, self.c_in],
        }
    }

    fn fan_in(&self) -> usize {
        match self.kind {
            LayerKind::Conv | LayerKind::Linear => self.c_in * self.k * self.k,
            // Each output of a stride-2, 4 × 4 transposed conv sees 2 × 2 taps per input channel.
            LayerKind::ConvTranspose => self.c_in * (self.k / self.stride) * (self.k / self.stride),
        }
    }
}

struct Layer {
    spec: LayerSpec,
    w: Var,
    b: Var,
}

impl Layer {
    fn bias4(&self) -> Result<Tensor> {
        self.b.as_tensor().reshape((1, self.spec.c_out, 1, 1))
    }

    fn forward(&self, x: &Tensor) -> Result<Tensor> {
        let s = &self.spec;
        match s.kind {
            LayerKind::Conv => crate::conv::conv2d(
                x,
                self.w.as_tensor(),
                s.stride,
                [s.pad, s.pad + s.extra_bottom, s.pad, s.pad],
            )?
            .broadcast_add(&self.bias4()?),
            LayerKind::ConvTranspose => {
                crate::conv::conv_transpose2d(x, self.w.as_tensor(), s.stride, s.pad)?
                    .broadcast_add(&self.bias4()?)
            }
            LayerKind::Linear => x
                .matmul(&self.w.as_tensor().t()?)?
                .broadcast_add(self.b.as_tensor()),
        }
    }

    /// A convolution of a constant input given as its im2col matrix
    /// `[B, Ho·Wo, C_in·k·k]` (see [`im2col`]), weight columns `c0..c0+n`.
    fn forward_cols(
        &self,
        cols: &Tensor,
        c0: usize,
        n: usize,
        ho: usize,
        wo: usize,
    ) -> Result<Tensor> {
        let s = &self.spec;
        let b = cols.dim(0)?;
        let w = self
            .w
            .as_tensor()
            .narrow(1, c0, n)?
            .reshape((s.c_out, n * s.k * s.k))?;
        // [B, HoWo, K] x [K, C_out] -> [B, HoWo, C_out] -> [B, C_out, Ho, Wo]
        let y = cols.broadcast_matmul(&w.t()?)?;
        y.transpose(1, 2)?.reshape((b, s.c_out, ho, wo))
    }
}

/// `(name, shape, row-major values)` of one parameter tensor.
pub type NamedParam = (String, Vec<usize>, Vec<f32>);

/// im2col of a `[C, H, W]` channel-major image for a `k × k` convolution with
/// `stride` and zero padding `pad`: `[Ho·Wo, C·k·k]` row-major, column index
/// `(c·k + ky)·k + kx` (the order of a flattened `[C_out, C, k, k]` weight).
#[allow(clippy::too_many_arguments)]
pub fn im2col(
    src: &[f32],
    c: usize,
    h: usize,
    w: usize,
    k: usize,
    stride: usize,
    pad: usize,
    out: &mut Vec<f32>,
) -> (usize, usize) {
    let g = crate::conv::Geometry {
        c,
        h,
        w,
        k,
        stride,
        pad: [pad; 4],
    };
    let (ho, wo) = g.out();
    out.clear();
    out.resize(ho * wo * g.cols(), 0.0);
    g.im2col_into(src, out);
    (ho, wo)
}

/// A batch of network inputs.
pub struct Batch {
    pub rgb: Tensor,
    pub depth: Tensor,
    pub context: Tensor,
    /// im2col matrices of the inputs for the first layers (see the module doc).
    pub rgb_cols: Tensor,
    pub depth_cols: Tensor,
    pub ctx_cols: Tensor,
    pub skip_cols: Tensor,
}

impl Batch {
    /// From flat f32 arrays: `rgb` [B,3,120,160] (value / 255), `depth` [B,1,120,160]
    /// metres, `context` [B,C,128,128] 0/1.
    pub fn new(rgb: Vec<f32>, depth: Vec<f32>, context: Vec<f32>, c_in: usize) -> Result<Self> {
        let dev = Device::Cpu;
        let b = depth.len() / (RGB_H * RGB_W);
        // Per sample (in parallel): the im2col matrices of the constant inputs.
        let per: Vec<[Vec<f32>; 4]> = (0..b)
            .into_par_iter()
            .map(|i| {
                let mut m: [Vec<f32>; 4] = Default::default();
                let r = &rgb[i * 3 * RGB_H * RGB_W..(i + 1) * 3 * RGB_H * RGB_W];
                im2col(r, 3, RGB_H, RGB_W, 5, 2, 2, &mut m[0]);
                let d = &depth[i * RGB_H * RGB_W..(i + 1) * RGB_H * RGB_W];
                im2col(d, 1, RGB_H, RGB_W, 5, 2, 2, &mut m[1]);
                let x = &context[i * c_in * CTX * CTX..(i + 1) * c_in * CTX * CTX];
                im2col(x, c_in, CTX, CTX, 3, 2, 1, &mut m[2]);
                let mut skip = vec![0f32; c_in * OUT * OUT];
                for ch in 0..c_in {
                    for r in 0..OUT {
                        let src = ch * CTX * CTX + r * CTX + SKIP_COL;
                        skip[ch * OUT * OUT + r * OUT..ch * OUT * OUT + (r + 1) * OUT]
                            .copy_from_slice(&x[src..src + OUT]);
                    }
                }
                im2col(&skip, c_in, OUT, OUT, 3, 1, 1, &mut m[3]);
                m
            })
            .collect();
        let cat =
            |k: usize| -> Vec<f32> { per.iter().flat_map(|m| m[k].iter().copied()).collect() };
        let (rc, dc, cc, sc) = (cat(0), cat(1), cat(2), cat(3));
        let rows = |v: Vec<f32>, n: usize| -> Result<Tensor> {
            let k = v.len() / (b * n);
            Tensor::from_vec(v, (b, n, k), &dev)
        };
        Ok(Batch {
            rgb_cols: rows(rc, 60 * 80)?,
            depth_cols: rows(dc, 60 * 80)?,
            ctx_cols: rows(cc, 64 * 64)?,
            skip_cols: rows(sc, OUT * OUT)?,
            rgb: Tensor::from_vec(rgb, (b, 3, RGB_H, RGB_W), &dev)?,
            depth: Tensor::from_vec(depth, (b, 1, RGB_H, RGB_W), &dev)?,
            context: Tensor::from_vec(context, (b, c_in, CTX, CTX), &dev)?,
        })
    }

    pub fn len(&self) -> usize {
        self.rgb.dims()[0]
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

pub struct Net {
    pub c_in: usize,
    pub c_out: usize,
    layers: Vec<Layer>,
    pub varmap: VarMap,
}

/// A deterministic He-uniform initialisation from `seed`.
fn init_layer(spec: &LayerSpec, rng: &mut ChaCha8Rng) -> Result<(Tensor, Tensor)> {
    let shape = spec.weight_shape();
    let n: usize = shape.iter().product();
    let a = (6.0 / spec.fan_in() as f64).sqrt();
    let w: Vec<f32> = (0..n).map(|_| rng.random_range(-a..a) as f32).collect();
    let w = Tensor::from_vec(w, shape, &Device::Cpu)?;
    let b = Tensor::zeros(spec.c_out, DType::F32, &Device::Cpu)?;
    Ok((w, b))
}

impl Net {
    pub fn new(c_in: usize, c_out: usize, seed: u64) -> Result<Self> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let varmap = VarMap::new();
        let mut layers = Vec::new();
        {
            let mut data = varmap.data().lock().unwrap();
            for spec in layer_specs(c_in, c_out) {
                let (w, b) = init_layer(&spec, &mut rng)?;
                let (w, b) = (Var::from_tensor(&w)?, Var::from_tensor(&b)?);
                data.insert(format!("{}.weight", spec.name), w.clone());
                data.insert(format!("{}.bias", spec.name), b.clone());
                layers.push(Layer { spec, w, b });
            }
        }
        Ok(Net {
            c_in,
            c_out,
            layers,
            varmap,
        })
    }

    /// The trainable variables, in layer order (weight, bias, ...).
    pub fn vars(&self) -> Vec<Var> {
        self.layers
            .iter()
            .flat_map(|l| [l.w.clone(), l.b.clone()])
            .collect()
    }

    /// The trainable variables with their names (`LAYER.weight`, `LAYER.bias`), in
    /// layer order.
    pub fn named_vars(&self) -> Vec<(String, Var)> {
        self.layers
            .iter()
            .flat_map(|l| {
                [
                    (format!("{}.weight", l.spec.name), l.w.clone()),
                    (format!("{}.bias", l.spec.name), l.b.clone()),
                ]
            })
            .collect()
    }

    pub fn parameter_count(&self) -> usize {
        self.vars().iter().map(|v| v.elem_count()).sum()
    }

    /// `(name, shape, values)` of every layer's weight and bias, in layer order.
    pub fn named_params(&self) -> Result<Vec<NamedParam>> {
        let mut out = Vec::new();
        for l in &self.layers {
            for (suffix, v) in [("weight", &l.w), ("bias", &l.b)] {
                let t = v.as_tensor();
                out.push((
                    format!("{}.{suffix}", l.spec.name),
                    t.dims().to_vec(),
                    t.flatten_all()?.to_vec1::<f32>()?,
                ));
            }
        }
        Ok(out)
    }

    pub fn specs(&self) -> Vec<LayerSpec> {
        self.layers.iter().map(|l| l.spec.clone()).collect()
    }

    fn layer(&self, name: &str) -> &Layer {
        self.layers
            .iter()
            .find(|l| l.spec.name == name)
            .unwrap_or_else(|| panic!("no layer {name}"))
    }

    /// Logits `[B, C_out, 64, 64]`.
    pub fn forward(&self, x: &Batch) -> Result<Tensor> {
        let l = |n: &str| self.layer(n);
        let relu = |t: Tensor| t.relu();
        let b = x.len();
        // RGB and depth encoders.
        let mut r = relu(l("rgb.conv1").forward_cols(&x.rgb_cols, 0, 3, 60, 80)?)?;
        for n in ["rgb.conv2", "rgb.conv3", "rgb.conv4"] {
            r = relu(l(n).forward(&r)?)?;
        }
        let mut d = relu(l("depth.conv1").forward_cols(&x.depth_cols, 0, 1, 60, 80)?)?;
        for n in ["depth.conv2", "depth.conv3", "depth.conv4"] {
            d = relu(l(n).forward(&d)?)?;
        }
        let o = Tensor::cat(&[&r, &d], 1)?;
        let o = relu(l("obs.conv").forward(&o)?)?;
        let o = relu(l("obs.fc").forward(&o.flatten_from(1)?)?)?;
        // Context encoder.
        let mut c = relu(l("ctx.conv1").forward_cols(&x.ctx_cols, 0, self.c_in, 64, 64)?)?;
        for n in ["ctx.conv2", "ctx.conv3", "ctx.conv4", "ctx.conv5"] {
            c = relu(l(n).forward(&c)?)?;
        }
        let z = relu(l("ctx.fc").forward(&c.flatten_from(1)?)?)?;
        // Mixing MLP and decoder.
        let m = Tensor::cat(&[&o, &z], D::Minus1)?;
        let m = relu(l("mix.fc1").forward(&m)?)?;
        let m = relu(l("mix.fc2").forward(&m)?)?;
        let mut u = m.reshape((b, 32, 4, 4))?;
        for n in ["dec.up1", "dec.up2", "dec.up3", "dec.up4"] {
            u = relu(l(n).forward(&u)?)?;
        }
        // Skip head: conv over concat(u, context slice) = conv_u(u) + conv_ctx(slice).
        let h1 = l("head.conv1");
        let s = &h1.spec;
        let wu = h1.w.as_tensor().narrow(1, 0, 16)?;
        let hu = crate::conv::conv2d(&u, &wu, s.stride, [s.pad; 4])?;
        let hc = h1.forward_cols(&x.skip_cols, 16, self.c_in, OUT, OUT)?;
        let h = relu((hu + hc)?.broadcast_add(&h1.bias4()?)?)?;
        l("head.conv2").forward(&h)
    }

    /// The same function computed with plain convolutions on the raw inputs (the
    /// ONNX graph's form); used by tests to check the im2col shortcuts.
    pub fn forward_reference(&self, x: &Batch) -> Result<Tensor> {
        let l = |n: &str| self.layer(n);
        let run = |names: &[&str], mut t: Tensor| -> Result<Tensor> {
            for n in names {
                t = l(n).forward(&t)?.relu()?;
            }
            Ok(t)
        };
        let b = x.len();
        let r = run(
            &["rgb.conv1", "rgb.conv2", "rgb.conv3", "rgb.conv4"],
            x.rgb.clone(),
        )?;
        let d = run(
            &["depth.conv1", "depth.conv2", "depth.conv3", "depth.conv4"],
            x.depth.clone(),
        )?;
        let o = run(&["obs.conv"], Tensor::cat(&[&r, &d], 1)?)?;
        let o = run(&["obs.fc"], o.flatten_from(1)?)?;
        let c = run(
            &[
                "ctx.conv1",
                "ctx.conv2",
                "ctx.conv3",
                "ctx.conv4",
                "ctx.conv5",
            ],
            x.context.clone(),
        )?;
        let z = run(&["ctx.fc"], c.flatten_from(1)?)?;
        let m = run(&["mix.fc1", "mix.fc2"], Tensor::cat(&[&o, &z], 1)?)?;
        let u = run(
            &["dec.up1", "dec.up2", "dec.up3", "dec.up4"],
            m.reshape((b, 32, 4, 4))?,
        )?;
        let slice = x.context.narrow(2, 0, OUT)?.narrow(3, SKIP_COL, OUT)?;
        let h = run(&["head.conv1"], Tensor::cat(&[&u, &slice], 1)?)?;
        l("head.conv2").forward(&h)
    }
}
