//! On-disk format. `DIR/dataset.toml` is the manifest ([`Manifest`]); each shard
//! `DIR/shard_NNNN.bin` is:
//!
//! * the 8 bytes `NAVLABDS`, a u32 LE header length L, L bytes of TOML
//!   ([`ShardHeader`]: class list, shapes, resolutions, seed, split, sample count);
//! * then `count` records, each: u32 configuration index, f32 x, y, yaw (world,
//!   radians), RGB u8 `[3, H, W]` (channel-major), depth f32 `[H, W]` metres,
//!   context u8 `[C, S, S]`, target u8 `[C, M, M]` — all little-endian.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};

const MAGIC: &[u8; 8] = b"NAVLABDS";

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shapes {
    pub rgb: [usize; 3],
    pub depth: [usize; 2],
    pub context: [usize; 3],
    pub target: [usize; 3],
    pub context_res: f64,
    pub target_res: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShardHeader {
    pub format: u32,
    pub classes: Vec<String>,
    pub shapes: Shapes,
    pub seed: u64,
    pub split: String,
    pub house: String,
    pub count: usize,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShardEntry {
    pub file: String,
    pub house: String,
    pub count: usize,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    pub format: u32,
    pub classes: Vec<String>,
    pub shapes: Shapes,
    pub split: String,
    pub config: super::DatasetConfig,
    pub shards: Vec<ShardEntry>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    pub config: u32,
    pub pose: [f32; 3],
    pub rgb: Vec<u8>,
    pub depth: Vec<f32>,
    pub context: Vec<u8>,
    pub target: Vec<u8>,
}

impl Shapes {
    fn sizes(&self) -> [usize; 4] {
        [
            self.rgb.iter().product(),
            self.depth.iter().product(),
            self.context.iter().product(),
            self.target.iter().product(),
        ]
    }
}

pub fn write_shard(path: &Path, header: &ShardHeader, samples: &[Sample]) -> Result<()> {
    if header.count != samples.len() {
        bail!(
            "shard header says {} samples, got {}",
            header.count,
            samples.len()
        );
    }
    let [nr, nd, nc, nt] = header.shapes.sizes();
    let text = toml::to_string(header)?;
    let mut buf = Vec::new();
    buf.extend_from_slice(MAGIC);
    buf.extend_from_slice(&(text.len() as u32).to_le_bytes());
    buf.extend_from_slice(text.as_bytes());
    for s in samples {
        if (s.rgb.len(), s.depth.len(), s.context.len(), s.target.len()) != (nr, nd, nc, nt) {
            bail!("sample {} does not have the header's shapes", s.config);
        }
        buf.extend_from_slice(&s.config.to_le_bytes());
        s.pose
            .iter()
            .for_each(|v| buf.extend_from_slice(&v.to_le_bytes()));
        buf.extend_from_slice(&s.rgb);
        s.depth
            .iter()
            .for_each(|v| buf.extend_from_slice(&v.to_le_bytes()));
        buf.extend_from_slice(&s.context);
        buf.extend_from_slice(&s.target);
    }
    let mut f =
        std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
    f.write_all(&buf)?;
    Ok(())
}

pub fn write_manifest(dir: &Path, m: &Manifest) -> Result<()> {
    let p = dir.join("dataset.toml");
    std::fs::write(&p, toml::to_string(m)?).with_context(|| format!("writing {}", p.display()))
}

/// A dataset folder opened for a given class list.
#[derive(Debug)]
pub struct DatasetReader {
    pub dir: PathBuf,
    pub manifest: Manifest,
}

/// Explains how two class lists differ, naming the classes.
fn class_difference(found: &[String], expected: &[String]) -> Option<String> {
    if found == expected {
        return None;
    }
    let missing: Vec<&str> = expected
        .iter()
        .filter(|c| !found.contains(c))
        .map(|s| s.as_str())
        .collect();
    let extra: Vec<&str> = found
        .iter()
        .filter(|c| !expected.contains(c))
        .map(|s| s.as_str())
        .collect();
    let mut parts = Vec::new();
    if !missing.is_empty() {
        parts.push(format!("missing from the dataset: {}", missing.join(", ")));
    }
    if !extra.is_empty() {
        parts.push(format!(
            "not in the current class list: {}",
            extra.join(", ")
        ));
    }
    if parts.is_empty() {
        let first = found
            .iter()
            .zip(expected)
            .position(|(a, b)| a != b)
            .unwrap_or(0);
        parts.push(format!(
            "same classes in another order (first difference at channel {first}: `{}` in the dataset, `{}` now)",
            found[first], expected[first]
        ));
    }
    Some(parts.join("; "))
}

impl DatasetReader {
    /// Opens `dir`, checking its class list against `classes` (the channel order).
    pub fn open(dir: &Path, classes: &[String]) -> Result<Self> {
        let p = dir.join("dataset.toml");
        let text =
            std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))?;
        let manifest: Manifest =
            toml::from_str(&text).with_context(|| format!("parsing {}", p.display()))?;
        if let Some(d) = class_difference(&manifest.classes, classes) {
            bail!(
                "{} was made from another class list ({d}); regenerate it with `navlab dataset`",
                dir.display()
            );
        }
        if manifest.shapes.context[0] != classes.len() || manifest.shapes.target[0] != classes.len()
        {
            bail!("{}: shapes do not have one channel per class", p.display());
        }
        Ok(DatasetReader {
            dir: dir.to_path_buf(),
            manifest,
        })
    }

    /// Reads one shard, checking its header against the manifest.
    pub fn read_shard(&self, index: usize) -> Result<(ShardHeader, Vec<Sample>)> {
        let e = &self.manifest.shards[index];
        let path = self.dir.join(&e.file);
        let mut bytes = Vec::new();
        std::fs::File::open(&path)
            .and_then(|mut f| f.read_to_end(&mut bytes))
            .with_context(|| format!("reading {}", path.display()))?;
        if bytes.len() < 12 || &bytes[..8] != MAGIC {
            bail!("{} is not a navlab dataset shard", path.display());
        }
        let hl = u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize;
        let text = std::str::from_utf8(bytes.get(12..12 + hl).context("truncated header")?)?;
        let header: ShardHeader = toml::from_str(text)
            .with_context(|| format!("parsing the header of {}", path.display()))?;
        if let Some(d) = class_difference(&header.classes, &self.manifest.classes) {
            bail!(
                "{}: class list differs from the manifest's ({d})",
                path.display()
            );
        }
        if header.shapes != self.manifest.shapes {
            bail!(
                "{}: shapes {:?} differ from the manifest's {:?}",
                path.display(),
                header.shapes,
                self.manifest.shapes
            );
        }
        let [nr, nd, nc, nt] = header.shapes.sizes();
        let rec = 16 + nr + 4 * nd + nc + nt;
        let body = &bytes[12 + hl..];
        if body.len() != rec * header.count {
            bail!(
                "{}: {} bytes of records, expected {} × {rec}",
                path.display(),
                body.len(),
                header.count
            );
        }
        let f32s = |b: &[u8]| -> Vec<f32> {
            b.chunks_exact(4)
                .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
                .collect()
        };
        let samples = body
            .chunks_exact(rec)
            .map(|r| {
                let mut o = 16;
                let mut take = |n: usize| {
                    let s = &r[o..o + n];
                    o += n;
                    s
                };
                let rgb = take(nr).to_vec();
                let depth = f32s(take(4 * nd));
                let context = take(nc).to_vec();
                let target = take(nt).to_vec();
                let p = f32s(&r[4..16]);
                Sample {
                    config: u32::from_le_bytes(r[..4].try_into().unwrap()),
                    pose: [p[0], p[1], p[2]],
                    rgb,
                    depth,
                    context,
                    target,
                }
            })
            .collect();
        Ok((header, samples))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shapes(c: usize) -> Shapes {
        Shapes {
            rgb: [3, 2, 3],
            depth: [2, 3],
            context: [c, 4, 4],
            target: [c, 2, 2],
            context_res: 0.05,
            target_res: 0.05,
        }
    }

    #[test]
    fn round_trip_and_class_list_check() {
        let dir = std::env::temp_dir().join(format!("navlab_ds_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let classes: Vec<String> = ["bed", "mug"].map(String::from).to_vec();
        let s = Sample {
            config: 7,
            pose: [1.0, -2.0, 0.5],
            rgb: (0..18).collect(),
            depth: (0..6).map(|v| v as f32 * 0.5).collect(),
            context: vec![1; 32],
            target: vec![0, 1, 0, 1, 1, 0, 1, 0],
        };
        let header = ShardHeader {
            format: 1,
            classes: classes.clone(),
            shapes: shapes(2),
            seed: 3,
            split: "train".into(),
            house: "h".into(),
            count: 1,
        };
        write_shard(
            &dir.join("shard_0000.bin"),
            &header,
            std::slice::from_ref(&s),
        )
        .unwrap();
        let m = Manifest {
            format: 1,
            classes: classes.clone(),
            shapes: shapes(2),
            split: "train".into(),
            config: Default::default(),
            shards: vec![ShardEntry {
                file: "shard_0000.bin".into(),
                house: "h".into(),
                count: 1,
            }],
        };
        write_manifest(&dir, &m).unwrap();
        let r = DatasetReader::open(&dir, &classes).unwrap();
        let (h, samples) = r.read_shard(0).unwrap();
        assert_eq!(h, header);
        assert_eq!(samples, vec![s]);
        let other: Vec<String> = ["bed", "cup"].map(String::from).to_vec();
        let e = DatasetReader::open(&dir, &other).unwrap_err().to_string();
        assert!(e.contains("cup") && e.contains("mug"), "{e}");
        let swapped: Vec<String> = ["mug", "bed"].map(String::from).to_vec();
        let e = DatasetReader::open(&dir, &swapped).unwrap_err().to_string();
        assert!(e.contains("order") && e.contains("channel 0"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
