//! One episode of one baseline: the simulator, the three plugin components and the
//! goal script, stepped together.
//!
//! Each step: observe → `Mapper::update` → (every `decide_every` steps, or when the
//! current goal is reached or unreachable) `ExplorationPolicy::propose` and the
//! script's `decide` → `Planner::plan` → act. An error from a component or the
//! script ends the episode as errored; its measures are those of the moment it
//! ended, and the run goes on.

use std::collections::VecDeque;
use std::sync::Arc;

use abi_stable::std_types::RResult;
use nav_common::projection::Projector;
use nav_common::semantic::{Camera, DetectorParams};
use navlab_plugin_api as api;
use navlab_plugin_api::{ExplorationBox, MapperBox, PlannerBox};

use super::baseline::BaselineSpec;
use super::contract::{frontier_problems, sampled_value_problems, structure_problems, MapShape};
use super::ffi_bridge;
use super::stages::{Laps, Stage, StageTimes};
use super::stop_rule::{Claim, FrameView, RejectedCells, StopRule, Verdict};
use crate::episodes::EpisodeSpec;
use crate::eval::goal_steps::holds_any;
use crate::eval::{
    EpisodeError, EpisodeRecord, ErrorKind, GoalKind, GoalSteps, Outcome, StopCause,
};
use crate::plugins::Registry;
use crate::scene::{ClassId, ClassTable};
use crate::script::map_snapshot::Masked;
use crate::script::{CloseView, Decision, DecisionState, GoalPolicy, MapSnapshot, Memory};
use crate::sim::agent::AgentConfig;
use crate::sim::camera::CameraConfig;
use crate::sim::detector::Detector;
use crate::sim::render::Renderer;
use crate::world::episode::{EpisodeResult, SimEpisode, NEAR_GOAL_DISTANCE};

use super::trace::{goal_instances, snapshot};
pub use super::trace::{
    DecisionNote, FinalMap, GoalInstance, Snapshot, SnapshotMap, Snapshots, Trace,
};
use crate::world::LoadedScene;

/// A scene with its renderer, shared by every worker.
pub struct SceneContext {
    pub scene: LoadedScene,
    pub renderer: Renderer,
}

/// The three components of a baseline, built from the registry.
pub struct Components {
    pub mapper: MapperBox,
    pub exploration: ExplorationBox,
    pub planner: PlannerBox,
    /// The mapper reads the colour image (`Mapper::READS_RGB`): without it the
    /// simulator renders depth and instances only.
    pub reads_rgb: bool,
}

impl Components {
    pub fn build(reg: &Registry, b: &BaselineSpec) -> Result<Self, String> {
        let mapper = reg.mapper(&b.mapper.name, &b.mapper.params);
        let exploration = reg.exploration(&b.exploration.name, &b.exploration.params);
        let planner = reg.planner(&b.planner.name, &b.planner.params);
        let reads_rgb = reg.mapper_reads_rgb(&b.mapper.name).unwrap_or(true);
        let mut errors = Vec::new();
        let (m, e, p) = (
            mapper.map_err(|e| errors.push(e.to_string())).ok(),
            exploration.map_err(|e| errors.push(e.to_string())).ok(),
            planner.map_err(|e| errors.push(e.to_string())).ok(),
        );
        match (m, e, p) {
            (Some(mapper), Some(exploration), Some(planner)) => Ok(Components {
                mapper,
                exploration,
                planner,
                reads_rgb,
            }),
            _ => Err(format!("baseline `{}`: {}", b.name, errors.join("; "))),
        }
    }
}

/// Everything an episode needs besides its components.
pub struct EpisodeInputs<'a> {
    pub ctx: &'a SceneContext,
    pub classes: &'a ClassTable,
    pub class_names: &'a Arc<Vec<String>>,
    pub detector: &'a Detector,
    pub agent: &'a AgentConfig,
    pub spec: &'a EpisodeSpec,
    pub goal: ClassId,
    pub baseline: &'a BaselineSpec,
    pub policy: &'a GoalPolicy,
    pub seed: u64,
}

/// A plugin call's result; its error ends the episode as a plugin error.
fn ok<T>(r: RResult<T, api::PluginError>, what: &str) -> Result<T, EpisodeError> {
    r.into_result()
        .map_err(|e| EpisodeError::new(ErrorKind::Plugin, format!("{what}: {e}")))
}

fn contract(what: &str, problems: &[String]) -> EpisodeError {
    EpisodeError::new(
        ErrorKind::Contract,
        format!("{what} breaks the plugin contract: {}", problems.join("; ")),
    )
}

/// Runs one episode. `comps` is `None` when the components could not be built (the
/// episode is then recorded as errored); after an error the caller should rebuild
/// them, since a failed component may be in any state. With `stages`, the time of
/// each stage is added to it (`runtime::stages`).
pub fn run(
    inp: &EpisodeInputs<'_>,
    comps: Option<&mut Components>,
    trace: Option<&mut Trace>,
    stages: Option<&mut StageTimes>,
) -> (EpisodeRecord, bool) {
    let mut laps = Laps::new(stages.is_some());
    let mut sim = SimEpisode::new(
        &inp.ctx.scene,
        &inp.ctx.renderer,
        inp.detector,
        inp.agent.clone(),
        inp.spec.start(),
        inp.goal,
        inp.seed,
    );
    let mut stopped = None;
    let mut rejected_stops = 0;
    let mut goal_steps = None;
    // A colour image only for a mapper that reads it, or for the trace's
    // snapshots.
    let snapshots = trace.as_ref().is_some_and(|t| t.snapshots.is_some());
    sim.set_colour(snapshots || comps.as_ref().is_none_or(|c| c.reads_rgb));
    let mut error = match comps {
        None => Some(EpisodeError::new(
            ErrorKind::Plugin,
            "components could not be built",
        )),
        Some(c) => match drive(
            inp,
            c,
            &mut sim,
            trace,
            &mut rejected_stops,
            goal_steps.insert(GoalSteps::default()),
            &mut laps,
        ) {
            Ok(s) => {
                stopped = s;
                None
            }
            Err(e) => Some(e),
        },
    };
    // An episode the ground truth cannot score still gets a record: a failure,
    // with what the agent did, and the reason.
    let r = sim.result().unwrap_or_else(|e| {
        error.get_or_insert(EpisodeError::new(ErrorKind::Simulator, e.to_string()));
        EpisodeResult {
            steps: sim.step_count(),
            called_stop: false,
            path_length: sim.path_length(),
            collisions: sim.collisions(),
            final_distance: None,
            success: false,
            spl: 0.0,
            dts: None,
        }
    });
    let (outcome, stop_cause) = classify(error.is_some(), stopped, &r, &sim);
    laps.lap(Stage::Score);
    if let Some(times) = stages {
        laps.times.steps = r.steps as u64;
        laps.times.episodes = 1;
        times.add(&laps.times);
    }
    let seen = sim.sightings();
    let rec = EpisodeRecord {
        baseline: inp.baseline.name.clone(),
        episode: inp.spec.id.clone(),
        scene: inp.spec.scene.clone(),
        goal: inp.spec.goal.clone(),
        group: inp.spec.group,
        success: r.success,
        spl: r.spl,
        dts: r.dts,
        steps: r.steps,
        path_length: r.path_length,
        collisions: r.collisions,
        error: error.clone(),
        seed: inp.seed,
        outcome,
        stop_cause,
        first_in_view: seen.in_view,
        first_detected: seen.detected,
        first_mapped: seen.mapped,
        rejected_stops,
        goal_steps,
    };
    (rec, error.is_some())
}

/// How an episode ended and, for a wrong stop, what lay at the stopping point:
/// a goal instance within [`NEAR_GOAL_DISTANCE`] (the class distance of Success),
/// else the nearest wrong goal label around the agent
/// ([`SimEpisode::wrong_label_here`]), else nothing.
fn classify(
    errored: bool,
    stopped: Option<StopSource>,
    r: &EpisodeResult,
    sim: &SimEpisode<'_>,
) -> (Outcome, Option<StopCause>) {
    let outcome = match stopped {
        _ if errored => Outcome::Errored,
        _ if r.success => Outcome::Success,
        Some(StopSource::Planner) => Outcome::WrongStop,
        Some(StopSource::Policy) => Outcome::GaveUp,
        None => Outcome::Timeout,
    };
    let cause = (outcome == Outcome::WrongStop).then(|| {
        if r.final_distance.is_some_and(|d| d <= NEAR_GOAL_DISTANCE) {
            StopCause::NearGoal
        } else {
            match sim.wrong_label_here() {
                Some(l) if l.confused => StopCause::ConfusedLabel,
                Some(_) => StopCause::FalsePositive,
                None => StopCause::Nothing,
            }
        }
    });
    (outcome, cause)
}

/// Who called STOP.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum StopSource {
    /// The planner said STOP: it reached a stop goal (`go_to(cells, true)`), or
    /// stops on its own (a random walk).
    Planner,
    /// The policy decided `stop()`.
    Policy,
}

struct Current {
    goal: api::Goal,
    frontier: Option<api::Frontier>,
    /// A `look_at` point: the agent turns, the planner is not asked.
    look_at: Option<[f32; 2]>,
    /// Turns taken toward `look_at`.
    turns: u32,
    chosen_at: u32,
    kind: &'static str,
    /// An approach goal whose cells hold no goal instance (ground truth, for
    /// `GoalSteps::empty_approach`; false for every other kind).
    empty: bool,
}

impl Current {
    /// What the steps spent on this goal are charged to.
    fn goal_kind(&self) -> GoalKind {
        match (self.kind, self.goal.stop_on_arrival) {
            ("explore", _) => GoalKind::Explore,
            ("look_at", _) => GoalKind::Look,
            (_, true) => GoalKind::Target,
            (_, false) => GoalKind::Approach,
        }
    }

    /// Whether `other` is the same goal (a decision that kept it).
    fn same_goal(&self, other: &Current) -> bool {
        self.kind == other.kind
            && self.goal.stop_on_arrival == other.goal.stop_on_arrival
            && self.goal.cells == other.goal.cells
            && self.look_at == other.look_at
    }
}

/// Which way to turn to face `target` from `pose`, or `None` if it is faced: its
/// bearing is within `max(hfov / 4, turn / 2)` (see `script::goal_policy`, look_at),
/// or it lies within `near` metres.
pub(super) fn face_turn(
    pose: &api::Pose2,
    target: [f32; 2],
    hfov_deg: f32,
    turn_deg: f32,
    near: f32,
) -> Option<api::Action> {
    let (dx, dy) = (target[0] - pose.x, target[1] - pose.y);
    if dx.hypot(dy) <= near {
        return None;
    }
    let mut b = dy.atan2(dx) - pose.yaw;
    while b > std::f32::consts::PI {
        b -= std::f32::consts::TAU;
    }
    while b < -std::f32::consts::PI {
        b += std::f32::consts::TAU;
    }
    let tol = (hfov_deg / 4.0).max(turn_deg / 2.0).to_radians() + 1e-4;
    if b.abs() <= tol {
        None
    } else if b > 0.0 {
        Some(api::Action::TurnLeft)
    } else {
        Some(api::Action::TurnRight)
    }
}

/// One step of the stop rule's look at `claim`, on the simulator's last
/// observation (seen at `pose` on a map of `resolution`).
fn look(
    claim: &mut Claim,
    sim: &SimEpisode<'_>,
    inp: &EpisodeInputs<'_>,
    pose: &api::Pose2,
    resolution: f32,
) -> Verdict {
    let (frame, dets) = sim.last_view();
    let view = FrameView {
        width: frame.width,
        height: frame.height,
        labels: &dets.labels,
        depth: &frame.depth,
        detections: &dets.detections,
        goal: inp.goal,
        camera: inp.ctx.renderer.camera(),
    };
    claim.look(&view, pose, inp.agent.turn_deg as f32, resolution / 2.0)
}

/// The projection of `camera`'s depth frames for [`CloseView::record`]: the
/// `semantic_mapper`'s own, from the camera as plugins are told it (only its
/// geometry and depth range matter there).
fn close_view_projector(camera: &CameraConfig) -> Projector {
    let cam = Camera::from(&ffi_bridge::camera_info(camera));
    Projector::new(DetectorParams::default().config(cam).projection)
}

/// Steps the episode to its end. `rejected_stops` counts the STOPs the verified
/// stop rule refused, `goal_steps` where the steps went (both kept when an error
/// ends the episode).
fn drive(
    inp: &EpisodeInputs<'_>,
    c: &mut Components,
    sim: &mut SimEpisode<'_>,
    mut trace: Option<&mut Trace>,
    rejected_stops: &mut u32,
    goal_steps: &mut GoalSteps,
    laps: &mut Laps,
) -> Result<Option<StopSource>, EpisodeError> {
    let info = ffi_bridge::episode_info(
        inp.classes,
        inp.goal,
        inp.ctx.renderer.camera(),
        inp.agent,
        inp.seed,
    );
    ok(c.mapper.reset(&info), "mapper reset")?;
    ok(c.exploration.reset(&info), "exploration reset")?;
    ok(c.planner.reset(&info), "planner reset")?;
    let mut current: Option<Current> = None;
    let mut collided = false;
    let mut last_action = api::Action::TurnLeft;
    let mut recent: VecDeque<(u16, f32, u32, u32)> = VecDeque::new();
    let memory = Memory::default();
    let mut shape: Option<MapShape> = None;
    let mut dets: Vec<api::Detection> = Vec::new();
    let mut stopped = None;
    // The verified stop rule's look in progress, and what it rejected so far.
    let mut claim: Option<Claim> = None;
    let mut rejected = RejectedCells::default();
    let mut masked: Option<Masked> = None;
    if let Some(t) = trace.as_deref_mut() {
        t.goal_instances = goal_instances(&inp.ctx.scene, inp.goal, inp.spec.start());
    }
    // The last frame seen, kept only for snapshots: (step, width, height, rgb).
    let mut last_view: Option<(u32, u32, u32, Vec<u8>)> = None;
    // What the camera has seen from how close, for the policy's `seen_within`
    // (sized at the first map; the map keeps its shape, `check_map`); only for
    // policies that can ask, as it costs a projection of every frame.
    let projector = inp
        .policy
        .uses_close_view(&inp.baseline.goal_params)
        .map_err(|e| EpisodeError::new(ErrorKind::Script, e.to_string()))?
        .then(|| close_view_projector(inp.ctx.renderer.camera()));
    let mut close_view: Option<Arc<CloseView>> = None;
    laps.lap(Stage::Setup);
    while !sim.is_done() {
        let obs = sim.observe();
        laps.lap(Stage::Observe);
        let step = obs.step;
        let pose = ffi_bridge::pose(&obs.gps_compass);
        if trace.as_ref().is_some_and(|t| t.snapshots.is_some()) {
            let f = obs.frame;
            let v = last_view.get_or_insert_with(Default::default);
            v.0 = step;
            (v.1, v.2) = (f.width as u32, f.height as u32);
            v.3.clear();
            v.3.extend_from_slice(&f.rgb);
        }
        for d in &obs.detections.detections {
            recent.push_back((d.class.0, d.confidence, d.pixels, step));
            if recent.len() > 64 {
                recent.pop_front();
            }
        }
        if let Some(t) = trace.as_deref_mut() {
            t.poses.push(pose);
            for d in obs
                .detections
                .detections
                .iter()
                .filter(|d| d.class == inp.goal)
            {
                t.detections.push((step, d.class.0, d.confidence));
            }
        }
        let o = ffi_bridge::observation(&obs, &mut dets);
        laps.lap(Stage::Host);
        ok(c.mapper.update(&o), "mapper update")?;
        let map = ok(c.mapper.map(), "mapper map")?;
        laps.lap(Stage::Map);
        check_map(&map, &mut shape, inp.class_names.len(), step)?;
        if let Some(projector) = &projector {
            let cv = close_view.get_or_insert_with(|| {
                Arc::new(CloseView::new(
                    map.width,
                    map.height,
                    map.resolution,
                    map.origin,
                ))
            });
            // No copy: the last decision's state, which shared it, is gone.
            Arc::make_mut(cv).record(projector, &obs.frame.depth, [pose.x, pose.y, pose.yaw]);
        }
        if let (Some(s), Some(v)) = (
            trace.as_deref_mut().and_then(|t| t.snapshots.as_mut()),
            &last_view,
        ) {
            s.record(step, false, || snapshot(&map, inp.goal, v));
        }
        if sim.sightings().mapped.is_none()
            && goal_in_channel(&map, inp.goal, sim.sightings().goal_points())
        {
            sim.note_goal_mapped(step);
        }
        let agent = api::AgentState {
            pose,
            step,
            collided,
            last_action,
        };
        let mut reason = match &current {
            None => Some("start"),
            Some(cur) if step >= cur.chosen_at + inp.baseline.decide_every => Some("periodic"),
            Some(_) => None,
        };
        let mut action = None;
        // What this step's action served: a goal's pursuit, or nothing in particular.
        let mut charge = (GoalKind::Other, false);
        let mut source = StopSource::Policy;
        // A look of the verified stop rule goes on before anything else is decided.
        if let Some(cl) = claim.as_mut() {
            laps.lap(Stage::Host);
            let verdict = look(cl, sim, inp, &agent.pose, map.resolution);
            laps.lap(Stage::Verify);
            match verdict {
                Verdict::Stop => {
                    action = Some(api::Action::Stop);
                    source = StopSource::Planner;
                    claim = None;
                    reason = None;
                }
                Verdict::Turn(a) => {
                    action = Some(a);
                    reason = None;
                }
                Verdict::Rejected => {
                    reject(&map, inp, claim.take(), &mut rejected, &mut masked);
                    *rejected_stops += 1;
                    current = None;
                    reason = Some("unverified");
                }
            }
        }
        for _attempt in 0..3 {
            if action.is_some() {
                break;
            }
            if let Some(why) = reason.take() {
                laps.lap(Stage::Host);
                let frontiers = ok(c.exploration.propose(&map, &agent), "exploration propose")?;
                laps.lap(Stage::Explore);
                let problems = frontier_problems(&map, &frontiers);
                if !problems.is_empty() {
                    return Err(contract("exploration propose", &problems));
                }
                // The script reads the mapper's map in place, for this call only.
                let d = MapSnapshot::scoped(
                    map.width,
                    map.height,
                    map.resolution,
                    map.origin,
                    map.channels as usize,
                    map.bounds,
                    map.semantic.as_slice(),
                    map.obstacle.as_slice(),
                    masked.clone(),
                    |snap| {
                        let state = decision_state(
                            inp,
                            &map,
                            &agent,
                            &frontiers,
                            &recent,
                            why,
                            current.as_ref(),
                            snap,
                            &memory,
                            close_view.clone(),
                        );
                        inp.policy.decide(state)
                    },
                )
                .map_err(|e| EpisodeError::new(ErrorKind::Script, e.to_string()))?;
                laps.lap(Stage::Decide);
                let next = match &d {
                    Decision::Stop => None,
                    Decision::LookAround => None,
                    Decision::LookAt { x, y } => Some(Current {
                        goal: api::Goal {
                            cells: Vec::new().into(),
                            stop_on_arrival: false,
                            approach_radius: 0.0,
                        },
                        frontier: None,
                        look_at: Some([*x, *y]),
                        turns: 0,
                        chosen_at: step,
                        kind: "look_at",
                        empty: false,
                    }),
                    Decision::GoTo {
                        cells,
                        stop,
                        radius,
                    } => Some(Current {
                        goal: api::Goal {
                            cells: cells.iter().copied().collect(),
                            stop_on_arrival: *stop,
                            // Approached within view, the same whether it stops.
                            approach_radius: radius.unwrap_or(inp.baseline.approach_radius),
                        },
                        frontier: None,
                        look_at: None,
                        turns: 0,
                        chosen_at: step,
                        kind: "go_to",
                        // Judged below, once per new goal.
                        empty: false,
                    }),
                    Decision::Explore { frontier } => {
                        let f = frontiers.get(*frontier).copied().ok_or_else(|| {
                            EpisodeError::new(
                                ErrorKind::Script,
                                format!(
                                    "{}: explore(frontier) got frontier {frontier}, but only {} were proposed",
                                    inp.policy.path.display(),
                                    frontiers.len()
                                ),
                            )
                        })?;
                        Some(Current {
                            goal: api::Goal {
                                cells: vec![f.target].into(),
                                stop_on_arrival: false,
                                // A frontier cell is reached itself.
                                approach_radius: 0.0,
                            },
                            frontier: Some(f),
                            look_at: None,
                            turns: 0,
                            chosen_at: step,
                            kind: "explore",
                            empty: false,
                        })
                    }
                };
                if let Some(t) = trace.as_deref_mut() {
                    let cells = next
                        .as_ref()
                        .map(|n| n.goal.cells.to_vec())
                        .unwrap_or_default();
                    t.notes.push(note(
                        &map,
                        inp.goal,
                        &agent,
                        why,
                        &frontiers,
                        next.as_ref(),
                        &cells,
                    ));
                    t.goals.push((step, d.clone(), cells));
                }
                match next {
                    None if d == Decision::LookAround => {
                        action = Some(api::Action::TurnLeft);
                        current = None;
                        break;
                    }
                    None => {
                        action = Some(api::Action::Stop);
                        break;
                    }
                    Some(mut n) => {
                        match current.as_ref().filter(|c| c.same_goal(&n)) {
                            // A decision that kept the goal: judged when it was set.
                            Some(kept) => n.empty = kept.empty,
                            None => {
                                let kind = n.goal_kind();
                                n.empty = kind == GoalKind::Approach
                                    && !holds_any(
                                        &n.goal.cells,
                                        map.resolution,
                                        map.origin,
                                        sim.sightings().goal_points(),
                                    );
                                goal_steps.count_goal(kind);
                                goal_steps.empty_approach[1] += u32::from(n.empty);
                            }
                        }
                        current = Some(n)
                    }
                }
            }
            let cur = current.as_mut().expect("a goal was just set");
            if let Some(target) = cur.look_at {
                let turn = face_turn(
                    &agent.pose,
                    target,
                    inp.ctx.renderer.camera().hfov_deg as f32,
                    inp.agent.turn_deg as f32,
                    map.resolution / 2.0,
                );
                // A full turn without facing it (cannot happen with a sane turn
                // step and field of view) counts as faced.
                let limit = (360.0 / inp.agent.turn_deg.max(1.0)).ceil() as u32;
                match turn {
                    Some(a) if cur.turns < limit => {
                        cur.turns += 1;
                        action = Some(a);
                        charge = (GoalKind::Look, false);
                        break;
                    }
                    _ => {
                        reason = Some("faced");
                        continue;
                    }
                }
            }
            let cur = &*cur;
            laps.lap(Stage::Host);
            let plan = ok(c.planner.plan(&map, &agent, &cur.goal), "planner plan")?;
            laps.lap(Stage::Plan);
            // The planner's STOP: on arrival at a stop goal, or its own.
            let planner_stop = match plan.status {
                api::PlanStatus::Planning if plan.action == api::Action::Stop => true,
                api::PlanStatus::Reached => cur.goal.stop_on_arrival,
                _ => false,
            };
            if planner_stop && inp.baseline.stop_rule == StopRule::Verified {
                let cells: &[[u32; 2]] = if cur.goal.stop_on_arrival {
                    &cur.goal.cells
                } else {
                    &[]
                };
                let mut cl = Claim::new(&map, cells, &agent.pose);
                let verdict = look(&mut cl, sim, inp, &agent.pose, map.resolution);
                laps.lap(Stage::Verify);
                match verdict {
                    Verdict::Stop => {
                        action = Some(api::Action::Stop);
                        source = StopSource::Planner;
                    }
                    Verdict::Turn(a) => {
                        action = Some(a);
                        claim = Some(cl);
                    }
                    Verdict::Rejected => {
                        reject(&map, inp, Some(cl), &mut rejected, &mut masked);
                        *rejected_stops += 1;
                        reason = Some("unverified");
                        continue;
                    }
                }
                break;
            }
            match plan.status {
                api::PlanStatus::Planning => {
                    action = Some(plan.action);
                    source = StopSource::Planner;
                    if plan.action != api::Action::Stop {
                        charge = (cur.goal_kind(), cur.empty);
                    }
                    break;
                }
                api::PlanStatus::Reached if cur.goal.stop_on_arrival => {
                    action = Some(api::Action::Stop);
                    source = StopSource::Planner;
                    break;
                }
                api::PlanStatus::Reached => reason = Some("reached"),
                api::PlanStatus::Unreachable => {
                    if let Some(f) = &cur.frontier {
                        ok(c.exploration.reject(f), "exploration reject")?;
                    }
                    reason = Some("unreachable");
                }
            }
        }
        // Three decisions in one step and still nothing to do: turn, which shows the
        // agent more of the house, and let the next step decide again.
        let action = action.unwrap_or(api::Action::TurnLeft);
        if reason.is_some() {
            current = None;
        }
        last_action = action;
        goal_steps.charge(charge.0);
        goal_steps.empty_approach[0] += u32::from(charge.1);
        if action == api::Action::Stop {
            stopped = Some(source);
        }
        if let Some(t) = trace.as_deref_mut() {
            t.actions.push(action);
        }
        laps.lap(Stage::Host);
        collided = sim.act(ffi_bridge::to_sim_action(action));
        laps.lap(Stage::Act);
    }
    if let Some(t) = trace {
        let map = ok(c.mapper.map(), "mapper map")?;
        if let (Some(s), Some(v)) = (t.snapshots.as_mut(), &last_view) {
            s.record(v.0, true, || snapshot(&map, inp.goal, v));
        }
        t.final_map = Some(FinalMap::of(&map, inp.goal));
    }
    Ok(stopped)
}

/// A rejected claim's cells masked from the goal channel the script reads from now on.
fn reject(
    map: &api::MapView<'_>,
    inp: &EpisodeInputs<'_>,
    claim: Option<Claim>,
    rejected: &mut RejectedCells,
    masked: &mut Option<Masked>,
) {
    let Some(target) = claim.and_then(|c| c.target) else {
        return;
    };
    rejected.reject(map, target);
    *masked = Some(Masked {
        channel: inp.goal.index(),
        cells: Arc::new(rejected.cells.clone()),
    });
}

/// The context of a decision for the trace (see [`DecisionNote`]).
fn note(
    map: &api::MapView<'_>,
    goal: ClassId,
    agent: &api::AgentState,
    why: &str,
    frontiers: &[api::Frontier],
    next: Option<&Current>,
    cells: &[[u32; 2]],
) -> DecisionNote {
    let n = map.width as usize * map.height as usize;
    let g = goal.index();
    let channel = map.semantic.get(g * n..(g + 1) * n);
    let in_channel = |c: &[u32; 2]| {
        c[0] < map.width
            && c[1] < map.height
            && channel.is_some_and(|ch| ch[map.index(c[0], c[1])] >= 0.5)
    };
    let p = agent.pose;
    let nearest = cells.iter().map(|&c| map.center(c)).min_by(|a, b| {
        let d = |q: &[f32; 2]| (q[0] - p.x).hypot(q[1] - p.y);
        d(a).total_cmp(&d(b))
    });
    DecisionNote {
        step: agent.step,
        reason: why.to_string(),
        pose: p,
        proposed: frontiers.to_vec(),
        frontier: next.and_then(|n| n.frontier),
        approach_radius: next.map_or(0.0, |n| n.goal.approach_radius),
        goal_channel_cells: cells.iter().filter(|c| in_channel(c)).count(),
        nearest,
    }
}

/// Whether the mapper's goal channel holds a value ≥ 0.5 at any of `points` (the
/// goal instances' footprints in the episode frame).
fn goal_in_channel(map: &api::MapView<'_>, goal: ClassId, points: &[[f32; 2]]) -> bool {
    let n = map.width as usize * map.height as usize;
    let g = goal.index();
    let Some(channel) = map.semantic.get(g * n..(g + 1) * n) else {
        return false;
    };
    points.iter().any(|p| {
        map.cell(p[0], p[1])
            .is_some_and(|c| channel[c[1] as usize * map.width as usize + c[0] as usize] >= 0.5)
    })
}

/// The map contract (`runtime::contract`) every step: the structure in full, plus
/// enough semantic channels for the class list, plus the values of a rotating
/// chunk of each array ([`sampled_value_problems`]): a scan of every value would
/// cost as much as the mapper's update, and a mapper that writes NaN keeps doing so.
fn check_map(
    map: &api::MapView<'_>,
    shape: &mut Option<MapShape>,
    classes: usize,
    step: u32,
) -> Result<(), EpisodeError> {
    let mut problems = structure_problems(map, shape.as_ref());
    if (map.channels as usize) < classes {
        problems.push(format!(
            "{} semantic channels for {classes} classes",
            map.channels
        ));
    }
    if problems.is_empty() {
        problems = sampled_value_problems(map, step);
    }
    if !problems.is_empty() {
        return Err(contract("mapper map", &problems));
    }
    // The last step's shape: fixed, and bounds that may only grow from it.
    *shape = Some(MapShape::of(map));
    Ok(())
}

#[allow(clippy::too_many_arguments)] // one field of the state each
fn decision_state(
    inp: &EpisodeInputs<'_>,
    map: &api::MapView<'_>,
    agent: &api::AgentState,
    frontiers: &[api::Frontier],
    recent: &VecDeque<(u16, f32, u32, u32)>,
    reason: &str,
    current: Option<&Current>,
    snap: Arc<MapSnapshot>,
    memory: &Memory,
    close_view: Option<Arc<CloseView>>,
) -> DecisionState {
    // Only the written window: outside `bounds` nothing is explored.
    let (cols, rows) = map.bounds_ranges();
    let w = map.width as usize;
    let explored = rows.fold(0usize, |c, j| {
        let row = j as usize * w;
        map.explored[row + cols.start as usize..row + cols.end as usize]
            .iter()
            .fold(c, |c, &v| c + (v >= 0.5) as usize)
    });
    let n = (map.width as usize * map.height as usize).max(1);
    DecisionState {
        goal: inp.spec.goal.clone(),
        goal_class: inp.goal.0 as i64,
        step: agent.step as i64,
        pose: [
            agent.pose.x as f64,
            agent.pose.y as f64,
            agent.pose.yaw as f64,
        ],
        reason: reason.to_string(),
        current: current.map_or("none", |c| c.kind).to_string(),
        explored_fraction: explored as f64 / n as f64,
        explored_m2: explored as f64 * (map.resolution as f64).powi(2),
        frontiers: frontiers
            .iter()
            .map(|f| (f.centroid, f.size, f.distance))
            .collect(),
        detections: recent.iter().copied().collect(),
        class_names: inp.class_names.clone(),
        map: snap,
        params: inp.baseline.goal_params.clone(),
        memory: memory.clone(),
        hfov_deg: inp.ctx.renderer.camera().hfov_deg,
        close_view,
    }
}

#[cfg(test)]
mod tests {
    //! Outcomes of hand-built episodes in `tests/fixtures/two_rooms.toml` plus a
    //! nightstand with an earphone in the living room (confused as a mug at
    //! `confusion.rate = 1`).
    use super::*;
    use crate::scene::House;
    use crate::sim::camera::CameraConfig;
    use crate::sim::detector::DetectorConfig;
    use crate::world::{EpisodeStart, LoadedScene, SceneLibrary};
    use std::path::Path;

    const EXTRA: &str = r#"
[[object]]
id = "nightstand_0"
class = "nightstand"
size = [0.45, 0.4, 0.55]
position = [7.6, 0.4, 0.0]

[[object]]
id = "earphone_0"
class = "earphone"
size = [0.06, 0.06, 0.03]
position = [7.6, 0.4, 0.55]
on = "nightstand_0"
"#;

    struct World {
        lib: SceneLibrary,
        scene: LoadedScene,
        renderer: Renderer,
    }

    fn world() -> World {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let lib = SceneLibrary::open(&root.join("scenes")).unwrap();
        let path = root.join("tests/fixtures/two_rooms.toml");
        let text = std::fs::read_to_string(&path).unwrap() + EXTRA;
        let house = House::parse(&path, &text, &lib.classes).unwrap();
        let scene = LoadedScene::from_house(&path, house, &lib.classes).unwrap();
        let renderer = Renderer::new(&scene.solids, &lib.classes, CameraConfig::default()).unwrap();
        World {
            lib,
            scene,
            renderer,
        }
    }

    /// Starts at `at` facing `yaw_deg` with `goal`, observes `frames` frames while
    /// turning on the spot back and forth, then ends the episode as `stopped` says
    /// (or at the step limit).
    fn outcome(
        w: &World,
        det: DetectorConfig,
        goal: &str,
        at: [f64; 2],
        yaw_deg: f64,
        stopped: Option<StopSource>,
    ) -> (Outcome, Option<StopCause>, Option<u32>, Option<u32>) {
        let detector = Detector::new(det, &w.lib.classes).unwrap();
        let goal = w.lib.classes.id(goal).unwrap();
        let cfg = AgentConfig {
            max_steps: 6,
            ..AgentConfig::default()
        };
        let start = EpisodeStart {
            position: at,
            yaw_deg,
            geodesic: 1.0,
        };
        let mut sim = SimEpisode::new(&w.scene, &w.renderer, &detector, cfg, start, goal, 5);
        let turns = [
            crate::sim::agent::Action::TurnLeft,
            crate::sim::agent::Action::TurnRight,
        ];
        for k in 0..5 {
            sim.observe();
            if k == 4 && stopped.is_some() {
                sim.act(crate::sim::agent::Action::Stop);
            } else {
                sim.act(turns[k % 2]);
            }
        }
        while !sim.is_done() {
            sim.observe();
            sim.act(turns[0]);
        }
        let r = sim.result().unwrap();
        let (o, c) = classify(false, stopped, &r, &sim);
        (o, c, sim.sightings().in_view, sim.sightings().detected)
    }

    fn clean(w: &World) -> DetectorConfig {
        let mut d = w.lib.detector.clone();
        d.confusion.rate = 0.0;
        d.false_positives.per_frame = 0.0;
        d
    }

    #[test]
    fn snapshots_stay_evenly_spaced_within_their_cap_and_keep_the_last_step() {
        let snap = |step: u32| Snapshot {
            step,
            width: 1,
            height: 1,
            rgb: vec![0; 3],
            map: SnapshotMap::default(),
        };
        let mut s = Snapshots::new(10);
        for step in 0..99 {
            s.record(step, false, || snap(step));
        }
        s.record(98, true, || snap(98));
        let steps: Vec<u32> = s.frames.iter().map(|f| f.step).collect();
        // 99 steps, at most 10 kept: every 16th, then the last.
        assert_eq!(s.every, 16);
        assert_eq!(steps, [0, 16, 32, 48, 64, 80, 96, 98]);
        // A last step that was due is not kept twice.
        let mut s = Snapshots::new(10);
        for step in 0..5 {
            s.record(step, false, || snap(step));
        }
        s.record(4, true, || snap(4));
        assert_eq!(s.frames.len(), 5);
    }

    #[test]
    fn look_at_turns_the_shorter_way_until_the_point_is_in_view() {
        let pose = |yaw_deg: f32| api::Pose2 {
            x: 1.0,
            y: 1.0,
            yaw: yaw_deg.to_radians(),
        };
        let face = |yaw: f32, p: [f32; 2]| face_turn(&pose(yaw), p, 79.0, 30.0, 0.025);
        // Straight ahead, or within a quarter of the field of view: faced.
        assert_eq!(face(0.0, [3.0, 1.0]), None);
        // 19.3° to the left.
        assert_eq!(face(0.0, [3.0, 1.7]), None);
        // Left of the view's central half (26.6°): turn left; right (−90°): turn
        // right.
        assert_eq!(face(0.0, [3.0, 2.0]), Some(api::Action::TurnLeft));
        assert_eq!(face(0.0, [1.0, -2.0]), Some(api::Action::TurnRight));
        // Across ±180°, the shorter way: facing 150°, a point at −170° is 40° to
        // the left; facing −150°, a point at 170° is 40° to the right.
        assert_eq!(face(150.0, [0.0, 0.824]), Some(api::Action::TurnLeft));
        assert_eq!(face(-150.0, [0.0, 1.176]), Some(api::Action::TurnRight));
        // Turning by 30° converges from anywhere in at most 6 turns.
        for start in (-180..180).step_by(7) {
            let mut yaw = start as f32;
            let mut turns = 0;
            while let Some(a) = face(yaw, [1.0, 3.0]) {
                yaw += if a == api::Action::TurnLeft {
                    30.0
                } else {
                    -30.0
                };
                turns += 1;
                assert!(turns <= 6, "from {start}°");
            }
        }
        // A point where the agent stands is faced.
        assert_eq!(face(0.0, [1.01, 0.99]), None);
    }

    #[test]
    fn a_planner_stop_near_the_goal_is_a_near_goal_wrong_stop() {
        let w = world();
        // 1.7 m from the mug's footprint across the table edge: not within 1 m.
        let (o, c, in_view, _) = outcome(
            &w,
            clean(&w),
            "mug",
            [2.3, 2.8],
            -90.0,
            Some(StopSource::Planner),
        );
        assert_eq!((o, c), (Outcome::WrongStop, Some(StopCause::NearGoal)));
        assert_eq!(in_view, Some(0), "the mug is in front of the agent");
    }

    #[test]
    fn a_stop_facing_false_positives_is_a_false_positive_stop() {
        let w = world();
        let mut d = clean(&w);
        d.false_positives.per_frame = 30.0;
        // In the living room, facing the east wall 2 m away; the mug is behind the
        // wall, several metres round through the doorway.
        let (o, c, in_view, detected) =
            outcome(&w, d, "mug", [6.0, 1.5], 0.0, Some(StopSource::Planner));
        assert_eq!((o, c), (Outcome::WrongStop, Some(StopCause::FalsePositive)));
        assert_eq!((in_view, detected), (None, None));
    }

    #[test]
    fn a_stop_at_an_earphone_labelled_mug_is_a_confused_label_stop() {
        let w = world();
        let mut d = clean(&w);
        d.confusion.rate = 1.0;
        // A step detector: the small earphone is detected (and confused) for sure.
        d.area_50 = 0.0;
        d.p_max = 1.0;
        d.min_pixels = 1.0;
        let (o, c, in_view, detected) =
            outcome(&w, d, "mug", [6.2, 1.0], -20.0, Some(StopSource::Planner));
        assert_eq!((o, c), (Outcome::WrongStop, Some(StopCause::ConfusedLabel)));
        assert_eq!(
            (in_view, detected),
            (None, None),
            "the earphone is not a mug"
        );
        // The same place with a clean detector: nothing there.
        let (o, c, ..) = outcome(
            &w,
            clean(&w),
            "mug",
            [6.2, 1.0],
            -20.0,
            Some(StopSource::Planner),
        );
        assert_eq!((o, c), (Outcome::WrongStop, Some(StopCause::Nothing)));
    }

    #[test]
    fn the_policy_s_stop_is_giving_up_and_no_stop_is_a_timeout() {
        let w = world();
        let (o, c, ..) = outcome(
            &w,
            clean(&w),
            "mug",
            [6.2, 1.0],
            0.0,
            Some(StopSource::Policy),
        );
        assert_eq!((o, c), (Outcome::GaveUp, None));
        let (o, c, ..) = outcome(&w, clean(&w), "mug", [6.2, 1.0], 0.0, None);
        assert_eq!((o, c), (Outcome::Timeout, None));
        // A stop within the success distance is a success whoever called it.
        let (o, c, _, detected) = outcome(
            &w,
            clean(&w),
            "mug",
            [2.3, 1.8],
            -90.0,
            Some(StopSource::Planner),
        );
        assert_eq!((o, c), (Outcome::Success, None));
        assert!(
            detected.is_some(),
            "a mug 0.7 m ahead is detected within five frames"
        );
    }
}
