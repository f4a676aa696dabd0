//! What the ground truth saw of the goal during an episode, beyond its measures:
//! the first step an instance of the goal class was in view, was detected, and was
//! in the mapper's goal channel, and every goal-class label the detector put on
//! something else (a false positive, a confused instance), with where it was.
//!
//! This is the host's evaluation data, built from the instance image and the house:
//! plugins never see it. It is what splits a failure into an exploration miss (the
//! goal never came into view), a perception miss (in view, never detected), a
//! mapping miss (detected, never in the goal channel) and a stop error.

use crate::scene::{ClassId, House};
use crate::sim::camera::CameraConfig;
use crate::sim::detector::{Detections, Detector};
use crate::sim::pose::Pose;
use crate::sim::render::Frame;

/// Most wrong labels kept per episode (false positives come at a few hundredths
/// per frame; the cap only bounds a pathological detector configuration).
const MAX_LABELS: usize = 4096;

/// Spacing of the points sampled over a goal footprint for the goal-channel check,
/// metres (the maps' usual cell).
const POINT_SPACING: f64 = 0.05;

/// Margin around a goal footprint that still counts as the instance in the map,
/// metres: a detected object's points land on its visible faces and the table top
/// around it, not inside its footprint.
const FOOTPRINT_MARGIN: f64 = 0.10;

/// A goal-class label on something that is not an instance of the goal class.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WrongLabel {
    pub step: u32,
    /// Where it was in the world frame (the confused object's footprint centre, or
    /// the false positive's centre pixel on the depth image), metres.
    pub at: [f64; 2],
    /// Whether it sat on a real instance of another class (else a false positive).
    pub confused: bool,
}

/// The first steps of the goal's sightings and the wrong labels so far.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Sightings {
    pub in_view: Option<u32>,
    pub detected: Option<u32>,
    pub mapped: Option<u32>,
    pub wrong_labels: Vec<WrongLabel>,
    /// Sample points over every goal instance's footprint (plus a margin), in the
    /// episode frame (the start pose's: what the maps use), metres.
    goal_points: Vec<[f32; 2]>,
}

impl Sightings {
    /// Sightings of `goal` in `house` for an episode starting at `start`.
    pub fn new(house: &House, object_classes: &[ClassId], goal: ClassId, start: Pose) -> Self {
        let (c0, s0) = (start.yaw.cos(), start.yaw.sin());
        let mut goal_points = Vec::new();
        for (o, _) in house
            .objects
            .iter()
            .zip(object_classes)
            .filter(|(_, &c)| c == goal)
        {
            let (c, s) = (o.rotation.to_radians().cos(), o.rotation.to_radians().sin());
            let half = [
                o.size[0] / 2.0 + FOOTPRINT_MARGIN,
                o.size[1] / 2.0 + FOOTPRINT_MARGIN,
            ];
            let n = [
                (2.0 * half[0] / POINT_SPACING).ceil() as usize + 1,
                (2.0 * half[1] / POINT_SPACING).ceil() as usize + 1,
            ];
            for a in 0..n[0] {
                for b in 0..n[1] {
                    let u = -half[0] + 2.0 * half[0] * a as f64 / (n[0] - 1).max(1) as f64;
                    let v = -half[1] + 2.0 * half[1] * b as f64 / (n[1] - 1).max(1) as f64;
                    let (wx, wy) = (o.position[0] + c * u - s * v, o.position[1] + s * u + c * v);
                    let (dx, dy) = (wx - start.x, wy - start.y);
                    goal_points.push([(c0 * dx + s0 * dy) as f32, (-s0 * dx + c0 * dy) as f32]);
                }
            }
        }
        Sightings {
            goal_points,
            ..Sightings::default()
        }
    }

    /// Points over the goal instances' footprints in the episode frame: the runtime
    /// reads the mapper's goal channel there until [`Sightings::note_mapped`].
    pub fn goal_points(&self) -> &[[f32; 2]] {
        &self.goal_points
    }

    /// The goal channel held an instance at `step` (the first call counts).
    pub fn note_mapped(&mut self, step: u32) {
        self.mapped.get_or_insert(step);
    }

    /// Takes in one frame's detections at `pose`.
    #[allow(clippy::too_many_arguments)] // the frame, its detections, and their context
    pub fn observe(
        &mut self,
        step: u32,
        frame: &Frame,
        dets: &Detections,
        detector: &Detector,
        camera: &CameraConfig,
        pose: Pose,
        house: &House,
        object_classes: &[ClassId],
        goal: ClassId,
    ) {
        let class_of = |id: u32| object_classes.get(id as usize - 1).copied();
        if self.in_view.is_none()
            && dets.visible.iter().any(|&(id, px)| {
                class_of(id) == Some(goal) && detector.config.in_view(px, frame.width, frame.height)
            })
        {
            self.in_view = Some(step);
        }
        for d in dets.detections.iter().filter(|d| d.class == goal) {
            let truth = (d.instance > 0).then(|| class_of(d.instance)).flatten();
            if truth == Some(goal) {
                self.detected.get_or_insert(step);
                continue;
            }
            if self.wrong_labels.len() >= MAX_LABELS {
                continue;
            }
            let at = match truth {
                Some(_) => {
                    let p = house.objects[d.instance as usize - 1].position;
                    [p[0], p[1]]
                }
                None => {
                    let u = (d.bbox[0] as usize + d.bbox[2] as usize) / 2;
                    let v = (d.bbox[1] as usize + d.bbox[3] as usize) / 2;
                    let z = frame.depth_at(u, v) as f64;
                    let x = z * camera.column_slope(u);
                    let (f, r) = (pose.forward(), pose.right());
                    [pose.x + z * f[0] + x * r[0], pose.y + z * f[1] + x * r[1]]
                }
            };
            self.wrong_labels.push(WrongLabel {
                step,
                at,
                confused: truth.is_some(),
            });
        }
    }

    /// The wrong label nearest to `p` within `radius` metres, if any.
    pub fn wrong_label_near(&self, p: [f64; 2], radius: f64) -> Option<&WrongLabel> {
        let d2 = |l: &WrongLabel| (l.at[0] - p[0]).powi(2) + (l.at[1] - p[1]).powi(2);
        self.wrong_labels
            .iter()
            .filter(|l| d2(l) <= radius * radius)
            .min_by(|a, b| d2(a).total_cmp(&d2(b)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::detector::DetectorConfig;
    use crate::sim::render::Renderer;
    use crate::world::SceneLibrary;
    use std::path::Path;

    fn root() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
    }

    /// The shipped perfect detector on a real frame: exactly the instances with at
    /// least `min_pixels` reference pixels are detected, each with its true class
    /// and confidence 1, their label pixels are the instance image's classes, and
    /// nothing else is labelled.
    #[test]
    fn perfect_detector_labels_exactly_the_visible_instances() {
        let lib = SceneLibrary::open(&root().join("scenes")).unwrap();
        let cfg = DetectorConfig::load(&root().join("scenes/detectors/perfect.toml")).unwrap();
        let det = Detector::new(cfg.clone(), &lib.classes).unwrap();
        let scene = lib.load("train_00").unwrap();
        let renderer = Renderer::new(&scene.solids, &lib.classes, CameraConfig::default()).unwrap();
        let mut frame = renderer.new_frame();
        let mut out = Detections::default();
        let (mut checked, mut tiny) = (0, 0);
        for (k, &free) in scene.trav.free.iter().enumerate().step_by(499).take(120) {
            if !free {
                continue;
            }
            let (i, j) = scene.trav.geom.cell_of_index(k);
            let [x, y] = scene.trav.geom.center(i, j);
            renderer.render(
                &Pose {
                    x,
                    y,
                    yaw: k as f64 * 0.7,
                },
                &mut frame,
            );
            det.detect(
                frame.width,
                frame.height,
                &frame.instance,
                &scene.object_classes,
                k as u64,
                &mut out,
            );
            let scale = cfg.reference_scale(frame.width, frame.height);
            let mut pixels = std::collections::BTreeMap::new();
            for &id in frame.instance.iter().filter(|&&id| id > 0) {
                *pixels.entry(id).or_insert(0u32) += 1;
            }
            let expected: Vec<u32> = pixels
                .iter()
                .filter(|(_, &n)| n as f64 * scale >= cfg.min_pixels)
                .map(|(&id, _)| id)
                .collect();
            tiny += pixels.len() - expected.len();
            let got: Vec<u32> = out.detections.iter().map(|d| d.instance).collect();
            assert_eq!(got, expected, "detected instances at cell {k}");
            assert_eq!(
                out.visible,
                pixels.iter().map(|(&a, &b)| (a, b)).collect::<Vec<_>>()
            );
            for d in &out.detections {
                assert_eq!(d.class, scene.object_classes[d.instance as usize - 1]);
                assert_eq!(d.confidence, 1.0);
            }
            for (px, (&id, &label)) in frame.instance.iter().zip(&out.labels).enumerate() {
                let want = if expected.contains(&id) {
                    scene.object_classes[id as usize - 1].label()
                } else {
                    0
                };
                assert_eq!(label, want, "label of pixel {px} at cell {k}");
            }
            checked += expected.len();
        }
        assert!(
            checked > 60,
            "too few instances in view to test ({checked})"
        );
        assert!(
            tiny > 0,
            "no instance below min_pixels was in view: the threshold went untested"
        );
    }
}
