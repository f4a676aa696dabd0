//! The map contract of `plugin_api::Mapper::map`, checked in one place: every
//! step of a run (the structure, cheap) and by `navlab plugins check` (the
//! structure and every value).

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
