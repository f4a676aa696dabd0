//! An interrupted training run, resumed from its checkpoint, ends with the very
//! weights (and losses) of the uninterrupted run; a checkpoint of other settings
//! is refused; a finished run takes more rounds.

use std::path::{Path, PathBuf};

use contextual_train::loss::LossKind;
use contextual_train::train::{train, TrainConfig};
use navlab::dataset::SamplingMode;

fn config(tmp: &Path, run: &str) -> TrainConfig {
    TrainConfig {
        scenes: Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes"),
        houses: vec!["train_00".into(), "train_01".into()],
        held_out: "train_07".into(),
        held_out_samples: 2,
        cache: tmp.join("cache"),
        pool_per_house: 4,
        data_seed: 1,
        shard_size: 2,
        rounds: 4,
        draws_per_round: 3,
        batch: 2,
        lr: 1e-3,
        loss: LossKind::SizeNormalisedBce,
        beta: 1.0,
        sampling: SamplingMode::Priority,
        gamma: 0.9,
        seed: 3,
        no_context: false,
        rollout_frames: 2,
        run_dir: tmp.join(run),
        init: None,
        restart: false,
        stop_after: None,
    }
}

#[test]
fn a_resumed_run_equals_an_uninterrupted_one_bit_for_bit() {
    let tmp: PathBuf = std::env::temp_dir().join(format!("ctx_resume_{}", std::process::id()));
    std::fs::remove_dir_all(&tmp).ok();

    let whole = train(&config(&tmp, "whole")).unwrap();
    assert!(whole.finished);
    assert_eq!(whole.epochs.len(), 4);
    assert_eq!(whole.rendered, 8, "two pools of four samples");

    // Interrupted after two rounds, then the same command again.
    let mut first = config(&tmp, "split");
    first.stop_after = Some(2);
    let part = train(&first).unwrap();
    assert!(!part.finished);
    assert_eq!(part.rendered, 0, "the cache is shared");
    let rest = train(&config(&tmp, "split")).unwrap();
    assert!(rest.finished);
    assert_eq!(rest.resumed_at, 2);

    let losses = |r: &contextual_train::train::TrainResult| -> Vec<u64> {
        r.epochs.iter().map(|e| e.train_loss.to_bits()).collect()
    };
    assert_eq!(losses(&whole), losses(&rest));
    assert_eq!(whole.sample_steps, rest.sample_steps);
    let (a, b) = (
        whole.net.named_params().unwrap(),
        rest.net.named_params().unwrap(),
    );
    assert_eq!(a.len(), b.len());
    for ((na, _, va), (nb, _, vb)) in a.iter().zip(&b) {
        assert_eq!(na, nb);
        let bits = |v: &Vec<f32>| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert!(bits(va) == bits(vb), "{na} differs after resuming");
    }
    // More rounds than planned: the finished run continues from its last round.
    let mut longer = config(&tmp, "split");
    longer.rounds = 5;
    let more = train(&longer).unwrap();
    assert_eq!((more.resumed_at, more.epochs.len()), (4, 5));
    // And the interruption mattered: the weights moved after round 2.
    let mut again = config(&tmp, "other");
    again.stop_after = Some(2);
    let two = train(&again).unwrap();
    assert!(two.net.named_params().unwrap() != a);

    // A checkpoint of other settings is not resumed.
    let mut changed = config(&tmp, "split");
    changed.lr = 2e-3;
    let e = train(&changed).err().unwrap().to_string();
    assert!(
        e.contains("other settings") && e.contains("--restart"),
        "{e}"
    );
    std::fs::remove_dir_all(&tmp).ok();
}
