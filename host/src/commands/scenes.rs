//! `navlab scenes list | show | generate`.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use crate::imaging::{self, TopDown};
use crate::scene::generate::{self, RoomsConfig};
use crate::scene::stats::HouseStats;
use crate::scene::Split;
use crate::world::{LoadedScene, SceneLibrary};

pub fn list(root: &Path, markdown: bool) -> Result<()> {
    let lib = SceneLibrary::open(root)?;
    if markdown {
        let mut stats = Vec::new();
        for name in lib.names().map(str::to_string).collect::<Vec<_>>() {
            let scene = lib.load(&name)?;
            stats.push(HouseStats::of(&scene.house, &lib.classes, &scene.trav));
        }
        print!("{}", HouseStats::markdown_table(&stats, &lib.classes));
        return Ok(());
    }
    println!(
        "{:<12} {:<6} {:>5} {:>5} {:>5} {:>7} {:>9}",
        "name", "split", "rooms", "big", "small", "context", "free m²"
    );
    for name in lib.names().map(str::to_string).collect::<Vec<_>>() {
        let scene = lib.load(&name)?;
        let s = HouseStats::of(&scene.house, &lib.classes, &scene.trav);
        println!(
            "{:<12} {:<6} {:>5} {:>5} {:>5} {:>7} {:>9.1}",
            name,
            scene.house.split.name(),
            s.rooms,
            s.big,
            s.small,
            s.context,
            s.free_area
        );
    }
    Ok(())
}

pub fn show(root: &Path, name: &str, out: &Path, scale: f64) -> Result<()> {
    let lib = SceneLibrary::open(root)?;
    let scene = lib.load(name)?;
    let td = TopDown::draw(
        &scene.house,
        &scene.solids,
        &lib.classes,
        scale.clamp(5.0, 200.0),
    );
    imaging::save_image(out, &td.image)?;
    println!("wrote {}", out.display());
    Ok(())
}

#[derive(clap::Args, Debug)]
pub struct GenerateArgs {
    #[arg(long)]
    pub seed: u64,
    #[arg(long, default_value_t = 1)]
    pub count: usize,
    #[arg(long)]
    pub out: PathBuf,
    /// Split written into the houses: train, test or other.
    #[arg(long, default_value = "other")]
    pub split: String,
    /// House names are PREFIX_00, PREFIX_01, …
    #[arg(long, default_value = "house")]
    pub prefix: String,
    /// The generator settings file. Default: the newest of the scenes folder,
    /// `generator/v2.toml` (`generator/v1.toml` made the checked-in houses).
    #[arg(long, value_name = "FILE")]
    pub settings: Option<PathBuf>,
}

/// The settings file `navlab scenes generate` uses without `--settings`, relative
/// to the scenes folder.
pub const DEFAULT_SETTINGS: &str = "generator/v2.toml";

pub fn generate(root: &Path, a: &GenerateArgs) -> Result<()> {
    let lib = SceneLibrary::open(root)?;
    let settings = a
        .settings
        .clone()
        .unwrap_or_else(|| root.join(DEFAULT_SETTINGS));
    let rooms = RoomsConfig::load(&settings, &lib.classes)?;
    let split = match a.split.as_str() {
        "train" => Split::Train,
        "test" => Split::Test,
        "other" => Split::Other,
        s => anyhow::bail!("--split must be train, test or other, got `{s}`"),
    };
    let started = std::time::Instant::now();
    let houses = generate::generate_houses(
        a.seed,
        a.count,
        split,
        &a.prefix,
        &lib.classes,
        &lib.affinity,
        &rooms,
    )?;
    let elapsed = started.elapsed();
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    let n = houses.len();
    for house in houses {
        let path = a.out.join(format!("{}.toml", house.name));
        // Load what was written, as any user of the file would: the check that the
        // file format round-trips and validates.
        std::fs::write(&path, generate::house_file_text(&house))
            .with_context(|| format!("cannot write {}", path.display()))?;
        let scene = LoadedScene::load(&path, &lib.classes)?;
        let s = HouseStats::of(&scene.house, &lib.classes, &scene.trav);
        println!(
            "wrote {} (seed {}): {} rooms, {:.1} m², {:.1} m² free, {} big / {} small / {} context objects",
            path.display(),
            scene.house.seed.unwrap_or(a.seed),
            s.rooms,
            s.total_area,
            s.free_area,
            s.big,
            s.small,
            s.context
        );
    }
    println!(
        "{n} houses from {} in {:.1} s",
        settings.display(),
        elapsed.as_secs_f64()
    );
    Ok(())
}
