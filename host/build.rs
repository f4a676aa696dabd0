//! Link settings for the benches only.
//!
//! `host/benches/pipeline.rs` links the `semantic_mapper`, `frontier` and
//! `fmm_planner` rlibs into one executable to compare static calls with calls
//! through the loaded libraries. Every plugin exports the abi_stable library header
//! under the same fixed symbol (`navlab_plugin_api::export_plugin!`), so three of
//! them in one executable define it three times. Nothing in a bench executable
//! refers to that symbol (the loader looks it up inside each `.so`), so the linker
//! may keep any one of them.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        println!("cargo:rustc-link-arg-benches=-Wl,--allow-multiple-definition");
    }
}
