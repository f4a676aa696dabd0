//! The registry: every plugin library found in the plugin folders, and its
//! components by (role, name).
//!
//! Search order (first wins when two libraries provide the same component name):
//! the `--plugin-dir` folders, then the folders of `NAVLAB_PLUGIN_PATH`
//! (colon-separated), then the workspace build folder next to the running binary
//! (`target/<profile>/`). Every failure is collected and reported together; a
//! broken library never stops the others from loading.
//!
//! A test binary runs from `target/<profile>/deps`. `cargo test` builds the
//! workspace's plugins there and only `cargo build` copies them up to
//! `target/<profile>/` (a hard link, left pointing at the old build when `cargo
//! test` rebuilds), so for a test binary `deps` is searched first, then its
//! parent. In the binary's folders, files with cargo's hash suffix
//! (`libclap_derive-0123456789abcdef.so`: proc macros and other intermediate
//! artefacts, never a plugin) are not opened, and a file name already loaded from
//! an earlier binary folder is the same build's copy, not a second library.
//!
//! **Test fixtures are skipped in the binary's own folder.** The workspace builds
//! deliberately broken plugins for the loading tests (`plugins/testing/`, package
//! names `navlab_test_*`) into the same `target/<profile>/` folder as the real ones.
//! So that a normal run neither loads a plugin that panics on purpose nor reports a
//! failure list full of fixtures, [`Registry::discover`] ignores files named
//! `libnavlab_test_*` in folders that come from the binary's location
//! ([`DirSource::BinaryFolder`]). Folders given explicitly — `--plugin-dir`,
//! `NAVLAB_PLUGIN_PATH`, or a plain path passed to `discover` — load everything,
//! and `navlab plugins check PATH` loads the one file it is given.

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

/// A component that a library provides but the registry does not use, because a
/// library found earlier provides one of the same role and name.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Shadowed {
    pub name: String,
    pub role: Role,
    /// The library whose component is hidden.
    pub path: PathBuf,
    /// The library whose component is used.
    pub by: PathBuf,
}

#[derive(Debug, Default)]
pub struct Registry {
    pub libraries: Vec<LoadedLibrary>,
    pub components: BTreeMap<(u8, String), ComponentEntry>,
    /// Components hidden by an earlier library with the same role and name.
    pub shadowed: Vec<Shadowed>,
    /// Libraries that failed to load.
    pub failures: Vec<LoadError>,
    /// Folders named explicitly (`--plugin-dir`, `NAVLAB_PLUGIN_PATH`) that do not
    /// exist or cannot be read: a typo there would otherwise pass unnoticed.
    pub missing_dirs: Vec<MissingDir>,
}

/// A search folder that could not be read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MissingDir {
    pub path: PathBuf,
    pub source: DirSource,
    /// Why: "does not exist", "is not a folder", or the OS error.
    pub reason: String,
}

impl DirSource {
    /// Where a folder came from, as the user gave it.
    pub fn describe(self) -> &'static str {
        match self {
            DirSource::Flag => "--plugin-dir",
            DirSource::EnvVar => "NAVLAB_PLUGIN_PATH",
            DirSource::BinaryFolder => "the binary's folder",
        }
    }
}

/// Whether a file name looks like a shared library of this platform.
pub fn is_library(p: &Path) -> bool {
    let ext = std::env::consts::DLL_EXTENSION;
    p.extension().is_some_and(|e| e == ext)
}

/// File-name prefix of the workspace's deliberately broken test plugins.
pub const TEST_FIXTURE_PREFIX: &str = "libnavlab_test_";

/// Where a search folder came from: it decides whether test fixtures in it are
/// loaded (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DirSource {
    /// `--plugin-dir`, or a folder a caller names explicitly.
    Flag,
    /// A folder of `NAVLAB_PLUGIN_PATH`.
    EnvVar,
    /// The folder of the running binary (where cargo puts the workspace's plugins).
    BinaryFolder,
}

/// One folder to search, and where it came from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SearchDir {
    pub path: PathBuf,
    pub source: DirSource,
}

impl SearchDir {
    /// Whether `file_name` is a file this folder must not load: a test fixture or
    /// one of cargo's intermediate artefacts in the binary's folder.
    pub fn skips(&self, file_name: &str) -> bool {
        self.source == DirSource::BinaryFolder
            && (file_name.starts_with(TEST_FIXTURE_PREFIX) || has_cargo_hash(file_name))
    }
}

/// Whether a file stem ends in cargo's `-<16 hex digits>` metadata hash.
/// Cargo names cdylibs without it, so a plugin never has one.
fn has_cargo_hash(file_name: &str) -> bool {
    let stem = Path::new(file_name)
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("");
    stem.rsplit_once('-')
        .is_some_and(|(_, h)| h.len() == 16 && h.bytes().all(|b| b.is_ascii_hexdigit()))
}

/// A plain path is an explicit folder: everything in it is loaded.
impl From<PathBuf> for SearchDir {
    fn from(path: PathBuf) -> Self {
        SearchDir {
            path,
            source: DirSource::Flag,
        }
    }
}

impl From<&Path> for SearchDir {
    fn from(path: &Path) -> Self {
        SearchDir::from(path.to_path_buf())
    }
}

/// The default search folders: `extra`, then `NAVLAB_PLUGIN_PATH`, then the folder of
/// the running binary (where cargo puts the workspace's plugin libraries). A folder
/// listed twice keeps its first place and source, so `--plugin-dir target/debug`
/// loads the test fixtures there even though it is also the binary's folder.
pub fn search_dirs(extra: &[PathBuf]) -> Vec<SearchDir> {
    let mut dirs: Vec<SearchDir> = extra.iter().cloned().map(SearchDir::from).collect();
    if let Some(p) = std::env::var_os("NAVLAB_PLUGIN_PATH") {
        dirs.extend(
            std::env::split_paths(&p)
                .filter(|d| !d.as_os_str().is_empty())
                .map(|path| SearchDir {
                    path,
                    source: DirSource::EnvVar,
                }),
        );
    }
    dirs.extend(binary_folders().into_iter().map(|path| SearchDir {
        path,
        source: DirSource::BinaryFolder,
    }));
    let mut seen = std::collections::HashSet::new();
    dirs.retain(|d| seen.insert(d.path.canonicalize().unwrap_or_else(|_| d.path.clone())));
    dirs
}

/// The folders cargo puts the workspace's libraries in, from the running binary:
/// its own folder; for a test binary in `target/<profile>/deps`, that folder and
/// then the profile folder (see the module doc).
pub fn binary_folders() -> Vec<PathBuf> {
    let Some(dir) = std::env::current_exe()
        .ok()
        .and_then(|e| e.parent().map(Path::to_path_buf))
    else {
        return Vec::new();
    };
    let mut out = vec![dir.clone()];
    if dir.file_name().is_some_and(|n| n == "deps") {
        if let Some(up) = dir.parent() {
            out.push(up.to_path_buf());
        }
    }
    out
}

impl Registry {
    /// Loads every shared library in `dirs` (not recursing). Folders that do not
    /// exist are skipped; files that fail are recorded in `failures`. Accepts plain
    /// paths (explicit folders, everything loaded) or the [`SearchDir`]s of
    /// [`search_dirs`] (test fixtures skipped in the binary's folder).
    pub fn discover<D>(dirs: &[D]) -> Registry
    where
        D: Clone + Into<SearchDir>,
    {
        let mut reg = Registry::default();
        let mut loaded = std::collections::HashSet::new();
        // File names loaded from binary folders: `deps/libx.so` and its copy
        // `target/<profile>/libx.so` are one build, not two libraries.
        let mut from_binary = std::collections::HashSet::new();
        for dir in dirs {
            let dir: SearchDir = dir.clone().into();
            let entries = match std::fs::read_dir(&dir.path) {
                Ok(entries) => entries,
                Err(e) => {
                    // The binary's `deps` folder exists only for test binaries;
                    // not finding a folder nobody named is not worth a warning.
                    if dir.source != DirSource::BinaryFolder {
                        let reason = if !dir.path.exists() {
                            "does not exist".to_string()
                        } else if !dir.path.is_dir() {
                            "is not a folder".to_string()
                        } else {
                            e.to_string()
                        };
                        reg.missing_dirs.push(MissingDir {
                            path: dir.path.clone(),
                            source: dir.source,
                            reason,
                        });
                    }
                    continue;
                }
            };
            let mut files: Vec<PathBuf> = entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_file() && is_library(p))
                .filter(|p| {
                    !p.file_name()
                        .and_then(|n| n.to_str())
                        .is_some_and(|n| dir.skips(n))
                })
                .collect();
            files.sort();
            for f in files {
                if dir.source == DirSource::BinaryFolder
                    && !from_binary.insert(f.file_name().map(|n| n.to_os_string()))
                {
                    continue;
                }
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
                    if let Some(winner) = self.components.get(&key) {
                        self.shadowed.push(Shadowed {
                            name: c.name.to_string(),
                            role: c.role,
                            path: path.to_path_buf(),
                            // A library listing one name twice shadows itself; it
                            // is not in `libraries` yet.
                            by: self
                                .libraries
                                .get(winner.library)
                                .map_or_else(|| path.to_path_buf(), |l| l.path.clone()),
                        });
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

    /// One line per plugin folder that could not be read and per library that
    /// failed to load (its summary line; `navlab plugins` gives the details), for
    /// a run to print before it starts. Empty when everything loaded.
    pub fn warnings(&self) -> Vec<String> {
        let mut out: Vec<String> = self
            .missing_dirs
            .iter()
            .map(|d| {
                format!(
                    "plugin folder {} ({}) {}; nothing loaded from it",
                    d.path.display(),
                    d.source.describe(),
                    d.reason
                )
            })
            .collect();
        out.extend(
            self.failures
                .iter()
                .map(|f| format!("plugin library not loaded: {}", f.summary())),
        );
        if !self.failures.is_empty() {
            out.push("(`navlab plugins` lists every load failure with its details)".into());
        }
        out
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

    /// Whether the named mapper reads the colour image (`Mapper::READS_RGB`); a
    /// library built before it could say so is taken to read it.
    pub fn mapper_reads_rgb(&self, name: &str) -> Result<bool, RegistryError> {
        let entry = self.find(Role::Mapper, name)?;
        Ok(self.libraries[entry.library].mapper_reads_rgb(name))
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binary_folders_skip_fixtures_and_hashed_artefacts_only() {
        let bin = SearchDir {
            path: PathBuf::from("target/debug"),
            source: DirSource::BinaryFolder,
        };
        assert!(bin.skips("libnavlab_test_panicking.so"));
        assert!(bin.skips("libclap_derive-c093c689f78c1819.so"));
        assert!(!bin.skips("libfrontier.so"));
        // A plugin whose name merely has a dash is not a cargo artefact.
        assert!(!bin.skips("libmy-planner.so"));
        let explicit = SearchDir::from(PathBuf::from("target/debug"));
        assert!(!explicit.skips("libnavlab_test_panicking.so"));
        assert!(!explicit.skips("libclap_derive-c093c689f78c1819.so"));
    }
}
