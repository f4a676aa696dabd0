//! What the binary-driven tests share: where the workspace is, and where `cargo
//! test` leaves the plugin libraries.

use std::path::{Path, PathBuf};

/// The workspace root (scenes, scripts, fixtures).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The folder of this test binary, where `cargo test` leaves the plugin
/// libraries (a fresh `cargo test` never copies them beside the `navlab` binary,
/// which is where the binary looks by default): the registry's own first folder.
/// Tests pass it to the binary as `--plugin-dir`.
// Not every test binary that shares this module runs the binary.
#[allow(dead_code)]
pub fn plugins() -> PathBuf {
    navlab::plugins::registry::binary_folders()
        .into_iter()
        .next()
        .expect("the test binary's folder")
}
