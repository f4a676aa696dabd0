//! The fusion on fixture models, worked by hand: constant logits over one and two
//! frames (with clamping), `predict_every`, a rotated pose, and the map contract
//! (1.0 = detected, beliefs below σ(l_max)).

mod common;

use common::*;
use contextual_mapper::fusion::sigmoid;
use nav_common::egocentric::{world_to_ego_cell, Anchor};
use navlab_plugin_api::{Mapper, Pose2};

/// logit(0.01) = ln(0.01 / 0.99).
const L_PRIOR: f32 = -4.595_12;

fn close(a: f32, b: f32) -> bool {
    (a - b).abs() < 1e-4
}

/// A cell's semantic value of class `c` at world point (x, y).
fn value(m: &contextual_mapper::ContextualMapper, c: u32, x: f32, y: f32) -> f32 {
    let v = m.map();
    let cell = v.cell(x, y).expect("inside the map");
    v.channel(c)[v.index(cell[0], cell[1])]
}

#[test]
fn constant_logits_fuse_as_worked_by_hand_and_clamp() {
    let spec = Spec::small();
    let dir = scratch("constant");
    // Output channels: chair (class 0) −3, mug (class 2) +2.
    let card = write_fixture(&dir, &spec, &constant_pattern(&spec, &[-3.0, 2.0]));
    let mut m = mapper(params(&card));
    m.reset(&episode(&spec)).unwrap();
    let f = Frame::blank(&spec);
    let pose = Pose2 {
        x: 0.0,
        y: 0.0,
        yaw: 0.0,
    };
    // Before any frame every predicted cell holds the prior, the others 0.
    assert!(close(value(&m, 0, 0.2, 0.0), 0.01));
    assert_eq!(value(&m, 1, 0.2, 0.0), 0.0);

    m.update(&f.obs(&spec, pose, 0)).unwrap();
    // Facing +x from the origin the 8 × 8 square of 5 cm covers x ∈ [0, 0.4],
    // y ∈ [−0.2, 0.2]. Frame 1: L = L_obs + L_prior − L_prior = L_obs.
    let b = m.belief().unwrap();
    let n = b.geom.len();
    let k = b.geom.index_of(0.2, 0.0).unwrap();
    assert!(close(b.logits[k], -3.0) && close(b.logits[n + k], 2.0));
    assert!(close(value(&m, 0, 0.2, 0.0), sigmoid(-3.0)));
    assert!(close(value(&m, 2, 0.2, 0.0), sigmoid(2.0)));
    // Non-goal classes stay the detector's (nothing seen), outside stays the prior.
    assert_eq!(value(&m, 1, 0.2, 0.0), 0.0);
    assert!(close(value(&m, 0, -0.2, 0.0), 0.01));
    assert!(close(value(&m, 0, 0.2, 0.3), 0.01));
    // Exactly the 64 cells of the square changed, per channel.
    let changed = b.logits[..n].iter().filter(|&&l| l != b.l_prior[0]).count();
    assert_eq!(changed, 64);

    m.update(&f.obs(&spec, pose, 1)).unwrap();
    // Frame 2: chair −3 − 3 + 4.595 = −1.405; mug 2 + 2 + 4.595 = 8.595 → 4.6.
    let b = m.belief().unwrap();
    assert!(close(b.logits[k], -3.0 - 3.0 - L_PRIOR), "{}", b.logits[k]);
    assert!(close(b.logits[k], -1.404_88));
    assert!(close(b.logits[n + k], 4.6));
    assert!(close(value(&m, 2, 0.2, 0.0), sigmoid(4.6)));
    assert!(value(&m, 2, 0.2, 0.0) < 1.0);

    // A reset starts over from the prior.
    m.reset(&episode(&spec)).unwrap();
    assert!(m
        .belief()
        .unwrap()
        .logits
        .iter()
        .all(|&l| l == m.belief().unwrap().l_prior[0]));
    assert!(close(value(&m, 2, 0.2, 0.0), 0.01));
}

#[test]
fn predict_every_skips_frames() {
    let spec = Spec::small();
    let dir = scratch("predict_every");
    let card = write_fixture(&dir, &spec, &constant_pattern(&spec, &[-3.0, 2.0]));
    let mut m = mapper(contextual_mapper::ContextualParams {
        predict_every: 2,
        ..params(&card)
    });
    m.reset(&episode(&spec)).unwrap();
    let f = Frame::blank(&spec);
    let pose = Pose2::default();
    let k = m.belief().unwrap().geom.index_of(0.2, 0.0).unwrap();
    let mut after = Vec::new();
    for step in 0..3 {
        m.update(&f.obs(&spec, pose, step)).unwrap();
        after.push(m.belief().unwrap().logits[k]);
    }
    // Runs at frames 0 and 2 only.
    assert!(close(after[0], -3.0) && close(after[1], -3.0) && close(after[2], -1.404_88));
}

/// A pattern with one hot cell (row 1, column 6) in the chair channel.
fn hot_pattern(spec: &Spec) -> Vec<f32> {
    let m = spec.out_size;
    let mut p = constant_pattern(spec, &[-2.0, 0.0]);
    p[m + 6] = 3.0;
    p
}

#[test]
fn a_rotated_pose_puts_the_prediction_where_expected() {
    let spec = Spec::small();
    let dir = scratch("rotated");
    let pattern = hot_pattern(&spec);
    let card = write_fixture(&dir, &spec, &pattern);
    let mut m = mapper(params(&card));
    m.reset(&episode(&spec)).unwrap();
    let f = Frame::blank(&spec);
    // Facing +y (north): ego row 1, column 6 is f = (8 − 1 − 0.5)·0.05 = 0.325 m
    // ahead and s = (6.5 − 4)·0.05 = 0.125 m to the right (east): (0.125, 0.325).
    let north = Pose2 {
        x: 0.0,
        y: 0.0,
        yaw: std::f32::consts::FRAC_PI_2,
    };
    m.update(&f.obs(&spec, north, 0)).unwrap();
    assert!(close(value(&m, 0, 0.125, 0.325), sigmoid(3.0)));
    for (x, y) in [
        (0.175, 0.325),
        (0.075, 0.325),
        (0.125, 0.375),
        (0.125, 0.275),
    ] {
        assert!(close(value(&m, 0, x, y), sigmoid(-2.0)), "({x}, {y})");
    }
    // The square now covers x ∈ [−0.2, 0.2], y ∈ [0, 0.4]; nothing ahead of it.
    assert!(close(value(&m, 0, 0.0, 0.45), 0.01));
    assert!(close(value(&m, 0, 0.25, 0.2), 0.01));

    // Any heading: every fused cell holds the logit of the ego cell its centre
    // falls in, and the fused cells are about the square's area.
    m.reset(&episode(&spec)).unwrap();
    let pose = [0.43, -0.61, 0.7f64];
    m.update(&f.obs(
        &spec,
        Pose2 {
            x: pose[0] as f32,
            y: pose[1] as f32,
            yaw: pose[2] as f32,
        },
        0,
    ))
    .unwrap();
    let b = m.belief().unwrap();
    let g = b.geom;
    let mut fused = 0;
    for k in 0..g.len() {
        let c = g.center([(k % g.width) as u32, (k / g.width) as u32]);
        let p = [
            pose[0] as f32 as f64,
            pose[1] as f32 as f64,
            pose[2] as f32 as f64,
        ];
        match world_to_ego_cell(p, [c[0] as f64, c[1] as f64], 8, 0.05, Anchor::BottomCentre) {
            Some((r, col)) => {
                fused += 1;
                assert!(close(b.logits[k], pattern[r * 8 + col]), "cell {k}");
            }
            None => assert_eq!(b.logits[k], b.l_prior[0], "cell {k} outside the square"),
        }
    }
    // (Nearest-cell sampling at equal resolutions: at an oblique heading some ego
    // cells are sampled twice and some not at all; no global cell is skipped.)
    assert!((56..=72).contains(&fused), "{fused} cells fused");
}

#[test]
fn detected_cells_are_exactly_one_and_beliefs_stay_below_it() {
    let spec = Spec::small();
    let dir = scratch("contract");
    let card = write_fixture(&dir, &spec, &constant_pattern(&spec, &[4.0, 4.0]));
    let mut m = mapper(params(&card));
    m.reset(&episode(&spec)).unwrap();
    // A wall 0.6 m ahead, the left half labelled mug, the right half sink, both
    // detected.
    let mut f = Frame::blank(&spec);
    f.depth.fill(0.6);
    for (i, l) in f.labels.iter_mut().enumerate() {
        *l = if i % spec.width < spec.width / 2 {
            3
        } else {
            4
        };
    }
    let dets = [
        navlab_plugin_api::Detection {
            class: 2,
            confidence: 0.9,
            pixels: 10,
            bbox: [0, 0, 7, 11],
        },
        navlab_plugin_api::Detection {
            class: 3,
            confidence: 0.9,
            pixels: 10,
            bbox: [8, 0, 15, 11],
        },
    ];
    for step in 0..4 {
        let mut obs = f.obs(&spec, Pose2::default(), step);
        obs.detections = navlab_plugin_api::abi_stable::std_types::RSlice::from_slice(&dets);
        m.update(&obs).unwrap();
    }
    let v = m.map();
    let n = (v.width * v.height) as usize;
    let mug = v.channel(2);
    let sink = v.channel(3);
    let cap = sigmoid(4.6);
    assert!(mug.contains(&1.0) && sink.contains(&1.0));
    // Mug (predicted): 1.0 where detected, else a belief ≤ σ(l_max) < 1; and the
    // belief reached the clamp.
    assert!(mug.iter().all(|&p| p == 1.0 || p <= cap));
    assert!(mug.iter().any(|&p| close(p, cap)));
    // Sink (not predicted): the detector's 0 / 1.
    assert!(sink.iter().all(|&p| p == 0.0 || p == 1.0));
    // Obstacle and explored are the baseline's binary maps.
    assert_eq!(v.obstacle.len(), n);
    assert!(v.obstacle.contains(&1.0));
    assert!(v.explored.iter().all(|&e| e == 0.0 || e == 1.0));
}

/// The network sees the crop of the detector map that `crop_centred` makes (the
/// dataset's function), and zeros for a `context_input = "zeros"` card.
#[test]
fn the_context_input_is_the_centred_crop_of_the_detector_map() {
    let spec = Spec {
        out_size: 16,
        ..Spec::small()
    };
    let (c_in, m, s) = (spec.classes.len(), spec.out_size, spec.context_size());
    // Output channel 0 (chair) = the number of sink (class 3) context cells in its
    // 2 × 2 block; channel 1 ignores the context.
    let mut w = vec![0f32; 2 * c_in * 4];
    w[3 * 4..4 * 4].fill(1.0);
    let pattern = vec![0f32; 2 * m * m];
    let dir = scratch("context");
    std::fs::write(
        dir.join("fixture.onnx"),
        model_bytes_with(&spec, &pattern, None, Some(&w)),
    )
    .unwrap();
    for (input, card_name) in [("map", "map.toml"), ("zeros", "zeros.toml")] {
        let card = dir.join(card_name);
        std::fs::write(&card, card_text(&spec, "fixture.onnx", input)).unwrap();
        let mut mp = mapper(params(&card));
        mp.reset(&episode(&spec)).unwrap();
        // A sink wall 0.6 m ahead, inside the ±0.8 m crop.
        let mut f = Frame::blank(&spec);
        f.depth.fill(0.6);
        f.labels.fill(4);
        let det = [navlab_plugin_api::Detection {
            class: 3,
            confidence: 0.9,
            pixels: 100,
            bbox: [0, 0, 15, 11],
        }];
        let pose = Pose2 {
            x: 0.1,
            y: -0.2,
            yaw: 0.4,
        };
        let mut obs = f.obs(&spec, pose, 0);
        obs.detections = navlab_plugin_api::abi_stable::std_types::RSlice::from_slice(&det);
        mp.update(&obs).unwrap();
        // The crop of the map as it was when the network ran (this frame included).
        let v = mp.map();
        let geom = nav_common::projection::MapGeom {
            width: v.width as usize,
            height: v.height as usize,
            res: v.resolution,
            origin: v.origin,
        };
        let sink = v.channel(3);
        assert!(sink.contains(&1.0));
        let p = [pose.x as f64, pose.y as f64, pose.yaw as f64];
        let mut crop = vec![0f32; s * s];
        nav_common::egocentric::crop_centred(sink, 1, &geom, p, s, 0.05, &mut crop);
        let expected = |r: usize, c: usize| -> f32 {
            if input == "zeros" {
                return 0.0;
            }
            let mut sum = 0.0;
            for dr in 0..2 {
                for dc in 0..2 {
                    sum += crop[(2 * r + dr) * s + 2 * c + dc];
                }
            }
            sum
        };
        let b = mp.belief().unwrap();
        let mut nonzero = 0;
        for k in 0..geom.len() {
            let cc = geom.center([(k % geom.width) as u32, (k / geom.width) as u32]);
            let at = [cc[0] as f64, cc[1] as f64];
            if let Some((r, c)) = world_to_ego_cell(p, at, m, 0.05, Anchor::BottomCentre) {
                let want = expected(r, c).clamp(-4.6, 4.6);
                assert!(close(b.logits[k], want), "{input}: cell {k} ({r}, {c})");
                nonzero += usize::from(want != 0.0);
            }
        }
        if input == "map" {
            assert!(nonzero > 0, "the context reached no output cell");
        }
    }
}

/// The card's per-class `map.prior` is the fusion's L_prior: a prediction equal to
/// it leaves the belief where it was, and the `prior` parameter overrides it.
#[test]
fn the_cards_prior_is_the_fusions_prior() {
    let spec = Spec::small();
    let dir = scratch("card_prior");
    let card = write_fixture(&dir, &spec, &constant_pattern(&spec, &[-3.0, 2.0]));
    let text = std::fs::read_to_string(&card)
        .unwrap()
        .replace("map_res = 0.05", "map_res = 0.05\nprior = [0.2, 0.5]");
    std::fs::write(&card, text).unwrap();
    let mut m = mapper(params(&card));
    m.reset(&episode(&spec)).unwrap();
    assert!(close(value(&m, 0, 0.2, 0.0), 0.2) && close(value(&m, 2, 0.2, 0.0), 0.5));
    let f = Frame::blank(&spec);
    let pose = Pose2 {
        x: 0.0,
        y: 0.0,
        yaw: 0.0,
    };
    m.update(&f.obs(&spec, pose, 0)).unwrap();
    m.update(&f.obs(&spec, pose, 1)).unwrap();
    // Two frames: L = 2·L_obs − L_prior, per class: chair −6 − logit(0.2) =
    // −4.614, clamped at −l_max = −4.6; mug 4 − logit(0.5) = 4.
    let b = m.belief().unwrap();
    let (n, k) = (b.geom.len(), b.geom.index_of(0.2, 0.0).unwrap());
    assert!(close(b.logits[k], -4.6), "{}", b.logits[k]);
    assert!(close(b.logits[n + k], 4.0), "{}", b.logits[n + k]);
    // An explicit `prior` parameter wins over the card.
    let mut p = params(&card);
    p.prior = 0.01;
    let mut m = mapper(p);
    m.reset(&episode(&spec)).unwrap();
    assert!(close(value(&m, 0, 0.2, 0.0), 0.01));
}
