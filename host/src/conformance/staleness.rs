//! Whether a plugin library is older than the sources it was built from — the
//! stale `.so` that still loads and passes, so a fix in the source seems to change
//! nothing. Cargo leaves a library in `<root>/target/<profile>/` (or its `deps/`);
//! the crate whose package name is the library's manifest name is found under
//! `<root>` (the root itself or a member up to three folders down), and its newest
//! `Cargo.toml`, `build.rs` or `src/**` file is compared with the library file.

use std::path::{Path, PathBuf};
use std::time::SystemTime;

/// The newest source file of the crate `package` built into `library`, if it is
/// newer than the library; `None` when the library is current or its crate is not
/// found beside it (an installed library, or one copied elsewhere).
pub fn newer_source(library: &Path, package: &str) -> Option<(PathBuf, SystemTime)> {
    let built = std::fs::metadata(library).ok()?.modified().ok()?;
    let root = library
        .ancestors()
        .find(|a| a.file_name().is_some_and(|n| n == "target"))?
        .parent()?;
    let krate = find_crate(root, package, 3)?;
    let newest = newest_file(&krate)?;
    (newest.1 > built).then_some(newest)
}

fn package_name(manifest: &Path) -> Option<String> {
    let text = std::fs::read_to_string(manifest).ok()?;
    let table: toml::Table = text.parse().ok()?;
    table
        .get("package")?
        .get("name")?
        .as_str()
        .map(str::to_string)
}

/// The folder of the crate named `package` (dashes and underscores alike, as
/// Cargo names the library) at or below `dir`.
fn find_crate(dir: &Path, package: &str, depth: usize) -> Option<PathBuf> {
    let norm = |s: &str| s.replace('-', "_");
    if package_name(&dir.join("Cargo.toml")).is_some_and(|n| norm(&n) == norm(package)) {
        return Some(dir.to_path_buf());
    }
    if depth == 0 {
        return None;
    }
    let mut subs: Vec<PathBuf> = std::fs::read_dir(dir)
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n != "target" && !n.starts_with('.'))
        })
        .collect();
    subs.sort();
    subs.iter().find_map(|s| find_crate(s, package, depth - 1))
}

/// The most recently modified of the crate's `Cargo.toml`, `build.rs` and files
/// under `src/`.
fn newest_file(krate: &Path) -> Option<(PathBuf, SystemTime)> {
    let mut files = vec![krate.join("Cargo.toml"), krate.join("build.rs")];
    let mut stack = vec![krate.join("src")];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                files.push(p);
            }
        }
    }
    files
        .into_iter()
        .filter_map(|f| Some((std::fs::metadata(&f).ok()?.modified().ok()?, f)))
        .max()
        .map(|(t, f)| (f, t))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    fn touch(p: &Path, t: SystemTime) {
        std::fs::File::options()
            .write(true)
            .open(p)
            .unwrap()
            .set_modified(t)
            .unwrap();
    }

    #[test]
    fn a_library_older_than_its_sources_is_named() {
        let d = std::env::temp_dir().join(format!("navlab-stale-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        let krate = d.join("plugins/my-mapper");
        std::fs::create_dir_all(krate.join("src")).unwrap();
        std::fs::create_dir_all(d.join("target/release")).unwrap();
        std::fs::write(
            d.join("Cargo.toml"),
            "[workspace]\nmembers = [\"plugins/*\"]\n",
        )
        .unwrap();
        std::fs::write(
            krate.join("Cargo.toml"),
            "[package]\nname = \"my-mapper\"\n",
        )
        .unwrap();
        std::fs::write(krate.join("src/lib.rs"), "// v1\n").unwrap();
        let lib = d.join("target/release/libmy_mapper.so");
        std::fs::write(&lib, "elf").unwrap();
        let t0 = SystemTime::now() - Duration::from_secs(3600);
        for f in [krate.join("Cargo.toml"), krate.join("src/lib.rs")] {
            touch(&f, t0);
        }
        touch(&lib, t0 + Duration::from_secs(60));
        assert_eq!(
            newer_source(&lib, "my_mapper"),
            None,
            "built after its sources"
        );
        touch(&krate.join("src/lib.rs"), t0 + Duration::from_secs(120));
        let (f, _) = newer_source(&lib, "my_mapper").expect("the edit is newer");
        assert_eq!(f, krate.join("src/lib.rs"));
        // A library away from any crate: nothing to compare.
        let lone = d.join("lone.so");
        std::fs::write(&lone, "elf").unwrap();
        assert_eq!(newer_source(&lone, "my_mapper"), None);
        std::fs::remove_dir_all(&d).unwrap();
    }
}
