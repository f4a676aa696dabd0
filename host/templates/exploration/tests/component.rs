//! `{{name}}` through the library's root module (what the host loads), then on a
//! hand-made map. `navlab plugins check target/debug/lib{{name}}.so` runs the
//! host's conformance episode on the built library.

use navlab_plugin_api::ffi::root_module;
use navlab_plugin_api::prelude::*;
use {{name}}::{NavlabPlugin, {{Name}}};

#[test]
fn the_library_lists_the_policy_and_refuses_bad_parameters() {
    let module = root_module::<NavlabPlugin>();
    let manifest = (module.manifest())().unwrap();
    let info = manifest.components.iter().find(|c| c.name.as_str() == "{{name}}").unwrap();
    assert_eq!(info.role, Role::Exploration);
    assert!((module.new_exploration())("{{name}}".into(), "min_size = 1".into()).is_ok());
    let err = (module.new_exploration())("{{name}}".into(), "min_size = -1".into()).into_result().err().expect("bad parameters are refused");
    assert!(err.to_string().contains("min_size"), "{err}");
}

#[test]
fn the_edge_of_the_explored_half_is_the_frontier() {
    // 20 × 20 cells of 0.1 m; the left half (i < 10) explored and free.
    let (w, h) = (20u32, 20u32);
    let explored: Vec<f32> = (0..w * h).map(|k| if k % w < 10 { 1.0 } else { 0.0 }).collect();
    let obstacle = vec![0.0f32; (w * h) as usize];
    let map = MapView {
        width: w,
        height: h,
        channels: 0,
        resolution: 0.1,
        origin: [0.0, 0.0],
        obstacle: RSlice::from_slice(&obstacle),
        explored: RSlice::from_slice(&explored),
        semantic: RSlice::from_slice(&[]),
        bounds: [0, 0, w, h],
    };
    let agent = AgentState {
        pose: Pose2 { x: 0.25, y: 1.05, yaw: 0.0 },
        step: 0,
        collided: false,
        last_action: Action::MoveForward,
    };
    let mut p = {{Name}}::new(parse_params("{{name}}", "").unwrap()).unwrap();
    let f = p.propose(&map, &agent).unwrap();
    assert_eq!(f.len(), 1, "{f:?}");
    assert_eq!(f[0].target, [9, 10], "the nearest cell of the edge column");
    assert_eq!(f[0].size, 20);
    assert!((f[0].distance - 0.7).abs() < 1e-4, "7 cells from (2, 10)");
    p.reject(&f[0]);
    assert!(p.propose(&map, &agent).unwrap().is_empty(), "a rejected frontier stays rejected");
}
