//! `navlab plugins` and `navlab plugins check PATH`: what the host can load, and a
//! conformance check for plugin authors.
//!
//! * [`list`] / [`listing`] — every component found in the plugin folders (name,
//!   role, version, library, description), then the components hidden by an
//!   earlier library of the same role and name, then every library that failed to
//!   load with its reason. A broken library never hides the others.
//! * [`check`] — loads one library and drives each of its components through a
//!   short episode with real observations from the simulator, checking the
//!   contracts of `navlab_plugin_api::roles` as it goes. The result is a
//!   [`CheckReport`] (PASS/FAIL per component, the step and what was wrong).
//!
//! The check is self-contained: exploration policies and planners are given a
//! synthetic map ([`synthetic_map`]) rather than one from some mapper, so that a
//! library is judged on its own components only.

use std::collections::HashSet;
use std::fmt;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use navlab_plugin_api::abi_stable::std_types::{RResult, RSlice, RStr, RVec};
use navlab_plugin_api::{
    self as api, AgentState, EpisodeInfo, ExplorationBox, Goal, MapView, MapperBox, PlanStatus,
    PlannerBox, PluginError, Role,
};

use crate::episodes::EpisodeSpec;
use crate::plugins::loader::{self, LoadedLibrary};
use crate::plugins::registry::{search_dirs, DirSource, Registry};
use crate::runtime::contract::{structure_problems, MapShape};
use crate::runtime::ffi_bridge;
use crate::scene::library::{LoadedScene, SceneLibrary};
use crate::scene::ClassId;
use crate::sim::agent::{self, Action, AgentConfig};
use crate::sim::camera::CameraConfig;
use crate::sim::detector::Detector;
use crate::sim::episode::SimEpisode;
use crate::sim::render::Renderer;

// ---------------------------------------------------------------------------------
// navlab plugins

/// `navlab plugins`: prints [`listing`] of the default search folders plus `extra`.
pub fn list(extra: &[PathBuf]) -> Result<()> {
    let dirs = search_dirs(extra);
    let reg = Registry::discover(&dirs);
    println!("Plugin folders, in search order:");
    for d in &dirs {
        let source = match d.source {
            DirSource::Flag => "--plugin-dir",
            DirSource::EnvVar => "NAVLAB_PLUGIN_PATH",
            DirSource::BinaryFolder => "the binary's folder; libnavlab_test_* skipped",
        };
        let missing = if d.path.is_dir() { "" } else { ", missing" };
        println!("  {} ({source}{missing})", d.path.display());
    }
    println!();
    print!("{}", listing(&reg));
    Ok(())
}

/// The registry as text: components, then shadowed components, then load failures.
pub fn listing(reg: &Registry) -> String {
    use fmt::Write;
    let mut out = String::new();
    let rows: Vec<[String; 5]> = reg
        .components
        .values()
        .map(|e| {
            let lib = &reg.libraries[e.library];
            [
                e.info.name.to_string(),
                e.info.role.name().to_string(),
                lib.manifest.version.to_string(),
                lib.path.display().to_string(),
                e.info.description.to_string(),
            ]
        })
        .collect();
    let _ = writeln!(
        out,
        "Components ({} from {} libraries):",
        rows.len(),
        reg.libraries.len()
    );
    if rows.is_empty() {
        let _ = writeln!(
            out,
            "  none (are the plugins built? `cargo build --workspace`, or pass --plugin-dir)"
        );
    } else {
        let header = [
            "name".to_string(),
            "role".into(),
            "version".into(),
            "library".into(),
            "description".into(),
        ];
        let mut widths = [0usize; 4];
        for r in std::iter::once(&header).chain(&rows) {
            for (w, cell) in widths.iter_mut().zip(r.iter()) {
                *w = (*w).max(cell.chars().count());
            }
        }
        for r in std::iter::once(&header).chain(&rows) {
            let _ = writeln!(
                out,
                "  {:<w0$}  {:<w1$}  {:<w2$}  {:<w3$}  {}",
                r[0],
                r[1],
                r[2],
                r[3],
                r[4],
                w0 = widths[0],
                w1 = widths[1],
                w2 = widths[2],
                w3 = widths[3],
            );
        }
    }
    let _ = writeln!(out, "\nShadowed components ({}):", reg.shadowed.len());
    if reg.shadowed.is_empty() {
        let _ = writeln!(out, "  none");
    }
    for s in &reg.shadowed {
        let _ = writeln!(
            out,
            "  {} `{}` in {} is hidden by the one in {}",
            s.role.name(),
            s.name,
            s.path.display(),
            s.by.display()
        );
    }
    let _ = writeln!(out, "\nLoad failures ({}):", reg.failures.len());
    if reg.failures.is_empty() {
        let _ = writeln!(out, "  none");
    }
    for f in &reg.failures {
        let _ = writeln!(out, "  {f}");
    }
    out
}

// ---------------------------------------------------------------------------------
// navlab plugins check

/// Default number of steps of the check's episode.
pub const DEFAULT_CHECK_STEPS: u32 = 30;

/// How `check` runs.
#[derive(Debug, Clone)]
pub struct CheckOptions {
    /// A house file; default: the workspace's `tests/fixtures/two_rooms.toml`, else
    /// the first house of the scenes folder.
    pub scene: Option<PathBuf>,
    pub steps: u32,
    pub seed: u64,
}

impl Default for CheckOptions {
    fn default() -> Self {
        CheckOptions {
            scene: None,
            steps: DEFAULT_CHECK_STEPS,
            seed: 1,
        }
    }
}

/// When a check failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Building the component from default parameters.
    New,
    Reset,
    Step(u32),
}

impl fmt::Display for Stage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Stage::New => write!(f, "new (default parameters)"),
            Stage::Reset => write!(f, "reset"),
            Stage::Step(s) => write!(f, "step {s}"),
        }
    }
}

/// The first failure of a component: when, and everything wrong at that point.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckFailure {
    pub stage: Stage,
    pub problems: Vec<String>,
}

/// One component's outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct ComponentReport {
    pub name: String,
    pub role: Role,
    /// Steps completed without a problem.
    pub steps_run: u32,
    pub failure: Option<CheckFailure>,
    /// Remarks that are not failures (a planner that stopped early, a policy that
    /// never proposed anything).
    pub notes: Vec<String>,
}

impl ComponentReport {
    pub fn passed(&self) -> bool {
        self.failure.is_none()
    }
}

/// What `check` found.
#[derive(Debug, Clone)]
pub struct CheckReport {
    pub path: PathBuf,
    /// The manifest's name, version and description.
    pub library: String,
    pub version: String,
    pub description: String,
    pub scene: PathBuf,
    pub steps: u32,
    /// Problems with the library as a whole (no components, duplicate names).
    pub library_problems: Vec<String>,
    pub components: Vec<ComponentReport>,
}

impl CheckReport {
    pub fn passed(&self) -> bool {
        self.library_problems.is_empty() && self.components.iter().all(|c| c.passed())
    }

    pub fn component(&self, name: &str) -> Option<&ComponentReport> {
        self.components.iter().find(|c| c.name == name)
    }

    pub fn failed(&self) -> impl Iterator<Item = &ComponentReport> {
        self.components.iter().filter(|c| !c.passed())
    }
}

impl fmt::Display for CheckReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "{}", self.path.display())?;
        writeln!(
            f,
            "  library {} {}: {}",
            self.library, self.version, self.description
        )?;
        writeln!(
            f,
            "  episode: up to {} steps in {}",
            self.steps,
            self.scene.display()
        )?;
        for p in &self.library_problems {
            writeln!(f, "  FAIL  library: {p}")?;
        }
        let w = self
            .components
            .iter()
            .map(|c| c.name.chars().count())
            .max()
            .unwrap_or(0);
        for c in &self.components {
            let head = format!(
                "  {}  {:<11} {:<w$}",
                if c.passed() { "PASS" } else { "FAIL" },
                c.role.name(),
                c.name
            );
            // Further lines start under the first line's message.
            let indent = " ".repeat(head.chars().count() + 2);
            match &c.failure {
                None => writeln!(f, "{head}  {} steps", c.steps_run)?,
                Some(fail) => {
                    let mut problems = fail.problems.iter();
                    let first = problems.next().map(String::as_str).unwrap_or("failed");
                    writeln!(f, "{head}  at {}: {first}", fail.stage)?;
                    for p in problems {
                        writeln!(f, "{indent}also: {p}")?;
                    }
                }
            }
            for n in &c.notes {
                writeln!(f, "{indent}note: {n}")?;
            }
        }
        let failed = self.failed().count();
        if self.passed() {
            writeln!(f, "PASS: all {} components conform", self.components.len())
        } else if failed > 0 {
            writeln!(
                f,
                "FAIL: {failed} of {} components failed",
                self.components.len()
            )
        } else {
            writeln!(f, "FAIL: the library itself has problems")
        }
    }
}

/// `navlab plugins check PATH`: prints the report; an error (non-zero exit) when
/// anything failed.
pub fn check_command(scenes_root: &Path, path: &Path, opts: &CheckOptions) -> Result<()> {
    let report = check(scenes_root, path, opts)?;
    print!("{report}");
    if !report.passed() {
        bail!(
            "{} does not pass the conformance check",
            report.path.display()
        );
    }
    Ok(())
}

/// Everything a check episode needs, built once per check.
struct World {
    lib: SceneLibrary,
    scene: LoadedScene,
    renderer: Renderer,
    detector: Detector,
    spec: EpisodeSpec,
    goal: ClassId,
    agent: AgentConfig,
    camera: CameraConfig,
}

impl World {
    fn build(scenes_root: &Path, opts: &CheckOptions) -> Result<World> {
        let lib = SceneLibrary::open(scenes_root)?;
        let scene_path = match &opts.scene {
            Some(p) => p.clone(),
            None => default_scene(&lib)?,
        };
        let scene = LoadedScene::load(&scene_path, &lib.classes)?;
        let camera = CameraConfig::default();
        let renderer = Renderer::new(&scene.solids, &lib.classes, camera)
            .with_context(|| format!("cannot render {}", scene_path.display()))?;
        let detector = Detector::new(lib.detector.clone(), &lib.classes)
            .map_err(anyhow::Error::msg)
            .with_context(|| format!("{}", lib.root.join("detector.toml").display()))?;
        let agent = AgentConfig::default();
        let start = roomiest_free_point(&scene, agent.radius).with_context(|| {
            format!(
                "{}: no free position for the agent to start from",
                scene_path.display()
            )
        })?;
        // Any goal class the house has and the start reaches; the check is about
        // the components' contracts, not about finding it.
        let goal = lib
            .classes
            .goal_classes()
            .find(|&c| scene.goals.shortest_path(c, start).is_some())
            .or_else(|| lib.classes.goal_classes().next())
            .with_context(|| format!("{}: no goal classes", lib.root.display()))?;
        let spec = EpisodeSpec {
            id: "plugins-check".into(),
            scene: scene.house.name.clone(),
            goal: lib.classes.name(goal).to_string(),
            group: lib.classes.group(goal),
            start,
            start_yaw: 0.0,
            geodesic: scene.goals.shortest_path(goal, start).unwrap_or(0.0),
        };
        Ok(World {
            lib,
            scene,
            renderer,
            detector,
            spec,
            goal,
            agent,
            camera,
        })
    }

    fn episode(&self, seed: u64) -> SimEpisode<'_> {
        SimEpisode::new(
            &self.scene,
            &self.renderer,
            &self.detector,
            self.agent.clone(),
            &self.spec,
            self.goal,
            seed,
        )
    }

    fn info(&self, seed: u64) -> EpisodeInfo {
        ffi_bridge::episode_info(
            &self.lib.classes,
            self.goal,
            &self.camera,
            &self.agent,
            seed,
        )
    }
}

/// The workspace's two-room fixture when it is there (a known, small house), else
/// the first house of the library.
fn default_scene(lib: &SceneLibrary) -> Result<PathBuf> {
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/two_rooms.toml");
    if fixture.is_file() {
        return Ok(fixture.canonicalize().unwrap_or(fixture));
    }
    let Some(first) = lib.names().next() else {
        bail!(
            "{} has no houses and the workspace fixture {} is missing; pass --scene FILE",
            lib.root.display(),
            fixture.display()
        );
    };
    Ok(lib.path_of(first)?.to_path_buf())
}

/// The free cell farthest from any blocked cell (ties: the first in row order), so
/// that the scripted actions have room to move.
fn roomiest_free_point(scene: &LoadedScene, radius: f64) -> Option<[f64; 2]> {
    let t = &scene.trav;
    let (w, h) = (t.geom.width, t.geom.height);
    // Breadth-first distance (in 4-connected steps) from the blocked cells.
    let mut dist = vec![u32::MAX; w * h];
    let mut queue = std::collections::VecDeque::new();
    for (k, &free) in t.free.iter().enumerate() {
        if !free {
            dist[k] = 0;
            queue.push_back(k);
        }
    }
    while let Some(k) = queue.pop_front() {
        let (i, j) = (k % w, k / w);
        let d = dist[k] + 1;
        let mut visit = |n: usize| {
            if dist[n] > d {
                dist[n] = d;
                queue.push_back(n);
            }
        };
        if i > 0 {
            visit(k - 1);
        }
        if i + 1 < w {
            visit(k + 1);
        }
        if j > 0 {
            visit(k - w);
        }
        if j + 1 < h {
            visit(k + w);
        }
    }
    let best = (0..w * h)
        .filter(|&k| t.free[k])
        .max_by_key(|&k| (dist[k], std::cmp::Reverse(k)))?;
    let p = t.geom.center(best % w, best / w);
    agent::disc_fits(p, radius, &scene.solids, t).then_some(p)
}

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

fn fail(stage: Stage, problem: impl Into<String>) -> CheckFailure {
    CheckFailure {
        stage,
        problems: vec![problem.into()],
    }
}

/// A plugin call's result, with a failure naming the call.
fn call<T>(stage: Stage, what: &str, r: RResult<T, PluginError>) -> Result<T, CheckFailure> {
    r.into_result()
        .map_err(|e| fail(stage, format!("{what} returned an error: {e}")))
}

/// The actions that drive the episode for mappers and exploration policies: look
/// around, walk a little, turn back, so that views and poses change.
const SCRIPT: [Action; 12] = [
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

fn build<T>(
    name: &str,
    f: extern "C" fn(RStr<'_>, RStr<'_>) -> RResult<T, PluginError>,
) -> Result<T, CheckFailure> {
    call(
        Stage::New,
        "construction with empty parameters",
        f(RStr::from_str(name), RStr::from_str("")),
    )
}

fn check_mapper(
    lib: &LoadedLibrary,
    name: &str,
    world: &World,
    opts: &CheckOptions,
    r: &mut ComponentReport,
) -> Result<(), CheckFailure> {
    let mut m: MapperBox = build(name, lib.module.new_mapper())?;
    let info = world.info(opts.seed);
    call(Stage::Reset, "reset", m.reset(&info))?;
    let mut ep = world.episode(opts.seed);
    let mut dets = Vec::new();
    let mut shape: Option<MapShape> = None;
    for step in 0..opts.steps {
        let stage = Stage::Step(step);
        {
            let sim_obs = ep.observe();
            let obs = ffi_bridge::observation(&sim_obs, &mut dets);
            call(stage, "update", m.update(&obs))?;
        }
        let view = call(stage, "map", m.map())?;
        let problems = map_problems(&view, shape.as_ref());
        if !problems.is_empty() {
            return Err(CheckFailure { stage, problems });
        }
        shape.get_or_insert_with(|| MapShape::of(&view));
        r.steps_run = step + 1;
        ep.act(SCRIPT[step as usize % SCRIPT.len()]);
    }
    Ok(())
}

/// Everything wrong with a mapper's map against the contract of `Mapper::map`
/// (and against the shape of the first step, when given): the structure the
/// runtime checks every step, plus every value (finite; obstacle and explored in
/// [0, 1]), which is too costly to scan every step of a run.
fn map_problems(v: &MapView<'_>, first: Option<&MapShape>) -> Vec<String> {
    let mut out = structure_problems(v, first);
    let arrays: [(&str, &RSlice<'_, f32>, bool); 3] = [
        ("obstacle", &v.obstacle, true),
        ("explored", &v.explored, true),
        ("semantic", &v.semantic, false),
    ];
    for (name, values, unit_range) in arrays {
        let values = values.as_slice();
        if let Some(k) = values.iter().position(|x| !x.is_finite()) {
            let n = values.iter().filter(|x| !x.is_finite()).count();
            out.push(format!(
                "{name}[{k}] is {} ({n} non-finite values in all); every value must be finite",
                values[k]
            ));
        } else if unit_range {
            if let Some(k) = values.iter().position(|x| !(0.0..=1.0).contains(x)) {
                out.push(format!(
                    "{name}[{k}] is {}; {name} values must be in [0, 1]",
                    values[k]
                ));
            }
        }
    }
    out
}

/// The map given to exploration policies and planners: `side × side` cells of 5 cm
/// centred on the episode start; explored and free within 2.5 m of the start,
/// unexplored beyond (so that there are frontiers), and a wall 1 m behind the start.
/// Built by [`synthetic_map`]; [`synthetic_view`] borrows it as a `MapView`.
pub struct SyntheticMap {
    pub side: u32,
    pub channels: u32,
    pub resolution: f32,
    pub obstacle: Vec<f32>,
    pub explored: Vec<f32>,
    pub semantic: Vec<f32>,
}

pub fn synthetic_map(channels: u32) -> SyntheticMap {
    let side = 160u32;
    let res = 0.05f32;
    let n = (side * side) as usize;
    let mut obstacle = vec![0.0; n];
    let mut explored = vec![0.0; n];
    let half = side as f32 * res / 2.0;
    for j in 0..side {
        for i in 0..side {
            let x = -half + (i as f32 + 0.5) * res;
            let y = -half + (j as f32 + 0.5) * res;
            let k = (j * side + i) as usize;
            if x * x + y * y <= 2.5 * 2.5 {
                explored[k] = 1.0;
            }
            if (-1.1..-1.0).contains(&x) && y.abs() <= 1.5 {
                obstacle[k] = 1.0;
            }
        }
    }
    SyntheticMap {
        side,
        channels,
        resolution: res,
        obstacle,
        explored,
        semantic: vec![0.0; n * channels as usize],
    }
}

pub fn synthetic_view(m: &SyntheticMap) -> MapView<'_> {
    let half = m.side as f32 * m.resolution / 2.0;
    MapView {
        width: m.side,
        height: m.side,
        channels: m.channels,
        resolution: m.resolution,
        origin: [-half, -half],
        obstacle: RSlice::from_slice(&m.obstacle),
        explored: RSlice::from_slice(&m.explored),
        semantic: RSlice::from_slice(&m.semantic),
    }
}

fn check_exploration(
    lib: &LoadedLibrary,
    name: &str,
    world: &World,
    opts: &CheckOptions,
    r: &mut ComponentReport,
) -> Result<(), CheckFailure> {
    let mut e: ExplorationBox = build(name, lib.module.new_exploration())?;
    let info = world.info(opts.seed);
    call(Stage::Reset, "reset", e.reset(&info))?;
    let map = synthetic_map(info.classes.len() as u32);
    let view = synthetic_view(&map);
    let mut ep = world.episode(opts.seed);
    let (mut collided, mut last) = (false, None);
    let mut proposed_any = false;
    let mut rejected = false;
    for step in 0..opts.steps {
        let stage = Stage::Step(step);
        let reading = ep.observe().gps_compass;
        let agent = ffi_bridge::agent_state(&reading, step, collided, last);
        let proposals: RVec<api::Frontier> = call(stage, "propose", e.propose(&view, &agent))?;
        let problems = frontier_problems(&view, &proposals);
        if !problems.is_empty() {
            return Err(CheckFailure { stage, problems });
        }
        if let Some(first) = proposals.first() {
            proposed_any = true;
            // Exercise `reject` once: it is part of the role.
            if !rejected {
                call(stage, "reject", e.reject(first))?;
                rejected = true;
            }
        }
        r.steps_run = step + 1;
        let a = SCRIPT[step as usize % SCRIPT.len()];
        collided = ep.act(a);
        last = Some(a);
    }
    if !proposed_any {
        r.notes.push(
            "never proposed a frontier, though the synthetic map has an unexplored ring 2.5 m around the start"
                .into(),
        );
    }
    Ok(())
}

/// What is wrong with a policy's proposals against the contract of
/// `ExplorationPolicy::propose`.
fn frontier_problems(map: &MapView<'_>, proposals: &[api::Frontier]) -> Vec<String> {
    let mut out = Vec::new();
    for (k, f) in proposals.iter().enumerate() {
        if !(f.distance.is_finite() && f.distance >= 0.0) {
            out.push(format!(
                "frontier {k} has distance {}; distances must be finite and >= 0 (drop unreachable frontiers)",
                f.distance
            ));
        }
        if f.target[0] >= map.width || f.target[1] >= map.height {
            out.push(format!(
                "frontier {k} targets cell {:?}, outside the {}×{} map",
                f.target, map.width, map.height
            ));
        }
        if !f.centroid.iter().all(|c| c.is_finite()) {
            out.push(format!(
                "frontier {k} has centroid {:?}; it must be finite",
                f.centroid
            ));
        }
    }
    out
}

fn check_planner(
    lib: &LoadedLibrary,
    name: &str,
    world: &World,
    opts: &CheckOptions,
    r: &mut ComponentReport,
) -> Result<(), CheckFailure> {
    let mut p: PlannerBox = build(name, lib.module.new_planner())?;
    let info = world.info(opts.seed);
    call(Stage::Reset, "reset", p.reset(&info))?;
    let map = synthetic_map(info.classes.len() as u32);
    let view = synthetic_view(&map);
    // A 3×3 goal 2 m ahead of the start, in the explored free area (far enough
    // for a few steps of planning before arrival).
    let Some(c) = view.cell(2.0, 0.0) else {
        return Err(fail(
            Stage::Reset,
            "internal: goal outside the synthetic map",
        ));
    };
    let goal = Goal {
        cells: (0..9)
            .map(|k| [c[0] + k % 3 - 1, c[1] + k / 3 - 1])
            .collect(),
        stop_on_arrival: true,
    };
    let mut ep = world.episode(opts.seed);
    let (mut collided, mut last) = (false, None);
    for step in 0..opts.steps {
        let stage = Stage::Step(step);
        let reading = ep.observe().gps_compass;
        let agent: AgentState = ffi_bridge::agent_state(&reading, step, collided, last);
        let plan = call(stage, "plan", p.plan(&view, &agent, &goal))?;
        r.steps_run = step + 1;
        if plan.status == PlanStatus::Unreachable {
            return Err(fail(
                stage,
                "plan reported Unreachable for a goal 2 m away across explored free space",
            ));
        }
        let a = ffi_bridge::to_sim_action(plan.action);
        if a == Action::Stop {
            r.notes
                .push(format!("stopped at step {step} ({:?})", plan.status));
            break;
        }
        collided = ep.act(a);
        last = Some(a);
    }
    Ok(())
}
