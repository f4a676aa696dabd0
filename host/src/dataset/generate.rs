//! The generator: for every house of the split, a configuration space, a sampler,
//! and `samples_per_house` samples drawn from it, written one shard per
//! `shard_size` samples of a house. No trainer runs here, so no loss reaches the
//! priority buffer: in `priority` mode every configuration counts with the default
//! loss and γ^N spreads the draws over configurations (a trainer calls
//! [`super::sampling::PrioritySampler::update`] between draws).

use std::path::Path;

use anyhow::{bail, Context, Result};

use super::config::DatasetConfig;
use super::context::ContextBuilder;
use super::egocentric::egocentric_map;
use super::sampling::{ConfigSpace, PrioritySampler};
use super::writer::{
    write_manifest, write_shard, Manifest, Sample, Shapes, ShardEntry, ShardHeader,
};
use crate::scene::library::SceneLibrary;
use crate::scene::Split;
use crate::sim::camera::CameraConfig;
use crate::sim::detector::{step_seed, Detector};
use crate::sim::render::Renderer;

pub fn generate(
    lib: &SceneLibrary,
    split: Split,
    cfg: &DatasetConfig,
    out: &Path,
) -> Result<Manifest> {
    cfg.validate().map_err(anyhow::Error::msg)?;
    if split == Split::Test {
        bail!("test houses are never used for training; use --split train");
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let classes: Vec<String> = lib
        .classes
        .ids()
        .map(|c| lib.classes.name(c).to_string())
        .collect();
    let c = classes.len();
    let cam = CameraConfig::default();
    let shapes = Shapes {
        rgb: [3, cam.height, cam.width],
        depth: [cam.height, cam.width],
        context: [c, cfg.crop_size, cfg.crop_size],
        target: [c, cfg.map_size, cfg.map_size],
        context_res: cfg.crop_res,
        target_res: cfg.map_res,
    };
    let detector = Detector::new(lib.detector.clone(), &lib.classes).map_err(anyhow::Error::msg)?;
    let mut shards = Vec::new();
    let names: Vec<String> = lib.names().map(String::from).collect();
    for (hi, name) in names.iter().enumerate() {
        let scene = lib.load(name)?;
        if scene.house.split != split {
            continue;
        }
        let renderer = Renderer::new(&scene.solids, &lib.classes, cam)?;
        let builder = ContextBuilder::new(&scene, &renderer, &detector, &cam, c, cfg.crop_res);
        let space = ConfigSpace::build(&scene, cfg.config_step, cfg.config_turn_deg);
        if space.is_empty() {
            bail!("house {name} has no free configuration");
        }
        let house_seed = step_seed(cfg.seed, hi as u32);
        let mut sampler = PrioritySampler::new(space.len(), cfg.sampling, cfg.gamma, house_seed);
        let mut batch = Vec::new();
        for k in 0..cfg.samples_per_house {
            let idx = sampler.draw().expect("non-empty");
            let pose = space.pose(idx);
            let cs = builder.build(pose, cfg, step_seed(house_seed, k as u32 + 1));
            let f = &cs.frame;
            let mut rgb = vec![0u8; 3 * f.width * f.height];
            for (p, px) in f.rgb.chunks_exact(3).enumerate() {
                for ch in 0..3 {
                    rgb[ch * f.width * f.height + p] = px[ch];
                }
            }
            batch.push(Sample {
                config: idx as u32,
                pose: [pose.x as f32, pose.y as f32, pose.yaw as f32],
                rgb,
                depth: f.depth.clone(),
                context: cs.context,
                target: egocentric_map(&scene, c, &pose, cfg.map_size, cfg.map_res),
            });
            if batch.len() == cfg.shard_size || k + 1 == cfg.samples_per_house {
                let file = format!("shard_{:04}.bin", shards.len());
                let header = ShardHeader {
                    format: 1,
                    classes: classes.clone(),
                    shapes: shapes.clone(),
                    seed: cfg.seed,
                    split: split.name().into(),
                    house: name.clone(),
                    count: batch.len(),
                };
                write_shard(&out.join(&file), &header, &batch)?;
                shards.push(ShardEntry {
                    file,
                    house: name.clone(),
                    count: batch.len(),
                });
                batch.clear();
            }
        }
    }
    if shards.is_empty() {
        bail!(
            "no house of split `{}` in {}",
            split.name(),
            lib.root.display()
        );
    }
    let m = Manifest {
        format: 1,
        classes,
        shapes,
        split: split.name().into(),
        config: cfg.clone(),
        shards,
    };
    write_manifest(out, &m)?;
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::writer::DatasetReader;

    #[test]
    fn a_small_train_dataset_round_trips_and_test_is_refused() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
        let lib = SceneLibrary::open(&root).unwrap();
        let dir = std::env::temp_dir().join(format!("navlab_gen_{}", std::process::id()));
        let cfg = DatasetConfig {
            samples_per_house: 2,
            rollout_frames: 3,
            ..Default::default()
        };
        let e = generate(&lib, Split::Test, &cfg, &dir)
            .unwrap_err()
            .to_string();
        assert!(e.contains("never used for training"), "{e}");
        let m = generate(&lib, Split::Train, &cfg, &dir).unwrap();
        let classes: Vec<String> = lib
            .classes
            .ids()
            .map(|c| lib.classes.name(c).to_string())
            .collect();
        let r = DatasetReader::open(&dir, &classes).unwrap();
        assert_eq!(r.manifest, m);
        assert!(!m.shards.is_empty());
        assert!(
            m.shards.iter().all(|s| !s.house.starts_with("test")),
            "{:?}",
            m.shards
        );
        let (h, s) = r.read_shard(0).unwrap();
        assert_eq!((h.split.as_str(), s.len()), ("train", 2));
        assert!(s[0].target.iter().all(|&v| v <= 1));
        std::fs::remove_dir_all(&dir).ok();
    }
}
