//! The ground-truth egocentric semantic map: C × M × M, channel-major, row-major in
//! the [`Anchor::BottomCentre`] frame (see [`super::config`]).
//!
//! Cell (c, r, k) is 1 when an object of class c covers it: the cell's centre lies
//! inside the object's footprint (the rotated rectangle of its [`Solid`]), and in
//! any case the cell holding the object's centre, so that an object smaller than a
//! cell is never lost. Every object counts, receptacles and small objects alike,
//! whatever its height, and whether or not it is visible from the pose (the map is
//! what is there, not what is seen). Walls and lintels have no class and are not
//! drawn.

use super::config::{ego_cell_offset, ego_cell_to_world, world_to_ego_cell, Anchor};
use crate::scene::solids::Solid;
use crate::sim::pose::Pose;
use crate::world::LoadedScene;

/// The target map of `scene` for an agent at `pose`: `channels × size × size` bytes
/// (0 or 1).
pub fn egocentric_map(
    scene: &LoadedScene,
    channels: usize,
    pose: &Pose,
    size: usize,
    res: f64,
) -> Vec<u8> {
    egocentric_map_anchored(scene, channels, pose, size, res, Anchor::BottomCentre)
}

/// The same map in either egocentric frame.
pub fn egocentric_map_anchored(
    scene: &LoadedScene,
    channels: usize,
    pose: &Pose,
    size: usize,
    res: f64,
    anchor: Anchor,
) -> Vec<u8> {
    let mut out = vec![0u8; channels * size * size];
    let (fw, rt) = (pose.forward(), pose.right());
    let half_diag = size as f64 * res * std::f64::consts::SQRT_2;
    let [cf, cs] = ego_cell_offset(0, 0, size, res, anchor);
    for s in &scene.solids.solids {
        let Some(class) = s.class else { continue };
        let ch = class.index();
        if ch >= channels {
            continue;
        }
        // Cheap reject: farther than the square's reach.
        let (dx, dy) = (s.center[0] - pose.x, s.center[1] - pose.y);
        let reach = s.half[0].hypot(s.half[1]);
        if dx.hypot(dy) > half_diag + reach {
            continue;
        }
        let plane = &mut out[ch * size * size..(ch + 1) * size * size];
        // The solid's extent in the ego grid: its centre's row/col ± reach.
        let f = dx * fw[0] + dy * fw[1];
        let sd = dx * rt[0] + dy * rt[1];
        let r_mid = (cf - f) / res;
        let c_mid = (sd - cs) / res;
        let span = reach / res + 1.0;
        let r0 = (r_mid - span).floor().max(0.0) as usize;
        let r1 = ((r_mid + span).ceil().max(0.0) as usize).min(size - 1);
        let c0 = (c_mid - span).floor().max(0.0) as usize;
        let c1 = ((c_mid + span).ceil().max(0.0) as usize).min(size - 1);
        if r_mid + span < 0.0 || c_mid + span < 0.0 {
            continue;
        }
        for r in r0..=r1 {
            for c in c0..=c1 {
                if covers(s, pose, r, c, size, res, anchor) {
                    plane[r * size + c] = 1;
                }
            }
        }
        if let Some((r, c)) = world_to_ego_cell(pose, s.center, size, res, anchor) {
            plane[r * size + c] = 1;
        }
    }
    out
}

fn covers(
    s: &Solid,
    pose: &Pose,
    r: usize,
    c: usize,
    size: usize,
    res: f64,
    anchor: Anchor,
) -> bool {
    let p = ego_cell_to_world(pose, r, c, size, res, anchor);
    s.footprint_distance(p) == 0.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::ClassTable;
    use crate::world::LoadedScene;
    use std::f64::consts::FRAC_PI_2;
    use std::path::Path;

    fn fixture() -> (ClassTable, LoadedScene) {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let classes = ClassTable::load(&root.join("scenes/classes.toml")).unwrap();
        let scene =
            LoadedScene::load(&root.join("tests/fixtures/two_rooms.toml"), &classes).unwrap();
        (classes, scene)
    }

    fn cells(map: &[u8], ch: usize, size: usize) -> Vec<(usize, usize)> {
        let plane = &map[ch * size * size..(ch + 1) * size * size];
        (0..size * size)
            .filter(|&k| plane[k] == 1)
            .map(|k| (k / size, k % size))
            .collect()
    }

    /// two_rooms: dining_table 1.4 × 0.9 at (2, 1), mug at (2.3, 1.1).
    #[test]
    fn the_table_and_mug_land_where_predicted() {
        let (classes, scene) = fixture();
        let n = classes.len();
        let table = classes.id("dining_table").unwrap().index();
        let mug = classes.id("mug").unwrap().index();
        // Facing east (+x) from (0.5, 1.0): the table spans 0.8..2.2 m ahead, ±0.45
        // m to the side (unrotated; the fixture's table has rotation 0 — checked).
        let pose = Pose::new(0.5, 1.0, 0.0);
        let m = egocentric_map(&scene, n, &pose, 64, 0.05);
        let t = cells(&m, table, 64);
        assert!(!t.is_empty());
        for &(r, c) in &t {
            let [f, s] = ego_cell_offset(r, c, 64, 0.05, Anchor::BottomCentre);
            assert!((0.8..=2.2).contains(&f) && s.abs() <= 0.45, "cell {r},{c}");
        }
        // 1.4 m × 0.9 m at 5 cm: 28 × 18 cells.
        assert_eq!(t.len(), 28 * 18);
        // The mug: 1.8 m ahead, 0.1 m to the left (y = 1.1 is left when facing +x).
        let mg = cells(&m, mug, 64);
        assert!(!mg.is_empty() && mg.len() <= 4, "{mg:?}");
        for &(r, c) in &mg {
            let [f, s] = ego_cell_offset(r, c, 64, 0.05, Anchor::BottomCentre);
            assert!((f - 1.8).abs() < 0.1 && (s + 0.1).abs() < 0.1, "{f} {s}");
        }
        // Nothing of any other class at this pose except what the fixture holds.
        let chair = classes.id("chair").unwrap().index();
        assert!(cells(&m, chair, 64).is_empty());
    }

    #[test]
    fn turning_the_agent_by_90_degrees_rotates_the_map() {
        let (classes, scene) = fixture();
        let n = classes.len();
        // Centred square (exactly symmetric under a quarter turn): turning left by
        // 90° sends cell (r, c) to (c, size − 1 − r).
        let size = 128;
        let a = Pose::new(1.3, 0.7, 0.0);
        let b = Pose::new(1.3, 0.7, FRAC_PI_2);
        let ma = egocentric_map_anchored(&scene, n, &a, size, 0.05, Anchor::Centre);
        let mb = egocentric_map_anchored(&scene, n, &b, size, 0.05, Anchor::Centre);
        let table = classes.id("dining_table").unwrap().index();
        let plane = |m: &[u8], r: usize, c: usize| m[table * size * size + r * size + c];
        let mut ones = 0;
        for r in 0..size {
            for c in 0..size {
                assert_eq!(
                    plane(&ma, r, c),
                    plane(&mb, c, size - 1 - r),
                    "cell {r},{c}"
                );
                ones += plane(&ma, r, c) as usize;
            }
        }
        assert_eq!(ones, 28 * 18);
        // And the bottom-centre map at yaw 90° from below the table sees it ahead.
        let up = Pose::new(2.0, -0.2, FRAC_PI_2);
        let m = egocentric_map(&scene, n, &up, 64, 0.05);
        let t = cells(&m, table, 64);
        assert_eq!(t.len(), 18 * 28);
        for &(r, c) in &t {
            let [f, s] = ego_cell_offset(r, c, 64, 0.05, Anchor::BottomCentre);
            assert!((0.75..=2.15).contains(&f) && s.abs() <= 0.7, "cell {r},{c}");
        }
    }
}
