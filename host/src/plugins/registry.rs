//! The registry: every plugin library found in the plugin folders, and its
//! components by (role, name).
//!
//! Search order (first wins when two libraries provide the same component name):
//! the `--plugin-dir` folders, then the folders of `NAVLAB_PLUGIN_PATH`
//! (colon-separated), then the workspace build folder next to the running binary
//! (`target/<profile>/`). Every failure is collected and reported together; a
//! broken library never stops the others from loading.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use abi_stable::std_types::{RResult, RStr};
use navlab_plugin_api::{ComponentInfo, ExplorationBox, MapperBox, PlannerBox, PluginError, Role};

use super::loader::{self, LoadError, LoadedLibrary};

#[derive(Debug, thiserror::Error)]
pub enum RegistryError {
    #[error("no {role} named `{name}`; known {role}s: {known}")]
    UnknownComponent {
        role: &'static str,
        name: String,
        known: String,
    },
    #[error("{role} `{name}` ({path}): {error}")]
    Construct {
        role: &'static str,
        name: String,
        path: PathBuf,
        error: PluginError,
    },
}

/// Where a component lives.
#[derive(Debug, Clone)]
pub struct ComponentEntry {
    pub info: ComponentInfo,
    /// Index into [`Registry::libraries`].
    pub library: usize,
}

#[derive(Debug, Default)]
pub struct Registry {
    pub libraries: Vec<LoadedLibrary>,
    pub components: BTreeMap<(u8, String), ComponentEntry>,
    /// Components hidden by an earlier library with the same role and name.
    pub shadowed: Vec<(String, PathBuf)>,
    /// Libraries that failed to load.
    pub failures: Vec<LoadError>,
}

/// Whether a file name looks like a shared library of this platform.
pub fn is_library(p: &Path) -> bool {
    let ext = std::env::consts::DLL_EXTENSION;
    p.extension().is_some_and(|e| e == ext)
}

/// The default search folders: `extra`, then `NAVLAB_PLUGIN_PATH`, then the folder of
/// the running binary (where cargo puts the workspace's plugin libraries).
pub fn search_dirs(extra: &[PathBuf]) -> Vec<PathBuf> {
    let mut dirs: Vec<PathBuf> = extra.to_vec();
    if let Some(p) = std::env::var_os("NAVLAB_PLUGIN_PATH") {
        dirs.extend(std::env::split_paths(&p).filter(|d| !d.as_os_str().is_empty()));
    }
    if let Ok(exe) = std::env::current_exe() {
        if let Some(dir) = exe.parent() {
            dirs.push(dir.to_path_buf());
            // Test binaries live in target/<profile>/deps.
            if dir.file_name().is_some_and(|n| n == "deps") {
                if let Some(up) = dir.parent() {
                    dirs.push(up.to_path_buf());
                }
            }
        }
    }
    let mut seen = std::collections::HashSet::new();
    dirs.retain(|d| seen.insert(d.canonicalize().unwrap_or_else(|_| d.clone())));
    dirs
}

impl Registry {
    /// Loads every shared library in `dirs` (not recursing). Folders that do not
    /// exist are skipped; files that fail are recorded in `failures`.
    pub fn discover(dirs: &[PathBuf]) -> Registry {
        let mut reg = Registry::default();
        let mut loaded = std::collections::HashSet::new();
        for dir in dirs {
            let Ok(entries) = std::fs::read_dir(dir) else {
                continue;
            };
            let mut files: Vec<PathBuf> = entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_file() && is_library(p))
                .collect();
            files.sort();
            for f in files {
                let key = f.canonicalize().unwrap_or_else(|_| f.clone());
                if loaded.insert(key) {
                    reg.add_file(&f);
                }
            }
        }
        reg
    }

    /// Loads one library file into the registry, recording a failure if it is not a
    /// usable plugin. Returns the library index on success.
    pub fn add_file(&mut self, path: &Path) -> Option<usize> {
        match loader::load(path) {
            Ok(lib) => {
                let idx = self.libraries.len();
                for c in lib.manifest.components.iter() {
                    let key = (c.role as u8, c.name.to_string());
                    if self.components.contains_key(&key) {
                        self.shadowed.push((c.name.to_string(), path.to_path_buf()));
                        continue;
                    }
                    self.components.insert(
                        key,
                        ComponentEntry {
                            info: c.clone(),
                            library: idx,
                        },
                    );
                }
                self.libraries.push(lib);
                Some(idx)
            }
            Err(e) => {
                self.failures.push(e);
                None
            }
        }
    }

    pub fn names(&self, role: Role) -> Vec<&str> {
        self.components
            .iter()
            .filter(|((r, _), _)| *r == role as u8)
            .map(|((_, n), _)| n.as_str())
            .collect()
    }

    pub fn find(&self, role: Role, name: &str) -> Result<&ComponentEntry, RegistryError> {
        self.components
            .get(&(role as u8, name.to_string()))
            .ok_or_else(|| {
                let known = self.names(role);
                RegistryError::UnknownComponent {
                    role: role.name(),
                    name: name.to_string(),
                    known: if known.is_empty() {
                        "none (are the plugins built? `cargo build --release`)".into()
                    } else {
                        known.join(", ")
                    },
                }
            })
    }

    fn construct<T>(
        &self,
        role: Role,
        name: &str,
        f: impl FnOnce(&LoadedLibrary) -> RResult<T, PluginError>,
    ) -> Result<T, RegistryError> {
        let entry = self.find(role, name)?;
        let lib = &self.libraries[entry.library];
        f(lib)
            .into_result()
            .map_err(|error| RegistryError::Construct {
                role: role.name(),
                name: name.to_string(),
                path: lib.path.clone(),
                error,
            })
    }

    /// Builds a mapper from its name and TOML parameters.
    pub fn mapper(&self, name: &str, params: &str) -> Result<MapperBox, RegistryError> {
        self.construct(Role::Mapper, name, |lib| {
            (lib.module.new_mapper())(RStr::from_str(name), RStr::from_str(params))
        })
    }

    pub fn exploration(&self, name: &str, params: &str) -> Result<ExplorationBox, RegistryError> {
        self.construct(Role::Exploration, name, |lib| {
            (lib.module.new_exploration())(RStr::from_str(name), RStr::from_str(params))
        })
    }

    pub fn planner(&self, name: &str, params: &str) -> Result<PlannerBox, RegistryError> {
        self.construct(Role::Planner, name, |lib| {
            (lib.module.new_planner())(RStr::from_str(name), RStr::from_str(params))
        })
    }
}
