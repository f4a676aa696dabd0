//! Every bad input is an error that says what is wrong: the card against the model,
//! the card against the episode, missing and corrupt ONNX files, a missing ONNX
//! Runtime (discovery as a pure function: ort's environment is process-global), bad
//! card TOML, and parameters against the card.

mod common;

use std::ffi::OsStr;
use std::path::PathBuf;

use common::*;
use contextual_mapper::card::ModelCard;
use contextual_mapper::ort_runtime::{self, find_library, find_library_with};
use contextual_mapper::{ContextualMapper, ContextualParams, Model};
use navlab_plugin_api::{Component, ErrorKind, Mapper, PluginError};

fn new_err(p: ContextualParams) -> PluginError {
    match ContextualMapper::new(p) {
        Ok(_) => panic!("the mapper was built"),
        Err(e) => e,
    }
}

fn open_err(card: &std::path::Path) -> String {
    match Model::open(card, 1) {
        Ok(_) => panic!("{} opened", card.display()),
        Err(e) => e,
    }
}

fn fixture(test: &str) -> (Spec, PathBuf, PathBuf) {
    let spec = Spec::small();
    let dir = scratch(test);
    let card = write_fixture(&dir, &spec, &constant_pattern(&spec, &[0.0, 0.0]));
    (spec, dir, card)
}

#[test]
fn onnx_runtime_is_installed() {
    // Everything else here needs it; say how to get it if not.
    if let Err(e) = ort_runtime::environment() {
        panic!("{e}");
    }
    let p = ort_runtime::library_path().unwrap();
    assert!(p.is_file(), "{}", p.display());
}

#[test]
fn a_good_fixture_loads() {
    let (_, _, card) = fixture("good");
    let m = Model::open(&card, 1).unwrap();
    assert_eq!(m.dims.out_size, 8);
    assert_eq!(m.card.training["seed"].as_integer(), Some(0));
}

#[test]
fn card_shape_differing_from_the_model_names_the_tensor_and_both_shapes() {
    let (spec, dir, card) = fixture("shape");
    // The model takes 32 × 32 contexts; the card says 16 × 16.
    let bytes = model_bytes(&spec, &constant_pattern(&spec, &[0.0, 0.0]), Some(32));
    std::fs::write(dir.join("fixture.onnx"), bytes).unwrap();
    let e = open_err(&card);
    assert!(e.contains("`context`"), "{e}");
    assert!(
        e.contains("[1, 4, 32, 32]") && e.contains("[1, 4, 16, 16]"),
        "{e}"
    );
    assert!(
        e.contains("fixture.onnx") && e.contains("fixture.toml"),
        "{e}"
    );
    // And through the mapper: a construction failure.
    let e = new_err(params(&card));
    assert_eq!(e.kind, ErrorKind::Failed);
    assert!(e.message.contains("`context`"), "{}", e.message);
}

#[test]
fn a_tensor_name_the_model_lacks_is_named() {
    let (spec, dir, _) = fixture("names");
    let text = card_text(&spec, "fixture.onnx", "map").replace("name = \"depth\"", "name = \"d\"");
    let card = dir.join("renamed.toml");
    std::fs::write(&card, text).unwrap();
    let e = open_err(&card);
    assert!(e.contains("\"d\"") && e.contains("inputs"), "{e}");
}

#[test]
fn card_classes_differing_from_the_episode_name_the_first_difference() {
    let (spec, _, card) = fixture("classes");
    let mut m = mapper(params(&card));
    // Classes in another order.
    let mut other = spec.clone();
    other.classes.swap(1, 3);
    let e = m.reset(&episode(&other)).unwrap_err();
    let msg = e.message.as_str();
    assert!(
        msg.contains("map.input_classes") && msg.contains("entry 1"),
        "{msg}"
    );
    assert!(msg.contains("`table`") && msg.contains("`sink`"), "{msg}");
    // An extra goal class in the episode.
    let mut more = spec.clone();
    more.classes.push("bowl");
    more.groups.push(1);
    let e = m.reset(&episode(&more)).unwrap_err();
    let msg = e.message.as_str();
    assert!(
        msg.contains("map.input_classes") && msg.contains("`bowl`"),
        "{msg}"
    );
    // Same classes, a different goal group.
    let mut regrouped = spec.clone();
    regrouped.groups[3] = 1;
    let e = m.reset(&episode(&regrouped)).unwrap_err();
    let msg = e.message.as_str();
    assert!(
        msg.contains("map.output_classes") && msg.contains("`sink`"),
        "{msg}"
    );
    // The right episode still works afterwards.
    m.reset(&episode(&spec)).unwrap();
}

#[test]
fn a_missing_onnx_file_is_named() {
    let (spec, dir, _) = fixture("missing_onnx");
    let card = dir.join("missing.toml");
    std::fs::write(&card, card_text(&spec, "nowhere.onnx", "map")).unwrap();
    let e = ModelCard::load(&card).unwrap_err();
    assert!(
        e.contains("nowhere.onnx") && e.contains("does not exist"),
        "{e}"
    );
    assert!(e.contains("missing.toml"), "{e}");
}

#[test]
fn a_missing_card_says_where_it_looked() {
    let e = new_err(ContextualParams {
        model: "no/such/card.toml".into(),
        ..ContextualParams::default()
    });
    assert_eq!(e.kind, ErrorKind::BadParams);
    assert!(e.message.contains("no/such/card.toml") && e.message.contains("looked in"));
}

#[test]
fn a_corrupt_onnx_file_is_named_with_onnx_runtimes_message() {
    let (_, dir, card) = fixture("corrupt");
    // Deterministic garbage.
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
    let bytes: Vec<u8> = (0..4096)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x as u8
        })
        .collect();
    std::fs::write(dir.join("fixture.onnx"), bytes).unwrap();
    let e = open_err(&card);
    assert!(e.contains("ONNX Runtime cannot load"), "{e}");
    assert!(e.contains("fixture.onnx"), "{e}");
    // ORT's own message follows the file name.
    let after = e.split("fixture.onnx: ").nth(1).unwrap_or("");
    assert!(after.len() > 10, "{e}");
}

#[test]
fn a_missing_onnx_runtime_says_how_to_install_it() {
    // ORT_DYLIB_PATH naming a missing file: that file is named.
    let e = find_library(Some(OsStr::new("/no/such/libonnxruntime.so")), || {
        panic!("python is not asked when ORT_DYLIB_PATH is set")
    })
    .unwrap_err();
    assert!(
        e.contains("ORT_DYLIB_PATH") && e.contains("/no/such/libonnxruntime.so"),
        "{e}"
    );
    assert!(e.contains("pip install onnxruntime==1.32.0"), "{e}");
    // No variable, no Python package.
    let e = find_library(None, || {
        Err("python3 cannot import onnxruntime (ModuleNotFoundError)".into())
    })
    .unwrap_err();
    assert!(e.contains("ModuleNotFoundError"), "{e}");
    assert!(
        e.contains("pip install onnxruntime==1.32.0") && e.contains("ORT_DYLIB_PATH"),
        "{e}"
    );
    // A package folder without the library.
    let dir = scratch("no_capi");
    std::fs::create_dir_all(dir.join("capi")).unwrap();
    std::fs::write(dir.join("capi/libonnxruntime_providers_shared.so"), b"").unwrap();
    let e = find_library(Some(OsStr::new("")), || Ok(dir.clone())).unwrap_err();
    assert!(
        e.contains("capi/libonnxruntime.so*") && e.contains("pip install"),
        "{e}"
    );
    // The wheel's layout is found.
    std::fs::write(dir.join("capi/libonnxruntime.so.1.32.0"), b"").unwrap();
    let p = find_library(None, || Ok(dir.clone())).unwrap();
    assert_eq!(p, dir.join("capi/libonnxruntime.so.1.32.0"));
}

#[test]
fn the_library_recorded_by_setup_comes_before_python_and_after_the_variable() {
    let dir = scratch("recorded");
    let lib = dir.join("libonnxruntime.so.1.32.0");
    std::fs::write(&lib, b"").unwrap();
    let record = dir.join("onnxruntime-path");
    let text = format!("{}\n", lib.display());
    let p = find_library_with(None, Some((&record, &text)), || {
        panic!("python is not asked when setup recorded a library")
    })
    .unwrap();
    assert_eq!(p, lib);
    // The variable still wins.
    let other = dir.join("libonnxruntime.so");
    std::fs::write(&other, b"").unwrap();
    let p = find_library_with(Some(other.as_os_str()), Some((&record, &text)), || {
        panic!("not asked")
    })
    .unwrap();
    assert_eq!(p, other);
    // A record whose library has gone names the record and the fix.
    let gone = "/no/such/venv/libonnxruntime.so.1.32.0";
    let e = find_library_with(None, Some((&record, gone)), || panic!("not asked")).unwrap_err();
    assert!(
        e.contains("onnxruntime-path") && e.contains(gone) && e.contains("scripts/setup.sh"),
        "{e}"
    );
}

/// `.ci/run` sets up ONNX Runtime with `scripts/setup.sh` only: in CI the plugin
/// must find it through the record, not through some system-wide install.
#[test]
fn in_ci_onnx_runtime_comes_from_the_setup_record() {
    if std::env::var("CI").as_deref() != Ok("true") || std::env::var_os("ORT_DYLIB_PATH").is_some()
    {
        return;
    }
    let record = ort_runtime::record_file();
    let text = std::fs::read_to_string(&record).unwrap_or_else(|e| {
        panic!(
            "{}: {e} (did .ci/run run scripts/setup.sh?)",
            record.display()
        )
    });
    assert_eq!(
        ort_runtime::library_path().unwrap(),
        std::path::PathBuf::from(text.trim())
    );
}

#[test]
fn bad_card_toml_names_the_field() {
    let spec = Spec::small();
    let good = card_text(&spec, "fixture.onnx", "map");
    let cases = [
        (
            good.replace("map_res = 0.05", "map_res = \"fine\""),
            "map_res",
        ),
        (good.replace("format = 1", "format = 1\nformt = 1"), "formt"),
        (good.replace("onnx = \"fixture.onnx\"\n", ""), "onnx"),
        (
            good.replace("context_input = \"map\"", "context_input = \"maps\""),
            "context_input",
        ),
        (
            good.replace("shape = [1, 3, 12, 16]", "shap = [1, 3, 12, 16]"),
            "shap",
        ),
        (good.replace("format = 1", "format = 2"), "format"),
        (
            good.replace("map_res = 0.05", "map_res = 0.05\nprior = [0.1]"),
            "`map.prior` has 1 values",
        ),
        (
            good.replace("map_res = 0.05", "map_res = 0.05\nprior = [0.1, 1.5]"),
            "`map.prior` value 1.5",
        ),
        (
            good.replace("shape = [1, 2, 8, 8]", "shape = [1, 3, 8, 8]"),
            "outputs.logits.shape",
        ),
    ];
    for (text, field) in cases {
        let e = ModelCard::parse(&text).unwrap_err();
        assert!(e.contains(field), "{field}: {e}");
    }
    // [training] is free-form.
    let extra = good.replace("[training]\n", "[training]\nanything = [1, \"two\"]\n");
    ModelCard::parse(&extra).unwrap();
    // Through load, the card's file is named too.
    let dir = scratch("bad_toml");
    let card = dir.join("bad.toml");
    std::fs::write(&card, cases_first(&good)).unwrap();
    let e = ModelCard::load(&card).unwrap_err();
    assert!(e.contains("bad.toml") && e.contains("map_res"), "{e}");
}

fn cases_first(good: &str) -> String {
    good.replace("map_res = 0.05", "map_res = \"fine\"")
}

#[test]
fn a_resolution_other_than_the_cards_is_refused() {
    let (_, _, card) = fixture("resolution");
    let mut p = params(&card);
    p.detector.resolution = 0.1;
    let e = new_err(p);
    assert_eq!(e.kind, ErrorKind::BadParams);
    assert!(
        e.message.contains("map_res") && e.message.contains("0.1"),
        "{}",
        e.message
    );
}

#[test]
fn a_camera_other_than_the_cards_is_refused() {
    let (spec, _, card) = fixture("camera");
    let mut m = mapper(params(&card));
    let mut ep = episode(&spec);
    ep.camera.width = 20;
    let e = m.reset(&ep).unwrap_err();
    assert!(
        e.message.contains("20×12") && e.message.contains("16×12"),
        "{}",
        e.message
    );
}

#[test]
fn parameters_out_of_range_are_refused() {
    for (text, what) in [
        ("l_max = 20.0", "l_max"),
        ("prior = -0.5", "prior"),
        ("prior = 1.0", "prior"),
        ("predict_every = 0", "predict_every"),
        ("threads = 0", "threads"),
        ("prior = 0.999", "logit(prior)"),
    ] {
        let e =
            navlab_plugin_api::params::parse_params::<ContextualParams>("contextual_mapper", text)
                .err()
                .unwrap_or_else(|| panic!("{text} accepted"));
        assert!(e.message.contains(what), "{text}: {}", e.message);
    }
}
