//! The scene library (a `scenes/` folder with its class list, affinity table,
//! detector rates and houses) and houses loaded with everything derived from them:
//! their solids, the traversability grid and the ground-truth goal distances.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::scene::error::SceneError;
use crate::scene::Traversability;
use crate::scene::{validate, AffinityTable, ClassId, ClassTable, House, Solids};
use crate::sim::detector::DetectorConfig;
use crate::truth::GoalDistances;

/// A `scenes/` folder: `classes.toml`, `affinity.toml`, `detector.toml`, and house
/// files in its sub-folders (`train/`, `test/`, any other), found by file stem.
#[derive(Debug, Clone)]
pub struct SceneLibrary {
    pub root: PathBuf,
    pub classes: ClassTable,
    pub affinity: AffinityTable,
    pub detector: DetectorConfig,
    houses: BTreeMap<String, PathBuf>,
}

/// A house with what every consumer derives from it, built once.
#[derive(Debug)]
pub struct LoadedScene {
    pub path: PathBuf,
    pub house: House,
    pub solids: Solids,
    pub trav: Traversability,
    pub goals: GoalDistances,
    /// The class of each object (instance id k + 1 is object k).
    pub object_classes: Vec<ClassId>,
}

/// The folders of a scenes folder that hold no houses.
pub const NOT_HOUSES: [&str; 3] = ["episodes", "generator", "detectors"];

impl SceneLibrary {
    pub fn open(root: &Path) -> Result<Self, SceneError> {
        let classes = ClassTable::load(&root.join("classes.toml"))?;
        let affinity = AffinityTable::load(&root.join("affinity.toml"), &classes)?;
        let detector = DetectorConfig::load(&root.join("detector.toml"))?;
        let mut houses = BTreeMap::new();
        let entries = std::fs::read_dir(root).map_err(|source| SceneError::Io {
            path: root.to_path_buf(),
            source,
        })?;
        let mut dirs: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                // `episodes/` holds episode sets, `generator/` the generator's
                // settings files, `detectors/` detector rates; every other folder
                // holds houses.
                p.is_dir()
                    && p.file_name()
                        .is_some_and(|n| !NOT_HOUSES.iter().any(|x| n == *x))
            })
            .collect();
        dirs.sort();
        for dir in dirs {
            let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
                .map_err(|source| SceneError::Io {
                    path: dir.clone(),
                    source,
                })?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "toml"))
                .collect();
            files.sort();
            for f in files {
                let name = f
                    .file_stem()
                    .unwrap_or_default()
                    .to_string_lossy()
                    .to_string();
                if let Some(prev) = houses.insert(name.clone(), f.clone()) {
                    return Err(SceneError::invalid(
                        &f,
                        format!("house name `{name}` is also used by {}", prev.display()),
                    ));
                }
            }
        }
        Ok(SceneLibrary {
            root: root.to_path_buf(),
            classes,
            affinity,
            detector,
            houses,
        })
    }

    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.houses.keys().map(|s| s.as_str())
    }

    pub fn path_of(&self, name: &str) -> Result<&Path, SceneError> {
        self.houses.get(name).map(|p| p.as_path()).ok_or_else(|| {
            SceneError::invalid(
                &self.root,
                format!(
                    "no house named `{name}`; known houses: {}",
                    self.houses.keys().cloned().collect::<Vec<_>>().join(", ")
                ),
            )
        })
    }

    /// Loads, validates and prepares a house by name.
    pub fn load(&self, name: &str) -> Result<LoadedScene, SceneError> {
        let path = self.path_of(name)?.to_path_buf();
        LoadedScene::load(&path, &self.classes)
    }
}

impl LoadedScene {
    /// Loads any house file, validates it and builds its ground truth.
    pub fn load(path: &Path, classes: &ClassTable) -> Result<Self, SceneError> {
        let house = House::load(path, classes)?;
        Self::from_house(path, house, classes)
    }

    /// Validates a house built in code or parsed, and builds its ground truth. The
    /// size limits come first: nothing is allocated for a house beyond them.
    pub fn from_house(path: &Path, house: House, classes: &ClassTable) -> Result<Self, SceneError> {
        house.check_limits(path)?;
        let solids = Solids::build(&house, classes);
        let trav = Traversability::build(&house, &solids);
        validate::validate_file(path, &house, classes, &solids, &trav)?;
        let goals = GoalDistances::build(&house, classes, &solids, &trav);
        let object_classes = house.object_classes(classes);
        Ok(LoadedScene {
            path: path.to_path_buf(),
            house,
            solids,
            trav,
            goals,
            object_classes,
        })
    }
}
