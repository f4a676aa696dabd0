//! A start at one end of a 38 m house: walking to the far end, the semantic
//! mapper's default map (1632 cells × 0.05 m, ±40.8 m) holds and explores the far
//! end, and reports it inside its `bounds`; the old 480-cell map (±12 m) could not.

use std::path::Path;

use nav_common::semantic::DetectorParams;
use navlab::runtime::contract::map_problems;
use navlab::runtime::ffi_bridge;
use navlab::sim::agent::{Action, AgentConfig};
use navlab::sim::detector::Detector;
use navlab::sim::render::Renderer;
use navlab::sim::CameraConfig;
use navlab::world::episode::{EpisodeStart, SimEpisode};
use navlab::world::{LoadedScene, SceneLibrary};
use navlab_plugin_api::{Component, Mapper};
use semantic_mapper::{SemanticMapper, SemanticParams};

#[test]
fn a_start_at_one_end_of_a_38_m_house_maps_the_far_end() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let lib = SceneLibrary::open(&root.join("scenes")).unwrap();
    let path = root.join("tests/fixtures/long_corridor.toml");
    let scene = LoadedScene::load(&path, &lib.classes).unwrap();
    let cam = CameraConfig::default();
    let renderer = Renderer::new(&scene.solids, &lib.classes, cam).unwrap();
    let detector = Detector::new(lib.detector.clone(), &lib.classes).unwrap();
    let goal = lib.classes.id("mug").unwrap();
    let agent = AgentConfig::default();
    // West end, facing east (+x): the episode frame is the start's, so the far
    // wall's inner face (x = 37.95) is 37.45 m ahead along episode x.
    let start = EpisodeStart {
        position: [0.5, 1.5],
        yaw_deg: 0.0,
        geodesic: 0.0,
    };
    let mut ep = SimEpisode::new(&scene, &renderer, &detector, agent.clone(), start, goal, 1);
    let mut mapper = SemanticMapper::new(SemanticParams::default()).unwrap();
    let info = ffi_bridge::episode_info(&lib.classes, goal, &cam, &agent, 1);
    Mapper::reset(&mut mapper, &info).unwrap();
    let mut dets = Vec::new();
    let mut last_bounds = [0u32; 4];
    for _ in 0..160 {
        {
            let sim_obs = ep.observe();
            let obs = ffi_bridge::observation(&sim_obs, &mut dets);
            mapper.update(&obs).unwrap();
        }
        let b = mapper.map().bounds;
        // Bounds only grow.
        assert!(
            b[0] <= last_bounds[0] || last_bounds == [0; 4],
            "{b:?} {last_bounds:?}"
        );
        assert!(
            b[2] >= last_bounds[2] && b[3] >= last_bounds[3],
            "{b:?} {last_bounds:?}"
        );
        last_bounds = b;
        ep.act(Action::MoveForward);
    }
    let pose = ep.pose();
    assert!(pose.x > 36.0, "the agent stopped at x = {}", pose.x);
    let map = mapper.map();
    assert!(
        map_problems(&map, None).is_empty(),
        "{:?}",
        map_problems(&map, None)
    );
    // The floor in front of the far wall, 37 m from the start, and the agent's cell.
    let far = map.cell(36.9, 0.0).expect("the far end is inside the map");
    assert!(
        map.in_bounds(far[0], far[1]),
        "{far:?} outside {:?}",
        map.bounds
    );
    let k = map.index(far[0], far[1]);
    assert_eq!(map.explored[k], 1.0, "the far end is not explored");
    let wall = map.cell(37.5, 0.0).unwrap();
    let near_wall = (0..3).any(|d| map.obstacle[map.index(wall[0] - d, wall[1])] == 1.0);
    assert!(near_wall, "the far wall is not an obstacle");
    let me = map
        .cell((pose.x - 0.5) as f32, (pose.y - 1.5) as f32)
        .unwrap();
    assert!(map.in_bounds(me[0], me[1]));
    // The old default (480 cells, ±12 m) would have lost it.
    let old = DetectorParams {
        map_size: 480,
        ..DetectorParams::default()
    };
    assert!(old.geom().cell_of(36.9, 0.0).is_none());
    // Bounds are tight: the corridor is 3 m wide, so at most ~3.1 m of rows.
    let rows = map.bounds[3] - map.bounds[1];
    assert!(rows <= 70, "bounds {:?}", map.bounds);
}
