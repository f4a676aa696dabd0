//! The conformance check behind `navlab plugins check PATH`: loads one library and
//! drives each of its components through a short episode with real observations
//! from the simulator, checking the contracts of `navlab_plugin_api::roles` (as
//! written once in [`crate::runtime::contract`]) as it goes. The result is a
//! [`CheckReport`] (PASS/FAIL per component, the step and what was wrong).
//!
//! The check is self-contained: exploration policies and planners are given a
//! synthetic map ([`synthetic_map`]) rather than one from some mapper, so that a
//! library is judged on its own components only; and its default house is built
//! into the binary ([`setup`]), so an installed `navlab` needs no source tree.
//!
//! * `report` — options, stages, per-component results and their text;
//! * `setup` — the house, renderer, detector and episode spec of the check;
//! * `synthetic` — the map given to exploration policies and planners;
//! * `roles` — one driver per role;
//! * `staleness` — whether the library is older than its crate's sources.

mod report;
mod roles;
mod setup;
mod staleness;
mod synthetic;

use std::collections::HashSet;
use std::path::Path;

use anyhow::Result;
use navlab_plugin_api::abi_stable::std_types::{RResult, RStr};
use navlab_plugin_api::{PluginError, Role};

pub use report::{
    CheckFailure, CheckOptions, CheckReport, ComponentReport, Stage, DEFAULT_CHECK_STEPS,
};
pub use synthetic::{synthetic_map, synthetic_view, SyntheticMap};

use crate::plugins::loader;
use crate::sim::agent::Action;
use roles::{check_exploration, check_mapper, check_planner};
use setup::World;

/// Loads `path` and checks every component it declares (see the module doc).
/// Errors only when the library cannot be loaded or the scene cannot be set up;
/// everything a component does wrong goes into the report.
pub fn check(scenes_root: &Path, path: &Path, opts: &CheckOptions) -> Result<CheckReport> {
    let lib = loader::load(path)?;
    let world = World::build(scenes_root, opts)?;
    let m = &lib.manifest;
    let mut report = CheckReport {
        path: lib.path.clone(),
        library: m.name.to_string(),
        version: m.version.to_string(),
        description: m.description.to_string(),
        scene: world.scene.path.clone(),
        steps: opts.steps,
        library_problems: Vec::new(),
        components: Vec::new(),
    };
    if m.components.is_empty() {
        report
            .library_problems
            .push("the manifest lists no components".into());
    }
    if let Some((source, _)) = staleness::newer_source(&lib.path, m.name.as_str()) {
        report.library_problems.push(format!(
            "stale library: {} was changed after {} was built; rebuild it (`cargo build`) — the \
             check would judge the old code",
            source.display(),
            lib.path.display()
        ));
    }
    let mut seen = HashSet::new();
    for c in m.components.iter() {
        if c.name.as_str().trim().is_empty() {
            report
                .library_problems
                .push(format!("a {} has an empty name", c.role.name()));
        }
        if !seen.insert((c.role as u8, c.name.to_string())) {
            report.library_problems.push(format!(
                "two {}s are named `{}` (the second can never be built)",
                c.role.name(),
                c.name
            ));
        }
    }
    for c in m.components.iter() {
        let name = c.name.to_string();
        let mut r = ComponentReport {
            name: name.clone(),
            role: c.role,
            steps_run: 0,
            failure: None,
            notes: Vec::new(),
        };
        let outcome = match c.role {
            Role::Mapper => check_mapper(&lib, &name, &world, opts, &mut r),
            Role::Exploration => check_exploration(&lib, &name, &world, opts, &mut r),
            Role::Planner => check_planner(&lib, &name, &world, opts, &mut r),
        };
        r.failure = outcome.err();
        report.components.push(r);
    }
    Ok(report)
}

pub(crate) fn fail(stage: Stage, problem: impl Into<String>) -> CheckFailure {
    CheckFailure {
        stage,
        problems: vec![problem.into()],
    }
}

/// A plugin call's result, with a failure naming the call.
pub(crate) fn call<T>(
    stage: Stage,
    what: &str,
    r: RResult<T, PluginError>,
) -> Result<T, CheckFailure> {
    r.into_result()
        .map_err(|e| fail(stage, format!("{what} returned an error: {e}")))
}

/// The actions that drive the episode for mappers and exploration policies: look
/// around, walk a little, turn back, so that views and poses change.
pub(crate) const SCRIPT: [Action; 12] = [
    Action::TurnLeft,
    Action::TurnLeft,
    Action::MoveForward,
    Action::MoveForward,
    Action::TurnRight,
    Action::TurnRight,
    Action::TurnRight,
    Action::MoveForward,
    Action::MoveForward,
    Action::TurnLeft,
    Action::MoveForward,
    Action::TurnRight,
];

pub(crate) fn build<T>(
    name: &str,
    f: extern "C" fn(RStr<'_>, RStr<'_>) -> RResult<T, PluginError>,
) -> Result<T, CheckFailure> {
    call(
        Stage::New,
        "construction with empty parameters",
        f(RStr::from_str(name), RStr::from_str("")),
    )
}
