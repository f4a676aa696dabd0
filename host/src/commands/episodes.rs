//! `navlab episodes generate | show`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::Result;

use crate::episodes::{self, EpisodeSet};
use crate::scene::Group;
use crate::world::{LoadedScene, SceneLibrary};

#[derive(clap::Args, Debug)]
pub struct GenerateArgs {
    /// The split whose houses the episodes are drawn in (train or test).
    #[arg(long)]
    pub split: String,
    /// Episodes per goal group (big, small) per house.
    #[arg(long)]
    pub per_group: usize,
    #[arg(long)]
    pub seed: u64,
    /// Output file; default scenes/episodes/SPLIT.toml.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn generate(root: &Path, a: &GenerateArgs) -> Result<()> {
    let lib = SceneLibrary::open(root)?;
    let mut scenes: Vec<(String, LoadedScene)> = Vec::new();
    for name in lib.names() {
        let scene = lib.load(name)?;
        if scene.house.split.name() == a.split {
            scenes.push((name.to_string(), scene));
        }
    }
    anyhow::ensure!(!scenes.is_empty(), "no house has split `{}`", a.split);
    let refs: Vec<(&str, &LoadedScene)> = scenes.iter().map(|(n, s)| (n.as_str(), s)).collect();
    let set = EpisodeSet {
        name: a.split.clone(),
        seed: a.seed,
        episodes: episodes::generate(&lib, &refs, a.per_group, a.seed),
    };
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| root.join("episodes").join(format!("{}.toml", a.split)));
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir)?;
    }
    set.save(&out)?;
    println!(
        "wrote {}: {} episodes ({} big, {} small)",
        out.display(),
        set.episodes.len(),
        set.count(Group::Big),
        set.count(Group::Small)
    );
    Ok(())
}

pub fn show(root: &Path, set: &str) -> Result<()> {
    let lib = SceneLibrary::open(root)?;
    let path = root.join("episodes").join(format!("{set}.toml"));
    let set = EpisodeSet::load(&path, &lib)?;
    let mut table: BTreeMap<(&str, &str), (usize, f64)> = BTreeMap::new();
    for e in &set.episodes {
        let t = table.entry((e.scene.as_str(), e.group.name())).or_default();
        t.0 += 1;
        t.1 += e.geodesic;
    }
    println!(
        "{:<12} {:<6} {:>8} {:>14}",
        "house", "group", "episodes", "mean geodesic"
    );
    for ((scene, group), (n, sum)) in table {
        println!("{scene:<12} {group:<6} {n:>8} {:>12.2} m", sum / n as f64);
    }
    println!(
        "total: {} episodes ({} big, {} small)",
        set.episodes.len(),
        set.count(Group::Big),
        set.count(Group::Small)
    );
    Ok(())
}
