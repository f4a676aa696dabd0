//! The CLI commands' work, one module per command group. Each takes the scenes
//! root and its parsed arguments and prints or writes its results.

pub mod dataset;
pub mod episode;
pub mod episodes;
pub mod merge;
pub mod new;
pub mod plugins;
pub mod policies;
pub mod prior;
pub mod render;
pub mod report;
pub mod run;
pub mod scenes;
pub mod slurm;

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};

/// The scenes folder: the flag, else `$NAVLAB_SCENES`, else `./scenes`, else the
/// workspace's `scenes/` (where the binary was built from).
pub fn scenes_root(flag: Option<&Path>) -> Result<PathBuf> {
    let candidates: Vec<PathBuf> = match flag {
        Some(p) => vec![p.to_path_buf()],
        None => std::env::var_os("NAVLAB_SCENES")
            .map(PathBuf::from)
            .into_iter()
            .chain([
                PathBuf::from("scenes"),
                Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes"),
            ])
            .collect(),
    };
    for c in &candidates {
        if c.join("classes.toml").is_file() {
            return Ok(c.clone());
        }
    }
    bail!(
        "no scenes folder found (looked for classes.toml in {}); pass --scenes DIR",
        candidates
            .iter()
            .map(|c| c.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    )
}
