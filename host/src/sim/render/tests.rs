//! The renderer's tests: depth against geometry, a brute-force ray caster, determinism, the recorded pixels.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use super::*;
use crate::scene::{House, Solids};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn classes() -> ClassTable {
    ClassTable::load(&root().join("scenes/classes.toml")).unwrap()
}

fn two_rooms() -> (ClassTable, House, Solids) {
    let classes = classes();
    let house = House::load(&root().join("tests/fixtures/two_rooms.toml"), &classes).unwrap();
    let solids = Solids::build(&house, &classes);
    (classes, house, solids)
}

fn render(r: &Renderer, pose: Pose) -> Frame {
    let mut f = r.new_frame();
    r.render(&pose, &mut f);
    f
}

/// A 10 m × 10 m single room with the given extra `[[object]]` TOML.
fn one_room(objects: &str) -> (ClassTable, Solids) {
    let classes = classes();
    let text = format!(
        r#"
name = "one_room"
split = "other"
[[room]]
id = "r"
type = "living_room"
outline = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]]
[[wall]]
from = [0.0, 0.0]
to = [10.0, 0.0]
[[wall]]
from = [10.0, 0.0]
to = [10.0, 10.0]
[[wall]]
from = [10.0, 10.0]
to = [0.0, 10.0]
[[wall]]
from = [0.0, 10.0]
to = [0.0, 0.0]
{objects}
"#
    );
    let house = House::parse(Path::new("one_room.toml"), &text, &classes).unwrap();
    let solids = Solids::build(&house, &classes);
    (classes, solids)
}

/// Brute-force reference: per pixel, the nearest 3-D ray hit over every solid and
/// the floor and ceiling planes, in f64. Returns (unclipped z-depth, instance).
fn reference(solids: &Solids, cam: &CameraConfig, pose: Pose, u: usize, v: usize) -> (f64, u32) {
    let (x, s) = (cam.column_slope(u), cam.row_slope(v));
    let (f, r) = (pose.forward(), pose.right());
    let d = [f[0] + x * r[0], f[1] + x * r[1]];
    let ch = cam.height_m;
    let mut best = if s > 0.0 {
        ((solids.wall_height - ch) / s, 0)
    } else if s < 0.0 {
        (-ch / s, 0)
    } else {
        (f64::INFINITY, 0)
    };
    for sol in &solids.solids {
        let o = sol.to_local([pose.x, pose.y]);
        let dl = [
            sol.cos * d[0] + sol.sin * d[1],
            -sol.sin * d[0] + sol.cos * d[1],
        ];
        let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
        for k in 0..2 {
            let (a, b) = ((-sol.half[k] - o[k]) / dl[k], (sol.half[k] - o[k]) / dl[k]);
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
        let (a, b) = ((sol.z0 - ch) / s, (sol.z1 - ch) / s);
        if s != 0.0 {
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        } else if !(sol.z0 <= ch && ch <= sol.z1) {
            continue;
        }
        if t0 <= t1 && t1 > 0.0 && t0.max(0.0) < best.0 {
            best = (t0.max(0.0), sol.instance());
        }
    }
    best
}

/// Fraction of pixels where the renderer and the reference agree on instance and
/// (clipped) depth within 1 mm per metre.
fn agreement(solids: &Solids, r: &Renderer, pose: Pose) -> f64 {
    let cam = r.camera();
    let f = render(r, pose);
    let mut ok = 0;
    for v in 0..cam.height {
        for u in 0..cam.width {
            let (t, id) = reference(solids, cam, pose, u, v);
            let t = t.clamp(cam.min_depth, cam.max_depth);
            let d = f64::from(f.depth_at(u, v));
            if f.instance_at(u, v) == id && (d - t).abs() <= 1e-3 * (1.0 + t) {
                ok += 1;
            }
        }
    }
    ok as f64 / cam.pixels() as f64
}

#[test]
fn fronto_parallel_wall_has_constant_z_depth() {
    let (classes, _, solids) = two_rooms();
    let r = Renderer::new(&solids, &classes, CameraConfig::default()).unwrap();
    // Facing the east wall of the living room (inner face x = 7.95) from 0.95 m:
    // the whole view is that wall (±0.78 m sideways, 0.30..1.46 m high).
    let f = render(&r, Pose::new(7.0, 2.0, 0.0));
    for v in 0..f.height {
        for u in 0..f.width {
            let d = f.depth_at(u, v);
            assert!((d - 0.95).abs() < 1e-3, "({u}, {v}): {d}");
            assert_eq!(f.instance_at(u, v), 0);
        }
    }
    // From 1.95 m in the kitchen, facing the middle wall (x = 3.95): centre and both
    // edge columns, in rows above the table and away from the doorway.
    let f = render(&r, Pose::new(2.0, 2.0, 0.0));
    for v in [5, 30, 59, 60, 70] {
        for u in [0, 1, 79, 80, 158, 159] {
            let d = f.depth_at(u, v);
            assert!((d - 1.95).abs() < 1e-3, "({u}, {v}): {d}");
        }
    }
}

#[test]
fn oblique_wall_depth_is_range_times_cosine() {
    let (classes, _, solids) = two_rooms();
    let cam = CameraConfig::default();
    let r = Renderer::new(&solids, &classes, cam).unwrap();
    // Facing the living room's east wall (x = 7.95) 0.95 m away, turned 10° right:
    // every pixel still sees that wall, obliquely.
    let pose = Pose::new(7.0, 2.0, (-10.0f64).to_radians());
    let f = render(&r, pose);
    let (fw, rt) = (pose.forward(), pose.right());
    for v in [0, 30, 60, 119] {
        for u in [0, 40, 80, 120, 159] {
            let (x, s) = (cam.column_slope(u), cam.row_slope(v));
            // Unit viewing ray of the pixel in the world and its range to the plane.
            let n = (1.0 + x * x + s * s).sqrt();
            let dir_x = (fw[0] + x * rt[0]) / n;
            let range = (7.95 - pose.x) / dir_x;
            // z-depth = range · cos(angle to the optical axis) = range / n.
            let z = range / n;
            let d = f64::from(f.depth_at(u, v));
            assert!((d - z).abs() < 1e-3, "({u}, {v}): {d} vs {z}");
        }
    }
    // The edge columns are the most oblique: z-depth differs clearly from range.
    let x0 = cam.column_slope(0);
    assert!((1.0 + x0 * x0).sqrt() > 1.25);
}

#[test]
fn floor_depth_follows_the_row_slope() {
    let (classes, _, solids) = two_rooms();
    let cam = CameraConfig::default();
    let r = Renderer::new(&solids, &classes, cam).unwrap();
    // Looking east through the doorway (y 2.55..3.45): the central columns see the
    // floor out to the far wall at 7.95 m, beyond the 5 m clipping range.
    let f = render(&r, Pose::new(0.5, 3.0, 0.0));
    let mut clipped = 0;
    for v in cam.height / 2..cam.height {
        let s = cam.row_slope(v);
        let t = cam.height_m / -s;
        let want = t.clamp(cam.min_depth, cam.max_depth);
        clipped += usize::from(t > cam.max_depth);
        for u in 78..82 {
            let d = f64::from(f.depth_at(u, v));
            assert!((d - want).abs() < 1e-3, "({u}, {v}): {d} vs {want}");
            assert_eq!(f.instance_at(u, v), 0);
        }
    }
    assert!(clipped > 0, "some rows should reach past max_depth");
}

#[test]
fn box_projects_to_the_predicted_rectangle() {
    // A wardrobe 1.2 m wide, 0.6 m deep and 2.0 m tall (top above the camera, so
    // only its near face shows), near face 3 m in front of the camera.
    for (size, rot) in [("[1.2, 0.6, 2.0]", 0.0), ("[0.6, 1.2, 2.0]", 90.0)] {
        let obj = format!(
            "[[object]]\nid = \"w\"\nclass = \"wardrobe\"\nsize = {size}\n\
             position = [5.0, 8.3, 0.0]\nrotation = {rot}\n"
        );
        let (classes, solids) = one_room(&obj);
        let cam = CameraConfig::default();
        let r = Renderer::new(&solids, &classes, cam).unwrap();
        // Camera 0.2 m west of the box centre, looking north at the face y = 8.0.
        let pose = Pose::new(4.8, 5.0, PI / 2.0);
        let f = render(&r, pose);
        let t = 3.0;
        let (fx, cx, cy) = (cam.fx(), cam.cx(), cam.cy());
        // Columns whose centre slope x_u lies in [r0/t, r1/t], r = offset to the right
        // (east): the face spans x 4.4..5.6, i.e. r -0.4..0.8.
        let u0 = (cx + fx * (-0.4 / t) - 0.5).ceil() as i64;
        let u1 = (cx + fx * (0.8 / t) - 0.5).floor() as i64;
        // Rows whose centre slope s_v lies in [(0 − h)/t, (2 − h)/t].
        let v0 = (cy - 0.5 - fx * ((2.0 - cam.height_m) / t)).ceil() as i64;
        let v1 = (cy - 0.5 - fx * ((0.0 - cam.height_m) / t)).floor() as i64;
        assert!(u0 > 0 && u1 < 159 && v0 > 0 && v1 < 119);
        for v in 0..cam.height as i64 {
            for u in 0..cam.width as i64 {
                let inside = (u0..=u1).contains(&u) && (v0..=v1).contains(&v);
                let boundary = (u - u0).abs() <= 1
                    || (u - u1).abs() <= 1
                    || (v - v0).abs() <= 1
                    || (v - v1).abs() <= 1;
                let got = f.instance_at(u as usize, v as usize);
                if !boundary {
                    assert_eq!(got, u32::from(inside), "rot {rot}: ({u}, {v})");
                }
                if inside {
                    let d = f.depth_at(u as usize, v as usize);
                    assert!(boundary || (d - 3.0).abs() < 1e-3, "({u}, {v}): {d}");
                }
            }
        }
    }
}

#[test]
fn matches_a_brute_force_ray_caster() {
    let (classes, _, solids) = two_rooms();
    let r = Renderer::new(&solids, &classes, CameraConfig::default()).unwrap();
    let poses = [
        Pose::new(2.0, 2.0, 0.0),
        Pose::new(2.3, 2.1, -PI / 2.0),
        Pose::new(1.0, 3.0, -0.6),
        Pose::new(3.5, 3.0, 0.1),  // looking through the doorway
        Pose::new(6.0, 1.2, 2.2),  // chair, doorway, lintel
        Pose::new(4.4, 3.0, PI),   // just past the doorway, looking back
        Pose::new(2.0, 1.0, 0.3),  // standing inside the table's footprint
        Pose::new(-3.0, 2.0, 0.2), // outside the house
    ];
    for p in poses {
        let a = agreement(&solids, &r, p);
        assert!(a > 0.995, "{p:?}: only {:.2} % agree", a * 100.0);
    }
    // A taller camera sees the table top; a wide, tall image stresses rows.
    let cam = CameraConfig {
        width: 320,
        height: 241,
        hfov_deg: 120.0,
        height_m: 1.6,
        ..CameraConfig::default()
    };
    let r = Renderer::new(&solids, &classes, cam).unwrap();
    for p in [poses[0], poses[1], poses[4], poses[6]] {
        let a = agreement(&solids, &r, p);
        assert!(a > 0.995, "{p:?}: only {:.2} % agree", a * 100.0);
    }
}

#[test]
fn frames_are_deterministic() {
    let (classes, _, solids) = two_rooms();
    let a = Renderer::new(&solids, &classes, CameraConfig::default()).unwrap();
    let b = Renderer::new(&solids, &classes, CameraConfig::default()).unwrap();
    let pose = Pose::new(1.2, 2.7, -0.4);
    let mut fa = a.new_frame();
    let mut fb = Frame::default(); // wrong size: render resizes it
    for _ in 0..2 {
        a.render(&pose, &mut fa);
        b.render(&pose, &mut fb);
        assert_eq!(fa.rgb, fb.rgb);
        assert_eq!(fa.instance, fb.instance);
        let bits = |f: &Frame| f.depth.iter().map(|d| d.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&fa), bits(&fb));
    }
    // Rendering another pose in between leaves nothing behind.
    let before = fa.rgb.clone();
    a.render(&Pose::new(6.0, 1.0, 2.0), &mut fa);
    a.render(&pose, &mut fa);
    assert_eq!(fa.rgb, before);
    // The texture does vary: a plain wall is not one flat colour.
    let f = render(&a, Pose::new(7.0, 2.0, 0.0));
    let distinct: std::collections::BTreeSet<[u8; 3]> =
        (0..f.width).map(|u| f.rgb_at(u, 60)).collect();
    assert!(distinct.len() > 4, "{distinct:?}");
}

#[test]
fn mug_is_visible_from_a_metre_and_hidden_behind_the_wall() {
    let (classes, house, solids) = two_rooms();
    let mug = house.object_index("mug_0").unwrap() as u32 + 1;
    let r = Renderer::new(&solids, &classes, CameraConfig::default()).unwrap();
    let count = |f: &Frame| f.instance.iter().filter(|&&i| i == mug).count();
    // About 1 m north of the mug, looking south at it.
    let f = render(&r, Pose::new(2.3, 2.1, -PI / 2.0));
    let n = count(&f);
    assert!(n > 30, "mug covers {n} pixels");
    // Its colour is the class colour, shaded and textured (yellow: r, g >> b).
    let i = f.instance.iter().position(|&i| i == mug).unwrap();
    let [cr, cg, cb] = [f.rgb[3 * i], f.rgb[3 * i + 1], f.rgb[3 * i + 2]];
    assert!(cr > 100 && cg > 100 && cb < 60, "{cr} {cg} {cb}");
    // From the living room, looking west straight at it through the middle wall.
    let f = render(&r, Pose::new(5.0, 1.1, PI));
    assert_eq!(count(&f), 0);
    assert!(f.instance.iter().all(|&i| i == 0));
}

#[test]
fn degenerate_poses_render_sanely() {
    let (classes, _, solids) = two_rooms();
    let cam = CameraConfig::default();
    let r = Renderer::new(&solids, &classes, cam).unwrap();
    let poses = [
        Pose::new(-50.0, 80.0, 1.0),   // far outside
        Pose::new(4.0, 1.0, 0.0),      // inside the middle wall
        Pose::new(4.0, 0.0, 0.7),      // inside a wall corner
        Pose::new(2.3, 1.1, 0.0),      // inside the mug's footprint
        Pose::new(6.5, 2.5, 1e9),      // inside the chair, huge yaw
        Pose::new(3.95, 1.0, PI),      // exactly on a wall face
        Pose::new(1e7, 0.0, 0.0),      // beyond the supported range
        Pose::new(f64::NAN, 1.0, 0.0), // not a pose at all
        Pose::new(1.0, 1.0, f64::INFINITY),
    ];
    let mut f = r.new_frame();
    for p in poses {
        r.render(&p, &mut f);
        assert!(
            f.depth
                .iter()
                .all(|&d| d >= cam.min_depth as f32 && d <= cam.max_depth as f32),
            "{p:?}"
        );
    }
    // Inside a wall: everything is that wall at min_depth.
    r.render(&Pose::new(4.0, 1.0, 0.0), &mut f);
    assert!(f.depth.iter().all(|&d| d == cam.min_depth as f32));
}

#[test]
fn camera_errors_reach_the_renderer() {
    let (classes, _, solids) = two_rooms();
    let bad = CameraConfig {
        hfov_deg: 10.0,
        ..CameraConfig::default()
    };
    let e = Renderer::new(&solids, &classes, bad)
        .unwrap_err()
        .to_string();
    assert!(e.contains("20..=150"), "{e}");
    // Valid on its own (<= 2.0 m) but the two_rooms ceiling is 2.5 m: fine; a lower
    // house would reject it.
    let high = CameraConfig {
        height_m: 2.0,
        ..CameraConfig::default()
    };
    assert!(Renderer::new(&solids, &classes, high).is_ok());
    let low = Solids {
        wall_height: 1.9,
        ..solids.clone()
    };
    let e = Renderer::new(&low, &classes, high).unwrap_err().to_string();
    assert!(e.contains("below") && e.contains("1.9"), "{e}");
}

/// Every pixel of a set of views, as the renderer drew them when this test
/// was written (FNV-1a of the colours, instance ids and depth bits): a change
/// of how a frame is drawn — the per-cell colour reuse of the column loops,
/// say — must leave each byte as it was, or update these on purpose.
#[test]
fn frames_hold_the_recorded_pixels() {
    let (classes, _, solids) = two_rooms();
    let r = Renderer::new(&solids, &classes, CameraConfig::default()).unwrap();
    let fnv = |h: u64, bytes: &[u8]| {
        bytes
            .iter()
            .fold(h, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3))
    };
    const GOLDEN: [u64; 6] = [
        0xb84670e9ac768d01,
        0xc64533a2901824e3,
        0x93270f5893f2fd4b,
        0x70f59061e8334ceb,
        0x548a7e19c08feb30,
        0x6dd4b7dceaeec651,
    ];
    let mut got = Vec::new();
    let mut objects = 0;
    for (x, y, yaw) in [
        (1.2, 2.7, -0.4),
        (6.0, 1.0, 2.0),
        (7.0, 2.0, 0.0),
        (3.0, 3.0, 1.3),
        (2.0, 1.5, 3.9),
        (8.5, 3.2, -2.2),
    ] {
        let f = render(&r, Pose::new(x, y, yaw));
        objects += f.instance.iter().filter(|&&id| id != 0).count();
        let mut h = fnv(0xcbf2_9ce4_8422_2325, &f.rgb);
        for &id in &f.instance {
            h = fnv(h, &id.to_le_bytes());
        }
        for &d in &f.depth {
            h = fnv(h, &d.to_bits().to_le_bytes());
        }
        got.push(h);
    }
    assert!(objects > 1000, "the views show furniture: {objects} pixels");
    assert_eq!(got, GOLDEN, "{got:x?}");
}

/// A frame without colour has the depth and instance images of the full frame,
/// bit for bit, at poses all over the house (the table's top face, the mug, the
/// chair, walls seen at every angle), and an empty colour image; the two kinds
/// of frame can share one buffer in either order.
#[test]
fn a_frame_without_colour_has_the_full_frames_geometry() {
    let (classes, _, solids) = two_rooms();
    let r = Renderer::new(&solids, &classes, CameraConfig::default()).unwrap();
    let bits = |f: &Frame| f.depth.iter().map(|d| d.to_bits()).collect::<Vec<_>>();
    let mut shared = r.new_frame();
    let mut seen_objects = 0;
    for k in 0..60 {
        let pose = Pose::new(
            0.4 + (k % 10) as f64 * 0.75,
            0.4 + (k / 10) as f64 * 0.55,
            k as f64 * 0.61,
        );
        let full = render(&r, pose);
        let mut geometry = Frame::default();
        r.render_geometry(&pose, &mut geometry);
        assert!(
            geometry.rgb.is_empty(),
            "pose {k}: a colour image was drawn"
        );
        assert_eq!(geometry.instance, full.instance, "pose {k}");
        assert_eq!(bits(&geometry), bits(&full), "pose {k}");
        seen_objects += usize::from(full.instance.iter().any(|&i| i > 0));
        // One buffer, the two kinds in turn.
        if k % 2 == 0 {
            r.render_geometry(&pose, &mut shared);
            assert!(shared.rgb.is_empty());
            r.render(&pose, &mut shared);
            assert_eq!(shared.rgb, full.rgb, "pose {k}");
        } else {
            r.render(&pose, &mut shared);
            r.render_geometry(&pose, &mut shared);
            assert!(shared.rgb.is_empty());
        }
        assert_eq!(shared.instance, full.instance, "pose {k}");
        assert_eq!(bits(&shared), bits(&full), "pose {k}");
    }
    assert!(
        seen_objects > 5,
        "objects in view at {seen_objects} poses of 60"
    );
}
