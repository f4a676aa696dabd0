//! One running ObjectNav episode in the simulator: observe, act, and at the end the
//! measured outcome.
//!
//! An episode is a pure function of (scene, episode spec, seed, actions): the
//! detector and the sensor noise draw from generators seeded by (seed, step), never
//! from shared state, so observations are byte-identical across runs and threads.

use serde::{Deserialize, Serialize};

use super::library::LoadedScene;
use super::sightings::Sightings;
use crate::scene::ClassId;
use crate::sim::agent::{self, Action, AgentConfig, GpsCompass};
use crate::sim::detector::{step_seed, Detections, Detector};
use crate::sim::pose::Pose;
use crate::sim::render::{Frame, Renderer};
use crate::truth::metrics::{self, EpisodeOutcome};

/// Everything an agent perceives at one step.
pub struct Observation<'a> {
    pub frame: &'a Frame,
    pub detections: &'a Detections,
    pub gps_compass: GpsCompass,
    pub goal: ClassId,
    pub step: u32,
}

/// The episode's record once it is over.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeResult {
    pub steps: u32,
    pub called_stop: bool,
    pub path_length: f64,
    pub collisions: u32,
    /// Geodesic distance to the nearest goal instance at the end (None: unreachable).
    pub final_distance: Option<f64>,
    pub success: bool,
    pub spl: f64,
    /// Distance to success at the end (None when no goal can be reached from there).
    pub dts: Option<f64>,
}

/// A wrong stop this close to a goal instance (the class distance Success uses,
/// metres) was a stop near the goal, not at a wrong label.
pub const NEAR_GOAL_DISTANCE: f64 = 2.0;

/// How far from the agent a wrong goal label can have drawn it to stop there,
/// metres: a stop goal is reached within the planner's approach radius (1 m) plus
/// its stop distance (0.8 m) of the labelled cells, and a label's point is its
/// object's centre or one pixel's depth.
pub const WRONG_LABEL_RADIUS: f64 = 2.5;

/// Where an episode starts. Built from an episode set's spec
/// (`EpisodeSpec::start`); the simulator does not know episode sets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeStart {
    /// Floor position (m).
    pub position: [f64; 2],
    /// Heading (degrees, counter-clockwise from +x).
    pub yaw_deg: f64,
    /// The spec's geodesic start distance, used for SPL when the ground truth finds
    /// no path from the start (it always does for a checked episode set).
    pub geodesic: f64,
}

pub struct SimEpisode<'s> {
    scene: &'s LoadedScene,
    renderer: &'s Renderer,
    detector: &'s Detector,
    cfg: AgentConfig,
    goal: ClassId,
    seed: u64,
    start: Pose,
    pose: Pose,
    step: u32,
    path_length: f64,
    collisions: u32,
    called_stop: bool,
    l_start: f64,
    trajectory: Vec<Pose>,
    frame: Frame,
    detections: Detections,
    sightings: Sightings,
    /// Observations carry the colour image ([`SimEpisode::set_colour`]).
    colour: bool,
}

impl<'s> SimEpisode<'s> {
    pub fn new(
        scene: &'s LoadedScene,
        renderer: &'s Renderer,
        detector: &'s Detector,
        cfg: AgentConfig,
        spec: EpisodeStart,
        goal: ClassId,
        seed: u64,
    ) -> Self {
        let start = Pose {
            x: spec.position[0],
            y: spec.position[1],
            yaw: spec.yaw_deg.to_radians(),
        };
        SimEpisode {
            scene,
            renderer,
            detector,
            cfg,
            goal,
            seed,
            start,
            pose: start,
            step: 0,
            path_length: 0.0,
            collisions: 0,
            called_stop: false,
            l_start: scene
                .goals
                .shortest_path(goal, spec.position)
                .unwrap_or(spec.geodesic),
            trajectory: vec![start],
            frame: renderer.new_frame(),
            detections: Detections::default(),
            sightings: Sightings::new(&scene.house, &scene.object_classes, goal, start),
            colour: true,
        }
    }

    /// Whether observations carry the colour image (on by default). Off, each
    /// frame is rendered without it (`Renderer::render_geometry`): the same
    /// depth, instances and detections, an empty `rgb`.
    pub fn set_colour(&mut self, on: bool) {
        self.colour = on;
    }

    pub fn pose(&self) -> Pose {
        self.pose
    }

    pub fn step_count(&self) -> u32 {
        self.step
    }

    /// Metres walked so far.
    pub fn path_length(&self) -> f64 {
        self.path_length
    }

    /// Forward steps blocked so far.
    pub fn collisions(&self) -> u32 {
        self.collisions
    }

    pub fn trajectory(&self) -> &[Pose] {
        &self.trajectory
    }

    /// The goal's sightings so far (ground truth for the evaluation).
    pub fn sightings(&self) -> &Sightings {
        &self.sightings
    }

    /// See [`Sightings::note_mapped`].
    pub fn note_goal_mapped(&mut self, step: u32) {
        self.sightings.note_mapped(step);
    }

    /// The wrong goal label nearest to the agent within [`WRONG_LABEL_RADIUS`]: what
    /// may have drawn a stop that did not succeed.
    pub fn wrong_label_here(&self) -> Option<&super::sightings::WrongLabel> {
        self.sightings
            .wrong_label_near([self.pose.x, self.pose.y], WRONG_LABEL_RADIUS)
    }

    pub fn is_done(&self) -> bool {
        self.called_stop || self.step >= self.cfg.max_steps
    }

    /// Renders and detects at the current pose.
    pub fn observe(&mut self) -> Observation<'_> {
        if self.colour {
            self.renderer.render(&self.pose, &mut self.frame);
        } else {
            self.renderer.render_geometry(&self.pose, &mut self.frame);
        }
        let s = step_seed(self.seed, self.step);
        self.detector.detect(
            self.frame.width,
            self.frame.height,
            &self.frame.instance,
            &self.scene.object_classes,
            s,
            &mut self.detections,
        );
        self.sightings.observe(
            self.step,
            &self.frame,
            &self.detections,
            self.detector,
            self.renderer.camera(),
            self.pose,
            &self.scene.house,
            &self.scene.object_classes,
            self.goal,
        );
        let reading = agent::noisy(
            agent::gps_compass(&self.start, &self.pose),
            &self.cfg,
            s ^ 0x5EED,
        );
        Observation {
            frame: &self.frame,
            detections: &self.detections,
            gps_compass: reading,
            goal: self.goal,
            step: self.step,
        }
    }

    /// The last observation's frame and detections (see [`SimEpisode::observe`]).
    pub fn last_view(&self) -> (&Frame, &Detections) {
        (&self.frame, &self.detections)
    }

    /// Applies an action; returns whether it collided. Actions after the end are
    /// ignored.
    pub fn act(&mut self, action: Action) -> bool {
        if self.is_done() {
            return false;
        }
        self.step += 1;
        if action == Action::Stop {
            self.called_stop = true;
            return false;
        }
        let m = agent::apply(
            action,
            self.pose,
            &self.cfg,
            &self.scene.solids,
            &self.scene.trav,
        );
        self.pose = m.pose;
        self.path_length += m.moved;
        if m.collided {
            self.collisions += 1;
        }
        if m.moved > 0.0 {
            self.trajectory.push(self.pose);
        }
        m.collided
    }

    /// The measured outcome. An error only when the ground truth cannot score the
    /// episode (e.g. a start with no path to the goal: an unchecked episode set).
    pub fn result(&self) -> Result<EpisodeResult, metrics::MetricsError> {
        let p = [self.pose.x, self.pose.y];
        // The agent's centre can end in a cell whose centre is not free (pressed
        // against furniture); measure from the nearest free cell centre then.
        let goals = &self.scene.goals;
        let d_end = goals.distance(self.goal, p).or_else(|| {
            goals
                .snap_to_free(p, 0.1)
                .and_then(|q| goals.distance(self.goal, q))
        });
        let m = metrics::measure(&EpisodeOutcome {
            called_stop: self.called_stop,
            d_end: d_end.unwrap_or(f64::INFINITY),
            l_start: self.l_start,
            path_length: self.path_length,
        })?;
        Ok(EpisodeResult {
            steps: self.step,
            called_stop: self.called_stop,
            path_length: self.path_length,
            collisions: self.collisions,
            final_distance: d_end,
            success: m.success,
            spl: m.spl,
            dts: m.dts.is_finite().then_some(m.dts),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::camera::CameraConfig;
    use crate::world::SceneLibrary;
    use std::path::Path;

    /// The same scene, seed and actions give byte-identical observations (RGB,
    /// depth, instances, detector labels and detections, GPS + compass) and the same
    /// result; another seed changes the detector's draws.
    #[test]
    fn same_scene_seed_and_actions_give_identical_observations() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
        let lib = SceneLibrary::open(&root).unwrap();
        let scene = lib.load("train_00").unwrap();
        let renderer = Renderer::new(&scene.solids, &lib.classes, CameraConfig::default()).unwrap();
        let detector = Detector::new(lib.detector.clone(), &lib.classes).unwrap();
        let goal = lib.classes.id("chair").unwrap();
        let (i, j) = scene
            .trav
            .geom
            .cell_of_index(scene.trav.free.iter().position(|&f| f).unwrap());
        let start = scene.trav.geom.center(i, j);
        let spec = EpisodeStart {
            position: start,
            yaw_deg: 30.0,
            geodesic: 0.0,
        };
        let actions = [
            Action::TurnLeft,
            Action::MoveForward,
            Action::TurnLeft,
            Action::MoveForward,
            Action::TurnRight,
        ];
        let cfg = AgentConfig {
            gps_noise_std: 0.05,
            ..AgentConfig::default()
        };
        let record = |seed: u64| {
            let mut ep =
                SimEpisode::new(&scene, &renderer, &detector, cfg.clone(), spec, goal, seed);
            let mut frames = Vec::new();
            for a in actions.iter().cycle().take(40) {
                let o = ep.observe();
                frames.push((
                    o.frame.rgb.clone(),
                    o.frame
                        .depth
                        .iter()
                        .map(|d| d.to_bits())
                        .collect::<Vec<_>>(),
                    o.frame.instance.clone(),
                    o.detections.clone(),
                    o.gps_compass,
                ));
                ep.act(*a);
            }
            (frames, ep.result().unwrap())
        };
        let (a, ra) = record(11);
        let (b, rb) = record(11);
        assert!(a == b, "observations differ between identical runs");
        assert_eq!(ra, rb);
        let (c, _) = record(12);
        assert!(
            a.iter().zip(&c).any(|(x, y)| x.3 != y.3 || x.4 != y.4),
            "the seed must matter"
        );
        assert!(
            a.iter().zip(&c).all(|(x, y)| x.0 == y.0),
            "rendering does not depend on the seed"
        );
    }
}
