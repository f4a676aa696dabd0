//! The order in which a run's workers take its (baseline, episode) tasks.
//!
//! Tasks come in episode order (every baseline of an episode before the next
//! episode), so that a run cut short has every baseline on the same episodes. Taken
//! strictly in that order, the run ends with the last episode's slowest baselines
//! (a learned mapper's time-out is ten times a Random episode) while the other
//! worker has nothing left: on a Table 1 of eight baselines that idle tail cost
//! most of the gap between two cores and twice one.
//!
//! So each worker takes, among the pending tasks less than `window` places after
//! the first pending one, the one whose baseline has taken longest per task so far
//! (a baseline with no finished task counts as the longest, so every baseline is
//! measured early; ties go to the earlier task). The window is two episodes' worth
//! of tasks: the order is still episode by episode, give or take two episodes, and
//! the last tasks of the run are the quick ones. Records do not depend on the order
//! (each is a function of its scene, episode, baseline and seed), and the run
//! writes them sorted.

use std::collections::VecDeque;

/// Pending tasks (indices into the run's task list, in its order) and what each
/// baseline's finished tasks took.
#[derive(Debug)]
pub struct Schedule {
    pending: VecDeque<usize>,
    /// Of each task, its baseline.
    baseline_of: Vec<usize>,
    /// Per baseline: seconds of its finished tasks, and how many.
    spent: Vec<(f64, u32)>,
    window: usize,
    /// Tasks still pending when the schedule was cancelled.
    cancelled: usize,
}

impl Schedule {
    /// `baseline_of[t]` is task `t`'s baseline (`< baselines`); a worker chooses
    /// among the pending tasks fewer than `window` (at least 1) places after the
    /// first pending one.
    pub fn new(baseline_of: Vec<usize>, baselines: usize, window: usize) -> Schedule {
        Schedule {
            pending: (0..baseline_of.len()).collect(),
            baseline_of,
            spent: vec![(0.0, 0); baselines],
            window: window.max(1),
            cancelled: 0,
        }
    }

    /// Seconds per task of baseline `b` so far (infinite before its first).
    fn estimate(&self, b: usize) -> f64 {
        match self.spent.get(b) {
            Some(&(s, n)) if n > 0 => s / n as f64,
            _ => f64::INFINITY,
        }
    }

    /// The next task to run, removed from the pending ones (`None` when none is
    /// left).
    pub fn take(&mut self) -> Option<usize> {
        let mut best: Option<(usize, f64)> = None;
        let front = *self.pending.front()?;
        let reach = self
            .pending
            .iter()
            .take_while(|&&t| t < front + self.window);
        for (pos, &t) in reach.enumerate() {
            let e = self.estimate(self.baseline_of[t]);
            if best.is_none_or(|(_, be)| e > be) {
                best = Some((pos, e));
            }
        }
        self.pending.remove(best?.0)
    }

    /// Hands out no more tasks (the run cannot keep what they would give: its
    /// record log failed). Returns how many were left.
    pub fn cancel(&mut self) -> usize {
        self.cancelled += self.pending.len();
        self.pending.clear();
        self.cancelled
    }

    /// How many tasks [`Schedule::cancel`] kept from running.
    pub fn cancelled(&self) -> usize {
        self.cancelled
    }

    /// Task `t` took `seconds`.
    pub fn finished(&mut self, t: usize, seconds: f64) {
        if let Some(s) = self.baseline_of.get(t).and_then(|&b| self.spent.get_mut(b)) {
            s.0 += seconds;
            s.1 += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three baselines over four episodes, episode-major, as `Prepared::tasks`
    /// lists them.
    fn tasks() -> Vec<usize> {
        (0..4).flat_map(|_| 0..3).collect()
    }

    #[test]
    fn every_task_is_handed_out_once_and_never_beyond_the_window() {
        let baseline_of = tasks();
        let mut s = Schedule::new(baseline_of.clone(), 3, 6);
        let mut seen = Vec::new();
        while let Some(t) = s.take() {
            // Fewer than `window` places after the first task not handed out.
            let first = (0..=t).find(|k| !seen.contains(k)).unwrap();
            assert!(t < first + 6, "task {t} taken while {first} waits");
            seen.push(t);
            s.finished(t, [3.0, 1.0, 0.1][baseline_of[t]]);
        }
        let mut sorted = seen.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..12).collect::<Vec<_>>());
    }

    #[test]
    fn the_slowest_baseline_goes_first_and_the_quick_ones_end_the_run() {
        let baseline_of = tasks();
        let cost = [0.1, 3.0, 1.0];
        let mut s = Schedule::new(baseline_of.clone(), 3, 6);
        // Measuring: each baseline once, in task order (none has a time yet).
        let mut order = Vec::new();
        while let Some(t) = s.take() {
            order.push(t);
            s.finished(t, cost[baseline_of[t]]);
        }
        assert_eq!(&order[..3], &[0, 1, 2]);
        // Then slowest first within the window's reach (tasks 3..9, then 6..12
        // once task 3 is gone): baseline 1, then 2, then 0.
        let bs: Vec<usize> = order[3..].iter().map(|&t| baseline_of[t]).collect();
        assert_eq!(bs, [1, 1, 2, 2, 0, 1, 2, 0, 0]);
        // The run ends on the quickest baseline.
        assert_eq!(baseline_of[*order.last().unwrap()], 0);
    }

    #[test]
    fn a_cancelled_schedule_hands_out_nothing_more() {
        let mut s = Schedule::new(tasks(), 3, 6);
        assert_eq!(s.take(), Some(0));
        assert_eq!(s.cancel(), 11);
        assert_eq!(s.take(), None);
    }

    #[test]
    fn a_window_of_one_is_the_task_order() {
        let mut s = Schedule::new(tasks(), 3, 1);
        let mut order = Vec::new();
        while let Some(t) = s.take() {
            s.finished(t, 10.0 - t as f64);
            order.push(t);
        }
        assert_eq!(order, (0..12).collect::<Vec<_>>());
    }
}
