//! `navlab dataset`: training data for the contextual mapper (see
//! [`crate::dataset`]).

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};

use crate::dataset::{generate::generate, DatasetConfig, SamplingMode};
use crate::scene::Split;
use crate::world::SceneLibrary;

#[derive(clap::Args, Debug)]
pub struct DatasetArgs {
    /// Houses to draw from: `train` (test houses are never used for training).
    #[arg(long)]
    pub split: String,
    #[arg(long)]
    pub out: PathBuf,
    /// Samples per house.
    #[arg(long)]
    pub samples: Option<usize>,
    #[arg(long)]
    pub seed: Option<u64>,
    #[arg(long, value_enum)]
    pub sampling: Option<SamplingMode>,
    /// A DatasetConfig TOML file (flags override it).
    #[arg(long)]
    pub config: Option<PathBuf>,
}

pub fn dataset(root: &Path, a: &DatasetArgs) -> Result<()> {
    let split = match a.split.as_str() {
        "train" => Split::Train,
        "test" => bail!("test houses are never used for training; use --split train"),
        "other" => Split::Other,
        s => bail!("unknown split `{s}`; use --split train"),
    };
    let mut cfg: DatasetConfig = match &a.config {
        Some(p) => toml::from_str(&std::fs::read_to_string(p)?)?,
        None => DatasetConfig::default(),
    };
    if let Some(n) = a.samples {
        cfg.samples_per_house = n;
    }
    if let Some(s) = a.seed {
        cfg.seed = s;
    }
    if let Some(m) = a.sampling {
        cfg.sampling = m;
    }
    let lib = SceneLibrary::open(root)?;
    let m = generate(&lib, split, &cfg, &a.out)?;
    let n: usize = m.shards.iter().map(|s| s.count).sum();
    println!(
        "{n} samples in {} shards ({} sampling) written to {}",
        m.shards.len(),
        cfg.sampling.name(),
        a.out.display()
    );
    Ok(())
}
