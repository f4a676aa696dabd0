//! The failure table: how the episodes of one baseline and group ended, what lay at
//! the wrong stops, and how far the goal got through perception in the failed
//! episodes — the split papers in this field make by hand, from the records'
//! `outcome`, `stop_cause` and `first_*` fields.

use super::record::{EpisodeRecord, Outcome, StopCause};

/// How far the goal got in a failed episode, in the order of the pipeline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Reach {
    /// No instance of the goal class ever came into view: an exploration miss.
    NeverInView,
    /// In view, never detected as the goal class: a perception miss.
    NotDetected,
    /// Detected, never in the mapper's goal channel: a mapping miss.
    NotMapped,
    /// In the goal channel, and still a failure: a planning or stopping error.
    Mapped,
}

impl Reach {
    pub const ALL: [Reach; 4] = [
        Reach::NeverInView,
        Reach::NotDetected,
        Reach::NotMapped,
        Reach::Mapped,
    ];

    pub fn of(r: &EpisodeRecord) -> Reach {
        if r.first_mapped.is_some() {
            Reach::Mapped
        } else if r.first_detected.is_some() {
            Reach::NotMapped
        } else if r.first_in_view.is_some() {
            Reach::NotDetected
        } else {
            Reach::NeverInView
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Reach::NeverInView => "never_in_view",
            Reach::NotDetected => "not_detected",
            Reach::NotMapped => "not_mapped",
            Reach::Mapped => "mapped",
        }
    }

    fn label(self) -> &'static str {
        match self {
            Reach::NeverInView => "never in view",
            Reach::NotDetected => "not detected",
            Reach::NotMapped => "not mapped",
            Reach::Mapped => "mapped",
        }
    }
}

/// Episode counts of one baseline in one group.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Failures {
    /// Per outcome, in [`Outcome::ALL`] order.
    pub outcomes: [usize; 5],
    /// Wrong stops per cause, in [`StopCause::ALL`] order.
    pub stop_causes: [usize; 4],
    /// Failed episodes (every outcome but success) per [`Reach`], in
    /// [`Reach::ALL`] order.
    pub reach: [usize; 4],
}

impl Failures {
    pub fn count<'r>(records: impl IntoIterator<Item = &'r EpisodeRecord>) -> Failures {
        let mut f = Failures::default();
        for r in records {
            f.outcomes[index(&Outcome::ALL, r.outcome)] += 1;
            if let Some(c) = r.stop_cause {
                f.stop_causes[index(&StopCause::ALL, c)] += 1;
            }
            if r.outcome != Outcome::Success {
                f.reach[index(&Reach::ALL, Reach::of(r))] += 1;
            }
        }
        f
    }

    pub fn outcome(&self, o: Outcome) -> usize {
        self.outcomes[index(&Outcome::ALL, o)]
    }

    pub fn stop_cause(&self, c: StopCause) -> usize {
        self.stop_causes[index(&StopCause::ALL, c)]
    }

    pub fn reach(&self, r: Reach) -> usize {
        self.reach[index(&Reach::ALL, r)]
    }

    /// The table's count cells, in [`column_labels`] order.
    pub fn cells(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        out.push(self.outcome(Outcome::Success).to_string());
        out.push(self.outcome(Outcome::WrongStop).to_string());
        out.extend(
            StopCause::ALL
                .iter()
                .map(|&c| self.stop_cause(c).to_string()),
        );
        for o in [Outcome::Timeout, Outcome::GaveUp, Outcome::Errored] {
            out.push(self.outcome(o).to_string());
        }
        out.extend(Reach::ALL.iter().map(|&r| self.reach(r).to_string()));
        out
    }
}

fn index<T: PartialEq>(all: &[T], x: T) -> usize {
    all.iter()
        .position(|a| *a == x)
        .expect("every variant is listed")
}

/// Column labels of the count cells ([`Failures::cells`]) in the tables.
pub fn column_labels() -> Vec<String> {
    let mut out = vec!["success".to_string(), "wrong stop".to_string()];
    out.extend(StopCause::ALL.iter().map(|c| {
        match c {
            StopCause::NearGoal => "·near goal",
            StopCause::FalsePositive => "·false pos.",
            StopCause::ConfusedLabel => "·confused",
            StopCause::Nothing => "·nothing",
        }
        .to_string()
    }));
    out.extend(["timeout", "gave up", "errored"].map(String::from));
    out.extend(Reach::ALL.iter().map(|r| format!("failed: {}", r.label())));
    out
}

/// Column names of the count cells in `summary.csv`.
pub fn csv_columns() -> Vec<String> {
    let mut out = vec![
        "outcome_success".to_string(),
        "outcome_wrong_stop".to_string(),
    ];
    out.extend(
        StopCause::ALL
            .iter()
            .map(|c| format!("wrong_stop_{}", c.name())),
    );
    out.extend(
        [Outcome::Timeout, Outcome::GaveUp, Outcome::Errored]
            .iter()
            .map(|o| format!("outcome_{}", o.name())),
    );
    out.extend(Reach::ALL.iter().map(|r| format!("failed_{}", r.name())));
    out
}

/// What the columns mean, for the notes under the table (one per line).
pub const NOTES: &str = "\
Episode counts. wrong stop: the planner's STOP, not within the success distance;
  ·near goal: a goal instance within 2 m; ·false pos. / ·confused: the nearest goal-class
  label within 2.5 m was a false positive / another class's instance; ·nothing: neither.
gave up: the policy's own stop() (nothing left to explore).
failed: how far the goal got in the failed episodes — in view (≥ the detector's min_pixels),
  detected as its class, in the mapper's goal channel (≥ 0.5 on its footprint).
";

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Group;

    fn rec(outcome: Outcome, cause: Option<StopCause>, firsts: [Option<u32>; 3]) -> EpisodeRecord {
        EpisodeRecord {
            baseline: "b".into(),
            episode: "e".into(),
            scene: "s".into(),
            goal: "mug".into(),
            group: Group::Small,
            success: outcome == Outcome::Success,
            spl: 0.0,
            dts: None,
            steps: 1,
            path_length: 0.0,
            collisions: 0,
            error: None,
            seed: 0,
            outcome,
            stop_cause: cause,
            first_in_view: firsts[0],
            first_detected: firsts[1],
            first_mapped: firsts[2],
            rejected_stops: 0,
            goal_steps: None,
        }
    }

    #[test]
    fn counts_split_outcomes_causes_and_reach() {
        let s = Some(3);
        let records = [
            rec(Outcome::Success, None, [s, s, s]),
            rec(
                Outcome::WrongStop,
                Some(StopCause::FalsePositive),
                [None, None, None],
            ),
            rec(Outcome::WrongStop, Some(StopCause::NearGoal), [s, s, s]),
            rec(Outcome::Timeout, None, [s, None, None]),
            rec(Outcome::GaveUp, None, [s, s, None]),
        ];
        let f = Failures::count(&records);
        assert_eq!(f.outcome(Outcome::Success), 1);
        assert_eq!(f.outcome(Outcome::WrongStop), 2);
        assert_eq!(f.outcome(Outcome::Errored), 0);
        assert_eq!(f.stop_cause(StopCause::FalsePositive), 1);
        assert_eq!(f.stop_cause(StopCause::NearGoal), 1);
        // The success does not count among the failures.
        assert_eq!(f.reach, [1, 1, 1, 1]);
        let cells = f.cells();
        assert_eq!(cells.len(), column_labels().len());
        assert_eq!(cells.len(), csv_columns().len());
        assert_eq!(
            cells,
            ["1", "2", "1", "1", "0", "0", "1", "1", "0", "1", "1", "1", "1"]
        );
    }
}
