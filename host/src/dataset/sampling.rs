//! The configuration space and priority sampling.
//!
//! Configurations are (x, y, θ) on a grid: positions every `step` metres over the
//! house's grid, kept where the agent's disc fits (traversability grid free and
//! [`crate::sim::agent::disc_fits`]), times headings every `turn_deg` degrees from 0.
//!
//! [`PrioritySampler`] keeps, per configuration, the last BCE loss the trainer
//! reported ([`PrioritySampler::update`]) and the visit count N (draws so far), and
//! draws with p ∝ L(x, y, θ) · γ^N(x, y, θ). A configuration with no loss yet counts
//! with the largest loss in the buffer (1 while the buffer is empty), so every
//! configuration gets tried. `uniform` ignores both. Draws come from a ChaCha8
//! generator seeded once: the same seed and the same updates give the same draws.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::config::SamplingMode;
use crate::sim::agent::disc_fits;
use crate::sim::pose::Pose;
use crate::truth::AGENT_RADIUS;
use crate::world::LoadedScene;

#[derive(Debug, Clone)]
pub struct ConfigSpace {
    /// Free positions.
    pub positions: Vec<[f64; 2]>,
    /// Headings, radians.
    pub headings: Vec<f64>,
}

impl ConfigSpace {
    pub fn build(scene: &LoadedScene, step: f64, turn_deg: f64) -> Self {
        let b = scene.solids.bounds;
        let mut positions = Vec::new();
        let nx = ((b[2] - b[0]) / step).floor() as usize;
        let ny = ((b[3] - b[1]) / step).floor() as usize;
        for j in 0..=ny {
            for i in 0..=nx {
                let p = [
                    b[0] + (i as f64 + 0.5) * step,
                    b[1] + (j as f64 + 0.5) * step,
                ];
                if scene.trav.is_free(p) && disc_fits(p, AGENT_RADIUS, &scene.solids, &scene.trav) {
                    positions.push(p);
                }
            }
        }
        let n = (360.0 / turn_deg).round().max(1.0) as usize;
        let headings = (0..n).map(|k| (k as f64 * turn_deg).to_radians()).collect();
        ConfigSpace {
            positions,
            headings,
        }
    }

    pub fn len(&self) -> usize {
        self.positions.len() * self.headings.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The pose of configuration `index` (position-major).
    pub fn pose(&self, index: usize) -> Pose {
        let h = self.headings.len();
        let p = self.positions[index / h];
        Pose::new(p[0], p[1], self.headings[index % h])
    }
}

/// Everything a [`PrioritySampler`] holds, to save and restore it exactly
/// (a trainer's checkpoint): the losses, the visit counts and the position of its
/// random stream.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SamplerState {
    pub mode: SamplingMode,
    pub gamma: f64,
    pub loss: Vec<Option<f64>>,
    pub visits: Vec<u32>,
    /// The ChaCha8 seed, as hex (32 bytes).
    pub seed: String,
    /// The ChaCha8 word position, as a decimal string (a u128).
    pub word_pos: String,
}

#[derive(Debug, Clone)]
pub struct PrioritySampler {
    mode: SamplingMode,
    gamma: f64,
    loss: Vec<Option<f64>>,
    visits: Vec<u32>,
    rng: ChaCha8Rng,
}

impl PrioritySampler {
    pub fn new(len: usize, mode: SamplingMode, gamma: f64, seed: u64) -> Self {
        PrioritySampler {
            mode,
            gamma,
            loss: vec![None; len],
            visits: vec![0; len],
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    pub fn len(&self) -> usize {
        self.loss.len()
    }

    /// The whole state (see [`SamplerState`]).
    pub fn state(&self) -> SamplerState {
        SamplerState {
            mode: self.mode,
            gamma: self.gamma,
            loss: self.loss.clone(),
            visits: self.visits.clone(),
            seed: self
                .rng
                .get_seed()
                .iter()
                .map(|b| format!("{b:02x}"))
                .collect(),
            word_pos: self.rng.get_word_pos().to_string(),
        }
    }

    /// The sampler a [`SamplerState`] describes: it continues with exactly the draws
    /// the saved one would have made.
    pub fn from_state(s: &SamplerState) -> Result<Self, String> {
        if s.loss.len() != s.visits.len() {
            return Err(format!(
                "sampler state: {} losses but {} visit counts",
                s.loss.len(),
                s.visits.len()
            ));
        }
        let bytes: Vec<u8> = (0..s.seed.len() / 2)
            .map(|i| u8::from_str_radix(s.seed.get(2 * i..2 * i + 2).unwrap_or("x"), 16))
            .collect::<Result<_, _>>()
            .map_err(|_| format!("sampler state: seed `{}` is not hex", s.seed))?;
        let seed: [u8; 32] = bytes
            .try_into()
            .map_err(|_| format!("sampler state: seed `{}` is not 32 bytes", s.seed))?;
        let pos: u128 = s
            .word_pos
            .parse()
            .map_err(|_| format!("sampler state: word_pos `{}` is not a u128", s.word_pos))?;
        let mut rng = ChaCha8Rng::from_seed(seed);
        rng.set_word_pos(pos);
        Ok(PrioritySampler {
            mode: s.mode,
            gamma: s.gamma,
            loss: s.loss.clone(),
            visits: s.visits.clone(),
            rng,
        })
    }

    pub fn is_empty(&self) -> bool {
        self.loss.is_empty()
    }

    pub fn visits(&self, index: usize) -> u32 {
        self.visits[index]
    }

    /// Records the trainer's latest BCE loss for a configuration.
    pub fn update(&mut self, index: usize, loss: f64) {
        if loss.is_finite() && loss >= 0.0 {
            self.loss[index] = Some(loss);
        }
    }

    /// Unnormalised probability of each configuration now.
    pub fn weights(&self) -> Vec<f64> {
        match self.mode {
            SamplingMode::Uniform => vec![1.0; self.len()],
            SamplingMode::Priority => {
                let max = self.loss.iter().flatten().copied().fold(f64::NAN, f64::max);
                let unseen = if max.is_finite() && max > 0.0 {
                    max
                } else {
                    1.0
                };
                self.loss
                    .iter()
                    .zip(&self.visits)
                    .map(|(l, &n)| l.unwrap_or(unseen) * self.gamma.powi(n as i32))
                    .collect()
            }
        }
    }

    /// Draws one configuration and counts the visit. `None` when empty.
    pub fn draw(&mut self) -> Option<usize> {
        if self.is_empty() {
            return None;
        }
        let k = match self.mode {
            SamplingMode::Uniform => self.rng.random_range(0..self.len()),
            SamplingMode::Priority => {
                let w = self.weights();
                let total: f64 = w.iter().sum();
                if total.is_nan() || total <= 0.0 {
                    self.rng.random_range(0..self.len())
                } else {
                    let mut t = self.rng.random::<f64>() * total;
                    let mut pick = w.len() - 1;
                    for (i, &wi) in w.iter().enumerate() {
                        if t < wi {
                            pick = i;
                            break;
                        }
                        t -= wi;
                    }
                    pick
                }
            }
        };
        self.visits[k] += 1;
        Some(k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_draws_are_uniform() {
        let (n, draws) = (20usize, 20_000usize);
        let mut s = PrioritySampler::new(n, SamplingMode::Uniform, 0.5, 7);
        s.update(3, 100.0); // ignored by uniform
        let mut counts = vec![0f64; n];
        for _ in 0..draws {
            counts[s.draw().unwrap()] += 1.0;
        }
        let e = draws as f64 / n as f64;
        let chi2: f64 = counts.iter().map(|c| (c - e) * (c - e) / e).sum();
        // 19 degrees of freedom: the 99.9th percentile is about 43.8.
        assert!(chi2 < 43.8, "chi2 = {chi2}");
    }

    #[test]
    fn priority_prefers_high_loss() {
        let n = 10;
        // γ = 1: no decay, so the loss alone sets the odds (9 : 1 for config 0).
        let mut s = PrioritySampler::new(n, SamplingMode::Priority, 1.0, 1);
        for i in 0..n {
            s.update(i, if i == 0 { 9.0 } else { 1.0 / 9.0 });
        }
        let mut zero = 0;
        for _ in 0..5000 {
            if s.draw() == Some(0) {
                zero += 1;
            }
        }
        // p(0) = 9 / (9 + 1) = 0.9.
        assert!((zero as f64 / 5000.0 - 0.9).abs() < 0.03, "{zero}");
    }

    #[test]
    fn unseen_configurations_get_the_max_loss_and_visits_decay() {
        let mut s = PrioritySampler::new(3, SamplingMode::Priority, 0.5, 2);
        s.update(0, 4.0);
        s.update(1, 2.0);
        assert_eq!(s.weights(), vec![4.0, 2.0, 4.0]);
        // γ^N: each draw halves the drawn configuration's weight.
        let k = s.draw().unwrap();
        let w = s.weights();
        let base = [4.0, 2.0, 4.0][k];
        assert_eq!(w[k], base * 0.5);
        // Repeated picks decay: with equal losses and γ = 0.5, draws spread out
        // instead of piling on one configuration.
        let mut s = PrioritySampler::new(4, SamplingMode::Priority, 0.5, 3);
        for _ in 0..400 {
            s.draw();
        }
        let v: Vec<u32> = (0..4).map(|i| s.visits(i)).collect();
        let (lo, hi) = (v.iter().min().unwrap(), v.iter().max().unwrap());
        assert!(hi - lo <= 6, "{v:?}");
    }

    #[test]
    fn a_restored_sampler_continues_the_same_draws() {
        let mut a = PrioritySampler::new(40, SamplingMode::Priority, 0.9, 11);
        for i in 0..25 {
            let k = a.draw().unwrap();
            a.update(k, (i % 5) as f64 + 0.5);
        }
        let saved = a.state();
        let text = serde_json::to_string(&saved).unwrap();
        let mut b = PrioritySampler::from_state(&serde_json::from_str(&text).unwrap()).unwrap();
        for i in 0..25 {
            let (ka, kb) = (a.draw().unwrap(), b.draw().unwrap());
            assert_eq!(ka, kb, "draw {i}");
            a.update(ka, i as f64);
            b.update(kb, i as f64);
        }
        let mut bad = saved.clone();
        bad.seed = "zz".into();
        assert!(PrioritySampler::from_state(&bad)
            .unwrap_err()
            .contains("not hex"));
    }

    #[test]
    fn draws_are_deterministic_per_seed() {
        let run = |seed| {
            let mut s = PrioritySampler::new(50, SamplingMode::Priority, 0.9, seed);
            (0..30)
                .map(|i| {
                    let k = s.draw().unwrap();
                    s.update(k, (i % 7) as f64);
                    k
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(run(5), run(5));
        assert_ne!(run(5), run(6));
    }

    #[test]
    fn the_configuration_space_covers_free_cells_of_a_real_house() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
        let lib = crate::world::SceneLibrary::open(&root).unwrap();
        let scene = lib.load("train_00").unwrap();
        let cs = ConfigSpace::build(&scene, 0.25, 30.0);
        assert_eq!(cs.headings.len(), 12);
        assert!(cs.positions.len() > 50, "{}", cs.positions.len());
        for i in (0..cs.len()).step_by(97) {
            let p = cs.pose(i);
            assert!(scene.trav.is_free([p.x, p.y]));
        }
    }
}
