//! Episode sets: the ObjectNav tasks every baseline is run on
//! (`scenes/episodes/<set>.toml`).
//!
//! An episode is a house, a start pose and a goal class. Starts are free cells of the
//! house's largest free component with a geodesic start-to-success distance of at
//! least 1.5 m (so no episode is solved by standing still).

use std::collections::BTreeMap;
use std::path::Path;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::scene::error::{read, SceneError};
use crate::scene::{ClassId, Group};
use crate::world::episode::EpisodeStart;
use crate::world::{LoadedScene, SceneLibrary};

/// Shortest allowed start-to-success geodesic distance, metres.
pub const MIN_GEODESIC: f64 = 1.5;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpisodeSpec {
    pub id: String,
    pub scene: String,
    /// Goal class name.
    pub goal: String,
    pub group: Group,
    /// Start position, world metres.
    pub start: [f64; 2],
    /// Start heading, degrees counter-clockwise from +x.
    pub start_yaw: f64,
    /// Geodesic distance from the start to the success region (SPL's l), metres.
    pub geodesic: f64,
}

impl EpisodeSpec {
    /// The simulator's view of where this episode starts.
    pub fn start(&self) -> EpisodeStart {
        EpisodeStart {
            position: self.start,
            yaw_deg: self.start_yaw,
            geodesic: self.geodesic,
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpisodeSet {
    pub name: String,
    /// Seed the set was generated with.
    pub seed: u64,
    #[serde(rename = "episode")]
    pub episodes: Vec<EpisodeSpec>,
}

impl EpisodeSet {
    /// Loads a set and checks every episode against its house: known house and goal
    /// class, a free start, and a recorded geodesic that still matches the house.
    pub fn load(path: &Path, lib: &SceneLibrary) -> Result<Self, SceneError> {
        Self::load_with_scenes(path, lib).map(|(set, _)| set)
    }

    /// [`EpisodeSet::load`], also handing back the houses it loaded to check the
    /// episodes (building a house's ground truth is the costly part of loading).
    pub fn load_with_scenes(
        path: &Path,
        lib: &SceneLibrary,
    ) -> Result<(Self, BTreeMap<String, LoadedScene>), SceneError> {
        let text = read(path)?;
        let set: EpisodeSet =
            toml::from_str(&text).map_err(|e| SceneError::from_toml(path, &text, e))?;
        let mut scenes: BTreeMap<String, LoadedScene> = BTreeMap::new();
        let mut ids = std::collections::HashSet::new();
        for ep in &set.episodes {
            if !ids.insert(ep.id.as_str()) {
                return Err(SceneError::invalid(
                    path,
                    format!("episode id `{}` is used twice", ep.id),
                ));
            }
            if !scenes.contains_key(ep.scene.as_str()) {
                let s = lib
                    .load(&ep.scene)
                    .map_err(|e| SceneError::invalid(path, format!("episode `{}`: {e}", ep.id)))?;
                scenes.insert(ep.scene.clone(), s);
            }
            let scene = &scenes[ep.scene.as_str()];
            ep.check(scene, lib)
                .map_err(|what| SceneError::invalid(path, what))?;
        }
        Ok((set, scenes))
    }

    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        std::fs::write(path, toml::to_string(self).expect("episode sets serialise"))
    }

    pub fn count(&self, group: Group) -> usize {
        self.episodes.iter().filter(|e| e.group == group).count()
    }
}

impl EpisodeSpec {
    pub fn goal_class(&self, lib: &SceneLibrary) -> Option<ClassId> {
        lib.classes.id(&self.goal)
    }

    fn check(&self, scene: &LoadedScene, lib: &SceneLibrary) -> Result<(), String> {
        let id = &self.id;
        let Some(class) = lib.classes.id(&self.goal) else {
            return Err(format!(
                "episode `{id}`: unknown goal class `{}`; known classes: {}",
                self.goal,
                lib.classes.known_names()
            ));
        };
        if lib.classes.group(class) != self.group {
            return Err(format!(
                "episode `{id}`: goal `{}` is a {} class, not {}",
                self.goal,
                lib.classes.group(class).name(),
                self.group.name()
            ));
        }
        if !self
            .start
            .iter()
            .chain([&self.start_yaw])
            .all(|v| v.is_finite())
        {
            return Err(format!(
                "episode `{id}`: start and start_yaw must be finite"
            ));
        }
        if !crate::sim::agent::disc_fits(
            self.start,
            crate::truth::AGENT_RADIUS,
            &scene.solids,
            &scene.trav,
        ) {
            return Err(format!(
                "episode `{id}`: start {:?} is not a free position in `{}`",
                self.start, self.scene
            ));
        }
        match scene.goals.shortest_path(class, self.start) {
            None => Err(format!(
                "episode `{id}`: no `{}` can be reached from the start in `{}`",
                self.goal, self.scene
            )),
            Some(l) if (l - self.geodesic).abs() > 0.05 => Err(format!(
                "episode `{id}`: recorded geodesic {:.3} m differs from the house's {l:.3} m (was the house edited? regenerate the set)",
                self.geodesic
            )),
            Some(_) => Ok(()),
        }
    }
}

/// Draws `per_group` episodes per goal group (big, small) in each scene, cycling
/// through the group's classes present in the house so that classes are balanced.
pub fn generate(
    lib: &SceneLibrary,
    scenes: &[(&str, &LoadedScene)],
    per_group: usize,
    seed: u64,
) -> Vec<EpisodeSpec> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::new();
    for &(name, scene) in scenes {
        let (labels, _) = scene.trav.components();
        let starts: Vec<usize> = (0..labels.len()).filter(|&k| labels[k] == 0).collect();
        for group in [Group::Big, Group::Small] {
            let classes: Vec<ClassId> = lib
                .classes
                .in_group(group)
                .filter(|&c| scene.goals.class_goal(c).is_some())
                .collect();
            if classes.is_empty() || starts.is_empty() {
                continue;
            }
            let mut made = 0;
            let mut tries = 0;
            while made < per_group && tries < per_group * 200 {
                tries += 1;
                let class = classes[made % classes.len()];
                let (i, j) = scene
                    .trav
                    .geom
                    .cell_of_index(starts[rng.random_range(0..starts.len())]);
                let p = scene.trav.geom.center(i, j);
                let p = [round3(p[0]), round3(p[1])];
                let yaw = round3(rng.random_range(0.0..360.0));
                if !crate::sim::agent::disc_fits(
                    p,
                    crate::truth::AGENT_RADIUS,
                    &scene.solids,
                    &scene.trav,
                ) {
                    continue;
                }
                let Some(l) = scene.goals.shortest_path(class, p) else {
                    continue;
                };
                if l < MIN_GEODESIC {
                    continue;
                }
                out.push(EpisodeSpec {
                    id: format!("{name}_{}_{made:03}", group.name()),
                    scene: name.to_string(),
                    goal: lib.classes.name(class).to_string(),
                    group,
                    start: p,
                    start_yaw: yaw,
                    geodesic: round3(l),
                });
                made += 1;
            }
        }
    }
    out
}

fn round3(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}
