//! `navlab new mapper|exploration|planner NAME` and `navlab new policy NAME`: a
//! starting point that builds and passes its own tests before a line is changed.
//!
//! A component crate (`host/templates/<role>/`) is a real plugin — a depth
//! projection mapper, a breadth-first frontier policy, a breadth-first planner —
//! with typed parameters, a test through the library's root module, and its own
//! `[workspace]` so that it builds out of any tree. Its only dependency is
//! `navlab_plugin_api`, by path to this workspace's copy (the interface version the
//! host was built with) unless `--api-path` names another. A policy is the
//! FBE script with the `state` reference of `docs/policies.md` in its header
//! (taken from the page at build time, so it is the page's text).

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

#[derive(clap::Args, Debug)]
pub struct NewArgs {
    /// What to write: `mapper`, `exploration`, `planner` (a plugin crate) or
    /// `policy` (a goal-policy script).
    pub kind: Kind,
    /// The component's name, lowercase with underscores (`decay_mapper`): the
    /// crate's and the component's name, or the script's file name.
    pub name: String,
    /// Where to write: the crate's folder (default `./NAME`), or the folder the
    /// script goes into (default `.`).
    #[arg(long)]
    pub dir: Option<PathBuf>,
    /// The `navlab_plugin_api` crate the plugin depends on by path (default: the
    /// copy in the workspace this binary was built from).
    #[arg(long)]
    pub api_path: Option<PathBuf>,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Mapper,
    Exploration,
    Planner,
    Policy,
}

struct Template {
    files: &'static [(&'static str, &'static str)],
}

const MAPPER: Template = Template {
    files: &[
        (
            "Cargo.toml",
            include_str!("../../templates/mapper/Cargo.toml"),
        ),
        (
            "src/lib.rs",
            include_str!("../../templates/mapper/src/lib.rs"),
        ),
        (
            "tests/component.rs",
            include_str!("../../templates/mapper/tests/component.rs"),
        ),
    ],
};
const EXPLORATION: Template = Template {
    files: &[
        (
            "Cargo.toml",
            include_str!("../../templates/exploration/Cargo.toml"),
        ),
        (
            "src/lib.rs",
            include_str!("../../templates/exploration/src/lib.rs"),
        ),
        (
            "tests/component.rs",
            include_str!("../../templates/exploration/tests/component.rs"),
        ),
    ],
};
const PLANNER: Template = Template {
    files: &[
        (
            "Cargo.toml",
            include_str!("../../templates/planner/Cargo.toml"),
        ),
        (
            "src/lib.rs",
            include_str!("../../templates/planner/src/lib.rs"),
        ),
        (
            "tests/component.rs",
            include_str!("../../templates/planner/tests/component.rs"),
        ),
    ],
};
const POLICY_BODY: &str = include_str!("../../templates/policy/body.rhai");
const POLICIES_PAGE: &str = include_str!("../../../docs/policies.md");

/// The names a component or script may have: what is a crate name, a Rust
/// identifier and a file name alike.
pub fn check_name(name: &str) -> Result<()> {
    let mut chars = name.chars();
    let ok = chars.next().is_some_and(|c| c.is_ascii_lowercase())
        && chars.all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
    if !ok {
        bail!("`{name}` is not a component name: expected lowercase letters, digits and `_`, starting with a letter (e.g. `decay_mapper`)");
    }
    Ok(())
}

/// `decay_mapper` → `DecayMapper`.
pub fn camel(name: &str) -> String {
    name.split('_')
        .filter(|p| !p.is_empty())
        .map(|p| {
            let mut c = p.chars();
            c.next()
                .map(|f| f.to_ascii_uppercase().to_string() + c.as_str())
                .unwrap_or_default()
        })
        .collect()
}

/// The workspace's `plugin_api` folder, if this binary was built from one.
fn workspace_api() -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../plugin_api");
    p.join("Cargo.toml")
        .is_file()
        .then(|| p.canonicalize().unwrap_or(p))
}

/// The dependency line of the generated Cargo.toml.
fn api_dependency(api_path: Option<&Path>) -> Result<String> {
    let path = match api_path {
        Some(p) => {
            if !p.join("Cargo.toml").is_file() {
                bail!("--api-path {}: no Cargo.toml there (expected the navlab_plugin_api crate's folder)", p.display());
            }
            p.canonicalize().unwrap_or_else(|_| p.to_path_buf())
        }
        None => workspace_api().context(
            "this navlab binary was not built from a workspace with plugin_api/; pass --api-path DIR (the navlab_plugin_api crate's folder)",
        )?,
    };
    // TOML basic strings: a path with a backslash or quote must be escaped.
    let quoted = toml::Value::String(path.display().to_string()).to_string();
    Ok(format!("navlab_plugin_api = {{ path = {quoted} }}"))
}

fn fill(text: &str, name: &str, dep: &str) -> String {
    text.replace("{{plugin_api_dependency}}", dep)
        .replace("{{Name}}", &camel(name))
        .replace("{{name}}", name)
}

/// Writes the crate of a component; returns the files written.
pub fn write_component(
    kind: Kind,
    name: &str,
    dir: &Path,
    api_path: Option<&Path>,
) -> Result<Vec<PathBuf>> {
    check_name(name)?;
    let t = match kind {
        Kind::Mapper => &MAPPER,
        Kind::Exploration => &EXPLORATION,
        Kind::Planner => &PLANNER,
        Kind::Policy => unreachable!("policies are scripts"),
    };
    if dir.exists()
        && fs::read_dir(dir)
            .map(|mut d| d.next().is_some())
            .unwrap_or(true)
    {
        bail!(
            "{} exists and is not empty: choose another --dir (nothing was written)",
            dir.display()
        );
    }
    let dep = api_dependency(api_path)?;
    let mut written = Vec::new();
    let extra = [
        (".gitignore", "/target\n/Cargo.lock\n".to_string()),
        ("README.md", readme(kind, name)),
    ];
    for (rel, text) in t
        .files
        .iter()
        .map(|(r, s)| (*r, fill(s, name, &dep)))
        .chain(extra)
    {
        let path = dir.join(rel);
        if let Some(parent) = path.parent() {
            fs::create_dir_all(parent)
                .with_context(|| format!("cannot create {}", parent.display()))?;
        }
        fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))?;
        written.push(path);
    }
    Ok(written)
}

fn readme(kind: Kind, name: &str) -> String {
    let role = match kind {
        Kind::Mapper => "mapper",
        Kind::Exploration => "exploration",
        Kind::Planner => "planner",
        Kind::Policy => "policy",
    };
    format!(
        "# {name}\n\nA navlab {role} plugin (from `navlab new {role} {name}`).\n\n\
         ```\ncargo test                       # its own tests\ncargo build --release\n\
         navlab plugins check target/release/lib{name}.so\n\
         navlab --plugin-dir target/release plugins show {name}\n\
         navlab --plugin-dir target/release run my_experiment.rhai --out out/mine\n```\n\n\
         In the experiment, name it as a baseline's `{role}: \"{name}\"`. The guide is navlab's \
         `docs/plugins.md`.\n"
    )
}

/// The policy script: the reference tables of `docs/policies.md` as a comment,
/// then a working `decide`.
pub fn policy_text(name: &str) -> String {
    let mut head = format!(
        "// {name}: a navlab goal policy (from `navlab new policy {name}`).\n//\n\
         // The host calls decide(state) every `decide_every` steps and when a goal is\n\
         // reached, unreachable or faced; it returns one decision. The `state`\n\
         // reference (docs/policies.md):\n"
    );
    let mut in_ref = false;
    for line in POLICIES_PAGE.lines() {
        if line.starts_with("## ") {
            in_ref = !line.contains("example");
        }
        if in_ref && !line.starts_with("|---") {
            head.push_str("//");
            if !line.is_empty() {
                head.push(' ');
                head.push_str(line);
            }
            head.push('\n');
        }
    }
    head + "\n" + POLICY_BODY
}

pub fn new(a: &NewArgs) -> Result<()> {
    check_name(&a.name)?;
    if a.kind == Kind::Policy {
        if a.api_path.is_some() {
            bail!("--api-path is for plugin crates, not for a policy script");
        }
        let dir = a.dir.clone().unwrap_or_else(|| PathBuf::from("."));
        let path = dir.join(format!("{}.rhai", a.name));
        if path.exists() {
            bail!("{} exists: nothing was written", path.display());
        }
        fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
        fs::write(&path, policy_text(&a.name))
            .with_context(|| format!("cannot write {}", path.display()))?;
        println!("wrote {}", path.display());
        println!(
            "name it in an experiment as `goal_policy: \"{}\"` with `--scripts {}`, or by its path",
            a.name,
            dir.display()
        );
        return Ok(());
    }
    let dir = a.dir.clone().unwrap_or_else(|| PathBuf::from(&a.name));
    let written = write_component(a.kind, &a.name, &dir, a.api_path.as_deref())?;
    for w in &written {
        println!("wrote {}", w.display());
    }
    println!(
        "next: cd {} && cargo test && cargo build --release && navlab plugins check target/release/lib{}.so",
        dir.display(),
        a.name
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_camel_case() {
        assert_eq!(camel("decay_mapper"), "DecayMapper");
        assert_eq!(camel("fbe2"), "Fbe2");
        for bad in ["", "Decay", "2x", "my-mapper", "a b", "ä"] {
            assert!(check_name(bad).is_err(), "{bad}");
        }
        check_name("decay_mapper").unwrap();
    }

    #[test]
    fn templates_are_filled_completely() {
        for t in [&MAPPER, &EXPLORATION, &PLANNER] {
            for (rel, text) in t.files {
                let out = fill(text, "my_thing", "navlab_plugin_api = { path = \"/x\" }");
                assert!(!out.contains("{{"), "{rel} keeps a placeholder");
                assert!(
                    !out.contains("navlab::"),
                    "{rel} must not need the host crate"
                );
            }
        }
        let p = policy_text("greedy");
        assert!(
            p.contains("// | `state.goal` |") && p.contains("fn decide(state)"),
            "{p}"
        );
        assert!(
            !p.contains("```"),
            "the example section is the body, not the header"
        );
    }

    #[test]
    fn refuses_a_folder_with_files() {
        let d = std::env::temp_dir().join(format!("navlab-new-{}", std::process::id()));
        fs::create_dir_all(&d).unwrap();
        fs::write(d.join("keep.txt"), "x").unwrap();
        let e = write_component(Kind::Mapper, "m", &d, None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("not empty"), "{e}");
        assert_eq!(fs::read_to_string(d.join("keep.txt")).unwrap(), "x");
        fs::remove_dir_all(&d).unwrap();
    }
}
