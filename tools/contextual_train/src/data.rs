//! Samples in memory and batches.
//!
//! Samples come from [`navlab::dataset::HouseStream`] (one per house), rendered
//! once into the cache ([`crate::cache`]). In RAM a sample keeps RGB u8
//! `[3,120,160]`, depth f32 `[120,160]`, the context `[C_in,128,128]` as packed
//! bits ([`Bits`]: it is 0/1, and 20,000 unpacked crops would take 8.5 GB) and only
//! the goal-class channels of the target, u8 `[C_out,64,64]`.

use anyhow::{bail, Result};
use candle_core::{Device, Tensor};
use navlab::dataset::writer;
use navlab::scene::{ClassTable, Group};

use crate::model::{Batch, CTX, OUT, RGB_H, RGB_W};

/// Input and output class lists.
#[derive(Debug, Clone, PartialEq)]
pub struct Classes {
    /// All classes, id order (context channels).
    pub input: Vec<String>,
    /// The goal classes, big then small (logit channels).
    pub output: Vec<String>,
    /// The class id (target channel in the host's maps) of each output class.
    pub output_ids: Vec<usize>,
    /// Whether each output class is a small goal.
    pub output_small: Vec<bool>,
}

impl Classes {
    pub fn from_table(t: &ClassTable) -> Result<Self> {
        let input: Vec<String> = t.ids().map(|c| t.name(c).to_string()).collect();
        let ids: Vec<_> = t
            .in_group(Group::Big)
            .chain(t.in_group(Group::Small))
            .collect();
        if ids.is_empty() {
            bail!("the class table has no goal class");
        }
        Ok(Classes {
            input,
            output: ids.iter().map(|&c| t.name(c).to_string()).collect(),
            output_ids: ids.iter().map(|c| c.index()).collect(),
            output_small: ids.iter().map(|&c| t.group(c) == Group::Small).collect(),
        })
    }

    pub fn c_in(&self) -> usize {
        self.input.len()
    }

    pub fn c_out(&self) -> usize {
        self.output.len()
    }
}

/// A 0/1 array packed 64 to a word (bit `i % 64` of word `i / 64`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Bits {
    pub len: usize,
    pub words: Vec<u64>,
}

impl Bits {
    /// Packs `v` (any nonzero value is a 1).
    pub fn pack(v: &[u8]) -> Self {
        let mut words = vec![0u64; v.len().div_ceil(64)];
        for (i, &x) in v.iter().enumerate() {
            if x != 0 {
                words[i / 64] |= 1 << (i % 64);
            }
        }
        Bits {
            len: v.len(),
            words,
        }
    }

    pub fn get(&self, i: usize) -> bool {
        self.words[i / 64] >> (i % 64) & 1 == 1
    }

    /// Appends the values as 0.0 / 1.0.
    pub fn extend_f32(&self, out: &mut Vec<f32>) {
        out.extend((0..self.len).map(|i| self.get(i) as u8 as f32));
    }

    /// The values as 0 / 1 bytes.
    pub fn unpack(&self) -> Vec<u8> {
        (0..self.len).map(|i| self.get(i) as u8).collect()
    }
}

#[derive(Debug, Clone)]
pub struct Sample {
    /// Index of the house's stream.
    pub house: usize,
    /// Configuration index in the house's configuration space.
    pub config: u32,
    pub rgb: Vec<u8>,
    pub depth: Vec<f32>,
    pub context: Bits,
    /// Goal channels only.
    pub target: Vec<u8>,
}

impl Sample {
    pub fn from_host(s: writer::Sample, house: usize, classes: &Classes) -> Self {
        let m = OUT * OUT;
        let mut target = Vec::with_capacity(classes.c_out() * m);
        for &id in &classes.output_ids {
            target.extend_from_slice(&s.target[id * m..(id + 1) * m]);
        }
        Sample {
            house,
            config: s.config,
            rgb: s.rgb,
            depth: s.depth,
            context: Bits::pack(&s.context),
            target,
        }
    }
}

/// The network inputs and the target `[B, C_out, 64, 64]` of some samples.
/// `zero_context` feeds zeros instead of the context (the no-context ablation).
pub fn make_batch(
    samples: &[&Sample],
    c_in: usize,
    c_out: usize,
    zero_context: bool,
) -> candle_core::Result<(Batch, Tensor)> {
    let b = samples.len();
    let px = RGB_H * RGB_W;
    let mut rgb = Vec::with_capacity(b * 3 * px);
    let mut depth = Vec::with_capacity(b * px);
    let mut context = Vec::with_capacity(b * c_in * CTX * CTX);
    let mut target = Vec::with_capacity(b * c_out * OUT * OUT);
    for s in samples {
        rgb.extend(s.rgb.iter().map(|&v| v as f32 / 255.0));
        depth.extend_from_slice(&s.depth);
        if zero_context {
            context.resize(context.len() + c_in * CTX * CTX, 0.0);
        } else {
            s.context.extend_f32(&mut context);
        }
        target.extend(s.target.iter().map(|&v| v as f32));
    }
    let batch = Batch::new(rgb, depth, context, c_in)?;
    let target = Tensor::from_vec(target, (b, c_out, OUT, OUT), &Device::Cpu)?;
    Ok((batch, target))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bits_round_trip_across_word_edges() {
        let v: Vec<u8> = (0..200)
            .map(|i| (i % 3 == 0 || i == 63 || i == 64) as u8)
            .collect();
        let b = Bits::pack(&v);
        assert_eq!(b.words.len(), 4);
        assert_eq!(b.unpack(), v);
        let mut f = Vec::new();
        b.extend_f32(&mut f);
        assert_eq!(f.iter().map(|&x| x as u8).collect::<Vec<_>>(), v);
    }
}
