//! The shipped cards load with the plugin's own card parser, and their ONNX files
//! are accepted by ONNX Runtime with the names and shapes the cards give.

use std::path::Path;

use contextual_mapper::card::ModelCard;

#[test]
fn the_shipped_cards_pass_the_plugins_checks() {
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../plugins/contextual_mapper/model");
    for name in [
        "contextual.toml",
        "rounds4/contextual.toml",
        "contextual_64.toml",
        "ablations/no_context.toml",
        "ablations/plain_bce.toml",
        "ablations/uniform.toml",
    ] {
        let card = ModelCard::load(&model.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        card.dims().unwrap_or_else(|e| panic!("{name}: {e}"));
        let prior = card.map.prior.as_ref().expect("map.prior");
        assert_eq!(prior.len(), card.map.output_classes.len());
        let session = contextual_mapper::ort_runtime::session(&card.onnx_path, 1)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        card.check_session(&session)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let f = std::fs::metadata(&card.onnx_path).unwrap().len();
        assert!(f < 20 << 20, "{name}: {f} bytes");
    }
}
