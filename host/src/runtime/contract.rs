//! The contracts of `plugin_api::roles` that the host checks, written in one
//! place: the map of `Mapper::map` (the structure, every step of a run; the
//! values, on a rotating sample every step and in full by `navlab plugins check`)
//! and the proposals of `ExplorationPolicy::propose` (every call).

use std::fmt;

use navlab_plugin_api::abi_stable::std_types::RSlice;
use navlab_plugin_api::MapView;

/// The part of a map that must stay fixed within an episode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapShape {
    width: u32,
    height: u32,
    channels: u32,
    resolution: f32,
    origin: [f32; 2],
}

impl MapShape {
    pub fn of(v: &MapView<'_>) -> Self {
        MapShape {
            width: v.width,
            height: v.height,
            channels: v.channels,
            resolution: v.resolution,
            origin: v.origin,
        }
    }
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
/// lengths that disagree with the shape, and (given the first step's shape) a
/// shape that changed within the episode. A wrong length would make every later
/// reader index out of bounds, so the runtime checks this every step.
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
    if let Some(first) = first {
        let now = MapShape::of(v);
        if now != *first {
            out.push(format!(
                "the map's shape changed within the episode: {first} at the first step, {now} now"
            ));
        }
    }
    out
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
    out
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

/// The number of steps over which [`sampled_value_problems`] looks at every value
/// once: each step checks one contiguous 1/128 of each array.
pub const VALUE_SAMPLE_PERIOD: usize = 128;

/// The slice of an array of `len` values that step `step` checks: chunk
/// `step % VALUE_SAMPLE_PERIOD` of `VALUE_SAMPLE_PERIOD` equal chunks.
pub fn sampled_range(len: usize, step: u32) -> std::ops::Range<usize> {
    let chunk = len.div_ceil(VALUE_SAMPLE_PERIOD);
    let start = (step as usize % VALUE_SAMPLE_PERIOD) * chunk;
    start.min(len)..(start + chunk).min(len)
}

/// The value contract of [`map_problems`] on one chunk of each array
/// ([`sampled_range`]): the runtime's per-step check. Every value is looked at
/// within [`VALUE_SAMPLE_PERIOD`] steps, and a mapper that writes a NaN keeps
/// writing them, at 1/128 of a full scan's cost; contiguous chunks rather than a
/// strided sample, so the scan streams through memory (see the pipeline bench's
/// `contract` group).
pub fn sampled_value_problems(v: &MapView<'_>, step: u32) -> Vec<String> {
    let arrays: [(&str, &RSlice<'_, f32>, bool); 3] = [
        ("obstacle", &v.obstacle, true),
        ("explored", &v.explored, true),
        ("semantic", &v.semantic, false),
    ];
    let mut out = Vec::new();
    for (name, values, unit_range) in arrays {
        let values = values.as_slice();
        let range = sampled_range(values.len(), step);
        let start = range.start;
        let chunk = &values[range];
        let ok = |x: &f32| {
            if unit_range {
                (0.0..=1.0).contains(x)
            } else {
                x.is_finite()
            }
        };
        // A branch-free pass first (it vectorises), the position only on failure.
        let any_bad = chunk.iter().fold(false, |acc, x| acc | !ok(x));
        let bad = if any_bad {
            chunk.iter().position(|x| !ok(x))
        } else {
            None
        };
        if let Some(k) = bad.map(|k| k + start) {
            let expected = if unit_range {
                "finite and in [0, 1]"
            } else {
                "finite"
            };
            out.push(format!(
                "{name}[{k}] is {}; {name} values must be {expected}",
                values[k]
            ));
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
        }
    }

    #[test]
    fn the_chunks_of_one_period_cover_every_value_once() {
        for len in [0usize, 1, 100, 127, 128, 129, 1000, 230_400] {
            let mut seen = vec![0u8; len];
            for step in 0..VALUE_SAMPLE_PERIOD as u32 {
                for k in sampled_range(len, step) {
                    seen[k] += 1;
                }
            }
            assert!(seen.iter().all(|&n| n == 1), "len {len}");
            // The next period repeats the first.
            assert_eq!(
                sampled_range(len, VALUE_SAMPLE_PERIOD as u32 + 3),
                sampled_range(len, 3)
            );
        }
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
        // Exactly the step whose chunk holds index 137 (chunks of 2 values).
        assert_eq!(found, [68]);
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
        let msg = &sampled_value_problems(&v, 3)[0];
        assert!(
            msg.contains("obstacle[3] is 2") && msg.contains("[0, 1]"),
            "{msg}"
        );
        assert!(sampled_value_problems(&v, 4).is_empty());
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
