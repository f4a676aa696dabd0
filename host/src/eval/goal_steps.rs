//! Where an episode's steps went: each step is charged to the kind of goal whose
//! pursuit chose its action, and new goals are counted by kind. It is the figure
//! that tells a policy that searches believed receptacles from one that explores:
//! how many steps went to approaching belief regions, and how many regions it
//! tried, in the episodes that failed as against those that did not — measured on
//! every episode of a run instead of on traces of a few.

use serde::{Deserialize, Serialize};

use super::record::{EpisodeRecord, Outcome};

/// The kind of goal a step served.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GoalKind {
    /// A frontier (`explore(f)`).
    Explore,
    /// Cells approached without stopping there (`go_to(cells, false, ..)`): in
    /// `belief_search.rhai`, a belief region.
    Approach,
    /// Cells approached to stop there (`go_to(cells)`): a detected target.
    Target,
    /// Turning to face a point (`look_at`).
    Look,
    /// No goal's pursuit: turning with nothing decided (`look_around`, three
    /// decisions in one step without an action), the verified stop rule's look,
    /// the STOP itself.
    Other,
}

impl GoalKind {
    pub const ALL: [GoalKind; 5] = [
        GoalKind::Explore,
        GoalKind::Approach,
        GoalKind::Target,
        GoalKind::Look,
        GoalKind::Other,
    ];

    pub fn name(self) -> &'static str {
        match self {
            GoalKind::Explore => "explore",
            GoalKind::Approach => "approach",
            GoalKind::Target => "target",
            GoalKind::Look => "look",
            GoalKind::Other => "other",
        }
    }
}

/// One episode's steps and goals by [`GoalKind`] (the record's `goal_steps`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GoalSteps {
    /// Steps per kind, in [`GoalKind::ALL`] order; they sum to the episode's steps.
    pub steps: [u32; 5],
    /// Goals set per kind (one that differs from the goal before it in kind or
    /// cells; a decision that keeps the goal sets none); `Other` is always 0.
    pub goals: [u32; 5],
    /// Of the approach goals and their steps, those whose cells held no instance
    /// of the goal class (none within [`HELD_RADIUS`] of a cell; ground truth no
    /// plugin sees): `[steps, goals]` — the search's steps on empty regions.
    #[serde(default)]
    pub empty_approach: [u32; 2],
}

/// How near a goal instance's footprint (its points, with their margin) must come
/// to a cell of an approach goal for the goal to have held it, metres: a belief
/// region is drawn on the receptacle's cells, and the object stands on it.
pub const HELD_RADIUS: f32 = 0.25;

impl GoalSteps {
    /// `ALL` lists the kinds in declaration order.
    fn at(k: GoalKind) -> usize {
        k as usize
    }

    pub fn charge(&mut self, k: GoalKind) {
        self.steps[Self::at(k)] += 1;
    }

    pub fn count_goal(&mut self, k: GoalKind) {
        self.goals[Self::at(k)] += 1;
    }

    pub fn steps_of(&self, k: GoalKind) -> u32 {
        self.steps[Self::at(k)]
    }

    pub fn goals_of(&self, k: GoalKind) -> u32 {
        self.goals[Self::at(k)]
    }
}

/// Whether any of `points` (episode frame, metres) lies within [`HELD_RADIUS`] of
/// the centre of one of `cells` (`[i, j]` of a map of `resolution`-metre cells,
/// cell (0, 0)'s corner at `origin`).
pub fn holds_any(
    cells: &[[u32; 2]],
    resolution: f32,
    origin: [f32; 2],
    points: &[[f32; 2]],
) -> bool {
    let r2 = HELD_RADIUS * HELD_RADIUS;
    cells.iter().any(|c| {
        let x = origin[0] + (c[0] as f32 + 0.5) * resolution;
        let y = origin[1] + (c[1] as f32 + 0.5) * resolution;
        points
            .iter()
            .any(|p| (p[0] - x).powi(2) + (p[1] - y).powi(2) <= r2)
    })
}

/// The steps of one baseline's episodes in one group, split by whether the
/// episode succeeded (the two rows of the table), summed over the episodes.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepSplit {
    /// `[successes, failures]`: episodes with `goal_steps` and their sums.
    pub episodes: [usize; 2],
    pub sums: [GoalSteps; 2],
}

impl StepSplit {
    /// Records without `goal_steps` (written before it existed) are left out.
    pub fn count<'r>(records: impl IntoIterator<Item = &'r EpisodeRecord>) -> StepSplit {
        let mut s = StepSplit::default();
        for r in records {
            let Some(g) = &r.goal_steps else { continue };
            let side = usize::from(r.outcome != Outcome::Success);
            s.episodes[side] += 1;
            for k in 0..5 {
                s.sums[side].steps[k] += g.steps[k];
                s.sums[side].goals[k] += g.goals[k];
            }
            for k in 0..2 {
                s.sums[side].empty_approach[k] += g.empty_approach[k];
            }
        }
        s
    }

    /// The table's cells for one side (0 = successes, 1 = failures): episodes, mean
    /// steps, the share of steps per kind (percent), approach goals per episode,
    /// the share of the steps spent on approach goals that held no goal instance
    /// (percent of all steps); `None` when that side has no episodes.
    pub fn cells(&self, side: usize) -> Option<Vec<String>> {
        let n = self.episodes[side];
        if n == 0 {
            return None;
        }
        let g = &self.sums[side];
        let total: u32 = g.steps.iter().sum();
        let mut out = vec![n.to_string(), format!("{:.0}", total as f64 / n as f64)];
        out.extend(GoalKind::ALL.iter().map(|&k| {
            let share = if total == 0 {
                0.0
            } else {
                100.0 * g.steps_of(k) as f64 / total as f64
            };
            format!("{share:.0} %")
        }));
        out.push(format!(
            "{:.1}",
            g.goals_of(GoalKind::Approach) as f64 / n as f64
        ));
        let empty = if total == 0 {
            0.0
        } else {
            100.0 * g.empty_approach[0] as f64 / total as f64
        };
        out.push(format!("{empty:.0} %"));
        Some(out)
    }
}

/// Column labels after baseline, group and side ([`StepSplit::cells`]).
pub fn column_labels() -> Vec<String> {
    let mut out = vec!["episodes".to_string(), "steps".to_string()];
    out.extend(GoalKind::ALL.iter().map(|k| k.name().to_string()));
    out.push("approach goals".into());
    out.push("on empty regions".into());
    out
}

/// What the table's columns mean, one per line.
pub const NOTES: &str = "steps: mean per episode; explore … other: the share of the steps \
spent pursuing a frontier, cells approached without stopping (belief regions), cells \
to stop at (detected targets), turning to face a point, and anything else (turning \
undecided, the verified stop's look); approach goals: new approach goals per episode; \
on empty regions: the share of the steps spent approaching cells that held no goal \
instance (ground truth: none within 0.25 m).\n";

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Group;

    fn rec(outcome: Outcome, g: Option<GoalSteps>) -> EpisodeRecord {
        EpisodeRecord {
            baseline: "b".into(),
            episode: "e".into(),
            scene: "s".into(),
            goal: "mug".into(),
            group: Group::Small,
            success: outcome == Outcome::Success,
            spl: 0.0,
            dts: None,
            steps: g.map_or(0, |g| g.steps.iter().sum()),
            path_length: 0.0,
            collisions: 0,
            error: None,
            seed: 0,
            outcome,
            stop_cause: None,
            first_in_view: None,
            first_detected: None,
            first_mapped: None,
            rejected_stops: 0,
            goal_steps: g,
        }
    }

    #[test]
    fn successes_and_failures_are_summed_apart_and_old_records_left_out() {
        let g = |steps, goals| {
            Some(GoalSteps {
                steps,
                goals,
                empty_approach: [0, 0],
            })
        };
        let records = [
            rec(Outcome::Success, g([30, 0, 10, 0, 0], [3, 0, 1, 0, 0])),
            rec(
                Outcome::Timeout,
                Some(GoalSteps {
                    steps: [100, 300, 0, 50, 50],
                    goals: [5, 12, 0, 2, 0],
                    empty_approach: [200, 10],
                }),
            ),
            rec(Outcome::GaveUp, g([200, 100, 0, 0, 0], [8, 4, 0, 0, 0])),
            rec(Outcome::Timeout, None),
        ];
        let s = StepSplit::count(&records);
        assert_eq!(s.episodes, [1, 2]);
        assert_eq!(s.sums[1].steps, [300, 400, 0, 50, 50]);
        assert_eq!(
            s.cells(0).unwrap(),
            ["1", "40", "75 %", "0 %", "25 %", "0 %", "0 %", "0.0", "0 %"]
        );
        // 800 steps over 2 failures; approach 400 of 800; 16 approach goals / 2;
        // 200 of the 800 on empty regions.
        assert_eq!(
            s.cells(1).unwrap(),
            ["2", "400", "38 %", "50 %", "0 %", "6 %", "6 %", "8.0", "25 %"]
        );
        assert_eq!(s.cells(0).unwrap().len(), column_labels().len());
        assert_eq!(StepSplit::count(&records[3..]).cells(1), None);
    }

    #[test]
    fn a_region_holds_a_goal_within_a_quarter_metre_of_a_cell_centre() {
        // 0.1 m cells from (−1, −1): cell (10, 10)'s centre is (0.05, 0.05).
        let cells = [[10, 10], [11, 10]];
        let holds = |p: [f32; 2]| holds_any(&cells, 0.1, [-1.0, -1.0], &[[9.0, 9.0], p]);
        assert!(holds([0.05, 0.05]));
        assert!(holds([0.15 + 0.24, 0.05]));
        assert!(!holds([0.15 + 0.26, 0.05]));
        assert!(!holds([0.05, -0.25]));
        assert!(!holds_any(&[], 0.1, [-1.0, -1.0], &[[0.05, 0.05]]));
    }

    #[test]
    fn charges_and_goals_go_to_their_kind() {
        let mut g = GoalSteps::default();
        g.charge(GoalKind::Approach);
        g.charge(GoalKind::Approach);
        g.charge(GoalKind::Other);
        g.count_goal(GoalKind::Approach);
        assert_eq!(g.steps_of(GoalKind::Approach), 2);
        assert_eq!(g.steps_of(GoalKind::Other), 1);
        assert_eq!(g.goals_of(GoalKind::Approach), 1);
        assert_eq!(g.steps, [0, 2, 0, 0, 1]);
        // The index of a kind is its place in ALL.
        for (i, &k) in GoalKind::ALL.iter().enumerate() {
            assert_eq!(GoalSteps::at(k), i);
        }
    }
}
