//! The commonsense mapper's fused belief on hand-built frames, worked by hand, and
//! its refusals (a prior whose classes differ from the episode's, a bad file).

use std::path::{Path, PathBuf};

use commonsense_mapper::{CommonsenseMapper, CommonsenseParams};
use navlab_plugin_api::abi_stable::std_types::{RSlice, RString, RVec};
use navlab_plugin_api::{
    CameraInfo, Component, Detection, EpisodeInfo, Mapper, Observation, Pose2,
};

const CLASSES: [&str; 4] = ["chair", "table", "mug", "sink"];
const GROUPS: [u8; 4] = [0, 2, 1, 2];
const W: usize = 16;
const H: usize = 12;

/// mug on table: k = 1 of n = 1 → (1 + ½) / 2 = ¾; mug on sink: 0 of 1 → ¼.
fn prior_text(classes: &[&str]) -> String {
    let list: Vec<String> = classes.iter().map(|c| format!("\"{c}\"")).collect();
    format!(
        r#"format = 1
split = "train"
houses = ["fixture"]
houses_sha256 = "00"
classes = [{}]
alpha = 0.5
beta = 0.5

[[pair]]
goal = "mug"
receptacle = "table"
receptacles = 1
holding = 1
p = 0.75

[[pair]]
goal = "mug"
receptacle = "sink"
receptacles = 1
holding = 0
p = 0.25
"#,
        list.join(", ")
    )
}

fn scratch(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("commonsense-{test}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write_prior(dir: &Path, classes: &[&str]) -> PathBuf {
    let p = dir.join("prior.toml");
    std::fs::write(&p, prior_text(classes)).unwrap();
    p
}

fn params(prior: &Path, p0: f64) -> CommonsenseParams {
    let mut p = CommonsenseParams {
        prior: prior.display().to_string(),
        p0,
        ..CommonsenseParams::default()
    };
    p.detector.map_size = 128;
    p.detector.resolution = 0.05;
    p
}

fn episode() -> EpisodeInfo {
    EpisodeInfo {
        classes: CLASSES.iter().map(|c| RString::from(*c)).collect(),
        class_groups: RVec::from(GROUPS.to_vec()),
        goal_class: 2,
        camera: CameraInfo {
            width: W as u32,
            height: H as u32,
            hfov_deg: 79.0,
            height_m: 0.88,
            min_depth: 0.5,
            max_depth: 5.0,
        },
        forward_step: 0.25,
        turn_deg: 30.0,
        agent_radius: 0.18,
        max_steps: 500,
        seed: 0,
    }
}

/// A frame at 1 m depth everywhere, every pixel labelled `class`, with one
/// confident detection of it.
struct Frame {
    rgb: Vec<u8>,
    depth: Vec<f32>,
    labels: Vec<u16>,
    detections: Vec<Detection>,
}

impl Frame {
    fn of(class: u16) -> Frame {
        Frame {
            rgb: vec![0; 3 * W * H],
            depth: vec![1.0; W * H],
            labels: vec![class + 1; W * H],
            detections: vec![Detection {
                class,
                confidence: 1.0,
                pixels: (W * H) as u32,
                bbox: [0, 0, W as u16 - 1, H as u16 - 1],
            }],
        }
    }

    fn obs(&self, step: u32) -> Observation<'_> {
        Observation {
            width: W as u32,
            height: H as u32,
            rgb: RSlice::from_slice(&self.rgb),
            depth: RSlice::from_slice(&self.depth),
            labels: RSlice::from_slice(&self.labels),
            detections: RSlice::from_slice(&self.detections),
            pose: Pose2 {
                x: 0.0,
                y: 0.0,
                yaw: 0.0,
            },
            goal_class: 2,
            step,
        }
    }
}

fn logit(p: f64) -> f64 {
    (p / (1.0 - p)).ln()
}

fn sigma(l: f64) -> f64 {
    1.0 / (1.0 + (-l).exp())
}

fn channel(m: &CommonsenseMapper, c: u32) -> Vec<f32> {
    m.map().channel(c).to_vec()
}

#[test]
fn beliefs_on_detected_receptacles_worked_by_hand() {
    let dir = scratch("fusion");
    let prior = write_prior(&dir, &CLASSES);
    for p0 in [0.01, 0.2] {
        let mut m = CommonsenseMapper::new(params(&prior, p0)).unwrap();
        m.reset(&episode()).unwrap();
        // Before any frame: p0 everywhere in the mug channel, 0 elsewhere.
        assert!(channel(&m, 2).iter().all(|&v| (v as f64 - p0).abs() < 1e-6));
        assert!(channel(&m, 1).iter().all(|&v| v == 0.0));

        // Frame 1: a table. Its cells: σ(logit p0 + logit ¾ − logit p0) = ¾.
        let table = Frame::of(1);
        m.update(&table.obs(0)).unwrap();
        let t = channel(&m, 1);
        let cells: Vec<usize> = (0..t.len()).filter(|&k| t[k] == 1.0).collect();
        assert!(!cells.is_empty(), "the table was not mapped");
        let want = sigma(logit(p0) + logit(0.75) - logit(p0));
        assert!((want - 0.75).abs() < 1e-12);
        let mug = channel(&m, 2);
        for (k, &v) in mug.iter().enumerate() {
            let expect = if t[k] == 1.0 { want } else { p0 };
            assert!(
                (v as f64 - expect).abs() < 1e-5,
                "cell {k}: {v} vs {expect}"
            );
        }
        // The big goal (chair) has no belief: the detector's 0.
        assert!(channel(&m, 0).iter().all(|&v| v == 0.0));

        // The same table seen again, many times: nothing new.
        for s in 1..20 {
            m.update(&table.obs(s)).unwrap();
        }
        assert_eq!(channel(&m, 2), mug);

        // The same cells now detected as a sink (a confusion): the sink's
        // observation is fused once, on top of the table's:
        // L = logit ¾ + logit ¼ − logit p0 (inside the clamp ±4.6).
        let sink = Frame::of(3);
        m.update(&sink.obs(20)).unwrap();
        m.update(&sink.obs(21)).unwrap();
        let l = logit(0.75) + logit(0.25) - logit(p0);
        assert!(l.abs() < 4.6);
        let both = channel(&m, 2);
        let s = channel(&m, 3);
        for &k in &cells {
            if s[k] == 1.0 {
                assert!(
                    (both[k] as f64 - sigma(l)).abs() < 1e-5,
                    "{} vs {}",
                    both[k],
                    sigma(l)
                );
            }
        }
        assert!(cells.iter().any(|&k| s[k] == 1.0));

        // A mug seen there: exactly 1.0 (the map contract), beliefs below 1.
        let mugs = Frame::of(2);
        m.update(&mugs.obs(22)).unwrap();
        let after = channel(&m, 2);
        let det: Vec<usize> = (0..after.len()).filter(|&k| after[k] == 1.0).collect();
        assert!(!det.is_empty());
        assert!(after.iter().all(|&v| v == 1.0 || v < 0.995));

        // A new episode starts from p0 again.
        m.reset(&episode()).unwrap();
        assert!(channel(&m, 2).iter().all(|&v| (v as f64 - p0).abs() < 1e-6));
    }
}

#[test]
fn a_prior_with_other_classes_is_refused_naming_file_and_class() {
    let dir = scratch("mismatch");
    // A class the episode lacks.
    let prior = write_prior(&dir, &["chair", "table", "mug", "sink", "bowl"]);
    let mut m = CommonsenseMapper::new(params(&prior, 0.01)).unwrap();
    let e = m.reset(&episode()).unwrap_err().to_string();
    assert!(e.contains(&prior.display().to_string()), "{e}");
    assert!(e.contains("`bowl`") && e.contains("classes"), "{e}");
    // The same classes in another order (the channel order differs).
    let prior = write_prior(&dir, &["chair", "mug", "table", "sink"]);
    let mut m = CommonsenseMapper::new(params(&prior, 0.01)).unwrap();
    let e = m.reset(&episode()).unwrap_err().to_string();
    assert!(e.contains(&prior.display().to_string()), "{e}");
    assert!(e.contains("`mug`") && e.contains("`table`"), "{e}");
}

#[test]
fn bad_prior_files_are_refused_naming_the_field() {
    let dir = scratch("bad");
    let p = dir.join("prior.toml");
    std::fs::write(&p, prior_text(&CLASSES).replace("p = 0.25", "p = 1.5")).unwrap();
    let e = match CommonsenseMapper::new(params(&p, 0.01)) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("accepted p = 1.5"),
    };
    assert!(
        e.contains("pair[1].p") && e.contains(&p.display().to_string()),
        "{e}"
    );
    let missing = dir.join("none.toml");
    let e = match CommonsenseMapper::new(params(&missing, 0.01)) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("accepted a missing file"),
    };
    assert!(e.contains("none.toml") && e.contains("not found"), "{e}");
}

#[test]
fn unknown_parameters_are_refused() {
    let e = match navlab_plugin_api::parse_params::<CommonsenseParams>(
        "commonsense_mapper",
        "prior = \"x.toml\"\nmodel = \"y\"\n",
    ) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("accepted `model`"),
    };
    assert!(e.contains("model"), "{e}");
}
