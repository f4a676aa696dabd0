//! The numbers behind the report's two charts, computed from the records alone
//! (the charts in [`super::svg`] only draw them): success per goal class, and the
//! fraction of episodes that succeeded within `t` steps.
//!
//! Both count every record of a baseline, errored ones included as failures, the
//! way the summary's `all` row does, so a curve's last point is that row's
//! success mean.

use std::collections::BTreeSet;

use crate::eval::EpisodeRecord;

/// Success rate of each baseline on each goal class.
#[derive(Debug, Clone, PartialEq)]
pub struct ClassSuccess {
    /// Goal classes, sorted by name.
    pub classes: Vec<String>,
    /// Per baseline (in the given order), per class: (successes, episodes).
    pub counts: Vec<(String, Vec<(usize, usize)>)>,
}

impl ClassSuccess {
    pub fn of(records: &[EpisodeRecord], baselines: &[String]) -> ClassSuccess {
        let classes: Vec<String> = records
            .iter()
            .filter(|r| baselines.contains(&r.baseline))
            .map(|r| r.goal.clone())
            .collect::<BTreeSet<_>>()
            .into_iter()
            .collect();
        let counts = baselines
            .iter()
            .map(|b| {
                let per_class = classes
                    .iter()
                    .map(|c| {
                        let of_class = records.iter().filter(|r| &r.baseline == b && &r.goal == c);
                        of_class.fold((0, 0), |(s, n), r| (s + usize::from(r.success), n + 1))
                    })
                    .collect();
                (b.clone(), per_class)
            })
            .collect();
        ClassSuccess { classes, counts }
    }
}

/// `successes / episodes`, `None` for no episodes (a class a baseline never saw).
pub fn rate((successes, episodes): (usize, usize)) -> Option<f64> {
    (episodes > 0).then(|| successes as f64 / episodes as f64)
}

/// One baseline's success-within-`t`-steps curve.
#[derive(Debug, Clone, PartialEq)]
pub struct SuccessCurve {
    pub baseline: String,
    pub episodes: usize,
    /// `within[t]`: the fraction of the baseline's episodes that succeeded in at
    /// most `t` steps, for `t = 0..=max_steps`.
    pub within: Vec<f64>,
}

/// The curves of `baselines`, over `t = 0..=max_steps`. A baseline without
/// records gets no curve (nothing to divide by).
pub fn success_curves(
    records: &[EpisodeRecord],
    baselines: &[String],
    max_steps: u32,
) -> Vec<SuccessCurve> {
    let mut out = Vec::new();
    for b in baselines {
        let mine: Vec<&EpisodeRecord> = records.iter().filter(|r| &r.baseline == b).collect();
        if mine.is_empty() {
            continue;
        }
        // Successes by the step they ended at; a success past `max_steps` (a run
        // with a longer limit than the one given) still counts at the end.
        let mut ended_at = vec![0usize; max_steps as usize + 1];
        for r in mine.iter().filter(|r| r.success) {
            ended_at[(r.steps.min(max_steps)) as usize] += 1;
        }
        let mut so_far = 0;
        let within = ended_at
            .iter()
            .map(|n| {
                so_far += n;
                so_far as f64 / mine.len() as f64
            })
            .collect();
        out.push(SuccessCurve {
            baseline: b.clone(),
            episodes: mine.len(),
            within,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::{Outcome, Report};
    use crate::scene::Group;

    fn rec(baseline: &str, episode: &str, goal: &str, success: bool, steps: u32) -> EpisodeRecord {
        EpisodeRecord {
            baseline: baseline.into(),
            episode: episode.into(),
            scene: "house".into(),
            goal: goal.into(),
            group: Group::Big,
            success,
            spl: if success { 0.5 } else { 0.0 },
            dts: Some(if success { 0.0 } else { 2.0 }),
            steps,
            path_length: 1.0,
            collisions: 0,
            error: None,
            seed: 0,
            outcome: if success {
                Outcome::Success
            } else {
                Outcome::Timeout
            },
            stop_cause: None,
            first_in_view: None,
            first_detected: None,
            first_mapped: None,
            rejected_stops: 0,
            goal_steps: None,
        }
    }

    fn records() -> Vec<EpisodeRecord> {
        vec![
            rec("a", "e1", "bed", true, 3),
            rec("a", "e2", "bed", false, 10),
            rec("a", "e3", "mug", true, 7),
            rec("a", "e4", "mug", true, 0),
            rec("b", "e1", "bed", false, 10),
            rec("b", "e2", "bed", false, 10),
            rec("b", "e3", "mug", true, 10),
            rec("b", "e4", "mug", false, 4),
        ]
    }

    #[test]
    fn curves_count_successes_within_t_steps() {
        let names = ["a", "b", "nobody"].map(String::from);
        let curves = success_curves(&records(), &names, 10);
        assert_eq!(curves.len(), 2, "a baseline without records has no curve");
        let a = &curves[0];
        assert_eq!(
            (a.baseline.as_str(), a.episodes, a.within.len()),
            ("a", 4, 11)
        );
        // a succeeded at 0, 3 and 7 steps; its 10-step episode failed.
        let expect = |t: usize| match t {
            0..=2 => 0.25,
            3..=6 => 0.5,
            _ => 0.75,
        };
        for (t, f) in a.within.iter().enumerate() {
            assert_eq!(*f, expect(t), "t = {t}");
        }
        // b's failure at 4 steps does not count; its success at the limit does.
        let b = &curves[1];
        assert!(b.within[..10].iter().all(|f| *f == 0.0));
        assert_eq!(b.within[10], 0.25);
        // The last point is the summary's success mean, the same number.
        let report = Report::build(&records(), &names[..2], 0, 0);
        for (c, s) in curves.iter().zip(report.summaries.iter().step_by(3)) {
            let mean = s.estimate(crate::eval::Measure::Success).unwrap().mean;
            assert_eq!(*c.within.last().unwrap(), mean, "{}", c.baseline);
        }
        // A shorter limit puts later successes at its end, never past 1.
        let short = success_curves(&records(), &names, 5);
        assert_eq!(short[0].within, vec![0.25, 0.25, 0.25, 0.5, 0.5, 0.75]);
    }

    #[test]
    fn class_success_is_per_baseline_and_class() {
        let names = ["a", "b"].map(String::from);
        let cs = ClassSuccess::of(&records(), &names);
        assert_eq!(cs.classes, ["bed", "mug"]);
        assert_eq!(cs.counts[0], ("a".to_string(), vec![(1, 2), (2, 2)]));
        assert_eq!(cs.counts[1], ("b".to_string(), vec![(0, 2), (1, 2)]));
        assert_eq!(rate(cs.counts[0].1[0]), Some(0.5));
        assert_eq!(rate((0, 0)), None);
    }
}
