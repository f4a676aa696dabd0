//! Where a plugin looks for a data file named by a relative parameter path (a model
//! card, a prior): the current folder and each of its parents, then the workspace
//! the plugin was built in — so a run from any folder of a checkout finds the
//! shipped files, and an installed plugin still finds them next to its sources.

use std::path::{Path, PathBuf};

/// The candidates for `path`, in order; an absolute path is its only candidate.
pub fn data_file_candidates(path: &str, cwd: Option<&Path>) -> Vec<PathBuf> {
    let p = Path::new(path);
    if p.is_absolute() {
        return vec![p.to_path_buf()];
    }
    let mut out: Vec<PathBuf> = cwd
        .into_iter()
        .flat_map(|d| d.ancestors())
        .map(|d| d.join(p))
        .collect();
    // crates/nav_common/../.. is the workspace root, as plugins/<name>/../.. is.
    let built_in = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let root = built_in.canonicalize().unwrap_or(built_in);
    let w = root.join(p);
    if !out.contains(&w) {
        out.push(w);
    }
    out
}
