//! Everything a check episode needs: a house (by default the two-room fixture,
//! built into the binary), its renderer and detector, an episode spec with a start
//! that leaves room to move.

use std::path::Path;

use anyhow::{Context, Result};
use navlab_plugin_api::EpisodeInfo;

use super::report::CheckOptions;
use crate::episodes::EpisodeSpec;
use crate::runtime::ffi_bridge;
use crate::scene::{ClassId, House};
use crate::sim::agent::{self, AgentConfig};
use crate::sim::camera::CameraConfig;
use crate::sim::detector::Detector;
use crate::sim::render::Renderer;
use crate::world::episode::SimEpisode;
use crate::world::{LoadedScene, SceneLibrary};

/// Everything a check episode needs, built once per check.
pub(super) struct World {
    lib: SceneLibrary,
    pub(super) scene: LoadedScene,
    renderer: Renderer,
    detector: Detector,
    spec: EpisodeSpec,
    goal: ClassId,
    agent: AgentConfig,
    camera: CameraConfig,
}

impl World {
    pub(super) fn build(scenes_root: &Path, opts: &CheckOptions) -> Result<World> {
        let lib = SceneLibrary::open(scenes_root)?;
        let scene = match &opts.scene {
            Some(p) => LoadedScene::load(p, &lib.classes)?,
            None => builtin_scene(&lib)?,
        };
        let scene_path = scene.path.clone();
        let camera = CameraConfig::default();
        let renderer = Renderer::new(&scene.solids, &lib.classes, camera)
            .with_context(|| format!("cannot render {}", scene_path.display()))?;
        let detector = Detector::new(lib.detector.clone(), &lib.classes)
            .map_err(anyhow::Error::msg)
            .with_context(|| format!("{}", lib.root.join("detector.toml").display()))?;
        let agent = AgentConfig::default();
        let start = roomiest_free_point(&scene, agent.radius).with_context(|| {
            format!(
                "{}: no free position for the agent to start from",
                scene_path.display()
            )
        })?;
        // Any goal class the house has and the start reaches; the check is about
        // the components' contracts, not about finding it.
        let goal = lib
            .classes
            .goal_classes()
            .find(|&c| scene.goals.shortest_path(c, start).is_some())
            .or_else(|| lib.classes.goal_classes().next())
            .with_context(|| format!("{}: no goal classes", lib.root.display()))?;
        let spec = EpisodeSpec {
            id: "plugins-check".into(),
            scene: scene.house.name.clone(),
            goal: lib.classes.name(goal).to_string(),
            group: lib.classes.group(goal),
            start,
            start_yaw: 0.0,
            geodesic: scene.goals.shortest_path(goal, start).unwrap_or(0.0),
        };
        Ok(World {
            lib,
            scene,
            renderer,
            detector,
            spec,
            goal,
            agent,
            camera,
        })
    }

    pub(super) fn episode(&self, seed: u64) -> SimEpisode<'_> {
        SimEpisode::new(
            &self.scene,
            &self.renderer,
            &self.detector,
            self.agent.clone(),
            self.spec.start(),
            self.goal,
            seed,
        )
    }

    pub(super) fn info(&self, seed: u64) -> EpisodeInfo {
        ffi_bridge::episode_info(
            &self.lib.classes,
            self.goal,
            &self.camera,
            &self.agent,
            seed,
        )
    }
}

/// The check's default house, `tests/fixtures/two_rooms.toml`, compiled in: a
/// known, small house, and an installed binary does not depend on the source tree.
const BUILTIN_HOUSE: &str = include_str!("../../../tests/fixtures/two_rooms.toml");
/// How reports name the built-in house.
pub const BUILTIN_HOUSE_NAME: &str = "<built-in two_rooms house>";

fn builtin_scene(lib: &SceneLibrary) -> Result<LoadedScene> {
    let path = Path::new(BUILTIN_HOUSE_NAME);
    let house = House::parse(path, BUILTIN_HOUSE, &lib.classes).with_context(|| {
        format!(
            "the built-in house does not fit the class list of {}; pass --scene FILE",
            lib.root.display()
        )
    })?;
    Ok(LoadedScene::from_house(path, house, &lib.classes)?)
}

/// The free cell farthest from any blocked cell (ties: the first in row order), so
/// that the scripted actions have room to move.
fn roomiest_free_point(scene: &LoadedScene, radius: f64) -> Option<[f64; 2]> {
    let t = &scene.trav;
    let (w, h) = (t.geom.width, t.geom.height);
    // Breadth-first distance (in 4-connected steps) from the blocked cells.
    let mut dist = vec![u32::MAX; w * h];
    let mut queue = std::collections::VecDeque::new();
    for (k, &free) in t.free.iter().enumerate() {
        if !free {
            dist[k] = 0;
            queue.push_back(k);
        }
    }
    while let Some(k) = queue.pop_front() {
        let (i, j) = (k % w, k / w);
        let d = dist[k] + 1;
        let mut visit = |n: usize| {
            if dist[n] > d {
                dist[n] = d;
                queue.push_back(n);
            }
        };
        if i > 0 {
            visit(k - 1);
        }
        if i + 1 < w {
            visit(k + 1);
        }
        if j > 0 {
            visit(k - w);
        }
        if j + 1 < h {
            visit(k + w);
        }
    }
    let best = (0..w * h)
        .filter(|&k| t.free[k])
        .max_by_key(|&k| (dist[k], std::cmp::Reverse(k)))?;
    let p = t.geom.center(best % w, best / w);
    agent::disc_fits(p, radius, &scene.solids, t).then_some(p)
}
