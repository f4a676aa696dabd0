//! Summary statistics of a run: per (baseline, group) means with bootstrap
//! intervals, and paired differences against the first baseline.
//!
//! # Definitions
//!
//! * **Groups.** `all` is every episode of the baseline; `big` and `small` are the
//!   episodes whose record has that [`Group`]. (A record with any other group is
//!   counted in `all` only.)
//! * **n, errored.** `n` counts the baseline's episodes in the group; `errored` those
//!   with an `error`. Errored episodes stay in every mean with the measures they
//!   ended with (see [`EpisodeRecord::error`]): dropping them would flatter a
//!   baseline that crashes on hard episodes.
//! * **Measures** are those of [`MEASURES`](super::measures::MEASURES), each averaged over the episodes that
//!   have a value ([`Measure::value`]): Success (as 0/1) and SPL over all `n`
//!   episodes; DTS over the episodes whose DTS is present and finite, its own
//!   count being [`Estimate::n`], which can be smaller than `n`. Episodes with no
//!   reachable goal have no distance to average, and any stand-in value would set
//!   the result.
//! * **95 % percentile bootstrap interval.** From the `m` values being averaged,
//!   draw `B` resamples of size `m` with replacement, take each resample's mean, and
//!   report the 2.5th and 97.5th percentiles of those `B` means. Percentiles use
//!   linear interpolation between order statistics: for sorted means
//!   `x[0] ≤ … ≤ x[B−1]` and `h = (B − 1)·p`, the `p`-quantile is
//!   `x[⌊h⌋] + (h − ⌊h⌋)·(x[⌊h⌋+1] − x[⌊h⌋])`. Each metric is resampled on its own;
//!   the marginal intervals are all that is reported.
//! * **Paired difference** of baseline `b` against the reference (the first
//!   baseline) in a group: the episodes both ran, matched by episode id, whose
//!   reference record is in the group, give one difference `b − reference` each;
//!   the estimate is their mean and the interval is the percentile bootstrap of the
//!   differences — resampling episode ids, so the same index set is applied to both
//!   baselines. A pair counts for a measure when both episodes have a value (for DTS,
//!   both finite).
//!   [`Estimate::excludes_zero`] flags intervals that do not contain 0.
//!
//! # Determinism
//!
//! Records are sorted by (baseline, episode id) before anything is computed, so the
//! input order does not matter (except that of a repeated (baseline, episode) key,
//! where the first in input order is used — [`RecordLog`](super::RecordLog) never
//! produces repeats). Every (estimate, baseline, group, metric) cell draws from its
//! own ChaCha8 stream of the configured seed, keyed by the names, so results are
//! reproducible and adding or removing a baseline leaves the others' intervals
//! unchanged.
//!
//! Baselines not named in the baseline order are ignored; named baselines without
//! records give `n = 0` rows whose estimates are `None`.

use std::collections::HashMap;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::failures::Failures;
use super::goal_steps::StepSplit;
use super::measures::{Measure, PerMeasure};
use super::EpisodeRecord;
use crate::scene::Group;

/// Default number of bootstrap resamples.
pub const DEFAULT_RESAMPLES: usize = 2000;

/// Two-sided coverage of the reported intervals.
pub const CONFIDENCE: f64 = 0.95;

/// The episode subsets every baseline is summarized over.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum GroupSel {
    All,
    Big,
    Small,
}

impl GroupSel {
    /// In report order.
    pub const EVERY: [GroupSel; 3] = [GroupSel::All, GroupSel::Big, GroupSel::Small];

    pub fn name(self) -> &'static str {
        match self {
            GroupSel::All => "all",
            GroupSel::Big => "big",
            GroupSel::Small => "small",
        }
    }

    pub fn contains(self, group: Group) -> bool {
        match self {
            GroupSel::All => true,
            GroupSel::Big => group == Group::Big,
            GroupSel::Small => group == Group::Small,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BootstrapConfig {
    /// Number of resamples `B`; 0 computes means without intervals.
    pub resamples: usize,
    pub seed: u64,
}

impl Default for BootstrapConfig {
    fn default() -> Self {
        BootstrapConfig {
            resamples: DEFAULT_RESAMPLES,
            seed: 0,
        }
    }
}

/// A closed interval `[lo, hi]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    pub lo: f64,
    pub hi: f64,
}

impl Interval {
    pub fn contains(&self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }

    pub fn width(&self) -> f64 {
        self.hi - self.lo
    }
}

/// A mean with its 95 % percentile bootstrap interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    pub mean: f64,
    /// `None` only when the bootstrap was switched off (`resamples = 0`).
    pub ci: Option<Interval>,
    /// Number of values averaged (episodes, or pairs for a difference).
    pub n: usize,
}

impl Estimate {
    /// Whether the interval lies entirely on one side of zero.
    pub fn excludes_zero(&self) -> bool {
        self.ci.is_some_and(|ci| !ci.contains(0.0))
    }
}

/// One baseline in one group. Estimates are `None` when there is nothing to
/// average (`n = 0`, or no finite DTS).
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    pub baseline: String,
    pub group: GroupSel,
    pub n: usize,
    pub errored: usize,
    /// One per measure of [`MEASURES`](super::measures::MEASURES).
    pub estimates: PerMeasure<Option<Estimate>>,
    /// How the episodes ended (the failure table).
    pub failures: Failures,
    /// Where their steps went, successes apart from failures.
    pub steps: StepSplit,
}

impl Summary {
    pub fn estimate(&self, m: Measure) -> Option<Estimate> {
        *self.estimates.get(m)
    }
}

/// `baseline − reference` over the episodes both ran, in one group. Estimates are
/// `None` when there are no pairs (no pairs with finite DTS, for `dts`).
#[derive(Debug, Clone, PartialEq)]
pub struct PairedDiff {
    pub baseline: String,
    pub reference: String,
    pub group: GroupSel,
    pub pairs: usize,
    /// One per measure of [`MEASURES`](super::measures::MEASURES).
    pub estimates: PerMeasure<Option<Estimate>>,
}

impl PairedDiff {
    pub fn estimate(&self, m: Measure) -> Option<Estimate> {
        *self.estimates.get(m)
    }
}

/// Per baseline (in the given order, repeats removed) × group (`all`, `big`,
/// `small`).
pub fn summarize(
    records: &[EpisodeRecord],
    baselines: &[String],
    cfg: BootstrapConfig,
) -> Vec<Summary> {
    let by_baseline = index(records, baselines);
    let mut out = Vec::new();
    for (baseline, recs) in &by_baseline {
        for group in GroupSel::EVERY {
            let in_group: Vec<&EpisodeRecord> = recs
                .iter()
                .copied()
                .filter(|r| group.contains(r.group))
                .collect();
            let estimates = PerMeasure::from_fn(|m| {
                let values: Vec<f64> = in_group.iter().filter_map(|r| m.value(r)).collect();
                let stream = stream_key(&["summary", baseline, group.name(), m.key()]);
                bootstrap_mean(&values, cfg, stream)
            });
            out.push(Summary {
                baseline: baseline.to_string(),
                group,
                n: in_group.len(),
                errored: in_group.iter().filter(|r| r.error.is_some()).count(),
                estimates,
                failures: Failures::count(in_group.iter().copied()),
                steps: StepSplit::count(in_group.iter().copied()),
            });
        }
    }
    out
}

/// For every baseline after the first (in order, repeats removed) × group: the
/// paired difference against the first baseline. Empty with fewer than two
/// baselines.
pub fn paired_differences(
    records: &[EpisodeRecord],
    baselines: &[String],
    cfg: BootstrapConfig,
) -> Vec<PairedDiff> {
    let by_baseline = index(records, baselines);
    let Some(((reference, ref_recs), others)) = by_baseline.split_first() else {
        return Vec::new();
    };
    let ref_by_episode: HashMap<&str, &EpisodeRecord> =
        ref_recs.iter().map(|r| (r.episode.as_str(), *r)).collect();
    let mut out = Vec::new();
    for (baseline, recs) in others {
        // Episode order (the records are sorted), so the resampling is reproducible.
        let pairs: Vec<(&EpisodeRecord, &EpisodeRecord)> = recs
            .iter()
            .filter_map(|b| ref_by_episode.get(b.episode.as_str()).map(|a| (*a, *b)))
            .collect();
        for group in GroupSel::EVERY {
            // The reference decides the group: an episode id has one goal, and the
            // reference is the baseline every difference is read against.
            let in_group: Vec<_> = pairs
                .iter()
                .filter(|(a, _)| group.contains(a.group))
                .collect();
            // A pair counts for a measure when both episodes have a value.
            let estimates = PerMeasure::from_fn(|m| {
                let values: Vec<f64> = in_group
                    .iter()
                    .filter_map(|(a, b)| Some(m.value(b)? - m.value(a)?))
                    .collect();
                let stream = stream_key(&["paired", reference, baseline, group.name(), m.key()]);
                bootstrap_mean(&values, cfg, stream)
            });
            out.push(PairedDiff {
                baseline: baseline.to_string(),
                reference: reference.to_string(),
                group,
                pairs: in_group.len(),
                estimates,
            });
        }
    }
    out
}

/// The mean of `values` with its percentile bootstrap interval, drawing from
/// stream `stream` of `cfg.seed`. `None` for no values.
pub fn bootstrap_mean(values: &[f64], cfg: BootstrapConfig, stream: u64) -> Option<Estimate> {
    if values.is_empty() {
        return None;
    }
    let n = values.len();
    let mean = values.iter().sum::<f64>() / n as f64;
    let ci = (cfg.resamples > 0).then(|| {
        let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
        rng.set_stream(stream);
        let mut means: Vec<f64> = (0..cfg.resamples)
            .map(|_| (0..n).map(|_| values[rng.random_range(0..n)]).sum::<f64>() / n as f64)
            .collect();
        means.sort_by(f64::total_cmp);
        let tail = (1.0 - CONFIDENCE) / 2.0;
        Interval {
            lo: quantile(&means, tail),
            hi: quantile(&means, 1.0 - tail),
        }
    });
    Some(Estimate { mean, ci, n })
}

/// The `p`-quantile of non-empty sorted `xs` by linear interpolation between
/// order statistics (see the module docs).
fn quantile(xs: &[f64], p: f64) -> f64 {
    let h = (xs.len() - 1) as f64 * p.clamp(0.0, 1.0);
    let i = h.floor() as usize;
    let frac = h - i as f64;
    match xs.get(i + 1) {
        // `frac == 0` must give x[i] exactly, also when x[i+1] is infinite.
        Some(&next) if frac > 0.0 => xs[i] + frac * (next - xs[i]),
        _ => xs[i],
    }
}

/// The records of each named baseline (order kept, repeats removed), sorted by
/// episode id, first record of a repeated episode id only.
fn index<'r>(
    records: &'r [EpisodeRecord],
    baselines: &[String],
) -> Vec<(String, Vec<&'r EpisodeRecord>)> {
    let mut order: Vec<String> = Vec::new();
    for b in baselines {
        if !order.contains(b) {
            order.push(b.clone());
        }
    }
    let slot: HashMap<&str, usize> = order
        .iter()
        .enumerate()
        .map(|(i, b)| (b.as_str(), i))
        .collect();
    let mut grouped: Vec<Vec<&EpisodeRecord>> = vec![Vec::new(); order.len()];
    for r in records {
        if let Some(&i) = slot.get(r.baseline.as_str()) {
            grouped[i].push(r);
        }
    }
    for recs in &mut grouped {
        // Stable: of a repeated episode id the first in input order survives.
        recs.sort_by(|a, b| a.episode.cmp(&b.episode));
        recs.dedup_by(|later, earlier| later.episode == earlier.episode);
    }
    order.into_iter().zip(grouped).collect()
}

/// A stable 64-bit key of the parts (FNV-1a, parts separated by a 0 byte): the
/// std hasher is not guaranteed to stay the same across Rust releases, and the
/// key selects the bootstrap stream, so it must.
fn stream_key(parts: &[&str]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for part in parts {
        for &byte in part.as_bytes().iter().chain(&[0u8]) {
            h ^= u64::from(byte);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::seq::SliceRandom;

    fn rec(baseline: &str, i: usize, group: Group, success: bool, spl: f64) -> EpisodeRecord {
        EpisodeRecord {
            baseline: baseline.into(),
            episode: format!("ep{i:03}"),
            scene: "house_000".into(),
            goal: "chair".into(),
            group,
            success,
            spl,
            dts: Some(if success { 0.0 } else { 1.0 + i as f64 * 0.01 }),
            steps: 100,
            path_length: 5.0,
            collisions: 0,
            error: None,
            seed: i as u64,
            outcome: if success {
                crate::eval::Outcome::Success
            } else {
                crate::eval::Outcome::Timeout
            },
            stop_cause: None,
            first_in_view: None,
            first_detected: None,
            first_mapped: None,
            rejected_stops: 0,
            goal_steps: None,
        }
    }

    fn names(ns: &[&str]) -> Vec<String> {
        ns.iter().map(|s| s.to_string()).collect()
    }

    fn cell<'a>(s: &'a [Summary], baseline: &str, group: GroupSel) -> &'a Summary {
        s.iter()
            .find(|x| x.baseline == baseline && x.group == group)
            .unwrap()
    }

    #[test]
    fn constant_values_collapse_the_interval() {
        let recs: Vec<_> = (0..50)
            .map(|i| {
                let mut r = rec("a", i, Group::Big, true, 0.7);
                r.dts = Some(1.25);
                r
            })
            .collect();
        let s = summarize(&recs, &names(&["a"]), BootstrapConfig::default());
        let all = cell(&s, "a", GroupSel::All);
        assert_eq!(all.n, 50);
        for (est, v) in [
            (all.estimate(Measure::Success), 1.0),
            (all.estimate(Measure::Spl), 0.7),
            (all.estimate(Measure::Dts), 1.25),
        ] {
            let est = est.unwrap();
            // Every resample sums the same numbers in the same way as the mean.
            let ci = est.ci.unwrap();
            assert_eq!((ci.lo, ci.hi), (est.mean, est.mean));
            assert!((est.mean - v).abs() < 1e-12);
        }
    }

    #[test]
    fn bernoulli_half_mean_is_exact_and_interval_is_about_seven_points() {
        let recs: Vec<_> = (0..200)
            .map(|i| rec("a", i, Group::Small, i % 2 == 0, 0.0))
            .collect();
        let s = summarize(&recs, &names(&["a"]), BootstrapConfig::default());
        let est = cell(&s, "a", GroupSel::All)
            .estimate(Measure::Success)
            .unwrap();
        assert_eq!(est.mean, 0.5);
        assert_eq!(est.n, 200);
        let ci = est.ci.unwrap();
        assert!(ci.contains(0.5), "{ci:?}");
        // Normal approximation: 1.96·√(0.25/200) ≈ 0.069 each side.
        for half in [0.5 - ci.lo, ci.hi - 0.5] {
            assert!((0.05..0.09).contains(&half), "{ci:?}");
        }
        // Small-only episodes: `big` is empty, `small` equals `all`.
        assert_eq!(cell(&s, "a", GroupSel::Big).n, 0);
        assert!(cell(&s, "a", GroupSel::Big)
            .estimate(Measure::Success)
            .is_none());
        // (Same values; the interval differs slightly, each cell has its own stream.)
        let small = cell(&s, "a", GroupSel::Small)
            .estimate(Measure::Success)
            .unwrap();
        assert_eq!((small.mean, small.n), (est.mean, est.n));
    }

    #[test]
    fn paired_difference_of_identical_baselines_is_zero_with_zero_width() {
        let a: Vec<_> = (0..200)
            .map(|i| rec("a", i, Group::Big, i % 3 == 0, (i % 7) as f64 / 7.0))
            .collect();
        let b: Vec<_> = a
            .iter()
            .map(|r| EpisodeRecord {
                baseline: "b".into(),
                ..r.clone()
            })
            .collect();
        let recs: Vec<_> = a.into_iter().chain(b).collect();
        let d = paired_differences(&recs, &names(&["a", "b"]), BootstrapConfig::default());
        assert_eq!(d.len(), 3);
        let all = &d[0];
        assert_eq!((all.group, all.pairs), (GroupSel::All, 200));
        for est in [
            all.estimate(Measure::Success),
            all.estimate(Measure::Spl),
            all.estimate(Measure::Dts),
        ] {
            let est = est.unwrap();
            assert_eq!(est.mean, 0.0);
            assert_eq!(est.ci, Some(Interval { lo: 0.0, hi: 0.0 }));
            assert!(!est.excludes_zero());
        }
    }

    #[test]
    fn clear_improvement_excludes_zero_and_pairs_only_shared_episodes() {
        // a succeeds on 30 % of 100 episodes, b on 80 % (including all of a's);
        // b also ran 20 episodes a did not.
        let a: Vec<_> = (0..100)
            .map(|i| rec("a", i, Group::Big, i % 10 < 3, 0.0))
            .collect();
        let b: Vec<_> = (0..120)
            .map(|i| rec("b", i, Group::Big, i % 10 < 8, 0.0))
            .collect();
        let recs: Vec<_> = a.into_iter().chain(b).collect();
        let d = paired_differences(&recs, &names(&["a", "b"]), BootstrapConfig::default());
        let all = d.iter().find(|x| x.group == GroupSel::All).unwrap();
        assert_eq!(all.pairs, 100);
        let ds = all.estimate(Measure::Success).unwrap();
        assert!((ds.mean - 0.5).abs() < 1e-12);
        assert!(ds.excludes_zero() && ds.ci.unwrap().lo > 0.3, "{ds:?}");
        // SPL is 0 for both: no difference.
        assert!(!all.estimate(Measure::Spl).unwrap().excludes_zero());
        // b's DTS is 0 where it succeeds and a's is not: DTS drops.
        let dd = all.estimate(Measure::Dts).unwrap();
        assert!(dd.mean < 0.0 && dd.excludes_zero(), "{dd:?}");
        let small = d.iter().find(|x| x.group == GroupSel::Small).unwrap();
        assert_eq!(small.pairs, 0);
        assert!(small.estimate(Measure::Success).is_none());
    }

    #[test]
    fn input_order_does_not_change_the_output() {
        let mut recs: Vec<_> = (0..60)
            .flat_map(|i| {
                let g = if i % 2 == 0 { Group::Big } else { Group::Small };
                [
                    rec("a", i, g, i % 3 == 0, 0.3),
                    rec("b", i, g, i % 4 != 0, (i % 5) as f64 / 5.0),
                ]
            })
            .collect();
        let order = names(&["a", "b"]);
        let cfg = BootstrapConfig::default();
        let s0 = summarize(&recs, &order, cfg);
        let d0 = paired_differences(&recs, &order, cfg);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for _ in 0..3 {
            recs.shuffle(&mut rng);
            assert_eq!(summarize(&recs, &order, cfg), s0);
            assert_eq!(paired_differences(&recs, &order, cfg), d0);
        }
        // The seed matters, and a baseline's intervals do not depend on the others.
        let other_seed = BootstrapConfig { seed: 1, ..cfg };
        assert_ne!(summarize(&recs, &order, other_seed), s0);
        let only_b = summarize(&recs, &names(&["b"]), cfg);
        assert_eq!(only_b[..], s0[3..]);
    }

    #[test]
    fn dts_averages_finite_values_only_and_errors_are_counted() {
        let mut recs: Vec<_> = (0..4)
            .map(|i| rec("a", i, Group::Big, false, 0.0))
            .collect();
        recs[0].dts = None;
        recs[1].dts = Some(f64::INFINITY);
        recs[2].dts = Some(2.0);
        recs[3].dts = Some(4.0);
        recs[3].error = Some(crate::eval::EpisodeError::new(
            crate::eval::ErrorKind::Plugin,
            "plugin panicked",
        ));
        let s = summarize(&recs, &names(&["a", "nobody"]), BootstrapConfig::default());
        let a = cell(&s, "a", GroupSel::All);
        assert_eq!((a.n, a.errored), (4, 1));
        let dts = a.estimate(Measure::Dts).unwrap();
        assert_eq!((dts.mean, dts.n), (3.0, 2));
        let nobody = cell(&s, "nobody", GroupSel::All);
        assert_eq!(nobody.n, 0);
        assert!(
            nobody.estimate(Measure::Success).is_none()
                && nobody.estimate(Measure::Spl).is_none()
                && nobody.estimate(Measure::Dts).is_none()
        );
    }

    #[test]
    fn degenerate_inputs_do_not_panic() {
        let cfg = BootstrapConfig::default();
        assert!(summarize(&[], &[], cfg).is_empty());
        assert!(paired_differences(&[], &names(&["a"]), cfg).is_empty());
        let d = paired_differences(&[], &names(&["a", "b", "a"]), cfg);
        assert_eq!(d.len(), 3);
        assert!(d
            .iter()
            .all(|x| x.pairs == 0 && x.estimate(Measure::Success).is_none()));
        let one = [rec("a", 0, Group::Big, true, 1.0)];
        let no_boot = BootstrapConfig {
            resamples: 0,
            seed: 0,
        };
        let s = summarize(&one, &names(&["a"]), no_boot);
        assert_eq!(s[0].estimate(Measure::Success).unwrap().ci, None);
        let s = summarize(
            &one,
            &names(&["a"]),
            BootstrapConfig {
                resamples: 1,
                seed: 0,
            },
        );
        assert_eq!(
            s[0].estimate(Measure::Success).unwrap().ci,
            Some(Interval { lo: 1.0, hi: 1.0 })
        );
    }

    #[test]
    fn streams_and_seeds_give_different_resamples() {
        let values: Vec<f64> = (0..100).map(|i| ((i * 37) % 101) as f64 / 10.0).collect();
        let cfg = BootstrapConfig::default();
        let ci = |cfg, stream| bootstrap_mean(&values, cfg, stream).unwrap().ci.unwrap();
        assert_eq!(ci(cfg, 1), ci(cfg, 1));
        assert_ne!(ci(cfg, 1), ci(cfg, 2));
        assert_ne!(ci(cfg, 1), ci(BootstrapConfig { seed: 9, ..cfg }, 1));
        assert_ne!(
            stream_key(&["summary", "a", "all", "spl"]),
            stream_key(&["summary", "a", "allspl"])
        );
    }

    #[test]
    fn quantile_interpolates_between_order_statistics() {
        let xs = [0.0, 1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile(&xs, 0.0), 0.0);
        assert_eq!(quantile(&xs, 1.0), 4.0);
        assert_eq!(quantile(&xs, 0.5), 2.0);
        assert!((quantile(&xs, 0.1) - 0.4).abs() < 1e-12);
        assert_eq!(quantile(&[5.0], 0.975), 5.0);
    }
}
