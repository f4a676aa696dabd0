//! A tiny training run on real samples: the loss goes down, and the same seed gives
//! the same weights bit for bit.

use std::path::Path;

use contextual_train::data::{Classes, Sample};
use contextual_train::loss::LossKind;
use contextual_train::model::{NamedParam, Net};
use contextual_train::train::Trainer;
use navlab::dataset::{DatasetConfig, HouseStream};
use navlab::world::SceneLibrary;

fn samples(n: usize) -> (Classes, Vec<Sample>) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let lib = SceneLibrary::open(&root).unwrap();
    let classes = Classes::from_table(&lib.classes).unwrap();
    let cfg = DatasetConfig {
        rollout_frames: 2,
        seed: 4,
        ..Default::default()
    };
    let mut s = HouseStream::new(&lib, "train_00", &cfg).unwrap();
    let v = (0..n)
        .map(|_| Sample::from_host(s.draw(), 0, &classes))
        .collect();
    (classes, v)
}

fn run(classes: &Classes, data: &[Sample], seed: u64) -> (Vec<f64>, Vec<NamedParam>) {
    let net = Net::new(classes.c_in(), classes.c_out(), seed).unwrap();
    let mut t = Trainer::new(net, 1e-3, LossKind::SizeNormalisedBce, 1.0, false).unwrap();
    let refs: Vec<&Sample> = data.iter().collect();
    let losses = (0..3).map(|_| t.step(&refs).unwrap().loss).collect();
    (losses, t.net.named_params().unwrap())
}

#[test]
fn a_tiny_run_learns_and_repeats() {
    let (classes, data) = samples(4);
    assert_eq!(classes.c_in(), 26);
    assert_eq!(classes.output[0], "chair");
    assert!(data
        .iter()
        .all(|s| s.target.len() == classes.c_out() * 64 * 64));
    let (l1, w1) = run(&classes, &data, 9);
    println!("losses {l1:?}");
    assert!(l1.iter().all(|l| l.is_finite()));
    assert!(l1[2] < l1[0], "loss did not decrease: {l1:?}");
    let (l2, w2) = run(&classes, &data, 9);
    assert_eq!(l1, l2);
    assert!(w1 == w2, "same seed, different weights");
    let (_, w3) = run(&classes, &data, 10);
    assert!(w1 != w3, "different seeds, same weights");
}
