//! Where a baseline's `goal_policy` is found.
//!
//! A name (`"belief_search"`) is looked up as `<name>.rhai` in, first to last:
//!
//! 1. the `--scripts DIR` folders, in the order given;
//! 2. the folders of `$NAVLAB_SCRIPTS_PATH` (`:`-separated);
//! 3. the experiment's own: `goal_policies/` beside the experiment's folder
//!    (`scripts/goal_policies` for `scripts/experiments/x.rhai`), from the path as
//!    given and from its canonical form;
//! 4. the shipped policies, `scripts/goal_policies/` of the workspace the binary
//!    was built from — so an experiment outside the repository still finds them.
//!
//! A path (`"../my_policies/greedy.rhai"`, anything with a `/` or ending in
//! `.rhai`) is taken relative to the experiment's folder and must exist.

use std::path::{Path, PathBuf};

/// Why a folder is on the search path.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PolicySource {
    Flag,
    EnvVar,
    Experiment,
    Shipped,
}

impl PolicySource {
    pub fn name(self) -> &'static str {
        match self {
            PolicySource::Flag => "--scripts",
            PolicySource::EnvVar => "NAVLAB_SCRIPTS_PATH",
            PolicySource::Experiment => "the experiment's folder",
            PolicySource::Shipped => "shipped",
        }
    }
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PolicyDir {
    pub path: PathBuf,
    pub source: PolicySource,
}

/// The shipped policies' folder.
pub fn shipped_dir() -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scripts/goal_policies");
    std::fs::canonicalize(&p).unwrap_or(p)
}

/// The folders searched for a policy name, in order, each once (by canonical
/// path). `experiment` and `scripts_root` (the folder holding `goal_policies/`,
/// the experiment's grandparent by default) give the experiment's own folders.
pub fn search_path(
    extra: &[PathBuf],
    experiment: Option<&Path>,
    scripts_root: Option<&Path>,
) -> Vec<PolicyDir> {
    let mut dirs: Vec<PolicyDir> = extra
        .iter()
        .map(|p| PolicyDir {
            path: p.clone(),
            source: PolicySource::Flag,
        })
        .collect();
    if let Some(v) = std::env::var_os("NAVLAB_SCRIPTS_PATH") {
        dirs.extend(
            std::env::split_paths(&v)
                .filter(|p| !p.as_os_str().is_empty())
                .map(|path| PolicyDir {
                    path,
                    source: PolicySource::EnvVar,
                }),
        );
    }
    if let Some(root) = scripts_root {
        dirs.push(PolicyDir {
            path: root.join("goal_policies"),
            source: PolicySource::Experiment,
        });
    }
    // The canonical grandparent too: `./x.rhai` run from `scripts/experiments`
    // has no grandparent as given.
    if let Some(b) = experiment
        .and_then(|e| std::fs::canonicalize(e).ok())
        .and_then(|p| Some(p.parent()?.parent()?.join("goal_policies")))
    {
        dirs.push(PolicyDir {
            path: b,
            source: PolicySource::Experiment,
        });
    }
    dirs.push(PolicyDir {
        path: shipped_dir(),
        source: PolicySource::Shipped,
    });
    let mut seen = std::collections::HashSet::new();
    dirs.retain(|d| seen.insert(std::fs::canonicalize(&d.path).unwrap_or_else(|_| d.path.clone())));
    dirs
}

/// Whether a `goal_policy` value is a path rather than a name.
pub fn is_path(s: &str) -> bool {
    s.contains(['/', '\\']) || s.ends_with(".rhai")
}

/// Resolves `goal_policy` (a name or a path, see the module docs) for the
/// experiment at `experiment`; the error says what was searched and what exists.
pub fn find(experiment: &Path, dirs: &[PolicyDir], value: &str) -> Result<PathBuf, String> {
    if value.is_empty() || value.contains('\0') {
        return Err(format!(
            "`{value}` is neither the name of a goal policy nor a path to one"
        ));
    }
    if is_path(value) {
        let base = experiment.parent().unwrap_or(Path::new("."));
        let p = base.join(value);
        return if p.is_file() {
            Ok(p)
        } else {
            Err(format!(
                "`{value}` is taken as a path (it has a `/` or ends in .rhai), relative to the \
                 experiment's folder: no file {}",
                p.display()
            ))
        };
    }
    let file = format!("{value}.rhai");
    if let Some(p) = dirs
        .iter()
        .map(|d| d.path.join(&file))
        .find(|p| p.is_file())
    {
        return Ok(p);
    }
    let searched: Vec<String> = dirs.iter().map(|d| d.path.display().to_string()).collect();
    let mut known: Vec<String> = list(dirs).into_iter().map(|p| p.name).collect();
    known.dedup();
    Err(format!(
        "no script {file} in {} ({})",
        searched.join(" or "),
        if known.is_empty() {
            "no goal policies found there".to_string()
        } else {
            format!("known goal policies: {}", known.join(", "))
        }
    ))
}

/// One policy on the search path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Listed {
    pub name: String,
    pub path: PathBuf,
    pub source: PolicySource,
    /// The script's first comment line, if it starts with one.
    pub summary: String,
    /// An earlier folder's script of the same name, which is the one used.
    pub shadowed_by: Option<PathBuf>,
}

/// Every `*.rhai` on the search path, by name, the one a name resolves to first.
pub fn list(dirs: &[PolicyDir]) -> Vec<Listed> {
    let mut out: Vec<Listed> = Vec::new();
    for d in dirs {
        let Ok(rd) = std::fs::read_dir(&d.path) else {
            continue;
        };
        let mut here: Vec<PathBuf> = rd
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "rhai") && p.is_file())
            .collect();
        here.sort();
        for path in here {
            let name = path
                .file_stem()
                .map(|s| s.to_string_lossy().to_string())
                .unwrap_or_default();
            let shadowed_by = out
                .iter()
                .find(|l| l.name == name && l.shadowed_by.is_none())
                .map(|l| l.path.clone());
            let summary = std::fs::read_to_string(&path)
                .ok()
                .and_then(|t| {
                    t.lines()
                        .next()
                        .and_then(|l| l.trim().strip_prefix("//").map(|s| s.trim().to_string()))
                })
                .unwrap_or_default();
            out.push(Listed {
                name,
                path,
                source: d.source,
                summary,
                shadowed_by,
            });
        }
    }
    let mut names: Vec<Listed> = out;
    names.sort_by(|a, b| {
        a.name
            .cmp(&b.name)
            .then(a.shadowed_by.is_some().cmp(&b.shadowed_by.is_some()))
    });
    names
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("navlab_policy_path_{}_{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn a_flag_folder_comes_before_the_experiments_and_the_shipped_ones() {
        let mine = tmp("mine");
        std::fs::write(
            mine.join("belief_search.rhai"),
            "// my own\nfn decide(s) { stop() }",
        )
        .unwrap();
        let dirs = search_path(std::slice::from_ref(&mine), None, None);
        assert_eq!(dirs.first().unwrap().source, PolicySource::Flag);
        assert_eq!(dirs.last().unwrap().source, PolicySource::Shipped);
        let exp = mine.join("x.rhai");
        assert_eq!(
            find(&exp, &dirs, "belief_search").unwrap(),
            mine.join("belief_search.rhai")
        );
        // A shipped name not in the flag's folder comes from the shipped folder.
        let p = find(&exp, &dirs, "detected_or_frontier").unwrap();
        assert!(p.starts_with(shipped_dir()), "{}", p.display());
        let listed = list(&dirs);
        let ours: Vec<_> = listed
            .iter()
            .filter(|l| l.name == "belief_search")
            .collect();
        assert_eq!(ours.len(), 2);
        assert_eq!(ours[0].path, mine.join("belief_search.rhai"));
        assert_eq!(ours[0].summary, "my own");
        assert_eq!(
            ours[1].shadowed_by.as_deref(),
            Some(mine.join("belief_search.rhai").as_path())
        );
    }

    #[test]
    fn a_path_is_relative_to_the_experiment_and_must_exist() {
        let d = tmp("paths");
        std::fs::create_dir_all(d.join("exps")).unwrap();
        std::fs::create_dir_all(d.join("pols")).unwrap();
        std::fs::write(d.join("pols/greedy.rhai"), "fn decide(s) { stop() }").unwrap();
        let exp = d.join("exps/x.rhai");
        let dirs = search_path(&[], Some(&exp), None);
        assert_eq!(
            find(&exp, &dirs, "../pols/greedy.rhai").unwrap(),
            d.join("exps/../pols/greedy.rhai")
        );
        let e = find(&exp, &dirs, "../pols/nothing.rhai").unwrap_err();
        assert!(
            e.contains("taken as a path") && e.contains("nothing.rhai"),
            "{e}"
        );
        let e = find(&exp, &dirs, "no_such_policy").unwrap_err();
        assert!(
            e.contains("no script no_such_policy.rhai") && e.contains("known goal policies: "),
            "{e}"
        );
        assert!(find(&exp, &dirs, "").is_err());
    }
}
