//! Conversions between the simulator's types and the plugin boundary's
//! (`navlab_plugin_api`): what a component is told at the start of an episode and
//! what it sees at each step. Shared by everything that drives plugins (the
//! episode runner, `navlab plugins check`), so that every driver hands components
//! the same data.
//!
//! Observations *borrow* the simulator's buffers (`RSlice::from_slice`): nothing
//! per pixel is copied. Only the detection list is converted, into a buffer the
//! caller keeps across steps, because the simulator's detections carry the
//! ground-truth instance id, which a component must not see.
//!
//! Poses are the GPS + compass reading, i.e. the episode frame the plugin API
//! documents (origin at the start, x along the start heading, y to its left).

use navlab_plugin_api as api;
use navlab_plugin_api::abi_stable::std_types::{RSlice, RString, RVec};

use crate::scene::{ClassId, ClassTable, Group};
use crate::sim::agent::{self, AgentConfig, GpsCompass};
use crate::sim::camera::CameraConfig;
use crate::sim::detector::Detections;
use crate::world::episode;

/// What a component learns at `reset`: the class list (names in channel order and
/// their goal groups), the goal, the camera, the agent's actions and the seed.
pub fn episode_info(
    classes: &ClassTable,
    goal: ClassId,
    camera: &CameraConfig,
    agent: &AgentConfig,
    seed: u64,
) -> api::EpisodeInfo {
    api::EpisodeInfo {
        classes: classes
            .classes
            .iter()
            .map(|c| RString::from(c.name.as_str()))
            .collect::<RVec<_>>(),
        class_groups: classes
            .ids()
            .map(|c| group_code(classes.group(c)))
            .collect(),
        goal_class: goal.0,
        camera: camera_info(camera),
        forward_step: agent.forward_step as f32,
        turn_deg: agent.turn_deg as f32,
        agent_radius: agent.radius as f32,
        max_steps: agent.max_steps,
        seed,
    }
}

/// The goal-group code of [`api::EpisodeInfo::class_groups`].
pub fn group_code(g: Group) -> u8 {
    match g {
        Group::Big => 0,
        Group::Small => 1,
        Group::Context => 2,
    }
}

pub fn camera_info(c: &CameraConfig) -> api::CameraInfo {
    api::CameraInfo {
        width: c.width as u32,
        height: c.height as u32,
        hfov_deg: c.hfov_deg as f32,
        height_m: c.height_m as f32,
        min_depth: c.min_depth as f32,
        max_depth: c.max_depth as f32,
    }
}

/// The GPS + compass reading as a plugin pose (episode frame).
pub fn pose(reading: &GpsCompass) -> api::Pose2 {
    api::Pose2 {
        x: reading.gps[0] as f32,
        y: reading.gps[1] as f32,
        yaw: reading.compass as f32,
    }
}

/// Converts the detector's output into `out` (cleared first), dropping the
/// ground-truth instance ids.
pub fn detections(d: &Detections, out: &mut Vec<api::Detection>) {
    out.clear();
    out.extend(d.detections.iter().map(|d| api::Detection {
        class: d.class.0,
        confidence: d.confidence,
        pixels: d.pixels,
        bbox: d.bbox,
    }));
}

/// One step's observation for the plugins, borrowing the frame and label buffers
/// of `obs`. `detections_buf` holds the converted detection list (see
/// [`detections`]); keep one per episode to avoid an allocation per step.
pub fn observation<'a>(
    obs: &episode::Observation<'a>,
    detections_buf: &'a mut Vec<api::Detection>,
) -> api::Observation<'a> {
    detections(obs.detections, detections_buf);
    let frame = obs.frame;
    api::Observation {
        width: frame.width as u32,
        height: frame.height as u32,
        rgb: RSlice::from_slice(&frame.rgb),
        depth: RSlice::from_slice(&frame.depth),
        labels: RSlice::from_slice(&obs.detections.labels),
        detections: RSlice::from_slice(detections_buf.as_slice()),
        pose: pose(&obs.gps_compass),
        goal_class: obs.goal.0,
        step: obs.step,
    }
}

/// The agent as components see it at a step: the GPS + compass pose, whether the
/// last action collided, and that action (`Stop` before the first one).
pub fn agent_state(
    reading: &GpsCompass,
    step: u32,
    collided: bool,
    last_action: Option<agent::Action>,
) -> api::AgentState {
    api::AgentState {
        pose: pose(reading),
        step,
        collided,
        last_action: last_action.map_or(api::Action::Stop, to_plugin_action),
    }
}

pub fn to_plugin_action(a: agent::Action) -> api::Action {
    match a {
        agent::Action::Stop => api::Action::Stop,
        agent::Action::MoveForward => api::Action::MoveForward,
        agent::Action::TurnLeft => api::Action::TurnLeft,
        agent::Action::TurnRight => api::Action::TurnRight,
    }
}

pub fn to_sim_action(a: api::Action) -> agent::Action {
    match a {
        api::Action::Stop => agent::Action::Stop,
        api::Action::MoveForward => agent::Action::MoveForward,
        api::Action::TurnLeft => agent::Action::TurnLeft,
        api::Action::TurnRight => agent::Action::TurnRight,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::episodes::EpisodeSpec;
    use crate::sim::detector::Detector;
    use crate::sim::render::Renderer;
    use crate::world::episode::SimEpisode;
    use crate::world::{LoadedScene, SceneLibrary};
    use std::path::Path;

    #[test]
    fn observation_borrows_the_frame_and_hides_instances() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let lib = SceneLibrary::open(&root.join("scenes")).unwrap();
        let scene =
            LoadedScene::load(&root.join("tests/fixtures/two_rooms.toml"), &lib.classes).unwrap();
        let cam = CameraConfig::default();
        let renderer = Renderer::new(&scene.solids, &lib.classes, cam).unwrap();
        let detector = Detector::new(lib.detector.clone(), &lib.classes).unwrap();
        let goal = lib.classes.id("mug").unwrap();
        let spec = EpisodeSpec {
            id: "t".into(),
            scene: "two_rooms".into(),
            goal: "mug".into(),
            group: lib.classes.group(goal),
            start: [1.0, 3.0],
            start_yaw: 0.0,
            geodesic: 0.0,
        };
        let cfg = AgentConfig::default();
        let mut ep = SimEpisode::new(
            &scene,
            &renderer,
            &detector,
            cfg.clone(),
            spec.start(),
            goal,
            7,
        );
        ep.act(agent::Action::TurnRight);
        let mut buf = Vec::new();
        let sim_obs = ep.observe();
        let obs = observation(&sim_obs, &mut buf);
        assert_eq!(
            (obs.width, obs.height),
            (cam.width as u32, cam.height as u32)
        );
        assert_eq!(obs.rgb.as_ptr(), sim_obs.frame.rgb.as_ptr());
        assert_eq!(obs.depth.as_ptr(), sim_obs.frame.depth.as_ptr());
        assert_eq!(obs.labels.len(), cam.width * cam.height);
        assert_eq!(obs.detections.len(), sim_obs.detections.detections.len());
        assert_eq!(obs.step, 1);
        // One right turn from the start: the episode-frame heading is -30°.
        assert!((obs.pose.yaw + 30f32.to_radians()).abs() < 1e-6);
        assert!(obs.pose.x.abs() < 1e-6 && obs.pose.y.abs() < 1e-6);

        let info = episode_info(&lib.classes, goal, &cam, &cfg, 7);
        assert_eq!(info.classes.len(), lib.classes.len());
        assert_eq!(info.classes[goal.index()].as_str(), "mug");
        assert_eq!(
            info.class_groups[goal.index()],
            group_code(lib.classes.group(goal))
        );
        assert_eq!(info.camera.width, cam.width as u32);
    }

    #[test]
    fn actions_round_trip() {
        for a in [
            agent::Action::Stop,
            agent::Action::MoveForward,
            agent::Action::TurnLeft,
            agent::Action::TurnRight,
        ] {
            assert_eq!(to_sim_action(to_plugin_action(a)), a);
        }
    }
}
