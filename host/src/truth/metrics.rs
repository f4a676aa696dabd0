//! The ObjectNav evaluation measures, computed from an episode's outcome.
//!
//! Inputs come from [`super::goals`]: `d` is the geodesic distance to the nearest
//! instance of the goal class, `l` the geodesic distance to the success region
//! `S = {d ≤ d_s}`, both on the ground-truth grid; `d_s` = 1.0 m
//! ([`SUCCESS_DISTANCE`]).
//!
//! * **Success** — habitat-lab's `Success` measure for ObjectNav, with SemExp's
//!   `d_s` = 1.0 m: `S = 1` iff the agent called STOP and `d(end) ≤ d_s`. (habitat-lab
//!   writes `distance_to_target < success_distance`; the two differ only on the
//!   boundary itself, a set of measure zero for a continuous agent.)
//! * **SPL** — Success weighted by (normalised inverse) Path Length, Anderson et al.
//!   2018, "On Evaluation of Embodied Navigation Agents" (arXiv:1807.06757), as
//!   habitat-lab's `SPL`: `SPL = S · l / max(l, p)`, with `l = l(start)` the
//!   shortest walk from the start into the success region and `p` the length of the
//!   path the agent walked. `max` makes `SPL ≤ 1` even if `p < l` through
//!   discretisation. When `l = p = 0` (the agent started inside `S` and stopped
//!   without moving) the ratio is 0/0; we define `SPL = S` there, the limit of
//!   `l / max(l, p)` along `p = l → 0` (habitat-lab would divide by zero).
//! * **DTS** — Distance To Success, Chaplot et al. 2020, "Object Goal Navigation
//!   using Goal-Oriented Semantic Exploration" (SemExp): `DTS = max(d(end) − d_s, 0)`,
//!   the distance from the success threshold boundary at the end of the episode,
//!   whether or not STOP was called. With `d` a geodesic distance this equals
//!   `l(end)` wherever the optimal path to the goal walks into `S` (see
//!   [`super::goals`]).
//!
//! Per-episode values are averaged over episodes by the caller.

use super::goals::SUCCESS_DISTANCE;

/// What the evaluation needs to know about one finished episode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeOutcome {
    /// The episode ended because the agent chose STOP (not a step limit).
    pub called_stop: bool,
    /// `d(end)`, metres: geodesic distance from the final position to the nearest
    /// goal instance. `f64::INFINITY` when the final position is cut off from every
    /// instance.
    pub d_end: f64,
    /// `l(start)`, metres: shortest walk from the start into the success region.
    pub l_start: f64,
    /// Length of the path the agent walked, metres.
    pub path_length: f64,
}

/// The per-episode measures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measures {
    pub success: bool,
    /// In [0, 1].
    pub spl: f64,
    /// Metres, ≥ 0; infinite when `d_end` is.
    pub dts: f64,
}

impl Measures {
    /// Success as 1.0 / 0.0, for averaging.
    pub fn success_value(&self) -> f64 {
        if self.success {
            1.0
        } else {
            0.0
        }
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MetricsError {
    /// An input that cannot describe a real episode: NaN, negative, or infinite
    /// where a finite value is required (an episode whose goal cannot be reached from
    /// the start has no shortest path and must not be scored).
    #[error("episode outcome: `{field}` = {value} is not valid ({why})")]
    InvalidInput {
        field: &'static str,
        value: f64,
        why: &'static str,
    },
}

/// Success: STOP was called and `d_end ≤ d_s`. A NaN distance never succeeds.
pub fn success(called_stop: bool, d_end: f64, d_s: f64) -> bool {
    called_stop && d_end <= d_s
}

/// SPL = `S · l / max(l, p)`; `S` when `l = p = 0` (see the module documentation).
pub fn spl(success: bool, l: f64, p: f64) -> f64 {
    if !success {
        return 0.0;
    }
    let m = l.max(p);
    if m > 0.0 {
        l / m
    } else {
        1.0
    }
}

/// DTS = `max(d_end − d_s, 0)`.
pub fn dts(d_end: f64, d_s: f64) -> f64 {
    // Written out rather than `f64::max`, which would turn a NaN into 0.
    let v = d_end - d_s;
    if v > 0.0 {
        v
    } else if v.is_nan() {
        f64::NAN
    } else {
        0.0
    }
}

/// All three measures with `d_s` = [`SUCCESS_DISTANCE`].
pub fn measure(o: &EpisodeOutcome) -> Result<Measures, MetricsError> {
    measure_with(o, SUCCESS_DISTANCE)
}

/// All three measures with an explicit success distance.
pub fn measure_with(o: &EpisodeOutcome, d_s: f64) -> Result<Measures, MetricsError> {
    let bad = |field, value, why| Err(MetricsError::InvalidInput { field, value, why });
    if !(d_s.is_finite() && d_s > 0.0) {
        return bad("d_s", d_s, "must be finite and positive");
    }
    if o.d_end.is_nan() || o.d_end < 0.0 {
        return bad("d_end", o.d_end, "must be >= 0 (infinity allowed)");
    }
    if !(o.l_start.is_finite() && o.l_start >= 0.0) {
        return bad("l_start", o.l_start, "must be finite and >= 0");
    }
    if !(o.path_length.is_finite() && o.path_length >= 0.0) {
        return bad("path_length", o.path_length, "must be finite and >= 0");
    }
    let s = success(o.called_stop, o.d_end, d_s);
    Ok(Measures {
        success: s,
        spl: spl(s, o.l_start, o.path_length),
        dts: dts(o.d_end, d_s),
    })
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;
    use crate::scene::{ClassTable, House, Solids};
    use crate::truth::{GoalDistances, Traversability};

    fn outcome(called_stop: bool, d_end: f64, l_start: f64, path_length: f64) -> EpisodeOutcome {
        EpisodeOutcome {
            called_stop,
            d_end,
            l_start,
            path_length,
        }
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn stop_inside_the_threshold_succeeds() {
        let m = measure(&outcome(true, 0.8, 4.0, 5.0)).unwrap();
        assert!(m.success);
        assert!(close(m.spl, 0.8));
        assert_eq!(m.dts, 0.0);
        assert_eq!(m.success_value(), 1.0);
    }

    #[test]
    fn stop_too_far_fails_with_distance_to_success() {
        let m = measure(&outcome(true, 2.5, 4.0, 5.0)).unwrap();
        assert!(!m.success);
        assert_eq!(m.spl, 0.0);
        assert!(close(m.dts, 1.5));
    }

    #[test]
    fn no_stop_is_failure_even_close_to_the_goal() {
        let m = measure(&outcome(false, 0.5, 4.0, 5.0)).unwrap();
        assert!(!m.success);
        assert_eq!(m.spl, 0.0);
        // DTS does not care about STOP.
        assert_eq!(m.dts, 0.0);
    }

    #[test]
    fn boundary_and_clamping() {
        // Exactly at d_s succeeds.
        assert!(measure(&outcome(true, 1.0, 3.0, 3.0)).unwrap().success);
        // p < l cannot happen with exact geometry but can through discretisation:
        // max(l, p) keeps SPL at 1.
        let m = measure(&outcome(true, 0.2, 4.0, 3.5)).unwrap();
        assert_eq!(m.spl, 1.0);
        // Started in S and stopped at once: SPL = S.
        assert_eq!(measure(&outcome(true, 0.3, 0.0, 0.0)).unwrap().spl, 1.0);
        // Started in S but wandered: l / p = 0.
        assert_eq!(measure(&outcome(true, 0.3, 0.0, 2.0)).unwrap().spl, 0.0);
        // Cut off from the goal at the end: failure, infinite DTS.
        let m = measure(&outcome(true, f64::INFINITY, 4.0, 5.0)).unwrap();
        assert!(!m.success && m.dts.is_infinite());
    }

    #[test]
    fn invalid_inputs_are_errors_not_panics() {
        for o in [
            outcome(true, f64::NAN, 4.0, 5.0),
            outcome(true, -0.1, 4.0, 5.0),
            outcome(true, 0.5, f64::INFINITY, 5.0),
            outcome(true, 0.5, f64::NAN, 5.0),
            outcome(true, 0.5, 4.0, -1.0),
            outcome(true, 0.5, 4.0, f64::INFINITY),
        ] {
            assert!(measure(&o).is_err(), "{o:?}");
        }
        assert!(measure_with(&outcome(true, 0.5, 4.0, 5.0), 0.0).is_err());
        let e = measure(&outcome(true, f64::NAN, 1.0, 1.0)).unwrap_err();
        assert!(e.to_string().contains("d_end"), "{e}");
        // The unit functions stay total on their own.
        assert!(!success(true, f64::NAN, 1.0));
        assert!(dts(f64::NAN, 1.0).is_nan());
    }

    /// The two_rooms fixture: start in the living room at the cell centre
    /// (6.025, 1.025), goal "mug" (on the dining table in the kitchen). The geodesic
    /// to the mug's nearest corner (2.345, 1.145) wraps the doorway's lower jamb,
    /// whose corners (4.05, 2.55) and (3.95, 2.55) the grid clears by r = 0.225 m (the
    /// first free cell centres; see the `goals` tests). By hand:
    ///   start → tangent of the first disc √(2.4952² − r²) = 2.4851, arc r × 0.7478 =
    ///   0.1683; 0.1 along the top; arc r × 0.8247 = 0.1856, tangent to the mug corner
    ///   √(2.1331² − r²) = 2.1212. d(start) = 5.0601 m, l(start) = d − 1 = 4.0601 m.
    #[test]
    fn two_rooms_episode_by_hand() {
        let ct = ClassTable::load(Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../scenes/classes.toml"
        )))
        .unwrap();
        let house = House::load(
            Path::new(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../tests/fixtures/two_rooms.toml"
            )),
            &ct,
        )
        .unwrap();
        let solids = Solids::build(&house, &ct);
        let trav = Traversability::build(&house, &solids);
        let goals = GoalDistances::build(&house, &ct, &solids, &trav);
        let mug = ct.id("mug").unwrap();

        let (d_hand, l_hand) = (5.0601, 4.0601);
        let d_start = goals.distance(mug, [6.025, 1.025]).unwrap();
        let l_start = goals.shortest_path(mug, [6.025, 1.025]).unwrap();
        assert!((d_start - d_hand).abs() < 0.05, "d {d_start}");
        assert!((l_start - l_hand).abs() < 0.05, "l {l_start}");

        // Ends beside the table straight above the mug (d = 0.53 m) after walking
        // 5.2 m: success, SPL = l / 5.2.
        let d_end = goals.distance(mug, [2.31, 1.69]).unwrap();
        let m = measure(&outcome(true, d_end, l_start, 5.2)).unwrap();
        assert!(m.success && m.dts == 0.0);
        assert!((m.spl - l_hand / 5.2).abs() < 0.01, "spl {}", m.spl);

        // Stops in the doorway at cell (3.975, 2.975): the straight line to the mug's
        // corner clears the jamb (0.26 m off it) and the last part reaches over the
        // table, so d = √(1.63² + 1.83²) = 2.4507 m and DTS = 1.4507 m.
        let d_end = goals.distance(mug, [3.99, 2.99]).unwrap();
        let m = measure(&outcome(true, d_end, l_start, 2.6)).unwrap();
        assert!(!m.success && m.spl == 0.0);
        assert!((m.dts - 1.4507).abs() < 0.03, "dts {}", m.dts);
    }
}
