//! `navlab policies`: the goal policies a baseline's `goal_policy` name can refer
//! to, in search order (`runtime::policy_path`), each with its file and the first
//! line of its header; a name found twice says which file wins.

use std::path::{Path, PathBuf};

use anyhow::Result;

use crate::runtime::policy_path::{list as list_policies, search_path};

pub fn list(experiment: Option<&Path>, script_dirs: &[PathBuf]) -> Result<()> {
    let scripts_root = experiment
        .and_then(|e| e.parent())
        .and_then(|p| p.parent())
        .map(Path::to_path_buf);
    let dirs = search_path(script_dirs, experiment, scripts_root.as_deref());
    println!("searched, in order:");
    for d in &dirs {
        let state = if d.path.is_dir() { "" } else { " (absent)" };
        println!("  {:<24} {}{state}", d.source.name(), d.path.display());
    }
    let listed = list_policies(&dirs);
    if listed.is_empty() {
        println!("no goal policies found");
        return Ok(());
    }
    let width = listed.iter().map(|l| l.name.len()).max().unwrap_or(0);
    println!();
    for l in &listed {
        match &l.shadowed_by {
            None => println!("{:<width$}  {}  ({})", l.name, l.summary, l.path.display()),
            Some(by) => println!(
                "{:<width$}  shadowed by {} ({})",
                l.name,
                by.display(),
                l.path.display()
            ),
        }
    }
    Ok(())
}
