//! The context input: a C × S × S crop (S = 128 by default) of the semantic map the
//! agent would have built, around the agent.
//!
//! How it is made, exactly:
//!
//! 1. **Rollout.** A random walk of K = `rollout_frames` poses *ending at the sample
//!    pose*, built backwards from it: each earlier pose is, with probability
//!    `rollout_forward_p`, the pose one forward step (0.25 m) behind (kept only if
//!    the agent could have made that step: [`crate::sim::agent::apply`] with the
//!    heading reversed, so a collision means a turn instead), else the pose turned
//!    by ±30° (either side equally likely). The walk is then played forwards.
//! 2. **Mapping.** At each of the K poses the sensors are rendered
//!    ([`Renderer`], default 160 × 120 camera), the detector runs with seed
//!    `step_seed(sample_seed, k)`, and the frame is projected with the baseline's
//!    projection ([`nav_common::projection::Projector`]) and label voting
//!    ([`nav_common::semantic::LabelVotes`], the mappers' own step) with the
//!    `semantic_mapper` defaults ([`DetectorParams::default`]): labels trusted when
//!    their class has a detection of confidence ≥ 0.5, points above 1.88 m ignored,
//!    5 points per cell per frame. The map is world-aligned,
//!    `crop_res` metres per cell, covering the house.
//! 3. **Crop.** Cell (c, r, k) of the crop is the semantic map's channel c at the
//!    world point of cell (r, k) in the [`super::config::Anchor::Centre`] frame (agent at the
//!    centre, heading up, see [`super::config`]); nearest cell, 0 outside the map.

use nav_common::projection::{MapGeom, Projector};
use nav_common::semantic::{Camera, DetectorParams, LabelVotes};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use nav_common::egocentric::crop_centred;

use super::config::{ego_pose, DatasetConfig};
use crate::sim::agent::{apply, Action, AgentConfig};
use crate::sim::detector::{step_seed, Detections, Detector};
use crate::sim::pose::{wrap_angle, Pose};
use crate::sim::render::{Frame, Renderer};
use crate::world::LoadedScene;

/// The backward-built random walk of `frames` poses ending at `end` (see step 1).
pub fn rollout(scene: &LoadedScene, end: Pose, cfg: &DatasetConfig, seed: u64) -> Vec<Pose> {
    let agent = AgentConfig::default();
    let turn = agent.turn_deg.to_radians();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut poses = vec![end];
    let mut cur = end;
    while poses.len() < cfg.rollout_frames {
        let forward = rng.random::<f64>() < cfg.rollout_forward_p;
        let left = rng.random::<bool>();
        let mut prev = None;
        if forward {
            let back = Pose::new(cur.x, cur.y, cur.yaw + std::f64::consts::PI);
            let m = apply(
                Action::MoveForward,
                back,
                &agent,
                &scene.solids,
                &scene.trav,
            );
            if !m.collided {
                prev = Some(Pose::new(m.pose.x, m.pose.y, cur.yaw));
            }
        }
        let prev = prev.unwrap_or_else(|| {
            // Turning left arrives from a pose turned right, and vice versa.
            let d = if left { -turn } else { turn };
            Pose::new(cur.x, cur.y, wrap_angle(cur.yaw + d))
        });
        poses.push(prev);
        cur = prev;
    }
    poses.reverse();
    poses
}

/// Everything the generator needs from one rollout.
pub struct ContextSample {
    /// C × S × S, 0 / 1.
    pub context: Vec<u8>,
    /// The sensors at the sample pose (the rollout's last frame).
    pub frame: Frame,
    pub trajectory: Vec<Pose>,
}

/// The mapping machinery for one house, reused across samples.
pub struct ContextBuilder<'a> {
    scene: &'a LoadedScene,
    renderer: &'a Renderer,
    detector: &'a Detector,
    channels: usize,
    projector: Projector,
    /// A fresh copy per rollout.
    labels: LabelVotes,
    geom: MapGeom,
}

impl<'a> ContextBuilder<'a> {
    pub fn new(
        scene: &'a LoadedScene,
        renderer: &'a Renderer,
        detector: &'a Detector,
        camera: &crate::sim::camera::CameraConfig,
        channels: usize,
        res: f64,
    ) -> Self {
        // The semantic_mapper's defaults; no ray fill (only the labels matter here).
        let params = DetectorParams::default();
        let mut map = params.config(Camera {
            width: camera.width,
            height: camera.height,
            hfov_deg: camera.hfov_deg as f32,
            height_m: camera.height_m as f32,
            min_depth: camera.min_depth as f32,
            max_depth: camera.max_depth as f32,
        });
        map.projection.ray_fill = false;
        let projector = Projector::new(map.projection);
        let labels = LabelVotes::new(
            map.min_confidence,
            map.class_votes,
            map.projection.obstacle_max_h,
            channels,
        );
        let b = scene.solids.bounds;
        let margin = 4.0 * res;
        let geom = MapGeom {
            width: ((b[2] - b[0] + 2.0 * margin) / res).ceil() as usize,
            height: ((b[3] - b[1] + 2.0 * margin) / res).ceil() as usize,
            res: res as f32,
            origin: [(b[0] - margin) as f32, (b[1] - margin) as f32],
        };
        ContextBuilder {
            scene,
            renderer,
            detector,
            channels,
            projector,
            labels,
            geom,
        }
    }

    /// The world-aligned semantic map of a rollout (steps 1–2), `C × geom.len()`.
    pub fn semantic_map(&self, trajectory: &[Pose], seed: u64, frame: &mut Frame) -> Vec<f32> {
        let c = self.channels;
        let mut semantic = vec![0f32; c * self.geom.len()];
        let mut labels = self.labels.clone();
        let mut dets = Detections::default();
        for (k, pose) in trajectory.iter().enumerate() {
            self.renderer.render(pose, frame);
            self.detector.detect(
                frame.width,
                frame.height,
                &frame.instance,
                &self.scene.object_classes,
                step_seed(seed, k as u32),
                &mut dets,
            );
            labels.integrate(
                &self.projector,
                &self.geom,
                &frame.depth,
                &dets.labels,
                dets.detections.iter().map(|d| (d.class.0, d.confidence)),
                [pose.x as f32, pose.y as f32, pose.yaw as f32],
                &mut semantic,
            );
        }
        semantic
    }

    /// Step 3: the centred, heading-up crop of a world-aligned map
    /// ([`nav_common::egocentric::crop_centred`], which the `contextual_mapper`
    /// plugin crops its own map with).
    pub fn crop(&self, semantic: &[f32], pose: &Pose, size: usize, res: f64) -> Vec<u8> {
        let mut out = vec![0u8; self.channels * size * size];
        crop_centred(
            semantic,
            self.channels,
            &self.geom,
            ego_pose(pose),
            size,
            res,
            &mut out,
        );
        out
    }

    /// Steps 1–3 for the sample at `pose`.
    pub fn build(&self, pose: Pose, cfg: &DatasetConfig, seed: u64) -> ContextSample {
        let trajectory = rollout(self.scene, pose, cfg, seed);
        let mut frame = self.renderer.new_frame();
        let semantic = self.semantic_map(&trajectory, seed, &mut frame);
        let context = self.crop(&semantic, &pose, cfg.crop_size, cfg.crop_res);
        ContextSample {
            context,
            frame,
            trajectory,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::camera::CameraConfig;
    use crate::world::SceneLibrary;
    use std::path::Path;

    #[test]
    fn the_rollout_ends_at_the_sample_pose_with_legal_steps() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
        let lib = SceneLibrary::open(&root).unwrap();
        let scene = LoadedScene::load(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/two_rooms.toml"),
            &lib.classes,
        )
        .unwrap();
        let cfg = DatasetConfig::default();
        let end = Pose::new(0.5, 1.0, 0.0);
        let t = rollout(&scene, end, &cfg, 3);
        assert_eq!(t.len(), cfg.rollout_frames);
        assert_eq!(*t.last().unwrap(), end);
        for w in t.windows(2) {
            let d = (w[1].x - w[0].x).hypot(w[1].y - w[0].y);
            assert!(d < 1e-9 || (d - 0.25).abs() < 1e-9, "step {d}");
        }
        assert_eq!(rollout(&scene, end, &cfg, 3), t);
    }

    /// Looking at the two_rooms table from 1.3 m, the context map holds table cells
    /// ahead of the agent (above the centre row) and none behind it.
    #[test]
    fn the_context_crop_sees_the_table_ahead() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let lib = SceneLibrary::open(&root.join("scenes")).unwrap();
        let scene =
            LoadedScene::load(&root.join("tests/fixtures/two_rooms.toml"), &lib.classes).unwrap();
        let cam = CameraConfig::default();
        let renderer = Renderer::new(&scene.solids, &lib.classes, cam).unwrap();
        let detector = Detector::new(lib.detector.clone(), &lib.classes).unwrap();
        let n = lib.classes.len();
        let b = ContextBuilder::new(&scene, &renderer, &detector, &cam, n, 0.05);
        let pose = Pose::new(0.3, 1.0, 0.0);
        let mut frame = renderer.new_frame();
        // Ten frames all at the pose: the detector fires at least once on the table.
        let sem = b.semantic_map(&[pose; 10], 1, &mut frame);
        let crop = b.crop(&sem, &pose, 128, 0.05);
        let table = lib.classes.id("dining_table").unwrap().index();
        let plane = &crop[table * 128 * 128..(table + 1) * 128 * 128];
        let rows: Vec<usize> = (0..128 * 128)
            .filter(|&k| plane[k] == 1)
            .map(|k| k / 128)
            .collect();
        assert!(!rows.is_empty(), "no table in the context map");
        assert!(rows.iter().all(|&r| r < 64), "{rows:?}");
    }
}
