//! One driver per role: build the component from default parameters, reset it,
//! and run it for the check's steps, stopping at the first contract violation.

use navlab_plugin_api::abi_stable::std_types::RVec;
use navlab_plugin_api::{
    self as api, AgentState, ExplorationBox, Goal, MapperBox, PlanStatus, PlannerBox,
};

use super::report::{CheckFailure, CheckOptions, ComponentReport, Stage};
use super::setup::World;
use super::synthetic::{synthetic_map, synthetic_view};
use super::{build, call, fail, SCRIPT};
use crate::plugins::loader::LoadedLibrary;
use crate::runtime::contract::{frontier_problems, map_problems, MapShape};
use crate::runtime::ffi_bridge;
use crate::sim::agent::Action;

pub(super) fn check_mapper(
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
    // As the runtime observes for it: without the colour image when the mapper
    // says it reads none, so that a wrong declaration fails here.
    ep.set_colour(lib.mapper_reads_rgb(name));
    let mut dets = Vec::new();
    let mut shape: Option<MapShape> = None;
    // Explored cells (≥ 0.5, as every reader counts them) after the first and the
    // last update: looking around and walking must reveal something.
    let (mut first, mut last) = (None, 0usize);
    for step in 0..opts.steps {
        let stage = Stage::Step(step);
        let pose = {
            let sim_obs = ep.observe();
            let obs = ffi_bridge::observation(&sim_obs, &mut dets);
            call(stage, "update", m.update(&obs))?;
            obs.pose
        };
        let view = call(stage, "map", m.map())?;
        let mut problems = map_problems(&view, shape.as_ref());
        if view.cell(pose.x, pose.y).is_none() {
            problems.push(format!(
                "the map does not cover the agent at ({:.2}, {:.2}) m (episode frame): a {}×{} map \
                 of {} m cells from ({}, {}) — centre it on the start and make it reach \
                 HOUSE_REACH_M",
                pose.x, pose.y, view.width, view.height, view.resolution, view.origin[0], view.origin[1]
            ));
        }
        if !problems.is_empty() {
            return Err(CheckFailure { stage, problems });
        }
        let (ri, rj) = view.bounds_ranges();
        let explored = rj
            .flat_map(|j| ri.clone().map(move |i| (i, j)))
            .filter(|&(i, j)| view.explored[view.index(i, j)] >= 0.5)
            .count();
        first.get_or_insert(explored);
        last = explored;
        shape = Some(MapShape::of(&view));
        r.steps_run = step + 1;
        ep.act(SCRIPT[step as usize % SCRIPT.len()]);
    }
    if let Some(first) = first {
        if opts.steps > 1 && last <= first {
            return Err(fail(
                Stage::Step(opts.steps - 1),
                format!(
                    "the explored area did not grow over {} steps of looking around and walking \
                     ({first} explored cells after the first update, {last} after the last; a \
                     cell counts as explored at ≥ 0.5)",
                    opts.steps
                ),
            ));
        }
    }
    Ok(())
}

pub(super) fn check_exploration(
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

pub(super) fn check_planner(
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
        approach_radius: crate::script::goal_policy::DEFAULT_APPROACH_RADIUS,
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
