//! Baselines and experiments as declared by `scripts/experiments/*.rhai`.
//!
//! An experiment script evaluates to a map:
//!
//! ```rhai
//! #{
//!     episodes: "test",                 // scenes/episodes/<set>.toml
//!     seed: 0,                          // optional, the run seed
//!     baselines: [
//!         #{ name: "Neural SLAM + FBE",
//!            mapper: "semantic_mapper", exploration: "frontier", planner: "fmm_planner",
//!            goal_policy: "detected_or_frontier",      // a name or a path: see policy_path
//!            decide_every: 25,                          // optional
//!            approach_radius: 1.0,                      // optional, metres (go_to)
//!            stop_rule: "verified",                     // optional, "paper" (default)
//!            params: #{ semantic_mapper: #{ class_votes: 5 } },   // optional, per component
//!            goal_params: #{ threshold: 0.5 },         // optional, seen as state.params
//!            detector: "perfect" },                     // optional, see below
//!     ],
//! }
//! ```
//!
//! `detector` chooses the simulated detector of the baseline: omitted, the scenes'
//! `detector.toml`; a name, `scenes/detectors/<name>.toml` (`"perfect"` ships); a
//! string ending in `.toml`, that file; a map, keys laid over `detector.toml`
//! (`detector: #{ false_positives: #{ per_frame: 0.0 } }`).
//!
//! `stop_rule` decides what a planner's STOP does (`runtime::stop_rule`): `"paper"`,
//! stop at once; `"verified"`, re-detect the goal at the claimed cells first.
//!
//! Scripts may compute the map (loops, functions) — ablations are usually a loop
//! over variants. Unknown fields are errors that name the script and the field.

use std::path::{Path, PathBuf};

use rhai::{Dynamic, Map};

use super::policy_path::{self, PolicyDir};
use super::stop_rule::StopRule;
use crate::script::error::function_spans;
pub use crate::script::goal_policy::{check_approach_radius, DEFAULT_APPROACH_RADIUS};
use crate::script::sandbox::{self, Limits};
use crate::script::ScriptError;

/// One component of a baseline: its registered name and its parameters as TOML.
#[derive(Debug, Clone, PartialEq)]
pub struct ComponentSpec {
    pub name: String,
    pub params: String,
}

#[derive(Debug, Clone)]
pub struct BaselineSpec {
    pub name: String,
    pub mapper: ComponentSpec,
    pub exploration: ComponentSpec,
    pub planner: ComponentSpec,
    pub goal_policy: PathBuf,
    pub goal_params: Map,
    pub decide_every: u32,
    /// Metres within which `go_to` goals are approached with a line of sight
    /// (`api::Goal::approach_radius`), unless the script's `go_to` names its own.
    pub approach_radius: f32,
    pub detector: DetectorSpec,
    /// What a planner's STOP does (`runtime::stop_rule`).
    pub stop_rule: StopRule,
}

/// Which simulated detector a baseline perceives with (resolved against the scenes
/// folder by `runtime::run::prepare`).
#[derive(Debug, Clone, PartialEq)]
pub enum DetectorSpec {
    /// The scenes' `detector.toml`.
    Default,
    /// `scenes/detectors/<name>.toml`, or a file when it ends in `.toml`.
    File(String),
    /// TOML keys laid over `detector.toml`.
    Overrides(String),
}

#[derive(Debug, Clone)]
pub struct ExperimentSpec {
    pub path: PathBuf,
    pub name: String,
    pub episodes: String,
    pub seed: u64,
    pub baselines: Vec<BaselineSpec>,
}

/// Default number of steps between two `decide` calls.
pub const DEFAULT_DECIDE_EVERY: u32 = 25;

impl ExperimentSpec {
    /// Evaluates an experiment script. `scripts_root` is the folder holding
    /// `goal_policies/` (the script's grandparent by default); the grandparent of the
    /// script's canonical path is searched after it, so that a path without two
    /// components (`./baselines.rhai`, run from `scripts/experiments`) still finds
    /// the policies beside the experiments.
    pub fn load(path: &Path, scripts_root: &Path) -> Result<Self, ScriptError> {
        Self::load_with(path, scripts_root, &[])
    }

    /// [`load`](Self::load) with `--scripts` folders searched first (see
    /// [`super::policy_path`] for the whole search path).
    pub fn load_with(
        path: &Path,
        scripts_root: &Path,
        extra_dirs: &[PathBuf],
    ) -> Result<Self, ScriptError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| err(path, format!("cannot read the experiment script: {e}")))?;
        Self::parse_with(path, &text, scripts_root, extra_dirs)
    }

    /// Evaluates the text of an experiment script; `path` names it in errors and
    /// places its goal policies (see [`ExperimentSpec::load`]).
    pub fn parse(path: &Path, text: &str, scripts_root: &Path) -> Result<Self, ScriptError> {
        Self::parse_with(path, text, scripts_root, &[])
    }

    fn parse_with(
        path: &Path,
        text: &str,
        scripts_root: &Path,
        extra_dirs: &[PathBuf],
    ) -> Result<Self, ScriptError> {
        let limits = Limits::default();
        let engine = sandbox::engine(limits);
        let value: Dynamic = engine.eval(text).map_err(|e| {
            // Where a limit was hit, rhai says only the outermost call (sandbox doc).
            let last = if sandbox::is_limit(&e) {
                let tracing = sandbox::tracing_engine(limits);
                sandbox::last_position(|| tracing.eval::<Dynamic>(text))
            } else {
                rhai::Position::NONE
            };
            ScriptError::eval(path, &e, last, &limits, &function_spans(text))
                .or_at_end(text, matches!(*e, rhai::EvalAltResult::ErrorParsing(..)))
        })?;
        let type_name = value.type_name().to_string();
        let map = value.try_cast::<Map>().ok_or_else(|| {
            err(
                path,
                format!("the script's value is a {type_name}; an experiment script must evaluate to a map #{{ episodes: .., baselines: [..] }}"),
            )
        })?;
        let dirs = policy_path::search_path(extra_dirs, Some(path), Some(scripts_root));
        Self::from_map(path, &dirs, map)
    }

    fn from_map(path: &Path, policy_dirs: &[PolicyDir], mut m: Map) -> Result<Self, ScriptError> {
        let f = Fields {
            path,
            ctx: String::new(),
        };
        let episodes = f.string(&mut m, "episodes")?;
        let seed = match f.opt_int(&mut m, "seed")? {
            None => 0,
            // A negative seed used to be taken as 0, silently running another seed.
            Some(s) => u64::try_from(s).map_err(|_| {
                err(
                    path,
                    format!("`seed` must be a non-negative integer, got {s}"),
                )
            })?,
        };
        let name = f.opt_string(&mut m, "name")?.unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().to_string())
                .unwrap_or_default()
        });
        let list = m
            .remove("baselines")
            .ok_or_else(|| {
                err(
                    path,
                    "missing field `baselines` (an array of baseline maps)",
                )
            })?
            .try_cast::<rhai::Array>()
            .ok_or_else(|| err(path, "`baselines` must be an array of maps"))?;
        f.no_more(&m)?;
        if list.is_empty() {
            return Err(err(path, "`baselines` is empty"));
        }
        let mut baselines = Vec::new();
        for (i, b) in list.into_iter().enumerate() {
            let ctx = format!("baselines[{i}]");
            let bm = b
                .try_cast::<Map>()
                .ok_or_else(|| err(path, format!("{ctx} must be a map")))?;
            baselines.push(baseline(path, policy_dirs, &ctx, bm)?);
        }
        let mut names = std::collections::HashMap::new();
        for (i, b) in baselines.iter().enumerate() {
            if let Some(first) = names.insert(b.name.clone(), i) {
                return Err(err(
                    path,
                    format!(
                        "baselines[{i}].name `{}` is used twice (also baselines[{first}].name)",
                        b.name
                    ),
                ));
            }
        }
        Ok(ExperimentSpec {
            path: path.to_path_buf(),
            name,
            episodes,
            seed,
            baselines,
        })
    }

    pub fn baseline(&self, name: &str) -> Result<&BaselineSpec, String> {
        self.baselines
            .iter()
            .find(|b| b.name == name)
            .ok_or_else(|| {
                format!(
                    "no baseline named `{name}` in {}; it has: {}",
                    self.path.display(),
                    self.baselines
                        .iter()
                        .map(|b| b.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })
    }
}

fn baseline(
    path: &Path,
    policy_dirs: &[PolicyDir],
    ctx: &str,
    mut m: Map,
) -> Result<BaselineSpec, ScriptError> {
    let f = Fields {
        path,
        ctx: format!("{ctx}."),
    };
    let name = f.string(&mut m, "name")?;
    let mapper = f.string(&mut m, "mapper")?;
    let exploration = f.string(&mut m, "exploration")?;
    let planner = f.string(&mut m, "planner")?;
    let policy = f.string(&mut m, "goal_policy")?;
    let decide_every = f
        .opt_int(&mut m, "decide_every")?
        .unwrap_or(DEFAULT_DECIDE_EVERY as i64);
    if !(1..=500).contains(&decide_every) {
        return Err(err(
            path,
            format!("{ctx}.decide_every must be in 1..=500, got {decide_every}"),
        ));
    }
    let approach_radius = match f.opt_number(&mut m, "approach_radius")? {
        None => DEFAULT_APPROACH_RADIUS,
        Some(r) => {
            check_approach_radius(r).map_err(|e| err(path, format!("{ctx}.approach_radius {e}")))?
        }
    };
    let stop_rule = match m.remove("stop_rule") {
        None => StopRule::Paper,
        Some(r) => r
            .clone()
            .into_string()
            .ok()
            .and_then(|s| StopRule::parse(&s))
            .ok_or_else(|| {
                err(
                    path,
                    format!(
                        "{ctx}.stop_rule must be one of {}, got {r}",
                        StopRule::NAMES.map(|n| format!("\"{n}\"")).join(", ")
                    ),
                )
            })?,
    };
    let mut params = match m.remove("params") {
        None => Map::new(),
        Some(p) => p.try_cast::<Map>().ok_or_else(|| {
            err(
                path,
                format!("{ctx}.params must be a map of component name to parameter map"),
            )
        })?,
    };
    let goal_params = match m.remove("goal_params") {
        None => Map::new(),
        Some(p) => p
            .try_cast::<Map>()
            .ok_or_else(|| err(path, format!("{ctx}.goal_params must be a map")))?,
    };
    let detector = match m.remove("detector") {
        None => DetectorSpec::Default,
        Some(d) if d.is_string() => DetectorSpec::File(d.into_string().unwrap_or_default()),
        Some(d) => match d.try_cast::<Map>() {
            Some(dm) => DetectorSpec::Overrides(
                to_toml(&dm).map_err(|e| err(path, format!("{ctx}.detector: {e}")))?,
            ),
            None => {
                return Err(err(
                    path,
                    format!(
                    "{ctx}.detector must be a name (\"perfect\"), a .toml file or a map of rates"
                ),
                ))
            }
        },
    };
    f.no_more(&m)?;
    let mut component = |n: String| -> Result<ComponentSpec, ScriptError> {
        let toml = match params.remove(n.as_str()) {
            None => String::new(),
            Some(p) => {
                let pm = p
                    .try_cast::<Map>()
                    .ok_or_else(|| err(path, format!("{ctx}.params.{n} must be a map")))?;
                to_toml(&pm).map_err(|e| err(path, format!("{ctx}.params.{n}: {e}")))?
            }
        };
        Ok(ComponentSpec {
            name: n,
            params: toml,
        })
    };
    let (mapper, exploration, planner) = (
        component(mapper)?,
        component(exploration)?,
        component(planner)?,
    );
    if let Some(k) = params.keys().next() {
        return Err(err(
            path,
            format!(
                "{ctx}.params.{k}: `{k}` is not a component of this baseline (mapper `{}`, exploration `{}`, planner `{}`)",
                mapper.name, exploration.name, planner.name
            ),
        ));
    }
    let goal_policy = find_policy(path, policy_dirs, ctx, &policy)?;
    Ok(BaselineSpec {
        name,
        mapper,
        exploration,
        planner,
        goal_policy,
        goal_params,
        decide_every: decide_every as u32,
        detector,
        approach_radius,
        stop_rule,
    })
}

/// `goal_policy` resolved (see [`super::policy_path`]), the error placed in the
/// experiment script.
fn find_policy(
    path: &Path,
    dirs: &[PolicyDir],
    ctx: &str,
    value: &str,
) -> Result<PathBuf, ScriptError> {
    policy_path::find(path, dirs, value).map_err(|e| err(path, format!("{ctx}.goal_policy: {e}")))
}

fn err(path: &Path, message: impl Into<String>) -> ScriptError {
    ScriptError {
        script: path.to_path_buf(),
        line: 0,
        column: 0,
        message: message.into(),
    }
}

struct Fields<'a> {
    path: &'a Path,
    ctx: String,
}

impl Fields<'_> {
    fn string(&self, m: &mut Map, k: &str) -> Result<String, ScriptError> {
        self.opt_string(m, k)?.ok_or_else(|| {
            err(
                self.path,
                format!("missing field `{}{k}` (a string)", self.ctx),
            )
        })
    }
    fn opt_string(&self, m: &mut Map, k: &str) -> Result<Option<String>, ScriptError> {
        match m.remove(k) {
            None => Ok(None),
            Some(v) => {
                let t = v.type_name().to_string();
                v.into_string().map(Some).map_err(|_| {
                    err(
                        self.path,
                        format!("`{}{k}` must be a string, got {t}", self.ctx),
                    )
                })
            }
        }
    }
    fn opt_int(&self, m: &mut Map, k: &str) -> Result<Option<i64>, ScriptError> {
        match m.remove(k) {
            None => Ok(None),
            Some(v) => v.as_int().map(Some).map_err(|t| {
                err(
                    self.path,
                    format!("`{}{k}` must be an integer, got {t}", self.ctx),
                )
            }),
        }
    }
    /// A float, or an integer taken as one.
    fn opt_number(&self, m: &mut Map, k: &str) -> Result<Option<f64>, ScriptError> {
        match m.remove(k) {
            None => Ok(None),
            Some(v) => {
                if let Ok(i) = v.as_int() {
                    return Ok(Some(i as f64));
                }
                v.as_float().map(Some).map_err(|t| {
                    err(
                        self.path,
                        format!("`{}{k}` must be a number, got {t}", self.ctx),
                    )
                })
            }
        }
    }
    fn no_more(&self, m: &Map) -> Result<(), ScriptError> {
        match m.keys().next() {
            None => Ok(()),
            Some(k) => Err(err(self.path, format!("unknown field `{}{k}`", self.ctx))),
        }
    }
}

/// A rhai map of parameters as a TOML table.
pub fn to_toml(m: &Map) -> Result<String, String> {
    let mut table = toml::map::Map::new();
    for (k, v) in m {
        table.insert(
            k.to_string(),
            to_toml_value(v, 1).map_err(|e| format!("{k}: {e}"))?,
        );
    }
    toml::to_string(&toml::Value::Table(table)).map_err(|e| e.to_string())
}

/// Most levels of arrays and tables in one parameter value. A script can build a
/// value nested thousands deep in a loop; converting (and later parsing) that
/// recursively would overflow the stack, and no plugin parameter is that deep.
pub const MAX_PARAM_DEPTH: usize = 32;

fn to_toml_value(v: &Dynamic, depth: usize) -> Result<toml::Value, String> {
    if depth > MAX_PARAM_DEPTH {
        return Err(format!(
            "the value nests arrays or maps deeper than {MAX_PARAM_DEPTH} levels"
        ));
    }
    if let Ok(i) = v.as_int() {
        return Ok(toml::Value::Integer(i));
    }
    if let Ok(f) = v.as_float() {
        return Ok(toml::Value::Float(f));
    }
    if let Ok(b) = v.as_bool() {
        return Ok(toml::Value::Boolean(b));
    }
    if v.is_string() {
        return Ok(toml::Value::String(
            v.clone().into_string().unwrap_or_default(),
        ));
    }
    if let Some(a) = v.read_lock::<rhai::Array>() {
        return a
            .iter()
            .map(|x| to_toml_value(x, depth + 1))
            .collect::<Result<Vec<_>, _>>()
            .map(toml::Value::Array);
    }
    if let Some(m) = v.read_lock::<Map>() {
        let mut t = toml::map::Map::new();
        for (k, x) in m.iter() {
            t.insert(k.to_string(), to_toml_value(x, depth + 1)?);
        }
        return Ok(toml::Value::Table(t));
    }
    Err(format!("a {} cannot be a parameter value", v.type_name()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(extra: &str) -> Result<ExperimentSpec, ScriptError> {
        let scripts = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scripts");
        let text = format!(
            "#{{ episodes: \"test\", baselines: [#{{ name: \"a\", mapper: \"semantic_mapper\", exploration: \"frontier\", planner: \"fmm_planner\", goal_policy: \"detected_or_frontier\"{extra} }}] }}"
        );
        ExperimentSpec::parse(Path::new("x.rhai"), &text, &scripts)
    }

    #[test]
    fn stop_rule_defaults_to_the_papers_and_names_the_choices() {
        assert_eq!(parse("").unwrap().baselines[0].stop_rule, StopRule::Paper);
        assert_eq!(
            parse(", stop_rule: \"verified\"").unwrap().baselines[0].stop_rule,
            StopRule::Verified
        );
        let e = parse(", stop_rule: \"strict\"").unwrap_err().to_string();
        assert!(
            e.contains("baselines[0].stop_rule must be one of \"paper\", \"verified\", got strict"),
            "{e}"
        );
    }

    #[test]
    fn approach_radius_defaults_and_is_checked() {
        assert_eq!(
            parse("").unwrap().baselines[0].approach_radius,
            DEFAULT_APPROACH_RADIUS
        );
        assert_eq!(
            parse(", approach_radius: 1.5").unwrap().baselines[0].approach_radius,
            1.5
        );
        assert_eq!(
            parse(", approach_radius: 2").unwrap().baselines[0].approach_radius,
            2.0
        );
        for bad in ["0", "-0.5", "3.01"] {
            let e = parse(&format!(", approach_radius: {bad}"))
                .unwrap_err()
                .to_string();
            assert!(
                e.contains("baselines[0].approach_radius must be a number of metres in (0, 3]"),
                "{e}"
            );
        }
        let e = parse(", approach_radius: true").unwrap_err().to_string();
        assert!(
            e.contains("`baselines[0].approach_radius` must be a number"),
            "{e}"
        );
    }
}
