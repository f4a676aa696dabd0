//! One running ObjectNav episode in the simulator: observe, act, and at the end the
//! measured outcome.
//!
//! An episode is a pure function of (scene, episode spec, seed, actions): the
//! detector and the sensor noise draw from generators seeded by (seed, step), never
//! from shared state, so observations are byte-identical across runs and threads.

use serde::{Deserialize, Serialize};

use super::agent::{self, Action, AgentConfig, GpsCompass};
use super::detector::{step_seed, Detections, Detector};
use super::pose::Pose;
use super::render::{Frame, Renderer};
use crate::episodes::EpisodeSpec;
use crate::scene::library::LoadedScene;
use crate::scene::ClassId;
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
}

impl<'s> SimEpisode<'s> {
    pub fn new(
        scene: &'s LoadedScene,
        renderer: &'s Renderer,
        detector: &'s Detector,
        cfg: AgentConfig,
        spec: &EpisodeSpec,
        goal: ClassId,
        seed: u64,
    ) -> Self {
        let start = Pose {
            x: spec.start[0],
            y: spec.start[1],
            yaw: spec.start_yaw.to_radians(),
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
                .shortest_path(goal, spec.start)
                .unwrap_or(spec.geodesic),
            trajectory: vec![start],
            frame: renderer.new_frame(),
            detections: Detections::default(),
        }
    }

    pub fn pose(&self) -> Pose {
        self.pose
    }

    pub fn step_count(&self) -> u32 {
        self.step
    }

    pub fn trajectory(&self) -> &[Pose] {
        &self.trajectory
    }

    pub fn is_done(&self) -> bool {
        self.called_stop || self.step >= self.cfg.max_steps
    }

    /// Renders and detects at the current pose.
    pub fn observe(&mut self) -> Observation<'_> {
        self.renderer.render(&self.pose, &mut self.frame);
        let s = step_seed(self.seed, self.step);
        self.detector.detect(
            self.frame.width,
            self.frame.height,
            &self.frame.instance,
            &self.scene.object_classes,
            s,
            &mut self.detections,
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

    pub fn result(&self) -> EpisodeResult {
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
        })
        .expect("distances from the ground truth are valid");
        EpisodeResult {
            steps: self.step,
            called_stop: self.called_stop,
            path_length: self.path_length,
            collisions: self.collisions,
            final_distance: d_end,
            success: m.success,
            spl: m.spl,
            dts: m.dts.is_finite().then_some(m.dts),
        }
    }
}
