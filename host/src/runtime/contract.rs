//! The contracts of `plugin_api::roles` that the host checks, written in one
//! place: the map of `Mapper::map` (the structure, every step of a run; the
//! values, on a rotating sample every step and in full by `navlab plugins check`)
//! and the proposals of `ExplorationPolicy::propose` (every call).

use std::fmt;

use navlab_plugin_api::abi_stable::std_types::RSlice;
use navlab_plugin_api::MapView;

/// The part of a map that must stay fixed within an episode, and the last step's
/// `bounds` (which may only grow). Equality compares the fixed part only.
#[derive(Debug, Clone, Copy)]
pub struct MapShape {
    width: u32,
    height: u32,
    channels: u32,
    resolution: f32,
    origin: [f32; 2],
    bounds: [u32; 4],
}

impl PartialEq for MapShape {
    fn eq(&self, o: &Self) -> bool {
        (
            self.width,
            self.height,
            self.channels,
            self.resolution,
            self.origin,
        ) == (o.width, o.height, o.channels, o.resolution, o.origin)
    }
}

impl MapShape {
    pub fn of(v: &MapView<'_>) -> Self {
        MapShape {
            width: v.width,
            height: v.height,
            channels: v.channels,
            resolution: v.resolution,
            origin: v.origin,
            bounds: v.bounds,
        }
    }
}

fn bounds_empty(b: [u32; 4]) -> bool {
    b[0] >= b[2] || b[1] >= b[3]
}

impl fmt::Display for MapShape {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}×{} cells × {} channels at {} m, origin ({}, {})",
            self.width, self.height, self.channels, self.resolution, self.origin[0], self.origin[1]
        )
    }
}

/// Structural problems of a map: no cells, a bad resolution or origin, array
/// lengths that disagree with the shape, `bounds` not within the map, and (given
/// the previous step's shape) a shape that changed within the episode or bounds
/// that shrank. A wrong length would make every later reader index out of bounds,
/// so the runtime checks this every step.
pub fn structure_problems(v: &MapView<'_>, first: Option<&MapShape>) -> Vec<String> {
    let mut out = Vec::new();
    // u128: a malformed map may claim sizes whose product overflows u64.
    let cells = v.width as u128 * v.height as u128;
    if cells == 0 {
        out.push(format!("map is {}×{}: it has no cells", v.width, v.height));
    }
    if !(v.resolution.is_finite() && v.resolution > 0.0) {
        out.push(format!(
            "resolution is {}; it must be a positive number of metres",
            v.resolution
        ));
    }
    if !v.origin.iter().all(|o| o.is_finite()) {
        out.push(format!("origin {:?} is not finite", v.origin));
    }
    let arrays: [(&str, &RSlice<'_, f32>, u128, String); 3] = [
        ("obstacle", &v.obstacle, cells, "width × height".into()),
        ("explored", &v.explored, cells, "width × height".into()),
        (
            "semantic",
            &v.semantic,
            cells * v.channels as u128,
            format!("channels × width × height = {} × {cells}", v.channels),
        ),
    ];
    for (name, values, expected, how) in arrays {
        if values.len() as u128 != expected {
            out.push(format!(
                "{name} has {} values; expected {how} = {expected}",
                values.len()
            ));
        }
    }
    let [i0, j0, i1, j1] = v.bounds;
    if i0 > i1 || j0 > j1 || i1 > v.width || j1 > v.height {
        out.push(format!(
            "bounds [{i0}, {j0}, {i1}, {j1}) are not a window of the {}×{} map \
             (need i0 <= i1 <= width, j0 <= j1 <= height)",
            v.width, v.height
        ));
    }
    if let Some(first) = first {
        let now = MapShape::of(v);
        if now != *first {
            out.push(format!(
                "the map's shape changed within the episode: {first} at the first step, {now} now"
            ));
        }
        let [p0, q0, p1, q1] = first.bounds;
        let holds = i0 <= p0 && j0 <= q0 && i1 >= p1 && j1 >= q1;
        if !bounds_empty(first.bounds) && !holds {
            out.push(format!(
                "bounds shrank within the episode: [{p0}, {q0}, {p1}, {q1}) at the last step, \
                 [{i0}, {j0}, {i1}, {j1}) now (they may only grow)"
            ));
        }
    }
    out
}

/// The planes of a map with what each must hold outside `bounds` and whether its
/// values must lie in [0, 1]: (name, offset of the plane in its array, plane,
/// background, unit range).
fn planes<'a>(v: &MapView<'a>) -> Vec<(&'static str, usize, &'a [f32], f32, bool)> {
    let n = v.width as usize * v.height as usize;
    let mut out: Vec<(&'static str, usize, &'a [f32], f32, bool)> = vec![
        ("obstacle", 0, v.obstacle.as_slice(), 0.0, true),
        ("explored", 0, v.explored.as_slice(), 0.0, true),
    ];
    let sem = v.semantic.as_slice();
    for c in 0..v.channels as usize {
        if let Some(plane) = sem.get(c * n..(c + 1) * n) {
            let bg = v.background(c as u32).unwrap_or(0.0);
            out.push(("semantic", c * n, plane, bg, false));
        }
    }
    out
}

/// The first cell of row `j` of `plane` (`w` wide) outside the columns `cols`
/// (when `j` is inside the bounds' rows) or anywhere in the row (when not) that
/// differs from `bg`: branch-free over the row first, the position on failure.
fn outside_mismatch(
    plane: &[f32],
    w: usize,
    j: usize,
    cols: std::ops::Range<usize>,
    row_inside: bool,
    bg: f32,
) -> Option<usize> {
    let row = &plane[j * w..(j + 1) * w];
    let segs: [std::ops::Range<usize>; 2] = if row_inside {
        [0..cols.start, cols.end..w]
    } else {
        [0..w, w..w]
    };
    for seg in segs {
        let part = &row[seg.clone()];
        if part.iter().fold(false, |acc, &x| acc | (x != bg)) {
            let o = part.iter().position(|&x| x != bg).expect("found above");
            return Some(j * w + seg.start + o);
        }
    }
    None
}

/// Everything wrong with a mapper's map against the contract of `Mapper::map`
/// (and against the shape of the first step, when given): the structure the
/// runtime checks every step, plus every value (finite; obstacle and explored in
/// [0, 1]), which is too costly to scan every step of a run.
pub fn map_problems(v: &MapView<'_>, first: Option<&MapShape>) -> Vec<String> {
    let mut out = structure_problems(v, first);
    let arrays: [(&str, &RSlice<'_, f32>, bool); 3] = [
        ("obstacle", &v.obstacle, true),
        ("explored", &v.explored, true),
        ("semantic", &v.semantic, false),
    ];
    for (name, values, unit_range) in arrays {
        let values = values.as_slice();
        if let Some(k) = values.iter().position(|x| !x.is_finite()) {
            let n = values.iter().filter(|x| !x.is_finite()).count();
            out.push(format!(
                "{name}[{k}] is {} ({n} non-finite values in all); every value must be finite",
                values[k]
            ));
        } else if unit_range {
            if let Some(k) = values.iter().position(|x| !(0.0..=1.0).contains(x)) {
                out.push(format!(
                    "{name}[{k}] is {}; {name} values must be in [0, 1]",
                    values[k]
                ));
            }
        }
    }
    if out.is_empty() {
        let (w, h) = (v.width as usize, v.height as usize);
        let (cols, rows) = v.bounds_ranges();
        let cols = cols.start as usize..cols.end as usize;
        let rows = rows.start as usize..rows.end as usize;
        'planes: for (name, off, plane, bg, _) in planes(v) {
            for j in 0..h {
                if let Some(k) = outside_mismatch(plane, w, j, cols.clone(), rows.contains(&j), bg)
                {
                    out.push(outside_message(v, name, off + k, plane[k], bg));
                    continue 'planes;
                }
            }
        }
    }
    out
}

fn outside_message(v: &MapView<'_>, name: &str, k: usize, x: f32, bg: f32) -> String {
    let [i0, j0, i1, j1] = v.bounds;
    format!(
        "{name}[{k}] is {x} outside the bounds [{i0}, {j0}, {i1}, {j1}); outside them {name} \
         must hold {bg} (MapView::bounds: the written window)"
    )
}

/// What is wrong with a policy's proposals against the contract of
/// `ExplorationPolicy::propose`.
pub fn frontier_problems(
    map: &MapView<'_>,
    proposals: &[navlab_plugin_api::Frontier],
) -> Vec<String> {
    let mut out = Vec::new();
    for (k, f) in proposals.iter().enumerate() {
        if !(f.distance.is_finite() && f.distance >= 0.0) {
            out.push(format!(
                "frontier {k} has distance {}; distances must be finite and >= 0 (drop unreachable frontiers)",
                f.distance
            ));
        }
        if f.target[0] >= map.width || f.target[1] >= map.height {
            out.push(format!(
                "frontier {k} targets cell {:?}, outside the {}×{} map",
                f.target, map.width, map.height
            ));
        }
        if !f.centroid.iter().all(|c| c.is_finite()) {
            out.push(format!(
                "frontier {k} has centroid {:?}; it must be finite",
                f.centroid
            ));
        }
    }
    out
}

/// The period, in steps, over which [`sampled_value_problems`] looks at every
/// value inside the bounds once (for bounds that stay fixed): each step checks the
/// bounds' rows j with `j % VALUE_SAMPLE_PERIOD == step % VALUE_SAMPLE_PERIOD`.
pub const VALUE_SAMPLE_PERIOD: usize = 128;

/// The value contract of [`map_problems`] on a sample, the runtime's per-step
/// check, whose cost follows the written window, not the map's size:
/// * inside the bounds, every 128th row (rotating: every value within
///   [`VALUE_SAMPLE_PERIOD`] steps): finite; obstacle and explored in [0, 1];
/// * outside them, one whole row (row `step % height`, so every row within
///   `height` steps): obstacle and explored 0, each semantic channel its background
///   ([`MapView::background`]).
///
/// Row segments are scanned branch-free (they vectorise), the position only on
/// failure; a mapper that writes a NaN, or writes outside its bounds, keeps doing
/// so, so a sample finds it.
pub fn sampled_value_problems(v: &MapView<'_>, step: u32) -> Vec<String> {
    let (w, h) = (v.width as usize, v.height as usize);
    let mut out = Vec::new();
    if w == 0 || h == 0 {
        return out;
    }
    let (cols, rows) = v.bounds_ranges();
    let cols = cols.start as usize..cols.end as usize;
    let rows = rows.start as usize..rows.end as usize;
    let phase = step as usize % VALUE_SAMPLE_PERIOD;
    let first_row = rows.start
        + (phase + VALUE_SAMPLE_PERIOD - rows.start % VALUE_SAMPLE_PERIOD) % VALUE_SAMPLE_PERIOD;
    let out_row = step as usize % h;
    let mut reported: Vec<&str> = Vec::new();
    for (name, off, plane, bg, unit_range) in planes(v) {
        if reported.contains(&name) {
            continue;
        }
        let ok = |x: &f32| {
            if unit_range {
                (0.0..=1.0).contains(x)
            } else {
                x.is_finite()
            }
        };
        let mut bad = None;
        for j in (first_row..rows.end).step_by(VALUE_SAMPLE_PERIOD) {
            let seg = &plane[j * w + cols.start..j * w + cols.end];
            if seg.iter().fold(false, |acc, x| acc | !ok(x)) {
                let o = seg.iter().position(|x| !ok(x)).expect("found above");
                bad = Some(j * w + cols.start + o);
                break;
            }
        }
        if let Some(k) = bad {
            let expected = if unit_range {
                "finite and in [0, 1]"
            } else {
                "finite"
            };
            out.push(format!(
                "{name}[{}] is {}; {name} values must be {expected}",
                off + k,
                plane[k]
            ));
            reported.push(name);
            continue;
        }
        if let Some(k) =
            outside_mismatch(plane, w, out_row, cols.clone(), rows.contains(&out_row), bg)
        {
            out.push(outside_message(v, name, off + k, plane[k], bg));
            reported.push(name);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn view<'a>(obstacle: &'a [f32], explored: &'a [f32], semantic: &'a [f32]) -> MapView<'a> {
        MapView {
            width: 10,
            height: 10,
            channels: 2,
            resolution: 0.05,
            origin: [0.0, 0.0],
            obstacle: RSlice::from_slice(obstacle),
            explored: RSlice::from_slice(explored),
            semantic: RSlice::from_slice(semantic),
            bounds: [0, 0, 10, 10],
        }
    }

    #[test]
    fn every_value_inside_the_bounds_is_sampled_within_one_period() {
        // 4 × 300 cells, bounds rows 20..290: a NaN in row 137 is seen at step 9.
        let n = 4 * 300;
        let (o, e) = (vec![0.0f32; n], vec![0.0f32; n]);
        let mut sem = vec![0.0f32; n];
        sem[137 * 4 + 2] = f32::NAN;
        let v = MapView {
            width: 4,
            height: 300,
            channels: 1,
            bounds: [0, 20, 4, 290],
            obstacle: RSlice::from_slice(&o),
            explored: RSlice::from_slice(&e),
            semantic: RSlice::from_slice(&sem),
            ..view(&[], &[], &[])
        };
        let found: Vec<u32> = (0..VALUE_SAMPLE_PERIOD as u32)
            .filter(|&s| !sampled_value_problems(&v, s).is_empty())
            .collect();
        assert_eq!(found, [9]);
    }

    #[test]
    fn a_nan_anywhere_in_the_map_is_found_within_one_period_of_steps() {
        let (o, e) = (vec![0.0f32; 100], vec![1.0f32; 100]);
        let mut sem = vec![0.25f32; 200];
        sem[137] = f32::NAN;
        let v = view(&o, &e, &sem);
        let found: Vec<u32> = (0..VALUE_SAMPLE_PERIOD as u32)
            .filter(|&s| !sampled_value_problems(&v, s).is_empty())
            .collect();
        // Exactly the step whose rows hold index 137 (channel 1, row 3).
        assert_eq!(found, [3]);
        let msg = &sampled_value_problems(&v, found[0])[0];
        assert!(msg.contains("semantic[137] is NaN"), "{msg}");
        assert!(map_problems(&v, None)[0].contains("semantic[137]"));
    }

    #[test]
    fn obstacle_values_outside_the_unit_range_are_contract_violations() {
        let mut o = vec![0.0f32; 100];
        o[3] = 2.0;
        let (e, sem) = (vec![1.0f32; 100], vec![0.0f32; 200]);
        let v = view(&o, &e, &sem);
        let msg = &sampled_value_problems(&v, 0)[0];
        assert!(
            msg.contains("obstacle[3] is 2") && msg.contains("[0, 1]"),
            "{msg}"
        );
        assert!(sampled_value_problems(&v, 1).is_empty());
    }

    /// A mapper whose map is written outside the bounds it reports breaks the
    /// contract: found by the sample (within `height` steps) and by the full scan.
    #[test]
    fn values_outside_the_bounds_must_be_background() {
        let (o, mut e) = (vec![0.0f32; 100], vec![0.0f32; 100]);
        // Explored in the window [2, 2, 5, 5) and, wrongly, at cell (7, 6).
        for j in 2..5 {
            for i in 2..5 {
                e[j * 10 + i] = 1.0;
            }
        }
        // Channel 0 is 0 outside; channel 1 a background belief of 0.25.
        let mut sem = vec![0.0f32; 200];
        sem[100..].fill(0.25);
        sem[3 * 10 + 3] = 1.0;
        sem[100 + 4 * 10 + 4] = 0.9;
        let mut v = view(&o, &e, &sem);
        v.bounds = [2, 2, 5, 5];
        assert!(
            map_problems(&v, None).is_empty(),
            "{:?}",
            map_problems(&v, None)
        );
        for s in 0..20 {
            assert!(sampled_value_problems(&v, s).is_empty());
        }
        let mut e2 = e.clone();
        e2[6 * 10 + 7] = 1.0;
        let v2 = MapView {
            explored: RSlice::from_slice(&e2),
            ..v
        };
        let found: Vec<u32> = (0..10)
            .filter(|&s| !sampled_value_problems(&v2, s).is_empty())
            .collect();
        assert_eq!(found, [6]);
        let msg = &map_problems(&v2, None)[0];
        assert!(
            msg.contains("explored[67] is 1 outside the bounds"),
            "{msg}"
        );
        // A belief cell outside the bounds that is not the background.
        let mut sem3 = sem.clone();
        sem3[100 + 9 * 10 + 1] = 0.5;
        let v3 = MapView {
            semantic: RSlice::from_slice(&sem3),
            ..v
        };
        assert!(map_problems(&v3, None)[0].contains("semantic[191] is 0.5"));
        assert!(!sampled_value_problems(&v3, 9).is_empty());
    }

    #[test]
    fn bounds_must_lie_in_the_map_and_only_grow() {
        let (o, e, sem) = (vec![0.0f32; 100], vec![0.0f32; 100], vec![0.0f32; 200]);
        let mut v = view(&o, &e, &sem);
        v.bounds = [0, 0, 11, 4];
        let p = structure_problems(&v, None);
        assert!(p[0].contains("not a window of the 10×10 map"), "{p:?}");
        v.bounds = [3, 3, 6, 6];
        assert!(structure_problems(&v, None).is_empty());
        // An empty window before the first update is fine, and anything holds it.
        v.bounds = [0; 4];
        let before = MapShape::of(&v);
        v.bounds = [3, 3, 6, 6];
        assert!(structure_problems(&v, Some(&before)).is_empty());
        let last = MapShape::of(&v);
        v.bounds = [2, 3, 7, 6];
        assert!(structure_problems(&v, Some(&last)).is_empty());
        v.bounds = [4, 3, 7, 6];
        let p = structure_problems(&v, Some(&last));
        assert!(p[0].contains("bounds shrank within the episode"), "{p:?}");
    }

    #[test]
    fn frontiers_with_nan_distance_or_outside_the_map_are_reported() {
        let (o, e, sem) = (vec![0.0f32; 100], vec![1.0f32; 100], vec![0.0f32; 200]);
        let v = view(&o, &e, &sem);
        let good = navlab_plugin_api::Frontier {
            centroid: [0.2, 0.2],
            target: [4, 4],
            size: 3,
            distance: 1.0,
        };
        assert!(frontier_problems(&v, &[good]).is_empty());
        let nan = navlab_plugin_api::Frontier {
            distance: f32::NAN,
            ..good
        };
        let outside = navlab_plugin_api::Frontier {
            target: [10, 2],
            ..good
        };
        let p = frontier_problems(&v, &[good, nan, outside]);
        assert_eq!(p.len(), 2, "{p:?}");
        assert!(p[0].starts_with("frontier 1 has distance NaN"), "{}", p[0]);
        assert!(p[1].contains("frontier 2 targets cell [10, 2], outside the 10×10 map"));
    }
}
