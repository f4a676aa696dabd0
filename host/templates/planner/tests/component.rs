//! `{{name}}` through the library's root module (what the host loads), then on a
//! hand-made map. `navlab plugins check target/debug/lib{{name}}.so` runs the
//! host's conformance episode on the built library.

use navlab_plugin_api::ffi::root_module;
use navlab_plugin_api::prelude::*;
use {{name}}::{NavlabPlugin, {{Name}}};

#[test]
fn the_library_lists_the_planner_and_refuses_bad_parameters() {
    let module = root_module::<NavlabPlugin>();
    let manifest = (module.manifest())().unwrap();
    let info = manifest.components.iter().find(|c| c.name.as_str() == "{{name}}").unwrap();
    assert_eq!(info.role, Role::Planner);
    assert!((module.new_planner())("{{name}}".into(), "".into()).is_ok());
    let err = (module.new_planner())("{{name}}".into(), "look_ahead = 0".into()).into_result().err().expect("bad parameters are refused");
    assert!(err.to_string().contains("look_ahead"), "{err}");
}

#[test]
fn it_heads_for_the_goal_and_stops_on_arrival() {
    let (w, h) = (20u32, 20u32);
    let zeros = vec![0.0f32; (w * h) as usize];
    let map = MapView {
        width: w,
        height: h,
        channels: 0,
        resolution: 0.1,
        origin: [0.0, 0.0],
        obstacle: RSlice::from_slice(&zeros),
        explored: RSlice::from_slice(&zeros),
        semantic: RSlice::from_slice(&[]),
        bounds: [0, 0, w, h],
    };
    let at = |x: f32, yaw: f32| AgentState {
        pose: Pose2 { x, y: 1.05, yaw },
        step: 0,
        collided: false,
        last_action: Action::MoveForward,
    };
    let goal = Goal { cells: vec![[15u32, 10u32]].into(), stop_on_arrival: true, approach_radius: 0.0 };
    let mut p = {{Name}}::new(parse_params("{{name}}", "").unwrap()).unwrap();
    let ahead = p.plan(&map, &at(0.55, 0.0), &goal).unwrap();
    assert_eq!((ahead.action, ahead.status), (Action::MoveForward, PlanStatus::Planning));
    let behind = p.plan(&map, &at(0.55, std::f32::consts::PI), &goal).unwrap();
    assert_ne!(behind.action, Action::MoveForward, "facing away: turn first");
    let there = p.plan(&map, &at(1.55, 0.0), &goal).unwrap();
    assert_eq!((there.action, there.status), (Action::Stop, PlanStatus::Reached));
    let near = Goal { approach_radius: 0.5, ..goal.clone() };
    assert_eq!(p.plan(&map, &at(1.15, 0.0), &near).unwrap().status, PlanStatus::Reached, "within 0.5 m");
}
