//! `fmm_planner` — SemExp's planner: a geodesic distance map to the goal cells by
//! fast marching over the dilated obstacle map, a short-term goal a little way along
//! it, and the discrete action toward that.
//!
//! * Passable cells: not within `obstacle_dilation` cells of an obstacle (unknown
//!   counts as free, as in SemExp), plus the cells around the agent (it is standing
//!   there), plus the goal region. For an approach goal (`Goal::approach_radius` >
//!   0, stop or not), every non-obstacle cell within the radius of a goal cell with
//!   a line of sight to it (`nav_common::approach`: goal objects stand on furniture
//!   that is obstacle; a wall in between blocks), seeded with its straight-line
//!   distance to the goal cell — and when none of those can be reached from the
//!   agent (the only viewpoints sit in a pocket between the furniture and a wall,
//!   or behind chairs a 2-D map cannot see over), every non-obstacle cell within
//!   the radius; otherwise the goal cells themselves.
//! * The distance field is solved only in the window spanning the explored area,
//!   the agent and the goal, plus a margin: nothing outside can shorten a path.
//!   It is repaired from the last step's (`Fmm::repair_near`: the cells below the
//!   lowest value the map's changes can reach are kept, the rest marched again),
//!   which gives exactly the field a fresh solve gives, and marched only until
//!   the agent's cell is accepted: the action reads no value above the agent's
//!   (`FmmPlanner::stop_margin`).
//!   A field that left the agent unreached on the last step is first checked
//!   for a 4-connected way from its seeds to the agent (`nav_common::component`):
//!   without one it is not marched, and the goal is unreachable as the march
//!   would have found.
//! * Arrival: the field at the agent is within `stop_distance` (approach goals and
//!   stop goals) or `arrive_distance` (other goals: frontiers). A stop goal then
//!   returns STOP, any other `Reached` with no move.
//! * Action: of the forward steps along the headings the agent can turn to, the one
//!   whose end has the least distance and whose swept disc touches no obstacle;
//!   forward if that is straight ahead, else a turn toward it. With no such step, an
//!   approach goal within its `approach_radius` counts as reached (as close as the
//!   body allows); otherwise the best step down the field that the body could not
//!   take is marked as a bump would be (below) — the field ran through a gap the
//!   dilation, thinner than the body, left open — so the next field goes round it;
//!   a full turn without a clear step reports the goal unreachable.
//! * A blocked forward step marks the cells just ahead as obstacles in the planner's
//!   own collision layer for the rest of the episode.

mod approach;
mod body;
mod params;
#[cfg(test)]
mod tests;

use approach::{approach_goal, ApproachKey, GoalKey};
use body::{body_clear, disc_cells};
use nav_common::approach::ApproachScratch;
use nav_common::component::Flood;
use nav_common::dilation::IncrementalDilation;
use nav_common::fmm::{Fmm, RepairStats};
use nav_common::morph::grow_window;
use navlab_plugin_api::{
    export_plugin, Action, AgentState, Component, EpisodeInfo, Goal, MapView, Plan, PlanStatus,
    Planner, PluginError,
};

pub use params::PlannerParams;

pub struct FmmPlanner {
    params: PlannerParams,
    turn: f32,
    /// The field to the goal's seeds, repaired from step to step.
    fmm: Fmm,
    /// The field to an approach goal's fallback seeds (every free cell near it),
    /// kept apart so that the two do not undo each other's repairs.
    fmm_fallback: Fmm,
    /// Obstacles and collision marks grown by `obstacle_dilation`, updated from
    /// the cells that changed since the last call.
    dilation: IncrementalDilation,
    /// Collision marks of this episode, map-sized.
    collisions: Vec<bool>,
    /// The cells set in `collisions` this episode (cleared at reset).
    marked: Vec<u32>,
    /// The planning window's passable cells (`dilation.passable_into`, then the
    /// agent's disc and the goal).
    passable: Vec<bool>,
    seeds: Vec<(usize, f32)>,
    /// Approach distances (cells) of the current goal over its box
    /// (`approach_box`), and what they were computed from.
    approach: Vec<f32>,
    /// The flipped cells `approach_key` found, and what the distances keep
    /// between calls for the same goal cells.
    approach_changed: Vec<[u32; 2]>,
    approach_scratch: ApproachScratch,
    /// The fallback's distances (no line of sight asked), apart from `approach`
    /// so that a fallback step leaves the sighted ones valid.
    approach_unsighted: Vec<f32>,
    unsighted_key: GoalKey,
    approach_key: ApproachKey,
    agent_radius: f32,
    forward_step: f32,
    /// Consecutive calls with no clear step closer to the goal.
    stuck: u32,
    /// What the last repair of the goal's field kept (`None` when the last step
    /// solved afresh by configuration, or did not march it: no way to the agent).
    last_repair: Option<RepairStats>,
    /// The march stops at the first cell above the agent's value plus this
    /// (`Fmm::solve_near`). Zero is exact for every decision: the action reads
    /// the field only at the agent and at step ends, and takes a step end only
    /// when its value is below the agent's. Every cell of value below the agent's
    /// is accepted before it, with its final value; every cell not accepted holds
    /// a tentative value no smaller than its final one, which is no smaller than
    /// the agent's — so a step end is taken with a zero margin exactly when it is
    /// with an infinite one (test `a_field_stopped_at_the_agent_plans_what_the_whole_field_plans`).
    /// A field marched 0.35 m past the agent, as before, cost a quarter more cells.
    stop_margin: f32,
    /// Whether the last solve of each field (sighted, fallback) left the
    /// agent's cell unreached; such a field is checked with `flood` before it
    /// is marched again.
    cut_off: [bool; 2],
    flood: Flood,
    /// Off only in tests: every field marched, as before the check.
    check_reach: bool,
}

impl Component for FmmPlanner {
    type Params = PlannerParams;
    const NAME: &'static str = "fmm_planner";
    const DESCRIPTION: &'static str =
        "fast-marching planner over the dilated obstacle map (SemExp)";
    fn new(params: PlannerParams) -> Result<Self, PluginError> {
        Ok(FmmPlanner {
            dilation: IncrementalDilation::new(params.obstacle_dilation),
            params,
            turn: 30f32.to_radians(),
            // The planner reads a dozen values of each field per step
            // (`Fmm::value`): no solve copies the whole window out.
            fmm: Fmm::new().without_field_copy(),
            fmm_fallback: Fmm::new().without_field_copy(),
            collisions: Vec::new(),
            marked: Vec::new(),
            passable: Vec::new(),
            seeds: Vec::new(),
            approach: Vec::new(),
            approach_unsighted: Vec::new(),
            unsighted_key: GoalKey::default(),
            approach_changed: Vec::new(),
            approach_scratch: ApproachScratch::default(),
            approach_key: ApproachKey::default(),
            agent_radius: 0.18,
            forward_step: 0.25,
            stuck: 0,
            last_repair: None,
            stop_margin: 0.0,
            cut_off: [false; 2],
            flood: Flood::default(),
            check_reach: true,
        })
    }
}

impl Planner for FmmPlanner {
    fn reset(&mut self, ep: &EpisodeInfo) -> Result<(), PluginError> {
        self.turn = ep.turn_deg.to_radians();
        self.forward_step = ep.forward_step;
        self.agent_radius = ep.agent_radius;
        // Clear the marks of the last episode, not the whole map-sized layer.
        for &k in &self.marked {
            if let Some(c) = self.collisions.get_mut(k as usize) {
                *c = false;
            }
        }
        self.marked.clear();
        self.dilation.clear();
        self.fmm.forget();
        self.fmm_fallback.forget();
        self.cut_off = [false; 2];
        self.approach_key.goal.forget();
        self.unsighted_key.forget();
        self.stuck = 0;
        Ok(())
    }

    fn plan(
        &mut self,
        map: &MapView<'_>,
        agent: &AgentState,
        goal: &Goal,
    ) -> Result<Plan, PluginError> {
        let (w, h) = (map.width as usize, map.height as usize);
        let n = w * h;
        if map.obstacle.len() != n || map.explored.len() != n {
            return Err(PluginError::failed(format!(
                "map is {w}x{h} but has {} obstacle and {} explored cells",
                map.obstacle.len(),
                map.explored.len()
            )));
        }
        if self.collisions.len() != n {
            self.collisions = vec![false; n];
            self.marked.clear();
        }
        let Some(ac) = map.cell(agent.pose.x, agent.pose.y) else {
            return Ok(Plan {
                action: Action::Stop,
                status: PlanStatus::Unreachable,
            });
        };
        if agent.collided {
            self.mark_collision(map, agent);
        }
        let goals: Vec<[u32; 2]> = goal
            .cells
            .iter()
            .copied()
            .filter(|c| (c[0] as usize) < w && (c[1] as usize) < h)
            .collect();
        if goals.is_empty() {
            return Ok(Plan {
                action: Action::Stop,
                status: PlanStatus::Unreachable,
            });
        }
        let res = map.resolution;
        let explored = map.explored.as_slice();
        let obstacle = map.obstacle.as_slice();
        // The mapper's written window (`MapView::bounds`: outside it nothing is
        // explored or an obstacle) instead of a scan of the whole explored array.
        let _ = explored;
        let known = if map.bounds_empty() {
            [
                ac[0] as usize,
                ac[1] as usize,
                ac[0] as usize + 1,
                ac[1] as usize + 1,
            ]
        } else {
            let (cols, rows) = map.bounds_ranges();
            [
                cols.start as usize,
                rows.start as usize,
                cols.end as usize,
                rows.end as usize,
            ]
        };
        let mut extra = goals.clone();
        extra.push(ac);
        let win = grow_window(known, self.params.window_margin as usize, &extra, w, h);
        // Snapped outward to multiples of 32 cells, so that the window (and with it
        // the cached field) changes only now and then as the explored area grows.
        let snap = |v: usize, up: bool, max: usize| {
            if up {
                v.div_ceil(32).saturating_mul(32).min(max)
            } else {
                v / 32 * 32
            }
        };
        let win = [
            snap(win[0], false, w),
            snap(win[1], false, h),
            snap(win[2], true, w),
            snap(win[3], true, h),
        ];

        // Everything below works on the window only, in local row-major arrays of
        // ww × wh cells, so that a step costs what the agent has seen, not the map.
        let (i0, j0) = (win[0], win[1]);
        let (ww, wh) = (win[2] - win[0], win[3] - win[1]);
        let local = |i: usize, j: usize| (j - j0) * ww + (i - i0);
        // Obstacles (map + collision marks), dilated: the mapper's obstacles lie
        // in its bounds, the marks near the agent's path, both inside the window.
        let collisions = &self.collisions;
        self.dilation.update_rows(w, h, known, |cells, row| {
            // `|`, not `||`: no branch per cell, so the loop vectorises.
            let (o, c) = (&obstacle[cells.clone()], &collisions[cells]);
            row.extend(o.iter().zip(c).map(|(&o, &c)| (o >= 0.5) | c));
        });
        self.dilation.passable_into(win, &mut self.passable);
        // The agent's own disc is passable unless an obstacle is really there.
        let ar = (self.agent_radius / res).ceil() as i64;
        for k in disc_cells(ac, ar, win) {
            if !self.dilation.obstacle_at(i0 + k % ww, j0 + k / ww) {
                self.passable[k] = true;
            }
        }
        self.seeds.clear();
        let approach = approach_goal(goal);
        if approach {
            self.approach_seeds(&goals, goal.approach_radius / res, win, map);
        } else {
            for &g in &goals {
                let k = local(g[0] as usize, g[1] as usize);
                self.passable[k] = true;
                self.seeds.push((k, 0.0));
            }
        }
        let a = local(ac[0] as usize, ac[1] as usize);
        let margin = self.stop_margin;
        // Two tries for an approach goal: the cells that see it, then — when none of
        // them can be reached (the only viewpoints sit between the furniture and a
        // wall, or behind chairs the 2-D map cannot see over) — every free cell
        // within the radius, as close as the map allows.
        let mut fallback = false;
        // The agent's value in the field solved last (sighted, then fallback).
        let mut d_agent = f32::INFINITY;
        for sighted in [true, false] {
            if !sighted {
                if !approach || d_agent.is_finite() {
                    break;
                }
                self.seeds.clear();
                self.approach_seeds_unsighted(&goals, goal.approach_radius / res, win, res);
                fallback = true;
            }
            let f = usize::from(fallback);
            // A field that left the agent unreached last time is checked for a
            // way from its seeds to the agent before it is marched: when there is
            // none, the march would accept the seeds' whole component and leave
            // the agent at infinity, which is all the plan reads of it (an
            // unreachable goal is re-planned step after step until the goal
            // policy gives it up, and those marches were over a third of the
            // planner's marching in Contextual + FBE). The field is then not marched: it holds
            // its last solve, which the next repair starts from as before.
            if self.cut_off[f] && self.check_reach && res.is_finite() && res > 0.0 {
                let seeds = self.seeds.iter().filter(|s| s.1.is_finite()).map(|s| s.0);
                if !self.flood.fill(&self.passable, ww, seeds, Some(a)) {
                    if !fallback {
                        self.last_repair = None;
                    }
                    d_agent = f32::INFINITY;
                    continue;
                }
            }
            let fmm = if fallback {
                &mut self.fmm_fallback
            } else {
                &mut self.fmm
            };
            let solved = if self.params.reuse_field {
                fmm.repair_near(&self.passable, ww, wh, res, &self.seeds, a, margin)
                    .map(|(_, stats)| Some(stats))
            } else {
                fmm.solve_near(&self.passable, ww, wh, res, &self.seeds, a, margin)
                    .map(|_| None)
            };
            let stats = solved.map_err(|e| PluginError::failed(e.to_string()))?;
            if !fallback {
                self.last_repair = stats;
            }
            d_agent = fmm.value(a);
            self.cut_off[f] = !d_agent.is_finite();
        }
        let field = if fallback {
            &self.fmm_fallback
        } else {
            &self.fmm
        };
        if !d_agent.is_finite() {
            return Ok(Plan {
                action: Action::Stop,
                status: PlanStatus::Unreachable,
            });
        }
        let reach = if approach || goal.stop_on_arrival {
            self.params.stop_distance
        } else {
            self.params.arrive_distance
        };
        if d_agent <= reach as f32 {
            return Ok(Plan {
                action: Action::Stop,
                status: PlanStatus::Reached,
            });
        }
        // The action: of the forward steps along the 12 headings the agent can turn
        // to, the one whose end has the least distance and whose swept disc touches
        // no obstacle (map or collision mark); forward if that is straight ahead,
        // else turn toward it. Checking the body, not just the dilated cells, is what
        // keeps the agent from pushing into an obstacle it has already bumped.
        let step = self.forward_step;
        let n_dirs = (std::f32::consts::TAU / self.turn).round().max(1.0) as i32;
        let mut order = vec![0i32];
        for k in 1..=n_dirs / 2 {
            order.push(k);
            if k != n_dirs - k {
                order.push(-k);
            }
        }
        let mut best: Option<(i32, f32)> = None;
        // The best step down the field that the body cannot take: the field runs
        // through a gap the dilation left open but the disc does not fit.
        let mut best_blocked: Option<(f32, f32)> = None;
        for &k in &order {
            let hd = agent.pose.yaw + k as f32 * self.turn;
            let (sy, cy) = hd.sin_cos();
            let end = [agent.pose.x + cy * step, agent.pose.y + sy * step];
            let Some(ec) = map.cell(end[0], end[1]) else {
                continue;
            };
            let (ei, ej) = (ec[0] as usize, ec[1] as usize);
            if ei < win[0] || ej < win[1] || ei >= win[2] || ej >= win[3] {
                continue;
            }
            let v = field.value(local(ei, ej));
            if !v.is_finite() || v >= d_agent - 1e-3 {
                continue;
            }
            if best.is_some_and(|(_, bv)| v >= bv) {
                continue;
            }
            if body_clear(
                map,
                &self.collisions,
                self.agent_radius,
                [agent.pose.x, agent.pose.y],
                [cy, sy],
                step,
            ) {
                best = Some((k, v));
            } else if best_blocked.is_none_or(|(_, bv)| v < bv) {
                best_blocked = Some((hd, v));
            }
        }
        if best.is_none() {
            self.stuck += 1;
            // As close as the body allows: an approach goal within its radius is
            // reached.
            if approach && d_agent <= goal.approach_radius {
                return Ok(Plan {
                    action: Action::Stop,
                    status: PlanStatus::Reached,
                });
            }
            // The way the field leads is too narrow for the body: mark it as a
            // bump would, so that the next field goes round it (or, with no way
            // left, finds the goal unreachable) instead of leading the agent back
            // into the same gap after every re-decision.
            if let Some((hd, _)) = best_blocked {
                self.mark_ahead(map, [agent.pose.x, agent.pose.y], hd);
            }
            // A full turn without a single clear step closer: give up on this goal.
            if self.stuck as i32 >= n_dirs {
                self.stuck = 0;
                return Ok(Plan {
                    action: Action::TurnLeft,
                    status: PlanStatus::Unreachable,
                });
            }
        } else {
            self.stuck = 0;
        }
        let action = match best {
            Some((0, _)) => Action::MoveForward,
            Some((k, _)) if k > 0 => Action::TurnLeft,
            Some(_) => Action::TurnRight,
            // No step brings the agent closer without touching anything: turn and
            // let the map and the marks catch up.
            None => Action::TurnLeft,
        };
        Ok(Plan {
            action,
            status: PlanStatus::Planning,
        })
    }
}

export_plugin! {
    description: "Fast-marching planner (SemExp)",
    mappers: [],
    explorations: [],
    planners: [FmmPlanner],
}
