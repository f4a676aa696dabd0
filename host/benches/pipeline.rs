//! Per-call cost of the Neural SLAM + FBE components on realistic inputs, and the
//! cost of calling them through the plugin boundary.
//!
//! Inputs come from the simulator: a training-house episode of the "nearest
//! frontier" baseline (`scripts/experiments/exploration.rhai`) is driven for
//! [`DRIVE_STEPS`] steps by the runtime's own episode loop — render, detect,
//! `semantic_mapper`, `frontier`, the baseline's goal script, `fmm_planner`, act —
//! which leaves a real 480×480 map, agent pose and last 160×120 frame. Then, per
//! call:
//!
//! * `update`: `semantic_mapper` on the last frame (depth projection, height
//!   binning, ray fill, semantic votes);
//! * `propose`: `frontier` on the map;
//! * `plan_frontier` / `plan_object`: `fmm_planner` toward the farthest proposed
//!   frontier and toward an object seen on the map (stop goal).
//!
//! Each is measured twice: `static` calls the plugin type linked as an rlib,
//! `dynamic` calls the same component built by `cargo build --release` and loaded
//! from `target/release/*.so` through `Registry` (abi_stable trait object, guarded
//! by `catch_unwind`). Both mappers have seen the same frames (the static one by a
//! replay of the episode's actions), so they hold identical state; the maps are
//! checked equal.
//! Repeated calls do the same work: the mapper keeps the maximum over frames, so
//! re-applying the last frame changes nothing, and the planner and the frontier
//! policy recompute from the map each call.
//!
//! The `contract` group measures the runtime's per-step check of the map contract
//! (structure + a rotating 1/128 chunk of the values) beside the full scan.
//!
//! Besides criterion's figures, `--bench` also prints a paired estimate of the
//! boundary overhead: blocks of calls alternate static / dynamic, and the median
//! of the per-block time ratios is reported (robust to load drifting between
//! criterion's separate runs).
//!
//! Build the plugin libraries first (`cargo build --release`), then
//! `cargo bench -p navlab --bench pipeline --no-run` and run the printed
//! executable with `--bench`.

use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Instant;

use criterion::{criterion_group, criterion_main, Criterion};
use navlab::plugins::Registry;
use navlab::runtime::contract::{map_problems, sampled_value_problems, structure_problems};
use navlab::runtime::episode::{self, Components, EpisodeInputs, Trace};
use navlab::runtime::ffi_bridge::{episode_info, to_sim_action};
use navlab::runtime::run::{episode_seed, prepare, Prepared, RunOptions};
use navlab::sim::agent::AgentConfig;
use navlab::world::episode::SimEpisode;
use navlab_plugin_api::abi_stable::std_types::{RSlice, RVec};
use navlab_plugin_api::{
    self as api, Component, ExplorationBox, ExplorationPolicy, MapView, Mapper, MapperBox, Planner,
    PlannerBox,
};

use fmm_planner::{FmmPlanner, PlannerParams};
use frontier::FrontierExploration;
use semantic_mapper::SemanticMapper;

/// Steps driven before measuring.
const DRIVE_STEPS: u32 = 150;

/// An observation owned by the bench (the simulator's borrows its frame).
struct OwnedObs {
    width: u32,
    height: u32,
    rgb: Vec<u8>,
    depth: Vec<f32>,
    labels: Vec<u16>,
    detections: Vec<api::Detection>,
    pose: api::Pose2,
    goal_class: u16,
    step: u32,
}

impl OwnedObs {
    fn view(&self) -> api::Observation<'_> {
        api::Observation {
            width: self.width,
            height: self.height,
            rgb: RSlice::from_slice(&self.rgb),
            depth: RSlice::from_slice(&self.depth),
            labels: RSlice::from_slice(&self.labels),
            detections: RSlice::from_slice(&self.detections),
            pose: self.pose,
            goal_class: self.goal_class,
            step: self.step,
        }
    }
}

struct Static {
    mapper: SemanticMapper,
    exploration: FrontierExploration,
    planner: FmmPlanner,
}

struct Dynamic {
    mapper: MapperBox,
    exploration: ExplorationBox,
    planner: PlannerBox,
}

fn ok<T>(r: api::abi_stable::std_types::RResult<T, api::PluginError>) -> T {
    r.into_result().expect("plugin call")
}

impl Dynamic {
    fn map(&self) -> MapView<'_> {
        ok(self.mapper.map())
    }
}

/// The state left after the drive, and the goals to plan toward.
struct Fixture {
    episode: String,
    obs: OwnedObs,
    agent: api::AgentState,
    far_frontier: api::Goal,
    far_distance: f32,
    object_goal: api::Goal,
    object_class: String,
    object_away: f32,
    frontiers: usize,
    s: Static,
    d: Dynamic,
}

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// `target/release/`: the bench runs from `target/release/deps/`.
fn library_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("current exe");
    let deps = exe.parent().expect("exe folder");
    deps.parent().expect("target/release").to_path_buf()
}

fn copy_obs(o: &navlab::world::episode::Observation<'_>) -> OwnedObs {
    OwnedObs {
        width: o.frame.width as u32,
        height: o.frame.height as u32,
        rgb: o.frame.rgb.clone(),
        depth: o.frame.depth.clone(),
        labels: o.detections.labels.clone(),
        detections: o
            .detections
            .detections
            .iter()
            .map(|d| api::Detection {
                class: d.class.0,
                confidence: d.confidence,
                pixels: d.pixels,
                bbox: d.bbox,
            })
            .collect(),
        pose: api::Pose2 {
            x: o.gps_compass.gps[0] as f32,
            y: o.gps_compass.gps[1] as f32,
            yaw: o.gps_compass.compass as f32,
        },
        goal_class: o.goal.0,
        step: o.step,
    }
}

/// Cells of semantic channel `c` at or above 0.5.
fn cells_of(map: &MapView<'_>, c: u32) -> Vec<[u32; 2]> {
    let w = map.width;
    map.channel(c)
        .iter()
        .enumerate()
        .filter(|(_, &v)| v >= 0.5)
        .map(|(k, _)| [k as u32 % w, k as u32 / w])
        .collect()
}

fn same_map(a: &MapView<'_>, b: &MapView<'_>) -> bool {
    a.width == b.width
        && a.height == b.height
        && a.obstacle.as_slice() == b.obstacle.as_slice()
        && a.explored.as_slice() == b.explored.as_slice()
        && a.semantic.as_slice() == b.semantic.as_slice()
}

/// Drives one episode of the baseline for [`DRIVE_STEPS`] steps through the
/// runtime's own episode loop (`runtime::episode::run`, the goal script included)
/// with the loaded components, then replays its actions in a fresh simulator
/// episode into the statically linked mapper, so that both mappers have seen the
/// same frames. Exploration and planner are built fresh on both sides (no
/// blacklist, no collision marks), so both sides hold identical state. `None` if
/// the episode ended earlier (the agent stopped at its goal).
fn drive(prep: &Prepared, reg: &Registry, e: &navlab::episodes::EpisodeSpec) -> Option<Fixture> {
    let b = &prep.exp.baselines[0];
    let seed = episode_seed(prep.seed, &e.id);
    let goal = prep.goal_class(e);
    let ctx = &prep.contexts[&e.scene];
    let info = episode_info(
        &prep.lib.classes,
        goal,
        ctx.renderer.camera(),
        &prep.opts.agent,
        seed,
    );
    let agent_cfg = AgentConfig {
        max_steps: DRIVE_STEPS,
        ..prep.opts.agent.clone()
    };
    let inputs = EpisodeInputs {
        ctx,
        classes: &prep.lib.classes,
        class_names: &prep.class_names,
        detector: &prep.detectors[0].0,
        agent: &agent_cfg,
        spec: e,
        goal,
        baseline: b,
        policy: &prep.policies[0],
        seed,
    };
    let mut comps = Components::build(reg, b).expect("the baseline's components");
    let mut trace = Trace::default();
    let (rec, errored) = episode::run(&inputs, Some(&mut comps), Some(&mut trace), None);
    assert!(!errored, "{}: {:?}", e.id, rec.error);
    if rec.steps < DRIVE_STEPS {
        eprintln!("{}: ended before {DRIVE_STEPS} steps, next episode", e.id);
        return None;
    }

    let mut s = Static {
        mapper: SemanticMapper::new(Default::default()).unwrap(),
        exploration: FrontierExploration::new(Default::default()).unwrap(),
        // Field reuse off: the bench calls plan again and again on one state, which
        // a reused field would answer without solving; a step is measured whole.
        planner: FmmPlanner::new(PlannerParams {
            reuse_field: false,
            ..Default::default()
        })
        .unwrap(),
    };
    let mut d = Dynamic {
        mapper: comps.mapper,
        exploration: reg
            .exploration(&b.exploration.name, &b.exploration.params)
            .unwrap(),
        planner: reg.planner(&b.planner.name, "reuse_field = false").unwrap(),
    };
    s.mapper.reset(&info).unwrap();
    s.exploration.reset(&info).unwrap();
    s.planner.reset(&info).unwrap();
    ok(d.exploration.reset(&info));
    ok(d.planner.reset(&info));

    let mut sim = SimEpisode::new(
        &ctx.scene,
        &ctx.renderer,
        &prep.detectors[0].0,
        agent_cfg.clone(),
        e.start(),
        goal,
        seed,
    );
    let mut collided = false;
    for &a in &trace.actions {
        let obs = copy_obs(&sim.observe());
        s.mapper.update(&obs.view()).unwrap();
        collided = sim.act(to_sim_action(a));
    }
    // The frame at DRIVE_STEPS, which neither side has seen yet.
    let obs = copy_obs(&sim.observe());
    s.mapper.update(&obs.view()).unwrap();
    ok(d.mapper.update(&obs.view()));
    let agent = api::AgentState {
        pose: obs.pose,
        step: obs.step,
        collided,
        last_action: trace
            .actions
            .last()
            .copied()
            .unwrap_or(api::Action::TurnLeft),
    };
    fixture(e, obs, agent, s, d, &prep.class_names)
}

fn fixture(
    e: &navlab::episodes::EpisodeSpec,
    obs: OwnedObs,
    agent: api::AgentState,
    mut s: Static,
    d: Dynamic,
    class_names: &[String],
) -> Option<Fixture> {
    let map = s.mapper.map();
    assert!(same_map(&map, &d.map()), "static and dynamic maps differ");
    let fs = s.exploration.propose(&map, &agent).unwrap();
    let far = fs
        .iter()
        .max_by(|a, b| a.distance.total_cmp(&b.distance))
        .copied();
    let Some(far) = far else {
        eprintln!(
            "{}: no frontier left after {DRIVE_STEPS} steps, next episode",
            e.id
        );
        return None;
    };
    // The goal object if mapped, else the mapped object class farthest from the
    // agent (nearest cell), so that the planner has a way to go.
    let a = [agent.pose.x, agent.pose.y];
    let away = |c: u32| {
        cells_of(&map, c)
            .iter()
            .map(|&k| {
                let p = map.center(k);
                (p[0] - a[0]).hypot(p[1] - a[1])
            })
            .fold(f32::INFINITY, f32::min)
    };
    let class = if !cells_of(&map, obs.goal_class as u32).is_empty() {
        obs.goal_class as u32
    } else {
        (0..map.channels)
            .filter(|&c| !cells_of(&map, c).is_empty())
            .max_by(|&x, &y| away(x).total_cmp(&away(y)))
            .unwrap_or(0)
    };
    let cells = cells_of(&map, class);
    if cells.is_empty() {
        eprintln!(
            "{}: no object on the map after {DRIVE_STEPS} steps, next episode",
            e.id
        );
        return None;
    }
    let frontiers = fs.len();
    Some(Fixture {
        episode: e.id.clone(),
        obs,
        agent,
        far_frontier: api::Goal {
            cells: vec![far.target].into(),
            stop_on_arrival: false,
            approach_radius: 0.0,
        },
        far_distance: far.distance,
        object_goal: api::Goal {
            cells: cells.into(),
            stop_on_arrival: true,
            approach_radius: navlab::script::goal_policy::DEFAULT_APPROACH_RADIUS,
        },
        object_class: class_names[class as usize].clone(),
        object_away: away(class),
        frontiers,
        s,
        d,
    })
}

fn setup() -> Fixture {
    let root = workspace();
    let libs = library_dir();
    let opts = RunOptions {
        episodes_per_group: Some(8),
        plugin_dirs: vec![libs.clone()],
        ..RunOptions::default()
    };
    let prep = prepare(
        &root.join("scenes"),
        &root.join("scripts/experiments/exploration.rhai"),
        opts,
    )
    .expect("prepare exploration.rhai (run `cargo build --release` first)");
    // The dynamic side: only the libraries `cargo build --release` put there.
    let reg = Registry::discover(std::slice::from_ref(&libs));
    for name in ["semantic_mapper", "frontier", "fmm_planner"] {
        assert!(
            reg.libraries
                .iter()
                .any(|l| l.manifest.components.iter().any(|c| c.name == name)),
            "{name} not found in {}; run `cargo build --release` first",
            libs.display()
        );
    }
    let f = prep
        .episodes
        .iter()
        .filter(|e| e.scene.starts_with("train_"))
        .find_map(|e| drive(&prep, &reg, e))
        .expect("a training episode that lasts the drive");
    let map = f.s.mapper.map();
    let explored = map.explored.iter().filter(|&&v| v >= 0.5).count();
    let obstacle = map.obstacle.iter().filter(|&&v| v >= 0.5).count();
    let w = map.width as usize;
    let (mut lo, mut hi) = ([usize::MAX; 2], [0usize; 2]);
    for (k, _) in map.explored.iter().enumerate().filter(|(_, &v)| v >= 0.5) {
        let (i, j) = (k % w, k / w);
        lo = [lo[0].min(i), lo[1].min(j)];
        hi = [hi[0].max(i + 1), hi[1].max(j + 1)];
    }
    eprintln!(
        "fixture: {} after {DRIVE_STEPS} steps; {}x{} map, {explored} explored and {obstacle} obstacle cells, explored box {}x{}; \
         {} frontiers, farthest {:.2} m; object goal `{}` ({} cells, nearest {:.2} m away); {} detections in the last frame; libraries from {}",
        f.episode,
        map.width,
        map.height,
        hi[0] - lo[0],
        hi[1] - lo[1],
        f.frontiers,
        f.far_distance,
        f.object_class,
        f.object_goal.cells.len(),
        f.object_away,
        f.obs.detections.len(),
        libs.display()
    );
    f
}

/// The three calls, on either side, as closures over the fixture.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Call {
    Update,
    Propose,
    PlanFrontier,
    PlanObject,
}

impl Call {
    const ALL: [Call; 4] = [
        Call::Update,
        Call::Propose,
        Call::PlanFrontier,
        Call::PlanObject,
    ];
    fn name(self) -> &'static str {
        match self {
            Call::Update => "semantic_mapper update",
            Call::Propose => "frontier propose",
            Call::PlanFrontier => "fmm_planner plan (far frontier)",
            Call::PlanObject => "fmm_planner plan (object goal)",
        }
    }
    fn id(self) -> &'static str {
        match self {
            Call::Update => "update",
            Call::Propose => "propose",
            Call::PlanFrontier => "plan_frontier",
            Call::PlanObject => "plan_object",
        }
    }
}

fn call_static(f: &mut Fixture, c: Call) {
    let o = f.obs.view();
    match c {
        Call::Update => f.s.mapper.update(black_box(&o)).unwrap(),
        Call::Propose => {
            let map = f.s.mapper.map();
            let r: RVec<api::Frontier> =
                f.s.exploration.propose(black_box(&map), &f.agent).unwrap();
            black_box(r.len());
        }
        Call::PlanFrontier | Call::PlanObject => {
            let g = if c == Call::PlanFrontier {
                &f.far_frontier
            } else {
                &f.object_goal
            };
            let map = f.s.mapper.map();
            black_box(f.s.planner.plan(black_box(&map), &f.agent, g).unwrap());
        }
    }
}

fn call_dynamic(f: &mut Fixture, c: Call) {
    let o = f.obs.view();
    match c {
        Call::Update => ok(f.d.mapper.update(black_box(&o))),
        Call::Propose => {
            let map = ok(f.d.mapper.map());
            let r = ok(f.d.exploration.propose(black_box(&map), &f.agent));
            black_box(r.len());
        }
        Call::PlanFrontier | Call::PlanObject => {
            let g = if c == Call::PlanFrontier {
                &f.far_frontier
            } else {
                &f.object_goal
            };
            let map = ok(f.d.mapper.map());
            black_box(ok(f.d.planner.plan(black_box(&map), &f.agent, g)));
        }
    }
}

/// Median of per-block dynamic/static time ratios; blocks alternate which side
/// goes first.
fn paired_overhead(f: &mut Fixture, c: Call, rounds: usize, per_block: usize) -> (f64, f64, f64) {
    let mut ratios = Vec::with_capacity(rounds);
    let (mut ts, mut td) = (Vec::new(), Vec::new());
    for r in 0..rounds {
        let time = |f: &mut Fixture, dynamic: bool| {
            let t = Instant::now();
            for _ in 0..per_block {
                if dynamic {
                    call_dynamic(f, c)
                } else {
                    call_static(f, c)
                }
            }
            t.elapsed().as_secs_f64() / per_block as f64
        };
        let (s, d) = if r % 2 == 0 {
            let s = time(f, false);
            (s, time(f, true))
        } else {
            let d = time(f, true);
            (time(f, false), d)
        };
        ratios.push(d / s);
        ts.push(s);
        td.push(d);
    }
    let med = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    (med(&mut ratios), med(&mut ts), med(&mut td))
}

fn bench(c: &mut Criterion) {
    let mut f = setup();
    // Both sides answer the same on the fixture.
    for g in [&f.far_frontier, &f.object_goal] {
        let map = f.s.mapper.map();
        let p = f.s.planner.plan(&map, &f.agent, g).unwrap();
        let dmap = ok(f.d.mapper.map());
        let dp = ok(f.d.planner.plan(&dmap, &f.agent, g));
        assert_eq!(p, dp);
        eprintln!(
            "plan toward {} goal: {:?} {:?}",
            if g.stop_on_arrival {
                "object"
            } else {
                "frontier"
            },
            p.status,
            p.action
        );
    }
    let mut group = c.benchmark_group("pipeline");
    for call in Call::ALL {
        group.bench_function(format!("static/{}", call.id()), |b| {
            b.iter(|| call_static(&mut f, call))
        });
        group.bench_function(format!("dynamic/{}", call.id()), |b| {
            b.iter(|| call_dynamic(&mut f, call))
        });
    }
    group.finish();

    // The runtime's per-step map contract (runtime::contract) on the fixture's
    // 480×480 map with every semantic channel: the structure plus a rotating 1/128
    // chunk of the values, against the full value scan of `plugins check`.
    let mut group = c.benchmark_group("contract");
    let map = f.s.mapper.map();
    let mut step = 0u32;
    group.bench_function("per_step", |b| {
        b.iter(|| {
            step = step.wrapping_add(1);
            let mut p = structure_problems(black_box(&map), None);
            p.extend(sampled_value_problems(black_box(&map), step));
            black_box(p)
        })
    });
    group.bench_function("full_scan", |b| {
        b.iter(|| black_box(map_problems(black_box(&map), None)))
    });
    group.finish();

    if std::env::args().any(|a| a == "--bench") {
        eprintln!("paired overhead (median of per-block dynamic/static ratios):");
        for call in Call::ALL {
            // About 2 s per call kind whatever its cost.
            let t = Instant::now();
            call_static(&mut f, call);
            let one = t.elapsed().as_secs_f64().max(1e-6);
            let per_block = ((0.02 / one) as usize).clamp(1, 10_000);
            let (r, s, d) = paired_overhead(&mut f, call, 50, per_block);
            eprintln!(
                "  {:34} static {:9.1} µs  dynamic {:9.1} µs  overhead {:+.2} %",
                call.name(),
                s * 1e6,
                d * 1e6,
                (r - 1.0) * 100.0
            );
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
