//! Adam (Kingma & Ba) whose state can be saved and restored exactly.
//!
//! Why not `candle_nn::AdamW`: its moments and step count are private, and a
//! training run that resumes after an interruption must continue with the very
//! moments it stopped with (a resumed run equals an uninterrupted one bit for bit,
//! `tests/resume.rs`). The update is the same as candle's AdamW with no weight
//! decay: m ← β₁m + (1−β₁)g, v ← β₂v + (1−β₂)g², θ ← θ − lr · m̂ / (√v̂ + ε).

use std::collections::HashMap;
use std::path::Path;

use anyhow::{bail, Context, Result};
use candle_core::backprop::GradStore;
use candle_core::{Device, Tensor, Var};

pub struct Adam {
    /// (name, parameter, first moment, second moment).
    vars: Vec<(String, Var, Var, Var)>,
    pub lr: f64,
    pub beta1: f64,
    pub beta2: f64,
    pub eps: f64,
    /// Steps taken.
    pub t: usize,
}

impl Adam {
    /// Over named parameters (the names key the saved moments).
    pub fn new(vars: Vec<(String, Var)>, lr: f64) -> Result<Self> {
        let vars = vars
            .into_iter()
            .map(|(n, v)| {
                let m = Var::zeros(v.shape(), v.dtype(), v.device())?;
                let s = Var::zeros(v.shape(), v.dtype(), v.device())?;
                Ok((n, v, m, s))
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Adam {
            vars,
            lr,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            t: 0,
        })
    }

    /// Back-propagates `loss` and takes one step.
    pub fn backward_step(&mut self, loss: &Tensor) -> Result<()> {
        let grads = loss.backward()?;
        self.step(&grads)
    }

    pub fn step(&mut self, grads: &GradStore) -> Result<()> {
        self.t += 1;
        let (b1, b2) = (self.beta1, self.beta2);
        let scale_m = 1.0 / (1.0 - b1.powi(self.t as i32));
        let scale_v = 1.0 / (1.0 - b2.powi(self.t as i32));
        for (_, theta, m, v) in &self.vars {
            let Some(g) = grads.get(theta) else { continue };
            let next_m = ((m.as_tensor() * b1)? + (g * (1.0 - b1))?)?;
            let next_v = ((v.as_tensor() * b2)? + (g.sqr()? * (1.0 - b2))?)?;
            let m_hat = (&next_m * scale_m)?;
            let v_hat = (&next_v * scale_v)?;
            let adjusted = (m_hat / (v_hat.sqrt()? + self.eps)?)?;
            let next_theta = (theta.as_tensor() - (adjusted * self.lr)?)?;
            m.set(&next_m)?;
            v.set(&next_v)?;
            theta.set(&next_theta)?;
        }
        Ok(())
    }

    /// Saves the moments (`m.NAME`, `v.NAME`) as safetensors; the step count and
    /// hyper-parameters belong to the caller's checkpoint.
    pub fn save(&self, path: &Path) -> Result<()> {
        let mut map: HashMap<String, Tensor> = HashMap::new();
        for (n, _, m, v) in &self.vars {
            map.insert(format!("m.{n}"), m.as_tensor().clone());
            map.insert(format!("v.{n}"), v.as_tensor().clone());
        }
        candle_core::safetensors::save(&map, path)
            .with_context(|| format!("writing {}", path.display()))
    }

    /// Restores moments saved by [`Adam::save`] and the step count `t`.
    pub fn load(&mut self, path: &Path, t: usize) -> Result<()> {
        let map = candle_core::safetensors::load(path, &Device::Cpu)
            .with_context(|| format!("reading {}", path.display()))?;
        for (n, theta, m, v) in &self.vars {
            for (key, var) in [(format!("m.{n}"), m), (format!("v.{n}"), v)] {
                let t = map
                    .get(&key)
                    .with_context(|| format!("{}: no tensor `{key}`", path.display()))?;
                if t.dims() != theta.dims() {
                    bail!(
                        "{}: `{key}` has shape {:?}, the parameter {:?}",
                        path.display(),
                        t.dims(),
                        theta.dims()
                    );
                }
                var.set(t)?;
            }
        }
        self.t = t;
        Ok(())
    }
}
