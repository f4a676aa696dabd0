//! The host's folders depend downwards only (ARCHITECTURE.md, "host/src/"): this
//! test reads every source file of a folder and lists each `crate::<module>` it
//! names that the folder may not depend on. A new arrow is a design decision, to
//! be made here and in ARCHITECTURE.md, not by accident.

use std::path::{Path, PathBuf};

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// `crate::name` paths in `text` (code and doc links alike: a doc link to a
/// higher layer is a dependency of the reader's understanding too).
fn crate_paths(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for (i, _) in text.match_indices("crate::") {
        if i > 0
            && (text.as_bytes()[i - 1].is_ascii_alphanumeric() || text.as_bytes()[i - 1] == b'_')
        {
            continue; // `navlab_crate::…` and the like
        }
        let name: String = text[i + 7..]
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect();
        if !name.is_empty() {
            out.push(name);
        }
    }
    out
}

/// Every `(file, module)` a folder names outside `allowed` (itself included).
fn violations(folder: &str, allowed: &[&str]) -> Vec<String> {
    let mut files = Vec::new();
    rust_files(&src().join(folder), &mut files);
    assert!(!files.is_empty(), "no sources in host/src/{folder}");
    let mut out = Vec::new();
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        for m in crate_paths(&text) {
            if m != folder && !allowed.contains(&m.as_str()) {
                out.push(format!("{} names crate::{m}", f.display()));
            }
        }
    }
    out.sort();
    out.dedup();
    out
}

#[test]
fn the_host_folders_depend_downwards_only() {
    let rules: [(&str, &[&str]); 8] = [
        ("scene", &[]),
        ("sim", &["scene"]),
        ("truth", &["scene"]),
        ("world", &["scene", "sim", "truth"]),
        ("eval", &["scene"]),
        ("script", &[]),
        ("plugins", &[]),
        ("prior", &["scene", "world"]),
    ];
    let all: Vec<String> = rules
        .iter()
        .flat_map(|(folder, allowed)| violations(folder, allowed))
        .collect();
    assert!(
        all.is_empty(),
        "arrows against the layering:\n{}",
        all.join("\n")
    );
}

#[test]
fn the_path_scanner_finds_crate_paths_and_nothing_else() {
    let text = "use crate::scene::House;\n/// see [`crate::world::episode`]\nlet x = my_crate::a;";
    assert_eq!(crate_paths(text), ["scene", "world"]);
}
