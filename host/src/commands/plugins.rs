//! `navlab plugins` and `navlab plugins check PATH`: what the host can load, and
//! the conformance check for plugin authors (the check itself is library code,
//! [`crate::conformance`]).
//!
//! * [`list`] — the search folders, then [`listing`]: every component found in the plugin folders (name,
//!   role, version, library, description), then the components hidden by an
//!   earlier library of the same role and name, then every library that failed to
//!   load with its reason. A broken library never hides the others.
//! * [`show`] — one component's parameters: type, default, doc.
//! * [`check_command`] — runs [`crate::conformance::check`] and prints its report.

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};

use crate::conformance::{self, CheckOptions};
use crate::plugins::registry::{search_dirs, DirSource, Registry};
use crate::plugins::{component_card, listing};

// ---------------------------------------------------------------------------------
// navlab plugins

/// `navlab plugins`: prints [`listing`] of the default search folders plus `extra`.
pub fn list(extra: &[PathBuf]) -> Result<()> {
    let dirs = search_dirs(extra);
    let reg = Registry::discover(&dirs);
    println!("Plugin folders, in search order:");
    for d in &dirs {
        let source = match d.source {
            DirSource::Flag => "--plugin-dir",
            DirSource::EnvVar => "NAVLAB_PLUGIN_PATH",
            DirSource::BinaryFolder => "the binary's folder; libnavlab_test_* skipped",
        };
        let missing = if d.path.is_dir() { "" } else { ", missing" };
        println!("  {} ({source}{missing})", d.path.display());
    }
    println!();
    print!("{}", listing(&reg));
    Ok(())
}

// ---------------------------------------------------------------------------------
// navlab plugins show

/// `navlab plugins show NAME`: the component's parameters with their types,
/// defaults and docs (every role that has a component of that name).
pub fn show(extra: &[PathBuf], name: &str) -> Result<()> {
    let reg = Registry::discover(&search_dirs(extra));
    match component_card(&reg, name) {
        Some(card) => {
            print!("{card}");
            Ok(())
        }
        None => {
            let mut known: Vec<&str> = reg
                .components
                .values()
                .map(|e| e.info.name.as_str())
                .collect();
            known.sort();
            known.dedup();
            bail!(
                "no component named `{name}` in the plugin folders; known: {}{}",
                if known.is_empty() {
                    "none".to_string()
                } else {
                    known.join(", ")
                },
                if reg.failures.is_empty() {
                    String::new()
                } else {
                    format!(
                        " ({} libraries failed to load: `navlab plugins` says why)",
                        reg.failures.len()
                    )
                }
            )
        }
    }
}

// ---------------------------------------------------------------------------------
// navlab plugins check

/// `navlab plugins check PATH`: prints the report; an error (non-zero exit) when
/// anything failed.
pub fn check_command(scenes_root: &Path, path: &Path, opts: &CheckOptions) -> Result<()> {
    let report = conformance::check(scenes_root, path, opts)?;
    print!("{report}");
    if !report.passed() {
        bail!(
            "{} does not pass the conformance check",
            report.path.display()
        );
    }
    Ok(())
}
