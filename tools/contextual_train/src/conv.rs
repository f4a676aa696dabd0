//! Convolutions as im2col + matrix product, with their own gradients.
//!
//! Why: candle's CPU backward of `conv2d` computes the input gradient with
//! `conv_transpose2d`, and its `conv_transpose2d` is a direct loop of dot products;
//! profiled, those loops were over half of a training step. Here a convolution is
//! `im2col(x) · Wᵀ` and a transposed convolution is `col2im(xᵀ · W)`. `im2col` and
//! `col2im` are adjoint memory rearrangements (each one's gradient is the other),
//! written as candle custom ops; the products are candle matmuls (gemm), whose
//! gradients candle already has. The functions are the same as candle's (and the
//! ONNX graph's) `Conv` / `ConvTranspose`; `tests/gradients.rs` checks the gradients
//! against central differences and `tests/parity.rs` the forward pass against ONNX
//! Runtime.

use candle_core::{CpuStorage, CustomOp1, Layout, Result, Shape, Tensor};
use rayon::prelude::*;

/// The geometry of a convolution over a `[C, H, W]` image: `k × k` taps, stride,
/// zero padding per side (top, bottom, left, right).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Geometry {
    pub c: usize,
    pub h: usize,
    pub w: usize,
    pub k: usize,
    pub stride: usize,
    pub pad: [usize; 4],
}

impl Geometry {
    /// Output height and width of the convolution.
    pub fn out(&self) -> (usize, usize) {
        let [t, b, l, r] = self.pad;
        (
            (self.h + t + b - self.k) / self.stride + 1,
            (self.w + l + r - self.k) / self.stride + 1,
        )
    }

    /// Columns of the im2col matrix: `C · k · k`.
    pub fn cols(&self) -> usize {
        self.c * self.k * self.k
    }

    /// Calls `f(row, col, pixel)` for every in-image tap of image-local im2col
    /// entries: row = output position, col = `(c·k + ky)·k + kx`, pixel = index in
    /// the `[C, H, W]` image.
    #[inline]
    fn for_each_tap(&self, mut f: impl FnMut(usize, usize, usize)) {
        let (ho, wo) = self.out();
        let (k, s) = (self.k, self.stride);
        let (pt, pl) = (self.pad[0] as isize, self.pad[2] as isize);
        for oy in 0..ho {
            for ox in 0..wo {
                let row = oy * wo + ox;
                for ci in 0..self.c {
                    for ky in 0..k {
                        let iy = (oy * s + ky) as isize - pt;
                        if iy < 0 || iy >= self.h as isize {
                            continue;
                        }
                        for kx in 0..k {
                            let ix = (ox * s + kx) as isize - pl;
                            if ix < 0 || ix >= self.w as isize {
                                continue;
                            }
                            let px = (ci * self.h + iy as usize) * self.w + ix as usize;
                            f(row, (ci * k + ky) * k + kx, px);
                        }
                    }
                }
            }
        }
    }

    /// im2col of one image `src` (`[C, H, W]`) into `dst` (`[Ho·Wo, C·k·k]`, zeroed
    /// here).
    pub fn im2col_into(&self, src: &[f32], dst: &mut [f32]) {
        let kk = self.cols();
        dst.iter_mut().for_each(|v| *v = 0.0);
        self.for_each_tap(|row, col, px| dst[row * kk + col] = src[px]);
    }

    /// col2im of one image: the adjoint of [`Geometry::im2col_into`] — every entry of
    /// `src` (`[Ho·Wo, C·k·k]`) is added to the pixel it was read from; `dst`
    /// (`[C, H, W]`) is zeroed here.
    pub fn col2im_into(&self, src: &[f32], dst: &mut [f32]) {
        let kk = self.cols();
        dst.iter_mut().for_each(|v| *v = 0.0);
        self.for_each_tap(|row, col, px| dst[px] += src[row * kk + col]);
    }
}

fn contiguous_f32<'a>(s: &'a CpuStorage, l: &Layout, op: &str) -> Result<&'a [f32]> {
    let v = match s {
        CpuStorage::F32(v) => v,
        _ => candle_core::bail!("{op}: only f32"),
    };
    match l.contiguous_offsets() {
        Some((a, b)) => Ok(&v[a..b]),
        None => candle_core::bail!("{op}: the input must be contiguous"),
    }
}

/// `[B, C, H, W]` → `[B, Ho·Wo, C·k·k]`.
#[derive(Debug, Clone, Copy)]
pub struct Im2Col(pub Geometry);

/// `[B, Ho·Wo, C·k·k]` → `[B, C, H, W]` (the adjoint of [`Im2Col`]).
#[derive(Debug, Clone, Copy)]
pub struct Col2Im(pub Geometry);

impl CustomOp1 for Im2Col {
    fn name(&self) -> &'static str {
        "im2col"
    }

    fn cpu_fwd(&self, s: &CpuStorage, l: &Layout) -> Result<(CpuStorage, Shape)> {
        let g = self.0;
        let dims = l.dims();
        if dims.len() != 4 || dims[1..] != [g.c, g.h, g.w] {
            candle_core::bail!("im2col: input {dims:?}, geometry {g:?}");
        }
        let src = contiguous_f32(s, l, "im2col")?;
        let (ho, wo) = g.out();
        let (n_in, n_out) = (g.c * g.h * g.w, ho * wo * g.cols());
        let mut out = vec![0f32; dims[0] * n_out];
        out.par_chunks_mut(n_out)
            .zip(src.par_chunks(n_in))
            .for_each(|(d, x)| g.im2col_into(x, d));
        Ok((
            CpuStorage::F32(out),
            Shape::from((dims[0], ho * wo, g.cols())),
        ))
    }

    fn bwd(&self, _arg: &Tensor, _res: &Tensor, grad: &Tensor) -> Result<Option<Tensor>> {
        Ok(Some(grad.contiguous()?.apply_op1(Col2Im(self.0))?))
    }
}

impl CustomOp1 for Col2Im {
    fn name(&self) -> &'static str {
        "col2im"
    }

    fn cpu_fwd(&self, s: &CpuStorage, l: &Layout) -> Result<(CpuStorage, Shape)> {
        let g = self.0;
        let (ho, wo) = g.out();
        let dims = l.dims();
        if dims.len() != 3 || dims[1..] != [ho * wo, g.cols()] {
            candle_core::bail!("col2im: input {dims:?}, geometry {g:?}");
        }
        let src = contiguous_f32(s, l, "col2im")?;
        let (n_img, n_cols) = (g.c * g.h * g.w, ho * wo * g.cols());
        let mut out = vec![0f32; dims[0] * n_img];
        out.par_chunks_mut(n_img)
            .zip(src.par_chunks(n_cols))
            .for_each(|(d, x)| g.col2im_into(x, d));
        Ok((CpuStorage::F32(out), Shape::from((dims[0], g.c, g.h, g.w))))
    }

    fn bwd(&self, _arg: &Tensor, _res: &Tensor, grad: &Tensor) -> Result<Option<Tensor>> {
        Ok(Some(grad.contiguous()?.apply_op1(Im2Col(self.0))?))
    }
}

/// `x` `[B, C_in, H, W]` convolved with `w` `[C_out, C_in, k, k]` (no bias):
/// `[B, C_out, Ho, Wo]`. `pad` = (top, bottom, left, right).
pub fn conv2d(x: &Tensor, w: &Tensor, stride: usize, pad: [usize; 4]) -> Result<Tensor> {
    let (b, c, h, wd) = x.dims4()?;
    let (c_out, _, k, _) = w.dims4()?;
    let g = Geometry {
        c,
        h,
        w: wd,
        k,
        stride,
        pad,
    };
    let (ho, wo) = g.out();
    let cols = x.contiguous()?.apply_op1(Im2Col(g))?;
    let wm = w.reshape((c_out, g.cols()))?;
    // [B, HoWo, K] · [K, C_out] → [B, HoWo, C_out] → [B, C_out, Ho, Wo]
    cols.broadcast_matmul(&wm.t()?)?
        .transpose(1, 2)?
        .reshape((b, c_out, ho, wo))
}

/// The transposed convolution of `x` `[B, C_in, H, W]` with `w`
/// `[C_in, C_out, k, k]` (ONNX / candle layout), stride `s`, padding `pad` on every
/// side, no output padding: `[B, C_out, (H−1)s − 2pad + k, …]`. It is the adjoint of
/// the convolution of the output image, so it is `col2im(xᵀ · W)`.
pub fn conv_transpose2d(x: &Tensor, w: &Tensor, stride: usize, pad: usize) -> Result<Tensor> {
    let (b, c_in, h, wd) = x.dims4()?;
    let (_, c_out, k, _) = w.dims4()?;
    let (ho, wo) = (
        (h - 1) * stride + k - 2 * pad,
        (wd - 1) * stride + k - 2 * pad,
    );
    let g = Geometry {
        c: c_out,
        h: ho,
        w: wo,
        k,
        stride,
        pad: [pad; 4],
    };
    debug_assert_eq!(g.out(), (h, wd));
    let xt = x.reshape((b, c_in, h * wd))?.transpose(1, 2)?; // [B, HW, C_in]
    let wm = w.reshape((c_in, g.cols()))?;
    xt.broadcast_matmul(&wm)?.contiguous()?.apply_op1(Col2Im(g))
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::{Device, Var};

    fn rand(shape: &[usize], seed: u64) -> Tensor {
        let n: usize = shape.iter().product();
        let mut s = seed;
        let v: Vec<f32> = (0..n)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((s >> 40) as f32 / (1u64 << 24) as f32) - 0.5
            })
            .collect();
        Tensor::from_vec(v, shape, &Device::Cpu).unwrap()
    }

    fn max_diff(a: &Tensor, b: &Tensor) -> f32 {
        (a - b)
            .unwrap()
            .abs()
            .unwrap()
            .flatten_all()
            .unwrap()
            .max(0)
            .unwrap()
            .to_scalar::<f32>()
            .unwrap()
    }

    /// Backpropagates the same random probe through both outputs and checks
    /// that every variable gets the same gradient from ours and candle's.
    fn assert_same_gradients(ours: &Tensor, theirs: &Tensor, vars: &[&Var], seed: u64, what: &str) {
        let probe = rand(ours.dims(), seed);
        let grads = |y: &Tensor| (y * &probe).unwrap().sum_all().unwrap().backward().unwrap();
        let (g1, g2) = (grads(ours), grads(theirs));
        for v in vars {
            let (a, b) = (g1.get(v).unwrap(), g2.get(v).unwrap());
            assert!(max_diff(a, b) < 1e-4, "{what}: {}", max_diff(a, b));
        }
    }

    #[test]
    fn conv_equals_candles_conv_forward_and_backward() {
        for (k, s, p, h, w) in [(3, 2, 1, 16, 20), (5, 2, 2, 12, 16), (3, 1, 1, 9, 7)] {
            let x = Var::from_tensor(&rand(&[2, 3, h, w], 1)).unwrap();
            let wt = Var::from_tensor(&rand(&[4, 3, k, k], 2)).unwrap();
            let ours = conv2d(x.as_tensor(), wt.as_tensor(), s, [p; 4]).unwrap();
            let theirs = x.as_tensor().conv2d(wt.as_tensor(), p, s, 1, 1).unwrap();
            assert_eq!(ours.dims(), theirs.dims());
            assert!(max_diff(&ours, &theirs) < 1e-5);
            assert_same_gradients(&ours, &theirs, &[&x, &wt], 3, &format!("k {k} s {s}"));
        }
    }

    #[test]
    fn an_extra_bottom_row_equals_padding_the_input() {
        let x = rand(&[1, 2, 15, 20], 4);
        let w = rand(&[3, 2, 3, 3], 5);
        let ours = conv2d(&x, &w, 2, [1, 2, 1, 1]).unwrap();
        let theirs = x
            .pad_with_zeros(2, 0, 1)
            .unwrap()
            .conv2d(&w, 1, 2, 1, 1)
            .unwrap();
        assert_eq!(ours.dims(), &[1, 3, 8, 10]);
        assert!(max_diff(&ours, &theirs) < 1e-5);
    }

    #[test]
    fn transposed_conv_equals_candles_forward_and_backward() {
        let x = Var::from_tensor(&rand(&[2, 5, 4, 6], 6)).unwrap();
        let w = Var::from_tensor(&rand(&[5, 3, 4, 4], 7)).unwrap();
        let ours = conv_transpose2d(x.as_tensor(), w.as_tensor(), 2, 1).unwrap();
        let theirs = x
            .as_tensor()
            .conv_transpose2d(w.as_tensor(), 1, 0, 2, 1)
            .unwrap();
        assert_eq!(ours.dims(), &[2, 3, 8, 12]);
        assert!(max_diff(&ours, &theirs) < 1e-5);
        assert_same_gradients(&ours, &theirs, &[&x, &w], 8, "transposed");
    }
}
