//! The simulated object detector: a Mask R-CNN stand-in over the ground-truth
//! instance image.
//!
//! Each visible instance is detected with a probability that rises with its visible
//! pixel area ([`DetectorConfig::detect_probability`]), so small objects are missed
//! from afar; detections may carry a confusable class, and false positives appear at
//! random. The output is a per-pixel class label image (class index + 1, 0 = nothing)
//! and one [`Detection`] per detected instance. All rates live in
//! `scenes/detector.toml`; draws come from a generator seeded by (seed, step), so the
//! same observation always gives the same detections.

use std::collections::BTreeMap;
use std::path::Path;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal, Poisson};
use serde::{Deserialize, Serialize};

use crate::scene::error::{read, SceneError};
use crate::scene::{ClassId, ClassTable};

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DetectorConfig {
    pub reference_width: u32,
    pub reference_height: u32,
    /// Visible pixels (at the reference resolution) where p = p_max / 2.
    pub area_50: f64,
    pub slope: f64,
    pub p_max: f64,
    /// Instances with fewer visible reference pixels are never detected.
    pub min_pixels: f64,
    pub confusion: ConfusionConfig,
    pub false_positives: FalsePositiveConfig,
    pub confidence: ConfidenceConfig,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ConfusionConfig {
    pub rate: f64,
    #[serde(default)]
    pub classes: BTreeMap<String, Vec<String>>,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FalsePositiveConfig {
    pub per_frame: f64,
    pub side_px: [u32; 2],
    pub confidence: [f64; 2],
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ConfidenceConfig {
    pub noise_std: f64,
}

impl DetectorConfig {
    /// p(detect) for an instance with `area` visible pixels at the reference
    /// resolution. `area_50 = 0` makes it a step: `p_max` from `min_pixels` on (the
    /// `perfect` detector, `scenes/detectors/perfect.toml`).
    pub fn detect_probability(&self, area: f64) -> f64 {
        if area < self.min_pixels || area <= 0.0 {
            return 0.0;
        }
        if self.area_50 == 0.0 {
            return self.p_max;
        }
        self.p_max / (1.0 + (self.area_50 / area).powf(self.slope))
    }

    /// Whether an instance with `pixels` visible pixels in a `width × height` frame
    /// is in view: at least `min_pixels` at the reference resolution (and at least
    /// one pixel).
    pub fn in_view(&self, pixels: u32, width: usize, height: usize) -> bool {
        pixels > 0 && pixels as f64 * self.reference_scale(width, height) >= self.min_pixels
    }

    /// Reference pixels per frame pixel.
    pub fn reference_scale(&self, width: usize, height: usize) -> f64 {
        (self.reference_width as f64 * self.reference_height as f64)
            / (width * height).max(1) as f64
    }

    /// This configuration with `overrides` (a TOML table of some of its keys, e.g.
    /// `[false_positives]\nper_frame = 0.0`) laid over it, checked like a file.
    /// `what` names the overrides in errors (e.g. ``baselines[1].detector``). A key
    /// the configuration does not have is an error that lists the keys it has;
    /// `confusion.classes` is replaced as a whole.
    pub fn with_overrides(&self, overrides: &str, what: &str) -> Result<DetectorConfig, String> {
        let over: toml::Table = toml::from_str(overrides)
            .map_err(|e| format!("{what}: {}", e.to_string().trim_end()))?;
        let mut base = toml::Value::try_from(self).map_err(|e| e.to_string())?;
        let toml::Value::Table(t) = &mut base else {
            unreachable!("a struct serialises to a table")
        };
        overlay(t, over, what)?;
        let cfg: DetectorConfig = base
            .try_into()
            .map_err(|e: toml::de::Error| format!("{what}: {}", e.message()))?;
        cfg.check().map_err(|e| format!("{what}: {e}"))?;
        Ok(cfg)
    }

    pub fn load(path: &Path) -> Result<Self, SceneError> {
        let text = read(path)?;
        Self::parse(path, &text)
    }

    pub fn parse(path: &Path, text: &str) -> Result<Self, SceneError> {
        let cfg: DetectorConfig =
            toml::from_str(text).map_err(|e| SceneError::from_toml(path, text, e))?;
        cfg.check()
            .map_err(|what| SceneError::invalid(path, what))?;
        Ok(cfg)
    }

    fn check(&self) -> Result<(), String> {
        let prob = |name: &str, v: f64| {
            if (0.0..=1.0).contains(&v) {
                Ok(())
            } else {
                Err(format!("`{name}` must be in [0, 1], got {v}"))
            }
        };
        prob("p_max", self.p_max)?;
        prob("confusion.rate", self.confusion.rate)?;
        let [c0, c1] = self.false_positives.confidence;
        prob("false_positives.confidence[0]", c0)?;
        prob("false_positives.confidence[1]", c1)?;
        if c0 > c1 {
            return Err("`false_positives.confidence` must be [low, high] with low <= high".into());
        }
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!("`{name}` must be a positive number, got {v}"))
            }
        };
        if !(self.area_50.is_finite() && self.area_50 >= 0.0) {
            return Err(format!(
                "`area_50` must be >= 0 (0: detected with p_max from min_pixels on), got {}",
                self.area_50
            ));
        }
        positive("slope", self.slope)?;
        if self.reference_width == 0 || self.reference_height == 0 {
            return Err("`reference_width` and `reference_height` must be positive".into());
        }
        if !(self.min_pixels.is_finite() && self.min_pixels >= 0.0) {
            return Err(format!(
                "`min_pixels` must be >= 0, got {}",
                self.min_pixels
            ));
        }
        if !(self.false_positives.per_frame.is_finite() && self.false_positives.per_frame >= 0.0) {
            return Err(format!(
                "`false_positives.per_frame` must be >= 0, got {}",
                self.false_positives.per_frame
            ));
        }
        let [s0, s1] = self.false_positives.side_px;
        if s0 == 0 || s0 > s1 {
            return Err(format!(
                "`false_positives.side_px` must be [low, high] with 1 <= low <= high, got [{s0}, {s1}]"
            ));
        }
        if !(self.confidence.noise_std.is_finite() && self.confidence.noise_std >= 0.0) {
            return Err(format!(
                "`confidence.noise_std` must be >= 0, got {}",
                self.confidence.noise_std
            ));
        }
        Ok(())
    }
}

/// Lays `over` onto `base` key by key; every key of `over` must exist in `base`.
fn overlay(base: &mut toml::Table, over: toml::Table, what: &str) -> Result<(), String> {
    for (k, v) in over {
        let path = format!("{what}.{k}");
        let Some(slot) = base.get_mut(&k) else {
            let known: Vec<&str> = base.keys().map(String::as_str).collect();
            return Err(format!(
                "{path}: unknown key `{k}`; expected one of: {}",
                known.join(", ")
            ));
        };
        match (slot, v) {
            // `confusion.classes` maps class names: replaced whole, not merged.
            (toml::Value::Table(b), toml::Value::Table(o)) if k != "classes" => {
                overlay(b, o, &path)?
            }
            // Scripts write `1` for `1.0`.
            (slot @ toml::Value::Float(_), toml::Value::Integer(i)) => {
                *slot = toml::Value::Float(i as f64)
            }
            (slot, v) if slot.same_type(&v) => *slot = v,
            (slot, v) => {
                return Err(format!(
                    "{path}: expected {} {}, got {} {}",
                    article(slot.type_str()),
                    slot.type_str(),
                    article(v.type_str()),
                    v.type_str()
                ))
            }
        }
    }
    Ok(())
}

fn article(word: &str) -> &'static str {
    if word.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    }
}

/// One detection in a frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Detection {
    /// The ground-truth instance (object index + 1), or 0 for a false positive.
    pub instance: u32,
    /// The class the detector reports (may differ from the truth).
    pub class: ClassId,
    pub confidence: f32,
    /// Labelled pixels of this detection in the frame.
    pub pixels: u32,
    /// [u_min, v_min, u_max, v_max], inclusive.
    pub bbox: [u16; 4],
}

/// The detector bound to a class list: class names resolved once.
#[derive(Debug, Clone)]
pub struct Detector {
    pub config: DetectorConfig,
    confusable: Vec<Vec<ClassId>>,
    goal_classes: Vec<ClassId>,
}

/// What the detector saw in one frame.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Detections {
    /// Per-pixel class label (class index + 1, 0 = nothing), row-major.
    pub labels: Vec<u16>,
    pub detections: Vec<Detection>,
    /// Every instance in the frame, detected or not: (instance id, visible pixels),
    /// in instance order. Ground truth for the evaluation; never shown to plugins.
    pub visible: Vec<(u32, u32)>,
}

impl Detector {
    pub fn new(config: DetectorConfig, classes: &ClassTable) -> Result<Self, String> {
        let mut confusable = vec![Vec::new(); classes.len()];
        for (name, others) in &config.confusion.classes {
            let id = classes.id(name).ok_or_else(|| {
                format!(
                    "confusion.classes: unknown class `{name}`; known classes: {}",
                    classes.known_names()
                )
            })?;
            for o in others {
                let oid = classes.id(o).ok_or_else(|| {
                    format!(
                        "confusion.classes.{name}: unknown class `{o}`; known classes: {}",
                        classes.known_names()
                    )
                })?;
                confusable[id.index()].push(oid);
            }
        }
        Ok(Detector {
            config,
            confusable,
            goal_classes: classes.goal_classes().collect(),
        })
    }

    /// Runs the detector over an instance image. `instance_class[k]` is the class of
    /// instance k + 1. `rng_seed` should be derived from (episode seed, step).
    pub fn detect(
        &self,
        width: usize,
        height: usize,
        instance: &[u32],
        instance_class: &[ClassId],
        rng_seed: u64,
        out: &mut Detections,
    ) {
        let cfg = &self.config;
        let mut rng = ChaCha8Rng::seed_from_u64(rng_seed);
        out.labels.clear();
        out.labels.resize(width * height, 0);
        out.detections.clear();
        out.visible.clear();
        let scale = cfg.reference_scale(width, height);

        // Visible pixels and bounding box per instance, in instance order (so the
        // random draws happen in a fixed order). Dense by instance id (ids run
        // 1..=instance_class.len()), and a row's runs of one instance taken at
        // once: counts and boxes do not depend on the order the pixels come in.
        let mut stats: Vec<(u32, [u16; 4])> =
            vec![(0, [u16::MAX, u16::MAX, 0, 0]); instance_class.len() + 1];
        for v in 0..height {
            let row = &instance[v * width..(v + 1) * width];
            let mut u = 0;
            while u < width {
                let id = row[u];
                let start = u;
                while u < width && row[u] == id {
                    u += 1;
                }
                if id == 0 || id as usize > instance_class.len() {
                    continue;
                }
                let e = &mut stats[id as usize];
                e.0 += (u - start) as u32;
                e.1 = [
                    e.1[0].min(start as u16),
                    e.1[1].min(v as u16),
                    e.1[2].max((u - 1) as u16),
                    e.1[3].max(v as u16),
                ];
            }
        }
        let stats = stats
            .iter()
            .enumerate()
            .filter(|(_, s)| s.0 > 0)
            .map(|(id, &s)| (id as u32, s));
        let noise = Normal::new(0.0, cfg.confidence.noise_std.max(1e-12)).expect("std checked");
        // The label each detected instance's pixels get, by instance id (0: none).
        let mut assigned: Vec<u16> = Vec::new();
        out.visible
            .extend(stats.clone().map(|(id, (pixels, _))| (id, pixels)));
        for (id, (pixels, bbox)) in stats {
            let p = cfg.detect_probability(pixels as f64 * scale);
            // Always draw the same number of values per instance so that one
            // instance's outcome does not shift the others' draws.
            let (u_det, u_conf, u_pick): (f64, f64, f64) =
                (rng.random(), rng.random(), rng.random());
            let conf_noise = noise.sample(&mut rng);
            if u_det >= p {
                continue;
            }
            let truth = instance_class[id as usize - 1];
            let options = &self.confusable[truth.index()];
            let class = if !options.is_empty() && u_conf < cfg.confusion.rate {
                options[((u_pick * options.len() as f64) as usize).min(options.len() - 1)]
            } else {
                truth
            };
            if assigned.is_empty() {
                assigned.resize(instance_class.len() + 1, 0);
            }
            assigned[id as usize] = class.label();
            out.detections.push(Detection {
                instance: id,
                class,
                confidence: (0.5 + 0.5 * p + conf_noise).clamp(0.05, 1.0) as f32,
                pixels,
                bbox,
            });
        }
        if !assigned.is_empty() {
            for (l, &id) in out.labels.iter_mut().zip(instance) {
                if let Some(&c) = assigned.get(id as usize) {
                    *l = c;
                }
            }
        }
        self.false_positives(width, height, scale, &mut rng, out);
    }

    fn false_positives(
        &self,
        width: usize,
        height: usize,
        scale: f64,
        rng: &mut ChaCha8Rng,
        out: &mut Detections,
    ) {
        let fp = &self.config.false_positives;
        if fp.per_frame <= 0.0 || self.goal_classes.is_empty() || width == 0 || height == 0 {
            return;
        }
        let n = Poisson::new(fp.per_frame)
            .expect("rate checked")
            .sample(rng) as usize;
        let px_per_ref = (1.0 / scale).sqrt();
        for _ in 0..n {
            let side_ref = rng.random_range(fp.side_px[0]..=fp.side_px[1]) as f64;
            let side = ((side_ref * px_per_ref).round() as usize).clamp(1, width.min(height));
            let u0 = rng.random_range(0..=width - side);
            let v0 = rng.random_range(0..=height - side);
            let class = self.goal_classes[rng.random_range(0..self.goal_classes.len())];
            let confidence = rng.random_range(fp.confidence[0]..=fp.confidence[1]) as f32;
            for v in v0..v0 + side {
                out.labels[v * width + u0..v * width + u0 + side].fill(class.label());
            }
            out.detections.push(Detection {
                instance: 0,
                class,
                confidence,
                pixels: (side * side) as u32,
                bbox: [
                    u0 as u16,
                    v0 as u16,
                    (u0 + side - 1) as u16,
                    (v0 + side - 1) as u16,
                ],
            });
        }
    }
}

/// The generator seed of the detector for one step of one episode.
pub fn step_seed(episode_seed: u64, step: u32) -> u64 {
    // SplitMix64 finaliser over the pair: cheap, and neighbouring steps get unrelated
    // streams.
    let mut z = episode_seed ^ (u64::from(step).wrapping_mul(0x9E37_79B9_7F4A_7C15));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn root() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
    }

    fn setup() -> (ClassTable, Detector) {
        let classes = ClassTable::load(&root().join("scenes/classes.toml")).unwrap();
        let cfg = DetectorConfig::load(&root().join("scenes/detector.toml")).unwrap();
        let det = Detector::new(cfg, &classes).unwrap();
        (classes, det)
    }

    #[test]
    fn probability_rises_with_area() {
        let (_, det) = setup();
        let c = &det.config;
        assert_eq!(c.detect_probability(0.0), 0.0);
        let ps: Vec<f64> = [5.0, 10.0, 20.0, 40.0, 80.0, 400.0]
            .iter()
            .map(|&a| c.detect_probability(a))
            .collect();
        assert!(ps.windows(2).all(|w| w[0] < w[1]), "{ps:?}");
        assert!((c.detect_probability(c.area_50) - c.p_max / 2.0).abs() < 1e-12);
        // A mug at 1 m (~80 px) is found most of the time, at 3 m (~9 px) rarely.
        assert!(c.detect_probability(80.0) > 0.8);
        assert!(c.detect_probability(9.0) < 0.05);
    }

    /// Detection frequency over many seeds matches p(A) for a big and a tiny blob.
    #[test]
    fn detection_rate_matches_probability() {
        let (classes, mut det) = setup();
        det.config.false_positives.per_frame = 0.0;
        let (w, h) = (160, 120);
        let mut inst = vec![0u32; w * h];
        // instance 1: 10x10 = 100 px; instance 2: 3x4 = 12 px
        for v in 10..20 {
            for u in 10..20 {
                inst[v * w + u] = 1;
            }
        }
        for v in 50..54 {
            for u in 50..53 {
                inst[v * w + u] = 2;
            }
        }
        let mug = classes.id("mug").unwrap();
        let cls = vec![mug, mug];
        let mut out = Detections::default();
        let (mut n1, mut n2) = (0, 0);
        let trials = 4000;
        for s in 0..trials {
            det.detect(w, h, &inst, &cls, step_seed(7, s), &mut out);
            n1 += out.detections.iter().filter(|d| d.instance == 1).count();
            n2 += out.detections.iter().filter(|d| d.instance == 2).count();
        }
        let (p1, p2) = (
            det.config.detect_probability(100.0),
            det.config.detect_probability(12.0),
        );
        let tol = |p: f64| 4.0 * (p * (1.0 - p) / trials as f64).sqrt() + 1e-3;
        assert!(
            (n1 as f64 / trials as f64 - p1).abs() < tol(p1),
            "{n1} vs {p1}"
        );
        assert!(
            (n2 as f64 / trials as f64 - p2).abs() < tol(p2),
            "{n2} vs {p2}"
        );
    }

    proptest::proptest! {
        /// The per-instance pixel counts, boxes and labels are the per-pixel
        /// definitions on frames of runs and speckle, ids out of range included:
        /// visible = every id in 1..=n seen with its count, a detection's box its
        /// pixels' extremes, a pixel labelled exactly when its instance is detected.
        #[test]
        fn counts_boxes_and_labels_are_the_per_pixel_definitions(
            runs in proptest::collection::vec((0u32..9, 1usize..30), 1..200),
            seed in 0u64..1000,
        ) {
            let (classes, mut det) = setup();
            det.config.false_positives.per_frame = 0.0;
            let (w, h) = (37usize, 23usize);
            let mut inst = Vec::with_capacity(w * h);
            'fill: loop {
                for &(id, len) in &runs {
                    for _ in 0..len {
                        if inst.len() == w * h {
                            break 'fill;
                        }
                        inst.push(id);
                    }
                }
            }
            let mug = classes.id("mug").unwrap();
            // Ids 7 and 8 are out of range: 6 instances.
            let cls = vec![mug; 6];
            let mut out = Detections::default();
            det.detect(w, h, &inst, &cls, seed, &mut out);
            let mut want: std::collections::BTreeMap<u32, (u32, [u16; 4])> = Default::default();
            for (k, &id) in inst.iter().enumerate() {
                if id == 0 || id > 6 {
                    continue;
                }
                let (u, v) = ((k % w) as u16, (k / w) as u16);
                let e = want.entry(id).or_insert((0, [u, v, u, v]));
                e.0 += 1;
                e.1 = [e.1[0].min(u), e.1[1].min(v), e.1[2].max(u), e.1[3].max(v)];
            }
            let visible: Vec<(u32, u32)> = want.iter().map(|(&id, &(n, _))| (id, n)).collect();
            proptest::prop_assert_eq!(&out.visible, &visible);
            for d in &out.detections {
                proptest::prop_assert_eq!((d.pixels, d.bbox), want[&d.instance]);
            }
            for (k, &id) in inst.iter().enumerate() {
                let detected = out.detections.iter().find(|d| d.instance == id);
                let label = detected.map_or(0, |d| d.class.label());
                proptest::prop_assert_eq!(out.labels[k], label, "pixel {}", k);
            }
        }
    }

    #[test]
    fn labels_cover_detected_instances_and_are_seeded() {
        let (classes, mut det) = setup();
        det.config.false_positives.per_frame = 0.0;
        det.config.confusion.rate = 0.0;
        let (w, h) = (32, 24);
        let mut inst = vec![0u32; w * h];
        inst[..w * 12].fill(1); // half the image: always detected
        let chair = classes.id("chair").unwrap();
        let mut a = Detections::default();
        det.detect(w, h, &inst, &[chair], 1, &mut a);
        assert_eq!(a.detections.len(), 1);
        assert_eq!(a.detections[0].class, chair);
        assert_eq!(a.detections[0].pixels, (w * 12) as u32);
        assert!(a.labels[..w * 12].iter().all(|&l| l == chair.label()));
        assert!(a.labels[w * 12..].iter().all(|&l| l == 0));
        let mut b = Detections::default();
        det.detect(w, h, &inst, &[chair], 1, &mut b);
        assert_eq!(a, b);
    }

    #[test]
    fn confusions_and_false_positives_happen_at_their_rates() {
        let (classes, mut det) = setup();
        det.config.confusion.rate = 0.5;
        det.config.false_positives.per_frame = 1.0;
        let (w, h) = (160, 120);
        let mut inst = vec![0u32; w * h];
        inst[..w * 60].fill(1);
        let mug = classes.id("mug").unwrap();
        let bowl = classes.id("bowl").unwrap();
        let mut out = Detections::default();
        let (mut confused, mut fps) = (0, 0);
        let n = 2000;
        for s in 0..n {
            det.detect(w, h, &inst, &[mug], s, &mut out);
            confused += out
                .detections
                .iter()
                .filter(|d| d.instance == 1 && d.class == bowl)
                .count();
            fps += out.detections.iter().filter(|d| d.instance == 0).count();
        }
        let c = confused as f64 / n as f64;
        let f = fps as f64 / n as f64;
        assert!((c - 0.5 * det.config.p_max).abs() < 0.05, "confusion {c}");
        assert!((f - 1.0).abs() < 0.1, "false positives per frame {f}");
    }

    #[test]
    fn bad_config_names_the_field() {
        let text = std::fs::read_to_string(root().join("scenes/detector.toml")).unwrap();
        let bad = text.replace("p_max = 0.97", "p_max = 1.7");
        let err = DetectorConfig::parse(Path::new("d.toml"), &bad)
            .unwrap_err()
            .to_string();
        assert!(err.contains("p_max") && err.contains("[0, 1]"), "{err}");
        let bad = text.replace("slope = 2.5", "slope = \"steep\"");
        let err = DetectorConfig::parse(Path::new("d.toml"), &bad)
            .unwrap_err()
            .to_string();
        assert!(
            err.starts_with("d.toml:16:9:") && err.contains("slope = \"steep\""),
            "{err}"
        );
        let classes = ClassTable::load(&root().join("scenes/classes.toml")).unwrap();
        let mut cfg = DetectorConfig::parse(Path::new("d.toml"), &text).unwrap();
        cfg.confusion
            .classes
            .insert("cup".into(), vec!["mug".into()]);
        let err = Detector::new(cfg, &classes).unwrap_err();
        assert!(
            err.contains("unknown class `cup`") && err.contains("mug"),
            "{err}"
        );
    }

    #[test]
    fn overrides_lay_keys_over_the_rates_and_name_unknown_ones() {
        let text = std::fs::read_to_string(root().join("scenes/detector.toml")).unwrap();
        let base = DetectorConfig::parse(Path::new("d.toml"), &text).unwrap();
        let cfg = base
            .with_overrides(
                "[false_positives]\nper_frame = 0.0\n[confusion]\nrate = 0.1",
                "b.detector",
            )
            .unwrap();
        assert_eq!(cfg.false_positives.per_frame, 0.0);
        assert_eq!(cfg.false_positives.side_px, base.false_positives.side_px);
        assert_eq!(cfg.confusion.rate, 0.1);
        assert_eq!(cfg.confusion.classes, base.confusion.classes);
        let err = base
            .with_overrides("[false_positives]\nper_frme = 0.0", "b.detector")
            .unwrap_err();
        assert!(
            err.starts_with("b.detector.false_positives.per_frme: unknown key `per_frme`"),
            "{err}"
        );
        assert!(err.contains("per_frame"), "{err}");
        let err = base
            .with_overrides("p_max = 1.5", "b.detector")
            .unwrap_err();
        assert!(
            err.contains("b.detector") && err.contains("p_max") && err.contains("[0, 1]"),
            "{err}"
        );
        let err = base
            .with_overrides("slope = \"steep\"", "b.detector")
            .unwrap_err();
        assert_eq!(err, "b.detector.slope: expected a float, got a string");
    }
}
