//! The commonsense object-on-receptacle prior file (`scenes/prior.toml`), written by
//! `navlab prior fit` and read by the `commonsense_mapper` plugin; the format is
//! defined here once.
//!
//! For each small goal class g and receptacle class R the fit counts, over the
//! houses of the training split, n_R (instances of R) and k_{g,R} (instances of R
//! holding at least one g), and estimates the probability that a given R holds a g
//! as the posterior mean under a Beta(α, β) prior:
//!
//! ```text
//! p(g on R) = (k + α) / (n + α + β),   α = β = 1/2 (Jeffreys)
//! ```
//!
//! Jeffreys' prior is the uninformative choice for a Bernoulli rate (invariant under
//! reparametrisation) and weighs as one pseudo-receptacle: it moves the frequency
//! k / n little for the 10–40 instances per receptacle class in the training houses,
//! and keeps p strictly inside (0, 1), so that logit(p) is finite even for a class
//! never (or always) seen on R. A receptacle class with no instance in the split
//! (n = 0) gets no entry: the houses say nothing about it.
//!
//! ```toml
//! format = 1
//! split = "train"
//! houses = ["train_00", "train_01"]
//! houses_sha256 = "…"          # SHA-256 over the house files (see `navlab prior fit`)
//! classes = ["chair", …]        # the class list the prior was fitted with, in order
//! alpha = 0.5
//! beta = 0.5
//!
//! [[pair]]
//! goal = "mug"                  # a small goal class
//! receptacle = "kitchen_counter"
//! receptacles = 12              # n_R
//! holding = 5                   # k_{g,R}
//! p = 0.423077                  # (k + α) / (n + α + β)
//! ```

use serde::{Deserialize, Serialize};

/// The only format this code reads and writes.
pub const PRIOR_FORMAT: u32 = 1;
/// α of the Beta prior (Jeffreys).
pub const ALPHA: f64 = 0.5;
/// β of the Beta prior (Jeffreys).
pub const BETA: f64 = 0.5;

/// `(k + α) / (n + α + β)`.
pub fn estimate(k: u32, n: u32, alpha: f64, beta: f64) -> f64 {
    (k as f64 + alpha) / (n as f64 + alpha + beta)
}

/// A prior file (see the module doc).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CommonsensePrior {
    pub format: u32,
    /// The split the houses came from (always `train` from `navlab prior fit`).
    pub split: String,
    /// The houses counted, by name.
    pub houses: Vec<String>,
    /// SHA-256 (lowercase hex) of the house files, each file's name, a NUL, its
    /// bytes and a NUL, in `houses` order.
    pub houses_sha256: String,
    /// The class list of the fit, in class order.
    pub classes: Vec<String>,
    pub alpha: f64,
    pub beta: f64,
    #[serde(rename = "pair", default)]
    pub pairs: Vec<PriorPair>,
}

/// One (goal class, receptacle class) estimate with its counts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PriorPair {
    pub goal: String,
    pub receptacle: String,
    /// n_R: instances of the receptacle class.
    pub receptacles: u32,
    /// k_{g,R}: of those, how many hold at least one instance of the goal class.
    pub holding: u32,
    /// `(holding + alpha) / (receptacles + alpha + beta)`.
    pub p: f64,
}

impl CommonsensePrior {
    /// Parses and checks a prior file's text; errors name the field.
    pub fn parse(text: &str) -> Result<Self, String> {
        let p: CommonsensePrior = toml::from_str(text).map_err(|e| e.to_string())?;
        p.check()?;
        Ok(p)
    }

    /// The checks [`CommonsensePrior::parse`] makes.
    pub fn check(&self) -> Result<(), String> {
        if self.format != PRIOR_FORMAT {
            return Err(format!(
                "`format` is {}; this version reads format {PRIOR_FORMAT}",
                self.format
            ));
        }
        for (what, v) in [("alpha", self.alpha), ("beta", self.beta)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("`{what}` must be a positive number, got {v}"));
            }
        }
        for (i, q) in self.pairs.iter().enumerate() {
            for (what, name) in [("goal", &q.goal), ("receptacle", &q.receptacle)] {
                if !self.classes.contains(name) {
                    return Err(format!("`pair[{i}].{what}` = `{name}` is not in `classes`"));
                }
            }
            if q.holding > q.receptacles {
                return Err(format!(
                    "`pair[{i}].holding` = {} exceeds `receptacles` = {}",
                    q.holding, q.receptacles
                ));
            }
            if !(q.p > 0.0 && q.p < 1.0) {
                return Err(format!("`pair[{i}].p` must be in (0, 1), got {}", q.p));
            }
        }
        Ok(())
    }

    /// Whether the prior was fitted with exactly the episode's class list (names
    /// and order); the error names the first class that differs.
    pub fn check_classes(&self, episode: &[&str]) -> Result<(), String> {
        for (i, c) in episode.iter().enumerate() {
            match self.classes.get(i) {
                Some(p) if p == c => {}
                Some(p) => {
                    return Err(format!(
                        "`classes`[{i}] is `{p}` but the episode's class {i} is `{c}`; \
                         refit the prior with this class list (navlab prior fit)"
                    ))
                }
                None => {
                    return Err(format!(
                        "`classes` has {} entries and lacks the episode's class `{c}`; \
                         refit the prior with this class list (navlab prior fit)",
                        self.classes.len()
                    ))
                }
            }
        }
        if let Some(extra) = self.classes.get(episode.len()) {
            return Err(format!(
                "`classes` has `{extra}`, which is not a class of the episode ({} classes); \
                 refit the prior with this class list (navlab prior fit)",
                episode.len()
            ));
        }
        Ok(())
    }

    /// The estimate for (goal, receptacle), if the file has one.
    pub fn p(&self, goal: &str, receptacle: &str) -> Option<f64> {
        self.pairs
            .iter()
            .find(|q| q.goal == goal && q.receptacle == receptacle)
            .map(|q| q.p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> CommonsensePrior {
        CommonsensePrior {
            format: 1,
            split: "train".into(),
            houses: vec!["h".into()],
            houses_sha256: "00".into(),
            classes: vec!["mug".into(), "table".into()],
            alpha: ALPHA,
            beta: BETA,
            pairs: vec![PriorPair {
                goal: "mug".into(),
                receptacle: "table".into(),
                receptacles: 2,
                holding: 1,
                p: estimate(1, 2, ALPHA, BETA),
            }],
        }
    }

    #[test]
    fn estimate_is_the_beta_posterior_mean() {
        assert_eq!(estimate(1, 2, 0.5, 0.5), 0.5);
        assert_eq!(estimate(0, 9, 0.5, 0.5), 0.05);
        assert_eq!(estimate(3, 3, 0.5, 0.5), 0.875);
    }

    #[test]
    fn round_trips_and_names_bad_fields() {
        let p = sample();
        let text = toml::to_string(&p).unwrap();
        assert_eq!(CommonsensePrior::parse(&text).unwrap(), p);
        let bad = text.replace("receptacle = \"table\"", "receptacle = \"sofa\"");
        let e = CommonsensePrior::parse(&bad).unwrap_err();
        assert!(e.contains("`pair[0].receptacle` = `sofa`"), "{e}");
        let e = CommonsensePrior::parse(&format!("{text}\nextra = 1\n")).unwrap_err();
        assert!(e.contains("extra"), "{e}");
    }

    #[test]
    fn class_lists_must_match() {
        let p = sample();
        p.check_classes(&["mug", "table"]).unwrap();
        let e = p.check_classes(&["mug", "desk"]).unwrap_err();
        assert!(e.contains("`table`") && e.contains("`desk`"), "{e}");
        let e = p.check_classes(&["mug", "table", "bowl"]).unwrap_err();
        assert!(e.contains("`bowl`"), "{e}");
        let e = p.check_classes(&["mug"]).unwrap_err();
        assert!(e.contains("`table`"), "{e}");
    }
}
