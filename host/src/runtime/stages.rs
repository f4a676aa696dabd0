//! Where an episode's time goes, stage by stage: the whole-episode bench prints
//! the split of a step (`Prepared::run_one_timed`). Off in runs, which pay nothing
//! for it.
//!
//! Every instant of `runtime::episode::run` belongs to exactly one stage: a lap
//! ends the stage that just ran, and the time since the previous lap is charged to
//! it, so the stages sum to the episode's wall time.

use std::time::Instant;

/// One stage of an episode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Building the episode: the ground truth's start-up (geodesic fields to the
    /// goal instances), the components' resets.
    Setup,
    /// Rendering the view and running the detector (`SimEpisode::observe`).
    Observe,
    /// The mapper's update and its map.
    Map,
    /// The exploration policy's proposals.
    Explore,
    /// The goal script's decision.
    Decide,
    /// The planner.
    Plan,
    /// The verified stop rule's looks.
    Verify,
    /// Moving the agent (collision checks, path length).
    Act,
    /// The host's own work per step: the map contract check, sightings, traces.
    Host,
    /// Scoring the episode at the end (SPL, DTS, the failure's cause).
    Score,
}

impl Stage {
    pub const ALL: [Stage; 10] = [
        Stage::Setup,
        Stage::Observe,
        Stage::Map,
        Stage::Explore,
        Stage::Decide,
        Stage::Plan,
        Stage::Verify,
        Stage::Act,
        Stage::Host,
        Stage::Score,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Stage::Setup => "setup (ground truth, resets)",
            Stage::Observe => "render + detector",
            Stage::Map => "mapper",
            Stage::Explore => "exploration policy",
            Stage::Decide => "goal script",
            Stage::Plan => "planner",
            Stage::Verify => "stop rule",
            Stage::Act => "agent motion",
            Stage::Host => "host (contract, sightings)",
            Stage::Score => "scoring",
        }
    }
}

/// Seconds spent in each stage and how many times it ran (both indexed by
/// `Stage as usize`), over the episodes added up.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StageTimes {
    pub seconds: [f64; Stage::ALL.len()],
    /// Laps that ended the stage: one per call for every stage but `Host`, whose
    /// laps fall between the others.
    pub calls: [u64; Stage::ALL.len()],
    pub steps: u64,
    pub episodes: u64,
}

impl StageTimes {
    pub fn get(&self, s: Stage) -> f64 {
        self.seconds[s as usize]
    }

    /// Milliseconds per call of a stage (0 when it never ran).
    pub fn ms_per_call(&self, s: Stage) -> f64 {
        let n = self.calls[s as usize];
        if n == 0 {
            0.0
        } else {
            1e3 * self.get(s) / n as f64
        }
    }

    pub fn total(&self) -> f64 {
        self.seconds.iter().sum()
    }

    pub fn add(&mut self, other: &StageTimes) {
        for (a, b) in self.seconds.iter_mut().zip(&other.seconds) {
            *a += b;
        }
        for (a, b) in self.calls.iter_mut().zip(&other.calls) {
            *a += b;
        }
        self.steps += other.steps;
        self.episodes += other.episodes;
    }
}

/// The stopwatch of one episode: `lap(s)` charges the time since the last lap to
/// `s`. Does nothing when off.
#[derive(Debug)]
pub(crate) struct Laps {
    last: Option<Instant>,
    pub(crate) times: StageTimes,
}

impl Laps {
    pub(crate) fn new(on: bool) -> Self {
        Laps {
            last: on.then(Instant::now),
            times: StageTimes::default(),
        }
    }

    #[inline]
    pub(crate) fn lap(&mut self, s: Stage) {
        if let Some(last) = self.last.as_mut() {
            let now = Instant::now();
            self.times.seconds[s as usize] += now.duration_since(*last).as_secs_f64();
            self.times.calls[s as usize] += 1;
            *last = now;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn laps_charge_the_time_since_the_last_lap_and_off_charges_nothing() {
        let mut on = Laps::new(true);
        std::thread::sleep(std::time::Duration::from_millis(20));
        on.lap(Stage::Plan);
        on.lap(Stage::Map);
        assert!(on.times.get(Stage::Plan) >= 0.02);
        assert!(on.times.get(Stage::Map) < on.times.get(Stage::Plan));
        assert_eq!(on.times.total(), on.times.seconds.iter().sum::<f64>());
        let mut off = Laps::new(false);
        std::thread::sleep(std::time::Duration::from_millis(5));
        off.lap(Stage::Plan);
        assert_eq!(off.times, StageTimes::default());
        let mut sum = StageTimes::default();
        sum.add(&on.times);
        sum.add(&on.times);
        assert_eq!(sum.get(Stage::Plan), 2.0 * on.times.get(Stage::Plan));
        assert_eq!(sum.calls[Stage::Plan as usize], 2);
        assert_eq!(
            sum.ms_per_call(Stage::Plan),
            1e3 * on.times.get(Stage::Plan)
        );
        assert_eq!(sum.ms_per_call(Stage::Score), 0.0);
    }
}
