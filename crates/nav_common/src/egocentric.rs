//! The egocentric frames of the learned mapper, written once for the dataset
//! generator (host) and the `contextual_mapper` plugin.
//!
//! **Egocentric frame.** A square of `size × size` cells of `res` metres, row-major,
//! row 0 at the top. The agent looks "up" (towards row 0); column index grows to the
//! agent's right. Cell (row r, col c) has its centre at, in the agent frame
//! (forward f, right s):
//!
//! * [`Anchor::BottomCentre`] (the network's output): the agent stands at the
//!   middle of the bottom edge, `f = (size − r − 0.5)·res`, `s = (c + 0.5 − size/2)·res`;
//!   so the map covers `size·res` metres ahead and `size·res / 2` to each side (64 ×
//!   5 cm: 3.2 m ahead, ±1.6 m).
//! * [`Anchor::Centre`] (the context crop): the agent stands at the centre,
//!   `f = (size/2 − r − 0.5)·res`, same `s`.
//!
//! World point = agent position + f·forward + s·right, with forward = (cos yaw,
//! sin yaw) and right = (sin yaw, −cos yaw). Poses are `[x, y, yaw]` in metres and
//! radians (yaw counter-clockwise from +x).

use crate::projection::MapGeom;

/// Where the agent stands in an egocentric square (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Anchor {
    BottomCentre,
    Centre,
}

impl Anchor {
    /// Rows of the square ahead of the agent.
    fn rows_ahead(self, size: usize) -> f64 {
        match self {
            Anchor::BottomCentre => size as f64,
            Anchor::Centre => size as f64 / 2.0,
        }
    }
}

/// Unit forward and right vectors of a heading.
#[inline]
fn axes(yaw: f64) -> ([f64; 2], [f64; 2]) {
    let (s, c) = yaw.sin_cos();
    ([c, s], [s, -c])
}

/// The agent-frame (forward, right) offset of cell (row, col)'s centre, metres.
pub fn ego_cell_offset(row: usize, col: usize, size: usize, res: f64, anchor: Anchor) -> [f64; 2] {
    [
        (anchor.rows_ahead(size) - row as f64 - 0.5) * res,
        (col as f64 + 0.5 - size as f64 / 2.0) * res,
    ]
}

/// The world point of cell (row, col)'s centre for an agent at `pose` = [x, y, yaw].
pub fn ego_cell_to_world(
    pose: [f64; 3],
    row: usize,
    col: usize,
    size: usize,
    res: f64,
    anchor: Anchor,
) -> [f64; 2] {
    let [f, s] = ego_cell_offset(row, col, size, res, anchor);
    let (fw, rt) = axes(pose[2]);
    [
        pose[0] + f * fw[0] + s * rt[0],
        pose[1] + f * fw[1] + s * rt[1],
    ]
}

/// The inverse: the (row, col) cell a world point falls in, if inside the square.
pub fn world_to_ego_cell(
    pose: [f64; 3],
    p: [f64; 2],
    size: usize,
    res: f64,
    anchor: Anchor,
) -> Option<(usize, usize)> {
    let (dx, dy) = (p[0] - pose[0], p[1] - pose[1]);
    let (fw, rt) = axes(pose[2]);
    let f = dx * fw[0] + dy * fw[1];
    let s = dx * rt[0] + dy * rt[1];
    let r = anchor.rows_ahead(size) - f / res;
    let c = s / res + size as f64 / 2.0;
    if r >= 0.0 && c >= 0.0 && r < size as f64 && c < size as f64 {
        Some((r as usize, c as usize))
    } else {
        None
    }
}

/// The centred, heading-up crop of a world-aligned `channels`-channel map: cell
/// (ch, r, k) of `out` (`channels × size × size`, channel-major) is 1 when channel
/// ch of `map` (`channels × geom.len()`, channel-major) is above 0.5 in the map cell
/// holding the world point of crop cell (r, k) in the [`Anchor::Centre`] frame of an
/// agent at `pose` (nearest cell), else 0 — also outside the map.
///
/// This is the context input of the contextual mapper, for the training data and
/// for the plugin at run time alike (which crops its `DetectorMap` with
/// [`crate::semantic::DetectorMap::crop_centred`], the same crop).
pub fn crop_centred<T: From<bool> + Copy>(
    map: &[f32],
    channels: usize,
    geom: &MapGeom,
    pose: [f64; 3],
    size: usize,
    res: f64,
    out: &mut [T],
) {
    let n = geom.len();
    debug_assert_eq!(map.len(), channels * n);
    debug_assert_eq!(out.len(), channels * size * size);
    out.fill(T::from(false));
    let plane = size * size;
    for_each_crop_cell(geom, pose, size, res, |c, k| {
        for ch in 0..channels {
            if map[ch * n + k] > 0.5 {
                out[ch * plane + c] = T::from(true);
            }
        }
    });
}

/// Calls `f(crop cell, map cell)` for every cell (row-major index) of a centred
/// `size × size` crop whose world point falls on the map — what both crops read.
fn for_each_crop_cell(
    geom: &MapGeom,
    pose: [f64; 3],
    size: usize,
    res: f64,
    mut f: impl FnMut(usize, usize),
) {
    for r in 0..size {
        for col in 0..size {
            let p = ego_cell_to_world(pose, r, col, size, res, Anchor::Centre);
            if let Some(k) = geom.index_of(p[0] as f32, p[1] as f32) {
                f(r * size + col, k);
            }
        }
    }
}

/// [`crop_centred`] of a map of 0 / 1 channels given as one word of bits per cell
/// (bit ch set when channel ch is 1, as [`crate::semantic::DetectorMap::marks`]
/// keeps them; at most 32 channels): the same crop, reading one word per crop cell
/// instead of one value per channel — on a large map each channel's value of a
/// cell lies on its own page.
pub fn crop_centred_marks<T: From<bool> + Copy>(
    marks: &[u32],
    channels: usize,
    geom: &MapGeom,
    pose: [f64; 3],
    size: usize,
    res: f64,
    out: &mut [T],
) {
    debug_assert_eq!(marks.len(), geom.len());
    debug_assert!(channels <= 32);
    debug_assert_eq!(out.len(), channels * size * size);
    out.fill(T::from(false));
    let plane = size * size;
    for_each_crop_cell(geom, pose, size, res, |c, k| {
        let mut bits = marks[k];
        while bits != 0 {
            let ch = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            if ch < channels {
                out[ch * plane + c] = T::from(true);
            }
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn bottom_centre_frame_puts_the_agent_on_the_bottom_edge_looking_up() {
        // Facing north (+y) from (1, 2): row 0 is 3.2 m ahead, the left column is west.
        let pose = [1.0, 2.0, FRAC_PI_2];
        let top_left = ego_cell_to_world(pose, 0, 0, 64, 0.05, Anchor::BottomCentre);
        assert!((top_left[0] - (1.0 - 1.575)).abs() < 1e-9);
        assert!((top_left[1] - (2.0 + 3.175)).abs() < 1e-9);
        let (r, c) = world_to_ego_cell(pose, [1.01, 2.1], 64, 0.05, Anchor::BottomCentre).unwrap();
        assert_eq!((r, c), (62, 32));
        assert!(world_to_ego_cell(pose, [1.0, 1.9], 64, 0.05, Anchor::BottomCentre).is_none());
    }

    #[test]
    fn the_transform_round_trips_for_both_anchors() {
        let pose = [-0.3, 4.2, 0.7];
        for anchor in [Anchor::BottomCentre, Anchor::Centre] {
            for (r, c) in [(0, 0), (5, 17), (63, 63), (31, 32)] {
                let p = ego_cell_to_world(pose, r, c, 64, 0.05, anchor);
                assert_eq!(world_to_ego_cell(pose, p, 64, 0.05, anchor), Some((r, c)));
            }
        }
    }

    #[test]
    fn the_crop_of_the_marks_is_the_crop_of_the_channels() {
        // A 0 / 1 map of five channels (a fixed pseudo-random pattern) and its bits;
        // poses at odd headings, one partly off the map.
        let geom = MapGeom::centered(90, 0.05);
        let (channels, n) = (5, geom.len());
        let map: Vec<f32> = (0..channels * n)
            .map(|k| ((k * 2_654_435_761) % 7 == 0) as u8 as f32)
            .collect();
        let marks: Vec<u32> = (0..n)
            .map(|k| {
                (0..channels)
                    .map(|c| ((map[c * n + k] == 1.0) as u32) << c)
                    .sum()
            })
            .collect();
        let s = 40;
        for pose in [[0.3, -0.2, 0.4], [-1.9, 1.7, 2.9], [0.0, 0.0, 0.0]] {
            let mut a = vec![0f32; channels * s * s];
            let mut b = vec![7f32; channels * s * s];
            crop_centred(&map, channels, &geom, pose, s, 0.05, &mut a);
            crop_centred_marks(&marks, channels, &geom, pose, s, 0.05, &mut b);
            assert_eq!(a, b, "{pose:?}");
            assert!(a.contains(&1.0) && a.contains(&0.0));
        }
    }

    #[test]
    fn the_crop_is_heading_up_and_zero_outside() {
        // One marked cell of channel 1 at x ∈ [1, 1.05), y ∈ [0, 0.05); a 64-cell crop
        // (±1.6 m). Facing east from the origin, the mark is 1.025 m straight ahead:
        // row 32 − 20.5 − 0.5 = 11, the column just left of the centre line (31).
        let geom = MapGeom::centered(100, 0.05);
        let mut map = vec![0f32; 2 * geom.len()];
        let k = geom.index_of(1.01, 0.01).unwrap();
        map[geom.len() + k] = 1.0;
        let s = 64;
        let mut out = vec![0u8; 2 * s * s];
        crop_centred(&map, 2, &geom, [0.0, 0.0, 0.0], s, 0.05, &mut out);
        let marks: Vec<usize> = (0..out.len()).filter(|&i| out[i] == 1).collect();
        assert_eq!(marks, [s * s + 11 * s + 31]);
        // Facing north, the same mark is 1.025 m to the right on the row just above
        // the centre: (31, 52).
        let mut f = vec![0f32; 2 * s * s];
        crop_centred(&map, 2, &geom, [0.0, 0.0, FRAC_PI_2], s, 0.05, &mut f);
        let marks: Vec<usize> = (0..f.len()).filter(|&i| f[i] == 1.0).collect();
        assert_eq!(marks, [s * s + 31 * s + 52]);
        // A crop around a point far outside the map is all zeros.
        crop_centred(&map, 2, &geom, [50.0, 50.0, 0.0], s, 0.05, &mut out);
        assert!(out.iter().all(|&v| v == 0));
    }
}
