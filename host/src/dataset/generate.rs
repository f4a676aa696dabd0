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
use crate::scene::Split;
use crate::sim::camera::CameraConfig;
use crate::sim::detector::{step_seed, Detector};
use crate::sim::render::Renderer;
use crate::world::{LoadedScene, SceneLibrary};

/// One house's sample stream: its configuration space, its sampler and the
/// rendering machinery, so that a trainer can draw samples one at a time and feed
/// losses back between draws ([`HouseStream::sampler`]`.update(config, loss)`).
///
/// Sample `k` (counting from 0) of a stream is, exactly as `navlab dataset` writes
/// it: configuration `sampler.draw()`, rollout and detector seed
/// `step_seed(house_seed, k + 1)`, with `house_seed = step_seed(cfg.seed,
/// house_index)` and `house_index` the house's position in [`SceneLibrary::names`].
pub struct HouseStream {
    pub name: String,
    pub scene: LoadedScene,
    pub space: ConfigSpace,
    pub sampler: PrioritySampler,
    renderer: Renderer,
    detector: Detector,
    cam: CameraConfig,
    cfg: DatasetConfig,
    channels: usize,
    house_seed: u64,
    drawn: u32,
}

impl HouseStream {
    /// The stream of house `name`; `cfg.sampling`, `cfg.gamma` and `cfg.seed` set
    /// its sampler. Refuses test houses: they are never used for training.
    pub fn new(lib: &SceneLibrary, name: &str, cfg: &DatasetConfig) -> Result<Self> {
        cfg.validate().map_err(anyhow::Error::msg)?;
        let house_index = lib
            .names()
            .position(|n| n == name)
            .with_context(|| format!("no house named `{name}`"))?;
        let scene = lib.load(name)?;
        if scene.house.split == Split::Test {
            bail!("house {name} is a test house; test houses are never used for training");
        }
        let cam = CameraConfig::default();
        let renderer = Renderer::new(&scene.solids, &lib.classes, cam)?;
        let detector =
            Detector::new(lib.detector.clone(), &lib.classes).map_err(anyhow::Error::msg)?;
        let space = ConfigSpace::build(&scene, cfg.config_step, cfg.config_turn_deg);
        if space.is_empty() {
            bail!("house {name} has no free configuration");
        }
        let house_seed = step_seed(cfg.seed, house_index as u32);
        let sampler = PrioritySampler::new(space.len(), cfg.sampling, cfg.gamma, house_seed);
        Ok(HouseStream {
            name: name.to_string(),
            scene,
            space,
            sampler,
            renderer,
            detector,
            cam,
            cfg: cfg.clone(),
            channels: lib.classes.len(),
            house_seed,
            drawn: 0,
        })
    }

    /// Samples drawn so far.
    pub fn drawn(&self) -> u32 {
        self.drawn
    }

    /// Draws the next configuration from the sampler and renders its sample.
    pub fn draw(&mut self) -> Sample {
        let (idx, seed) = self.next_draw();
        self.sample_at(idx, seed)
    }

    /// What [`HouseStream::draw`] would render next — the configuration and the
    /// rollout/detector seed — without rendering it, so that many draws can be
    /// rendered in parallel with [`HouseStream::sample_at`].
    pub fn next_draw(&mut self) -> (usize, u64) {
        let idx = self.sampler.draw().expect("non-empty configuration space");
        self.drawn += 1;
        (idx, step_seed(self.house_seed, self.drawn))
    }

    /// The sample of configuration `index` with rollout/detector seed `seed`
    /// (does not touch the sampler).
    pub fn sample_at(&self, index: usize, seed: u64) -> Sample {
        let builder = ContextBuilder::new(
            &self.scene,
            &self.renderer,
            &self.detector,
            &self.cam,
            self.channels,
            self.cfg.crop_res,
        );
        let pose = self.space.pose(index);
        let cs = builder.build(pose, &self.cfg, seed);
        let f = &cs.frame;
        let mut rgb = vec![0u8; 3 * f.width * f.height];
        for (p, px) in f.rgb.chunks_exact(3).enumerate() {
            for ch in 0..3 {
                rgb[ch * f.width * f.height + p] = px[ch];
            }
        }
        Sample {
            config: index as u32,
            pose: [pose.x as f32, pose.y as f32, pose.yaw as f32],
            rgb,
            depth: f.depth.clone(),
            context: cs.context,
            target: egocentric_map(
                &self.scene,
                self.channels,
                &pose,
                self.cfg.map_size,
                self.cfg.map_res,
            ),
        }
    }
}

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
    let mut shards = Vec::new();
    let names: Vec<String> = lib.names().map(String::from).collect();
    for name in &names {
        let split_of = crate::scene::House::load(lib.path_of(name)?, &lib.classes)?.split;
        if split_of != split {
            continue;
        }
        let mut stream = HouseStream::new(lib, name, cfg)?;
        let mut batch = Vec::new();
        for k in 0..cfg.samples_per_house {
            batch.push(stream.draw());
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
        // The stream gives exactly what the generator wrote.
        let mut stream = HouseStream::new(&lib, &h.house, &cfg).unwrap();
        assert_eq!(stream.draw(), s[0]);
        assert_eq!(stream.drawn(), 1);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_stream_refuses_test_houses_and_feeds_losses_back() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
        let lib = SceneLibrary::open(&root).unwrap();
        let cfg = DatasetConfig {
            rollout_frames: 2,
            ..Default::default()
        };
        let test_house = lib.names().find(|n| n.starts_with("test")).unwrap();
        let e = HouseStream::new(&lib, test_house, &cfg).err().unwrap();
        assert!(e.to_string().contains("never used for training"), "{e}");
        let mut s = HouseStream::new(&lib, "train_00", &cfg).unwrap();
        let a = s.draw();
        assert_eq!(a.context.len(), lib.classes.len() * 128 * 128);
        // A huge loss on one configuration makes the priority sampler pick it next.
        let n = s.sampler.len();
        for i in 0..n {
            s.sampler.update(i, 1e-9);
        }
        s.sampler.update(7, 1e9);
        assert_eq!(s.draw().config, 7);
    }
}
