//! `{{name}}` through the same entry points the host uses (the library's root
//! module: manifest, constructor with TOML parameters), then on a synthetic frame.
//! `navlab plugins check target/debug/lib{{name}}.so` runs the host's conformance
//! episode on the built library.

use navlab_plugin_api::prelude::*;
use navlab_plugin_api::ffi::root_module;
use {{name}}::{NavlabPlugin, {{Name}}};

fn episode() -> EpisodeInfo {
    EpisodeInfo {
        classes: vec![RString::from("chair"), RString::from("mug")].into(),
        class_groups: vec![0, 1].into(),
        goal_class: 1,
        camera: CameraInfo { width: 32, height: 24, hfov_deg: 79.0, height_m: 0.88, min_depth: 0.1, max_depth: 5.0 },
        forward_step: 0.25,
        turn_deg: 30.0,
        agent_radius: 0.18,
        max_steps: 500,
        seed: 0,
    }
}

#[test]
fn the_library_lists_the_mapper_and_refuses_bad_parameters() {
    let module = root_module::<NavlabPlugin>();
    let manifest = (module.manifest())().unwrap();
    let info = manifest.components.iter().find(|c| c.name.as_str() == "{{name}}").unwrap();
    assert_eq!(info.role, Role::Mapper);
    assert!(info.params.iter().any(|p| p.name.as_str() == "resolution"));
    assert!((module.new_mapper())("{{name}}".into(), "".into()).is_ok());
    let err = (module.new_mapper())("{{name}}".into(), "resolution = \"fine\"".into())
        .into_result()
        .err()
        .expect("bad parameters are refused")
        .to_string();
    assert!(err.contains("resolution"), "{err}");
    assert!((module.new_mapper())("{{name}}".into(), "resoltion = 0.1".into()).is_err());
}

#[test]
fn a_wall_ahead_becomes_obstacle_and_the_way_to_it_explored() {
    let ep = episode();
    let mut m = {{Name}}::new(parse_params("{{name}}", "pixel_stride = 1").unwrap()).unwrap();
    m.reset(&ep).unwrap();
    let (w, h) = (ep.camera.width as usize, ep.camera.height as usize);
    // A wall facing the camera 2.04 m ahead: the same z-depth in every pixel.
    let depth = vec![2.04f32; w * h];
    let labels = vec![0u16; w * h];
    let rgb = vec![0u8; w * h * 3];
    let obs = Observation {
        width: w as u32,
        height: h as u32,
        rgb: RSlice::from_slice(&rgb),
        depth: RSlice::from_slice(&depth),
        labels: RSlice::from_slice(&labels),
        detections: RSlice::from_slice(&[]),
        pose: Pose2 { x: 0.0, y: 0.0, yaw: 0.0 },
        goal_class: 1,
        step: 0,
    };
    m.update(&obs).unwrap();
    let map = m.map();
    let at = |x: f32, y: f32| map.index(map.cell(x, y).unwrap()[0], map.cell(x, y).unwrap()[1]);
    assert_eq!(map.obstacle[at(2.04, 0.0)], 1.0, "the wall");
    assert_eq!(map.obstacle[at(1.0, 0.0)], 0.0, "free in front of it");
    assert_eq!(map.explored[at(1.0, 0.0)], 1.0);
    assert_eq!(map.explored[at(-1.0, 0.0)], 0.0, "behind the camera: unseen");
    assert!(map.in_bounds(map.cell(0.0, 0.0).unwrap()[0], map.cell(0.0, 0.0).unwrap()[1]));
}
