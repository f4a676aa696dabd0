//! The verified stop rule end to end (`runtime::stop_rule`): one host rule for
//! every baseline, whatever its planner, and the paper's rule left as it was.

mod common;

use std::collections::HashSet;

use common::root;
use navlab::eval::{EpisodeRecord, Outcome, StopCause};
use navlab::runtime::run::{prepare, RunOptions};
use navlab::sim::agent::AgentConfig;

/// Runs `baselines` (rhai map literals over the shared Neural SLAM + FBE parts,
/// `m`) on 3 training episodes per group.
fn run(name: &str, baselines: &str) -> Vec<EpisodeRecord> {
    let dir = std::env::temp_dir().join(format!("navlab_stop_{name}_{}", std::process::id()));
    std::fs::create_dir_all(dir.join("goal_policies")).unwrap();
    std::fs::create_dir_all(dir.join("experiments")).unwrap();
    std::fs::copy(
        root().join("scripts/goal_policies/detected_or_frontier.rhai"),
        dir.join("goal_policies/detected_or_frontier.rhai"),
    )
    .unwrap();
    let exp = dir.join("experiments/rule.rhai");
    std::fs::write(
        &exp,
        format!(
            r#"let m = #{{ mapper: "semantic_mapper", exploration: "frontier", planner: "fmm_planner",
                          goal_policy: "detected_or_frontier" }};
               // Many false positives: the paper's rule stops at some of them.
               let noisy = #{{ false_positives: #{{ per_frame: 1.5 }} }};
               #{{ episodes: "train", seed: 11, baselines: [{baselines}] }}"#
        ),
    )
    .unwrap();
    let opts = RunOptions {
        episodes_per_group: Some(3),
        jobs: 2,
        agent: AgentConfig {
            max_steps: 200,
            ..AgentConfig::default()
        },
        ..RunOptions::default()
    };
    let prep = prepare(&root().join("scenes"), &exp, opts).unwrap();
    let mut out = Vec::new();
    prep.run_all(&HashSet::new(), |r| {
        out.push(r.clone());
        Ok(())
    })
    .unwrap();
    std::fs::remove_dir_all(&dir).ok();
    out.sort_by_key(|r| r.key());
    out
}

fn of<'a>(recs: &'a [EpisodeRecord], baseline: &str) -> Vec<&'a EpisodeRecord> {
    recs.iter().filter(|r| r.baseline == baseline).collect()
}

fn false_positive_stops(recs: &[&EpisodeRecord]) -> usize {
    recs.iter()
        .filter(|r| r.stop_cause == Some(StopCause::FalsePositive))
        .count()
}

#[test]
fn the_verified_rule_refuses_false_stops_of_every_planner_and_the_papers_rule_never_does() {
    let recs = run(
        "planners",
        r#"m + #{ name: "paper", detector: noisy },
           m + #{ name: "verified", detector: noisy, stop_rule: "verified" },
           m + #{ name: "random paper", detector: noisy, planner: "random_walk" },
           m + #{ name: "random verified", detector: noisy, planner: "random_walk",
                  stop_rule: "verified" }"#,
    );
    let (paper, verified) = (of(&recs, "paper"), of(&recs, "verified"));
    let (rpaper, rverified) = (of(&recs, "random paper"), of(&recs, "random verified"));
    assert_eq!(paper.len(), 6);
    assert!(recs.iter().all(|r| r.error.is_none()), "{recs:#?}");
    // The paper's rule takes every STOP: nothing is refused.
    for r in paper.iter().chain(&rpaper) {
        assert_eq!(r.rejected_stops, 0, "{}", r.episode);
    }
    // The false positives draw the paper's rule into wrong stops; the verified
    // rule refuses those claims (counted) and stops at false positives less.
    let fp = false_positive_stops(&paper);
    assert!(fp >= 2, "the fixture should draw false stops: {fp}");
    let refused: u32 = verified.iter().map(|r| r.rejected_stops).sum();
    assert!(
        refused >= fp as u32,
        "refused {refused} of {fp} false stops"
    );
    assert!(false_positive_stops(&verified) < fp, "{verified:#?}");
    // The same rule holds for a planner that stops on its own: the random walk's
    // STOPs far from any goal label are refused, so it stops wrongly less often.
    let wrong = |rs: &[&EpisodeRecord]| {
        rs.iter()
            .filter(|r| r.outcome == Outcome::WrongStop)
            .count()
    };
    let rrefused: u32 = rverified.iter().map(|r| r.rejected_stops).sum();
    assert!(rrefused > 0, "{rverified:#?}");
    assert!(
        wrong(&rverified) < wrong(&rpaper),
        "{} vs {}",
        wrong(&rverified),
        wrong(&rpaper)
    );
}

#[test]
fn naming_the_papers_rule_is_the_default() {
    let recs = run(
        "identity",
        r#"m + #{ name: "default" }, m + #{ name: "paper", stop_rule: "paper" }"#,
    );
    // Naming the paper's rule is the default: the same records, step for step.
    let (a, b) = (of(&recs, "default"), of(&recs, "paper"));
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(
            (x.success, x.steps, x.path_length, x.outcome),
            (y.success, y.steps, y.path_length, y.outcome),
            "{}",
            x.episode
        );
    }
}

#[test]
fn every_step_is_charged_to_the_goal_it_served() {
    use navlab::eval::GoalKind;
    let recs = run(
        "goal_steps",
        r#"m + #{ name: "paper" }, m + #{ name: "verified", stop_rule: "verified" }"#,
    );
    assert_eq!(recs.len(), 12);
    for r in &recs {
        let g = r
            .goal_steps
            .unwrap_or_else(|| panic!("{}: no goal_steps", r.episode));
        // Every step counted once, whatever ended the episode.
        assert_eq!(g.steps.iter().sum::<u32>(), r.steps, "{} {g:?}", r.episode);
        // This policy explores frontiers and goes to detected targets to stop
        // there; it never approaches cells without stopping or turns to a point.
        assert!(g.goals_of(GoalKind::Explore) >= 1, "{} {g:?}", r.episode);
        assert!(g.steps_of(GoalKind::Explore) > 0, "{} {g:?}", r.episode);
        for k in [GoalKind::Approach, GoalKind::Look] {
            assert_eq!(
                (g.steps_of(k), g.goals_of(k)),
                (0, 0),
                "{} {g:?}",
                r.episode
            );
        }
        assert_eq!(g.goals_of(GoalKind::Other), 0);
        assert_eq!(g.empty_approach, [0, 0], "{} {g:?}", r.episode);
        // A success set a target to stop at (the planner's STOP on arrival).
        if r.success {
            assert!(g.goals_of(GoalKind::Target) >= 1, "{} {g:?}", r.episode);
        }
        // The STOP itself serves no goal's pursuit.
        if matches!(
            r.outcome,
            Outcome::Success | Outcome::WrongStop | Outcome::GaveUp
        ) {
            assert!(g.steps_of(GoalKind::Other) >= 1, "{} {g:?}", r.episode);
        }
        // Target steps only after a target goal was set.
        if g.goals_of(GoalKind::Target) == 0 {
            assert_eq!(g.steps_of(GoalKind::Target), 0, "{} {g:?}", r.episode);
        }
    }
}
