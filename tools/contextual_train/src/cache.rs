//! The sample cache: every house's samples rendered once, in parallel, into
//! compressed shards on disk, and read back by every training run that asks for
//! the same data (the model, its ablations, a resumed run).
//!
//! ```text
//! CACHE/<house>-seed<S>/pool.toml        what the samples are (checked on every use)
//! CACHE/<house>-seed<S>/shard_NNNN.bin   samples [N·size, (N+1)·size) of the pool
//! ```
//!
//! Sample `k` of a pool is draw `k` of the house's [`HouseStream`] with the pool's
//! dataset settings (uniform draws over the configuration space, rollout and
//! detector seed from the stream): a pool of 2,000 samples is a prefix of a pool of
//! 3,000, so asking for more renders only the missing shards, and an interrupted
//! rendering resumes at the first missing shard. A shard is written to a temporary
//! name and renamed when complete, so a shard file is never half written.
//!
//! A shard: the 8 bytes `NVLPOOL1`, a u32 LE sample count, then per sample a u32 LE
//! length and that many bytes of a deflate stream of: u32 configuration, u64 seed,
//! RGB u8 `[3,H,W]`, depth f32 LE `[H,W]`, the context bits (u64 LE words,
//! [`Bits`]), the goal-channel target bits (u64 LE words).

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use flate2::read::DeflateDecoder;
use flate2::write::DeflateEncoder;
use flate2::Compression;
use navlab::dataset::{DatasetConfig, HouseStream, SamplingMode};
use navlab::world::SceneLibrary;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::data::{Bits, Classes, Sample};
use crate::model::{CTX, OUT, RGB_H, RGB_W};

const MAGIC: &[u8; 8] = b"NVLPOOL1";

/// `pool.toml`: what a pool's samples are. Every field must match for a run to
/// use the pool.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoolInfo {
    pub format: u32,
    pub house: String,
    /// SHA-256 of the house file: an edited house is a different pool.
    pub house_sha256: String,
    pub shard_size: usize,
    pub input_classes: Vec<String>,
    pub output_classes: Vec<String>,
    pub dataset: DatasetConfig,
}

/// One house's pool in a cache folder.
#[derive(Debug, Clone)]
pub struct Pool {
    pub dir: PathBuf,
    pub info: PoolInfo,
}

/// The dataset settings of a pool with data seed `seed`.
pub fn pool_config(seed: u64, rollout_frames: usize) -> DatasetConfig {
    DatasetConfig {
        seed,
        sampling: SamplingMode::Uniform,
        rollout_frames,
        ..Default::default()
    }
}

impl Pool {
    /// The pool of `house` under `cache` with settings `dataset` (its seed names the
    /// folder). Creates `pool.toml` if the folder is new; refuses a folder whose
    /// `pool.toml` differs, naming the field.
    pub fn open(
        cache: &Path,
        lib: &SceneLibrary,
        house: &str,
        classes: &Classes,
        dataset: &DatasetConfig,
        shard_size: usize,
    ) -> Result<Self> {
        if shard_size == 0 {
            bail!("the shard size must be at least 1");
        }
        let path = lib.path_of(house)?;
        let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
        let info = PoolInfo {
            format: 1,
            house: house.to_string(),
            house_sha256: navlab::runtime::identity::sha256_hex(&bytes),
            shard_size,
            input_classes: classes.input.clone(),
            output_classes: classes.output.clone(),
            dataset: dataset.clone(),
        };
        let dir = cache.join(format!("{house}-seed{}", dataset.seed));
        let toml_path = dir.join("pool.toml");
        if toml_path.exists() {
            let text = std::fs::read_to_string(&toml_path)
                .with_context(|| format!("reading {}", toml_path.display()))?;
            let found: PoolInfo = toml::from_str(&text)
                .with_context(|| format!("{}: not a pool description", toml_path.display()))?;
            if found != info {
                bail!(
                    "{}: this cache was rendered with other settings ({}); use another --cache folder or delete this one",
                    toml_path.display(),
                    difference(&found, &info)
                );
            }
        } else {
            std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
            std::fs::write(&toml_path, toml::to_string(&info)?)
                .with_context(|| format!("writing {}", toml_path.display()))?;
        }
        Ok(Pool { dir, info })
    }

    fn shard_path(&self, k: usize) -> PathBuf {
        self.dir.join(format!("shard_{k:04}.bin"))
    }

    fn shards_for(&self, n: usize) -> usize {
        n.div_ceil(self.info.shard_size)
    }

    /// Renders the shards the first `n` samples need and are missing (in parallel
    /// over samples). Returns how many samples were rendered.
    pub fn render(&self, lib: &SceneLibrary, classes: &Classes, n: usize) -> Result<usize> {
        let size = self.info.shard_size;
        let missing: Vec<usize> = (0..self.shards_for(n))
            .filter(|&k| shard_count(&self.shard_path(k)).ok() != Some(size))
            .collect();
        if missing.is_empty() {
            return Ok(0);
        }
        let mut stream = HouseStream::new(lib, &self.info.house, &self.info.dataset)?;
        let mut rendered = 0;
        let mut next = 0;
        for k in missing {
            // Draws are a stream: skip the ones of the shards already on disk.
            while next < k * size {
                stream.next_draw();
                next += 1;
            }
            let draws: Vec<(usize, u64)> = (0..size).map(|_| stream.next_draw()).collect();
            next += size;
            let records: Vec<Vec<u8>> = draws
                .par_iter()
                .map(|&(idx, seed)| {
                    let s = Sample::from_host(stream.sample_at(idx, seed), 0, classes);
                    encode(&s, seed)
                })
                .collect::<Result<_>>()?;
            write_shard(&self.shard_path(k), &records)?;
            rendered += size;
        }
        Ok(rendered)
    }

    /// The first `n` samples (rendered before: see [`Pool::render`]); `house` is
    /// stored in each sample.
    pub fn load(&self, n: usize, house: usize, classes: &Classes) -> Result<Vec<Sample>> {
        let mut out = Vec::with_capacity(n);
        for k in 0..self.shards_for(n) {
            let path = self.shard_path(k);
            let records = read_shard(&path)?;
            let want = (n - out.len()).min(records.len());
            let decoded: Vec<Sample> = records[..want]
                .par_iter()
                .enumerate()
                .map(|(i, r)| {
                    decode(r, house, classes)
                        .with_context(|| format!("{}: sample {i}", path.display()))
                })
                .collect::<Result<_>>()?;
            out.extend(decoded);
        }
        if out.len() < n {
            bail!(
                "{}: {} samples cached, {n} asked for",
                self.dir.display(),
                out.len()
            );
        }
        Ok(out)
    }
}

/// The first differing field of two pool descriptions, for the error message.
fn difference(found: &PoolInfo, want: &PoolInfo) -> String {
    let f = |a: &dyn std::fmt::Debug, b: &dyn std::fmt::Debug| {
        format!("{a:?} in the cache, {b:?} asked for")
    };
    if found.format != want.format {
        return format!("format: {}", f(&found.format, &want.format));
    }
    if found.house_sha256 != want.house_sha256 {
        return "house_sha256: the house file changed since the cache was rendered".into();
    }
    if found.shard_size != want.shard_size {
        return format!("shard_size: {}", f(&found.shard_size, &want.shard_size));
    }
    if found.input_classes != want.input_classes || found.output_classes != want.output_classes {
        return "the class lists differ".into();
    }
    let (a, b) = (
        toml::Value::try_from(&found.dataset).ok(),
        toml::Value::try_from(&want.dataset).ok(),
    );
    if let (Some(toml::Value::Table(a)), Some(toml::Value::Table(b))) = (a, b) {
        for (k, v) in &b {
            if a.get(k) != Some(v) {
                return format!("dataset.{k}: {}", f(&a.get(k), &Some(v)));
            }
        }
    }
    "the house name".into()
}

fn encode(s: &Sample, seed: u64) -> Result<Vec<u8>> {
    let mut raw = Vec::with_capacity(16 + s.rgb.len() + 4 * s.depth.len());
    raw.extend_from_slice(&s.config.to_le_bytes());
    raw.extend_from_slice(&seed.to_le_bytes());
    raw.extend_from_slice(&s.rgb);
    s.depth
        .iter()
        .for_each(|v| raw.extend_from_slice(&v.to_le_bytes()));
    for bits in [&s.context, &Bits::pack(&s.target)] {
        bits.words
            .iter()
            .for_each(|w| raw.extend_from_slice(&w.to_le_bytes()));
    }
    let mut e = DeflateEncoder::new(Vec::new(), Compression::fast());
    e.write_all(&raw)?;
    Ok(e.finish()?)
}

fn decode(bytes: &[u8], house: usize, classes: &Classes) -> Result<Sample> {
    let (px, ctx, tgt) = (
        RGB_H * RGB_W,
        classes.c_in() * CTX * CTX,
        classes.c_out() * OUT * OUT,
    );
    let want = 12 + 3 * px + 4 * px + 8 * ctx.div_ceil(64) + 8 * tgt.div_ceil(64);
    let mut raw = Vec::with_capacity(want);
    DeflateDecoder::new(bytes)
        .read_to_end(&mut raw)
        .context("a corrupt compressed sample")?;
    if raw.len() != want {
        bail!("{} bytes, expected {want}", raw.len());
    }
    let mut at = 0;
    let mut take = |n: usize| {
        let s = &raw[at..at + n];
        at += n;
        s
    };
    let config = u32::from_le_bytes(take(4).try_into().unwrap());
    let _seed = u64::from_le_bytes(take(8).try_into().unwrap());
    let rgb = take(3 * px).to_vec();
    let depth = take(4 * px)
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
        .collect();
    let mut words = |len: usize| Bits {
        len,
        words: take(8 * len.div_ceil(64))
            .chunks_exact(8)
            .map(|b| u64::from_le_bytes(b.try_into().unwrap()))
            .collect(),
    };
    let context = words(ctx);
    let target = words(tgt).unpack();
    Ok(Sample {
        house,
        config,
        rgb,
        depth,
        context,
        target,
    })
}

fn write_shard(path: &Path, records: &[Vec<u8>]) -> Result<()> {
    let tmp = path.with_extension("bin.tmp");
    let mut f = std::io::BufWriter::new(
        std::fs::File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?,
    );
    f.write_all(MAGIC)?;
    f.write_all(&(records.len() as u32).to_le_bytes())?;
    for r in records {
        f.write_all(&(r.len() as u32).to_le_bytes())?;
        f.write_all(r)?;
    }
    f.into_inner()
        .map_err(|e| e.into_error())?
        .sync_all()
        .with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path)
        .with_context(|| format!("renaming {} to {}", tmp.display(), path.display()))
}

/// The sample count in a shard's header (cheap: the header only).
fn shard_count(path: &Path) -> Result<usize> {
    let mut f = std::fs::File::open(path)?;
    let mut head = [0u8; 12];
    f.read_exact(&mut head)?;
    if &head[..8] != MAGIC {
        bail!("{}: not a pool shard", path.display());
    }
    Ok(u32::from_le_bytes(head[8..].try_into().unwrap()) as usize)
}

/// A shard's compressed records. A truncated or foreign file is an error that names
/// it (delete it and the next run renders it again).
fn read_shard(path: &Path) -> Result<Vec<Vec<u8>>> {
    let bytes = std::fs::read(path).with_context(|| {
        format!(
            "reading {} (render the cache first: it is made by the training command)",
            path.display()
        )
    })?;
    let bad = |what: String| {
        anyhow::anyhow!(
            "{}: {what}; delete the file and the next run renders it again",
            path.display()
        )
    };
    if bytes.len() < 12 || &bytes[..8] != MAGIC {
        return Err(bad("not a pool shard (no NVLPOOL1 header)".into()));
    }
    let count = u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize;
    let mut at = 12;
    let mut out = Vec::with_capacity(count);
    for i in 0..count {
        let len = bytes
            .get(at..at + 4)
            .map(|b| u32::from_le_bytes(b.try_into().unwrap()) as usize)
            .ok_or_else(|| bad(format!("truncated at sample {i} of {count}")))?;
        let rec = bytes
            .get(at + 4..at + 4 + len)
            .ok_or_else(|| bad(format!("truncated in sample {i} of {count}")))?;
        out.push(rec.to_vec());
        at += 4 + len;
    }
    if at != bytes.len() {
        return Err(bad(format!(
            "{} bytes after the last sample",
            bytes.len() - at
        )));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lib() -> SceneLibrary {
        SceneLibrary::open(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes")).unwrap()
    }

    #[test]
    fn a_pool_renders_once_reads_back_the_stream_and_grows_by_its_missing_shards() {
        let lib = lib();
        let classes = Classes::from_table(&lib.classes).unwrap();
        let dir = std::env::temp_dir().join(format!("ctx_cache_{}", std::process::id()));
        std::fs::remove_dir_all(&dir).ok();
        let cfg = pool_config(3, 2);
        let pool = Pool::open(&dir, &lib, "train_01", &classes, &cfg, 2).unwrap();
        assert_eq!(pool.render(&lib, &classes, 3).unwrap(), 4);
        assert_eq!(pool.render(&lib, &classes, 3).unwrap(), 0, "cached");
        let got = pool.load(3, 5, &classes).unwrap();
        // The same samples as drawing the stream one by one.
        let mut stream = HouseStream::new(&lib, "train_01", &cfg).unwrap();
        for s in &got {
            let want = Sample::from_host(stream.draw(), 5, &classes);
            assert_eq!(
                (s.config, &s.rgb, &s.depth, &s.context, &s.target, s.house),
                (
                    want.config,
                    &want.rgb,
                    &want.depth,
                    &want.context,
                    &want.target,
                    5
                )
            );
        }
        // Growing renders only the third shard; a deleted shard is rendered again.
        assert_eq!(pool.render(&lib, &classes, 6).unwrap(), 2);
        std::fs::remove_file(pool.shard_path(0)).unwrap();
        assert_eq!(pool.render(&lib, &classes, 6).unwrap(), 2);
        assert_eq!(pool.load(6, 0, &classes).unwrap()[..3].len(), 3);
        // Other settings in the same folder are refused, naming the field.
        let other = pool_config(3, 4);
        let e = Pool::open(&dir, &lib, "train_01", &classes, &other, 2)
            .unwrap_err()
            .to_string();
        assert!(e.contains("dataset.rollout_frames"), "{e}");
        // A truncated shard is named.
        let p = pool.shard_path(1);
        let b = std::fs::read(&p).unwrap();
        std::fs::write(&p, &b[..b.len() - 10]).unwrap();
        let e = format!("{:#}", pool.load(4, 0, &classes).unwrap_err());
        assert!(
            e.contains("shard_0001.bin") && e.contains("truncated"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
