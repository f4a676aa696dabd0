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

use nav_common::approach::ApproachScratch;
use nav_common::dilation::IncrementalDilation;
use nav_common::fmm::{Fmm, RepairStats};
use nav_common::morph::grow_window;
use navlab_plugin_api::{
    export_plugin, Action, AgentState, Component, EpisodeInfo, Goal, MapView, Params, Plan,
    PlanStatus, Planner, PluginError,
};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerParams {
    /// Obstacle dilation, cells.
    pub obstacle_dilation: u32,
    /// Approach and stop goals are reached within this geodesic distance, metres.
    pub stop_distance: f64,
    /// Explore goals are reached within this geodesic distance, metres.
    pub arrive_distance: f64,
    /// Extra cells around the planning window.
    pub window_margin: u32,
    /// Repair the last step's distance field (`Fmm::repair_near`: the same field
    /// as a fresh solve, bit for bit) instead of solving afresh every step.
    pub reuse_field: bool,
}

impl Default for PlannerParams {
    fn default() -> Self {
        PlannerParams {
            obstacle_dilation: 3,
            stop_distance: 0.8,
            arrive_distance: 0.4,
            window_margin: 20,
            reuse_field: true,
        }
    }
}

impl Params for PlannerParams {
    const DOCS: &'static [(&'static str, &'static str, &'static str)] = &[
        (
            "obstacle_dilation",
            "integer",
            "obstacle dilation in cells (SemExp: disk(3))",
        ),
        (
            "stop_distance",
            "float",
            "approach and stop goals are reached within this geodesic distance, metres",
        ),
        (
            "arrive_distance",
            "float",
            "other goals (frontiers, approach_radius 0) are reached within this geodesic distance, metres",
        ),
        (
            "window_margin",
            "integer",
            "cells of margin around the planning window",
        ),
        (
            "reuse_field",
            "bool",
            "repair the last step's distance field instead of solving afresh (the same field either way)",
        ),
    ];
    fn check(&self) -> Result<(), String> {
        let nonneg = |n: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(format!("{n} must be a number >= 0, got {v}"))
            }
        };
        nonneg("stop_distance", self.stop_distance)?;
        nonneg("arrive_distance", self.arrive_distance)?;
        if self.obstacle_dilation > 20 {
            return Err(format!(
                "obstacle_dilation must be at most 20 cells, got {}",
                self.obstacle_dilation
            ));
        }
        Ok(())
    }
}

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
    approach_key: ApproachKey,
    agent_radius: f32,
    forward_step: f32,
    /// Consecutive calls with no clear step closer to the goal.
    stuck: u32,
    /// What the last repair of the goal's field kept (`None` when the last step
    /// solved afresh by configuration).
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
            approach_changed: Vec::new(),
            approach_scratch: ApproachScratch::default(),
            approach_key: ApproachKey::default(),
            agent_radius: 0.18,
            forward_step: 0.25,
            stuck: 0,
            last_repair: None,
            stop_margin: 0.0,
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
        self.approach_key.valid = false;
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
        for sighted in [true, false] {
            if !sighted {
                if !approach || self.fmm.value(a).is_finite() {
                    break;
                }
                self.seeds.clear();
                self.approach_seeds_unsighted(&goals, goal.approach_radius / res, win, res);
                fallback = true;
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
        }
        let field = if fallback {
            &self.fmm_fallback
        } else {
            &self.fmm
        };
        let d_agent = field.value(a);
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

/// Whether a goal is approached (within its radius, with a line of sight) rather
/// than reached cell by cell.
fn approach_goal(goal: &Goal) -> bool {
    goal.approach_radius.is_finite() && goal.approach_radius > 0.0
}

impl FmmPlanner {
    /// Seeds of an approach goal: goal objects stand on or in furniture that is
    /// obstacle. Every cell of the window within `radius` cells of a goal cell, not
    /// itself an obstacle (nor a collision mark) and with a line of sight to it on
    /// the map, is a seed carrying its straight-line distance to the goal cell
    /// (reaching over the table), and passable even inside the dilation band.
    fn approach_seeds(
        &mut self,
        goals: &[[u32; 2]],
        radius: f32,
        win: [usize; 4],
        map: &MapView<'_>,
    ) {
        let (w, res) = (map.width as usize, map.resolution);
        let obstacle = map.obstacle.as_slice();
        // Only cells within the radius of a goal cell can be seeds, and the sight
        // lines between them stay in their box: the distances depend on the goal,
        // the radius and the obstacles of that box, and are kept while those stay.
        let bx = approach_box(goals, radius, win);
        let found = self.approach_key.check(
            goals,
            radius,
            bx,
            |k| obstacle[k] >= 0.5,
            w,
            &mut self.approach_changed,
        );
        // The sight lines read the key's copy of the box's obstacles: the same
        // cells, in a small array instead of rows of the whole map.
        let key = &self.approach_key.obstacles;
        let bw = bx[2] - bx[0];
        let obstacle_at = |i: u32, j: u32| key[(j as usize - bx[1]) * bw + (i as usize - bx[0])];
        match found {
            KeyMatch::Same => {}
            // A few cells flipped (the mapper's frame touches a wedge): only the
            // cells whose sight lines can pass through them are computed again —
            // the same distances as a fresh call, bit for bit.
            KeyMatch::Edited => nav_common::approach::approach_distances_after(
                goals,
                radius,
                bx,
                &self.approach_changed,
                obstacle_at,
                &mut self.approach,
                &mut self.approach_scratch,
            ),
            KeyMatch::New => nav_common::approach::approach_distances(
                goals,
                radius,
                bx,
                obstacle_at,
                &mut self.approach,
                &mut self.approach_scratch,
            ),
        }
        self.push_approach_seeds(bx, win, res, false);
    }

    /// Seeds from `self.approach` (or, `unsighted`, `self.approach_unsighted`:
    /// distances over the box `bx`, cells): every finite one on a cell that is not
    /// itself an obstacle, in window order.
    fn push_approach_seeds(&mut self, bx: [usize; 4], win: [usize; 4], res: f32, unsighted: bool) {
        let (bw, ww) = (bx[2] - bx[0], win[2] - win[0]);
        let distances = if unsighted {
            &self.approach_unsighted
        } else {
            &self.approach
        };
        for (b, &d) in distances.iter().enumerate() {
            let (i, j) = (bx[0] + b % bw, bx[1] + b / bw);
            let k = (j - win[1]) * ww + (i - win[0]);
            if d.is_finite() && !self.dilation.obstacle_at(i, j) {
                self.passable[k] = true;
                self.seeds.push((k, d * res));
            }
        }
    }

    /// The fallback seeds of an approach goal: every cell within `radius` cells of
    /// a goal cell that is not an obstacle, line of sight or not.
    fn approach_seeds_unsighted(
        &mut self,
        goals: &[[u32; 2]],
        radius: f32,
        win: [usize; 4],
        res: f32,
    ) {
        let bx = approach_box(goals, radius, win);
        nav_common::approach::approach_distances(
            goals,
            radius,
            bx,
            |_, _| false,
            &mut self.approach_unsighted,
            &mut self.approach_scratch,
        );
        // Its own buffer: the sighted distances stay what their key says.
        self.push_approach_seeds(bx, win, res, true);
    }

    fn mark_collision(&mut self, map: &MapView<'_>, agent: &AgentState) {
        self.mark_ahead(map, [agent.pose.x, agent.pose.y], agent.pose.yaw);
    }

    /// Marks the cells just ahead of a body at `p` heading `yaw` (a line across the
    /// heading, the body's width) in the collision layer.
    fn mark_ahead(&mut self, map: &MapView<'_>, p: [f32; 2], yaw: f32) {
        let (s, c) = yaw.sin_cos();
        let ahead = self.agent_radius + map.resolution;
        let half = self.agent_radius;
        let steps = (2.0 * half / map.resolution).ceil() as i32;
        for k in -steps..=steps {
            let lat = k as f32 * map.resolution * 0.25;
            let x = p[0] + c * ahead + s * lat;
            let y = p[1] + s * ahead - c * lat;
            if let Some(cell) = map.cell(x, y) {
                let k = map.index(cell[0], cell[1]);
                if !self.collisions[k] {
                    self.collisions[k] = true;
                    self.marked.push(k as u32);
                    // A mark outside the bounds is not scanned by the update.
                    let (w, h) = (map.width as usize, map.height as usize);
                    self.dilation.set(w, h, k, true);
                }
            }
        }
    }
}

/// The box of the cells within `radius` cells of a goal cell, clipped to the
/// window (empty when no goal cell is in it).
fn approach_box(goals: &[[u32; 2]], radius: f32, win: [usize; 4]) -> [usize; 4] {
    let r = if radius.is_finite() && radius > 0.0 {
        radius.floor() as usize
    } else {
        0
    };
    let inside = goals.iter().filter(|g| {
        let (i, j) = (g[0] as usize, g[1] as usize);
        i >= win[0] && j >= win[1] && i < win[2] && j < win[3]
    });
    let mut b = [usize::MAX, usize::MAX, 0, 0];
    for g in inside {
        let (i, j) = (g[0] as usize, g[1] as usize);
        b = [b[0].min(i), b[1].min(j), b[2].max(i + 1), b[3].max(j + 1)];
    }
    if b[0] == usize::MAX {
        return [win[0], win[1], win[0], win[1]];
    }
    [
        b[0].saturating_sub(r).max(win[0]),
        b[1].saturating_sub(r).max(win[1]),
        (b[2] + r).min(win[2]),
        (b[3] + r).min(win[3]),
    ]
}

/// What the approach distances of a goal depend on: the goal cells, the radius,
/// the box and the obstacles in it.
#[derive(Debug, Default)]
struct ApproachKey {
    valid: bool,
    goals: Vec<[u32; 2]>,
    radius: u32,
    bx: [usize; 4],
    obstacles: Vec<bool>,
}

/// What [`ApproachKey::check`] found.
#[derive(Debug, PartialEq, Eq)]
enum KeyMatch {
    /// The same inputs: the distances stand.
    Same,
    /// The same goal, radius and box; the obstacle cells listed flipped.
    Edited,
    /// Anything else: the distances are to be computed afresh.
    New,
}

impl ApproachKey {
    /// Compares the key with these inputs and rewrites it to them in place (a
    /// plan call compares, it does not allocate); on `Edited`, `changed` lists the
    /// flipped cells (map coordinates).
    fn check(
        &mut self,
        goals: &[[u32; 2]],
        radius: f32,
        bx: [usize; 4],
        obstacle: impl Fn(usize) -> bool,
        w: usize,
        changed: &mut Vec<[u32; 2]>,
    ) -> KeyMatch {
        changed.clear();
        let cells = (bx[1]..bx[3]).flat_map(|j| (bx[0]..bx[2]).map(move |i| (i, j)));
        if self.valid && self.radius == radius.to_bits() && self.bx == bx && self.goals == goals {
            for ((i, j), old) in cells.zip(self.obstacles.iter_mut()) {
                let now = obstacle(j * w + i);
                if now != *old {
                    *old = now;
                    changed.push([i as u32, j as u32]);
                }
            }
            // However many cells flipped, the update computes at most the box
            // again, and never more than a fresh call would.
            return if changed.is_empty() {
                KeyMatch::Same
            } else {
                KeyMatch::Edited
            };
        }
        self.valid = true;
        self.goals.clear();
        self.goals.extend_from_slice(goals);
        self.radius = radius.to_bits();
        self.bx = bx;
        self.obstacles.clear();
        self.obstacles
            .extend(cells.map(|(i, j)| obstacle(j * w + i)));
        KeyMatch::New
    }
}

/// Local (window) indices of the cells of a disc of `r` cells around `c`, clipped
/// to the window `win` = [i0, j0, i1, j1).
fn disc_cells(c: [u32; 2], r: i64, win: [usize; 4]) -> impl Iterator<Item = usize> {
    let ww = (win[2] - win[0]) as i64;
    (-r..=r)
        .flat_map(move |dj| (-r..=r).map(move |di| (di, dj)))
        .filter_map(move |(di, dj)| {
            let (i, j) = (c[0] as i64 + di, c[1] as i64 + dj);
            let inside = di * di + dj * dj <= r * r
                && i >= win[0] as i64
                && j >= win[1] as i64
                && i < win[2] as i64
                && j < win[3] as i64;
            inside.then(|| ((j - win[1] as i64) * ww + (i - win[0] as i64)) as usize)
        })
}

/// Whether the agent's disc (radius `r`), swept `len` metres along `dir` from `p`,
/// stays clear of every obstacle cell of the map and of the collision layer.
fn body_clear(
    map: &MapView<'_>,
    collisions: &[bool],
    r: f32,
    p: [f32; 2],
    dir: [f32; 2],
    len: f32,
) -> bool {
    let res = map.resolution;

    let rc = (r / res).ceil() as i64 + 1;
    let samples = (len / (res * 0.5)).ceil().max(1.0) as usize;
    let obstacle = map.obstacle.as_slice();
    for s in 1..=samples {
        let d = len * s as f32 / samples as f32;
        let q = [p[0] + dir[0] * d, p[1] + dir[1] * d];
        let Some(c) = map.cell(q[0], q[1]) else {
            return false;
        };
        for dj in -rc..=rc {
            for di in -rc..=rc {
                let (i, j) = (c[0] as i64 + di, c[1] as i64 + dj);
                if i < 0 || j < 0 || i >= map.width as i64 || j >= map.height as i64 {
                    continue;
                }
                let k = j as usize * map.width as usize + i as usize;
                if obstacle[k] < 0.5 && !collisions[k] {
                    continue;
                }
                // Distance from q to the cell's nearest point.
                let x0 = map.origin[0] + i as f32 * res;
                let y0 = map.origin[1] + j as f32 * res;
                let dx = (x0 - q[0]).max(0.0).max(q[0] - (x0 + res));
                let dy = (y0 - q[1]).max(0.0).max(q[1] - (y0 + res));
                // Cells the agent stands in at the start do not count (the map is
                // coarse and the agent is there).
                let start_d = {
                    let dx0 = (x0 - p[0]).max(0.0).max(p[0] - (x0 + res));
                    let dy0 = (y0 - p[1]).max(0.0).max(p[1] - (y0 + res));
                    (dx0 * dx0 + dy0 * dy0).sqrt()
                };
                if (dx * dx + dy * dy).sqrt() < r && start_d >= r * 0.5 {
                    return false;
                }
            }
        }
    }
    true
}

export_plugin! {
    description: "Fast-marching planner (SemExp)",
    mappers: [],
    explorations: [],
    planners: [FmmPlanner],
}

#[cfg(test)]
mod tests {
    use super::*;
    use navlab_plugin_api::abi_stable::std_types::{RSlice, RVec};
    use navlab_plugin_api::{CameraInfo, Pose2};

    fn info() -> EpisodeInfo {
        EpisodeInfo {
            classes: RVec::new(),
            class_groups: RVec::new(),
            goal_class: 0,
            camera: CameraInfo {
                width: 160,
                height: 120,
                hfov_deg: 79.0,
                height_m: 0.88,
                min_depth: 0.5,
                max_depth: 5.0,
            },
            forward_step: 0.25,
            turn_deg: 30.0,
            agent_radius: 0.18,
            max_steps: 500,
            seed: 0,
        }
    }

    /// A 100×100 map at 5 cm, all explored; `wall` cells are obstacles.
    fn map(wall: &dyn Fn(usize, usize) -> bool) -> (Vec<f32>, Vec<f32>) {
        let n = 100;
        let obstacle = (0..n * n)
            .map(|k| if wall(k % n, k / n) { 1.0 } else { 0.0 })
            .collect();
        (obstacle, vec![1.0; n * n])
    }

    fn view<'a>(o: &'a [f32], e: &'a [f32]) -> MapView<'a> {
        MapView {
            width: 100,
            height: 100,
            channels: 0,
            resolution: 0.05,
            origin: [0.0, 0.0],
            obstacle: RSlice::from_slice(o),
            explored: RSlice::from_slice(e),
            semantic: RSlice::from_slice(&[]),
            bounds: [0, 0, 100, 100],
        }
    }

    fn agent(x: f32, y: f32, yaw: f32) -> AgentState {
        AgentState {
            pose: Pose2 { x, y, yaw },
            step: 0,
            collided: false,
            last_action: Action::TurnLeft,
        }
    }

    fn planner() -> FmmPlanner {
        let mut p = FmmPlanner::new(PlannerParams::default()).unwrap();
        p.reset(&info()).unwrap();
        p
    }

    #[test]
    fn drives_toward_a_goal_ahead_and_turns_toward_one_behind() {
        let (o, e) = map(&|_, _| false);
        let mut p = planner();
        let goal = Goal {
            cells: vec![[80, 50]].into(),
            stop_on_arrival: true,
            approach_radius: 1.0,
        };
        let plan = p.plan(&view(&o, &e), &agent(1.0, 2.5, 0.0), &goal).unwrap();
        assert_eq!(
            (plan.action, plan.status),
            (Action::MoveForward, PlanStatus::Planning)
        );
        // Facing +y with the goal along +x: the goal is to the right.
        let plan = p
            .plan(
                &view(&o, &e),
                &agent(1.0, 2.5, std::f32::consts::FRAC_PI_2),
                &goal,
            )
            .unwrap();
        assert_eq!(plan.action, Action::TurnRight);
        // Within stop_distance of the goal: STOP, reached.
        let plan = p
            .plan(&view(&o, &e), &agent(3.75, 2.5, 0.0), &goal)
            .unwrap();
        assert_eq!(
            (plan.action, plan.status),
            (Action::Stop, PlanStatus::Reached)
        );
    }

    #[test]
    fn goes_around_a_wall_not_into_it_and_reports_unreachable_goals() {
        // A wall at x = 2.5 m from y = 0 to 4 m, open above y = 4 m.
        let (o, e) = map(&|i, j| i == 50 && j < 80);
        let mut p = planner();
        let goal = Goal {
            cells: vec![[80, 20]].into(),
            stop_on_arrival: false,
            approach_radius: 0.0,
        };
        // 0.3 m in front of the wall, facing it: forward would touch it.
        let plan = p.plan(&view(&o, &e), &agent(2.2, 1.0, 0.0), &goal).unwrap();
        assert_ne!(plan.action, Action::MoveForward);
        assert_eq!(plan.status, PlanStatus::Planning);
        // A goal enclosed by obstacles is unreachable.
        let (o, e) = map(&|i, j| {
            (i == 70 || i == 90) && (10..=30).contains(&j)
                || (j == 10 || j == 30) && (70..=90).contains(&i)
        });
        let plan = p.plan(&view(&o, &e), &agent(1.0, 1.0, 0.0), &goal).unwrap();
        assert_eq!(plan.status, PlanStatus::Unreachable);
    }

    /// Follows the planner from `start` for at most `steps` steps, moving the agent
    /// as the simulator would (the planner only moves where its body is clear).
    /// Every (action, status) and the pose at the end.
    fn drive(
        p: &mut FmmPlanner,
        v: &MapView<'_>,
        start: AgentState,
        goal: &Goal,
        steps: usize,
    ) -> (Vec<(Action, PlanStatus)>, Pose2) {
        let mut a = start;
        let mut out = Vec::new();
        for _ in 0..steps {
            let plan = p.plan(v, &a, goal).unwrap();
            out.push((plan.action, plan.status));
            if plan.status != PlanStatus::Planning || plan.action == Action::Stop {
                break;
            }
            step_agent(&mut a, plan.action);
        }
        (out, a.pose)
    }

    /// Moves the agent as the simulator would for an action other than STOP:
    /// 0.25 m forward or a 30° turn.
    fn step_agent(a: &mut AgentState, action: Action) {
        let t = 30f32.to_radians();
        match action {
            Action::MoveForward => {
                a.pose.x += a.pose.yaw.cos() * 0.25;
                a.pose.y += a.pose.yaw.sin() * 0.25;
            }
            Action::TurnLeft => a.pose.yaw += t,
            Action::TurnRight => a.pose.yaw -= t,
            Action::Stop => {}
        }
        a.last_action = action;
    }

    /// A gap of 7 cells (0.35 m) in a wall: the dilation (3 cells each side) leaves
    /// its middle cell open, so the field runs through it, but the 0.36 m body does
    /// not fit. The planner marks the gap when no step down the field is clear and
    /// goes round the wall's end, instead of turning on the spot until it reports
    /// the goal unreachable.
    #[test]
    fn a_gap_the_body_does_not_fit_is_marked_and_gone_round() {
        let (o, e) = map(&|i, j| i == 50 && j < 80 && !(48..=54).contains(&j));
        let mut p = planner();
        let goal = Goal {
            cells: vec![[80, 51]].into(),
            stop_on_arrival: false,
            approach_radius: 0.0,
        };
        let start = agent(1.0, 2.575, 0.0);
        let (trace, end) = drive(&mut p, &view(&o, &e), start, &goal, 400);
        assert_eq!(trace.last().map(|t| t.1), Some(PlanStatus::Reached));
        assert!(!trace.iter().any(|&(_, s)| s == PlanStatus::Unreachable));
        assert!(end.x > 3.5, "ended at {end:?}");
        // The gap (cells 48..=54 of column 50) was marked, where the agent stood
        // in front of it: it went round the wall's end, not through.
        let in_gap = |k: usize| (47..=55).contains(&(k / 100)) && (48..=51).contains(&(k % 100));
        assert!(
            (0..10_000).any(|k| p.collisions[k] && in_gap(k)),
            "nothing marked at the gap"
        );
    }

    /// Maps every wall cell of `world` within 1.5 m of the agent as an obstacle
    /// of the 100 × 100 map `o` (0.05 m cells): what comes into view as it drives.
    fn map_around(o: &mut [f32], world: &dyn Fn(usize, usize) -> bool, a: &AgentState) {
        let (ci, cj) = (a.pose.x / 0.05, a.pose.y / 0.05);
        for (k, v) in o.iter_mut().enumerate() {
            let (i, j) = (k % 100, k / 100);
            let d2 = (i as f32 + 0.5 - ci).powi(2) + (j as f32 + 0.5 - cj).powi(2);
            if world(i, j) && d2 <= 30.0 * 30.0 {
                *v = 1.0;
            }
        }
    }

    /// Obstacles come into view as the agent drives (every wall cell within 1.5 m
    /// of it is mapped), toward a stop goal on a table and then toward a far cell:
    /// the planner that repairs its field plans the same actions as one that solves
    /// afresh, and holds the same field, bit for bit, at every step.
    #[test]
    fn a_repaired_field_plans_what_a_fresh_solve_plans() {
        let world = |i: usize, j: usize| {
            (i == 40 && (10..70).contains(&j))
                || (j == 70 && (20..60).contains(&i))
                || ((75..82).contains(&i) && (55..62).contains(&j))
        };
        let goals = [
            Goal {
                cells: vec![[78, 58]].into(),
                stop_on_arrival: true,
                approach_radius: 1.0,
            },
            Goal {
                cells: vec![[90, 90]].into(),
                stop_on_arrival: false,
                approach_radius: 0.0,
            },
        ];
        let mut fresh = FmmPlanner::new(PlannerParams {
            reuse_field: false,
            ..PlannerParams::default()
        })
        .unwrap();
        fresh.reset(&info()).unwrap();
        let mut repaired = planner();
        let mut a = agent(1.0, 2.0, 0.0);
        let mut o = vec![0f32; 100 * 100];
        let e = vec![1f32; 100 * 100];
        let (mut plans, mut reused, mut kept, mut marched) = (0, 0, 0, 0);
        for goal in &goals {
            for _ in 0..120 {
                map_around(&mut o, &world, &a);
                let want = fresh.plan(&view(&o, &e), &a, goal).unwrap();
                let got = repaired.plan(&view(&o, &e), &a, goal).unwrap();
                if let Some(r) = repaired.last_repair {
                    reused += usize::from(!r.fresh);
                    kept += r.kept;
                    marched += r.marched;
                }
                assert_eq!((got.action, got.status), (want.action, want.status));
                let bits = |f: &Fmm| f.values().map(f32::to_bits).collect::<Vec<_>>();
                assert_eq!(bits(&repaired.fmm), bits(&fresh.fmm));
                plans += 1;
                if want.status != PlanStatus::Planning || want.action == Action::Stop {
                    break;
                }
                step_agent(&mut a, want.action);
            }
        }
        assert!(plans > 30, "{plans} plans");
        // The repairs did keep most of the field on most steps.
        assert!(
            reused > plans / 2 && kept > marched,
            "{reused} of {plans} repaired, {kept} cells kept, {marched} marched"
        );
    }

    /// The field stopped at the agent's value (`stop_margin` 0) plans what the
    /// field marched over the whole window plans, at every step of drives where
    /// walls and clutter come into view (approach, stop and explore goals, from
    /// several starts); and it marches fewer cells.
    #[test]
    fn a_field_stopped_at_the_agent_plans_what_the_whole_field_plans() {
        let mut rng = 0x9e37_79b9_7f4a_7c15u64;
        let mut clutter = vec![false; 100 * 100];
        for c in clutter.iter_mut() {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            *c = rng.is_multiple_of(300);
        }
        // None on or next to the starts.
        for (si, sj) in [(20usize, 40usize), (90, 12), (12, 92)] {
            for j in sj - 6..sj + 6 {
                for i in si - 6..(si + 6).min(100) {
                    clutter[j * 100 + i] = false;
                }
            }
        }
        let world = |i: usize, j: usize| {
            (i == 40 && (10..70).contains(&j))
                || (j == 70 && (20..60).contains(&i))
                || ((75..82).contains(&i) && (55..62).contains(&j))
                || clutter[j * 100 + i]
        };
        let goals = [
            Goal {
                cells: vec![[78, 58]].into(),
                stop_on_arrival: true,
                approach_radius: 1.0,
            },
            Goal {
                cells: vec![[90, 90]].into(),
                stop_on_arrival: false,
                approach_radius: 0.0,
            },
            Goal {
                cells: vec![[10, 85], [11, 85]].into(),
                stop_on_arrival: true,
                approach_radius: 0.0,
            },
        ];
        let (mut plans, mut moves, mut marched_stopped, mut marched_whole) = (0, 0, 0, 0);
        for start in [(1.0, 2.0, 0.0), (4.5, 0.6, 1.2), (0.6, 4.6, -0.5)] {
            let mut stopped = planner();
            let mut whole = planner();
            whole.stop_margin = f32::INFINITY;
            let mut a = agent(start.0, start.1, start.2);
            let mut o = vec![0f32; 100 * 100];
            let e = vec![1f32; 100 * 100];
            for goal in &goals {
                for _ in 0..150 {
                    map_around(&mut o, &world, &a);
                    let want = whole.plan(&view(&o, &e), &a, goal).unwrap();
                    let got = stopped.plan(&view(&o, &e), &a, goal).unwrap();
                    assert_eq!(
                        (got.action, got.status),
                        (want.action, want.status),
                        "plan {plans}"
                    );
                    marched_stopped += stopped.last_repair.map_or(0, |r| r.marched);
                    marched_whole += whole.last_repair.map_or(0, |r| r.marched);
                    plans += 1;
                    if want.status != PlanStatus::Planning || want.action == Action::Stop {
                        break;
                    }
                    moves += usize::from(want.action == Action::MoveForward);
                    let before = a.pose;
                    step_agent(&mut a, want.action);
                    // A step that would end in an obstacle is a bump: no move.
                    let (i, j) = ((a.pose.x / 0.05) as usize, (a.pose.y / 0.05) as usize);
                    if a.pose.x < 0.0 || a.pose.y < 0.0 || i >= 100 || j >= 100 || world(i, j) {
                        a.pose = before;
                        a.collided = true;
                    } else {
                        a.collided = false;
                    }
                }
            }
        }
        assert!(plans > 100 && moves > 50, "{plans} plans, {moves} moves");
        assert!(
            marched_stopped < marched_whole,
            "stopped {marched_stopped} vs whole {marched_whole} cells"
        );
    }

    fn centre(c: [u32; 2]) -> [f32; 2] {
        [(c[0] as f32 + 0.5) * 0.05, (c[1] as f32 + 0.5) * 0.05]
    }

    #[test]
    fn a_goal_on_a_table_is_approached_whether_or_not_it_stops() {
        // A 0.5 m table at x 3.0–3.5 m, y 2.25–2.75 m; the goal cells on it.
        let table = |i: usize, j: usize| (60..70).contains(&i) && (45..55).contains(&j);
        let (o, e) = map(&table);
        let v = view(&o, &e);
        let cells: Vec<[u32; 2]> = vec![[64, 49], [65, 50]];
        let mut runs = Vec::new();
        for stop in [true, false] {
            let goal = Goal {
                cells: cells.clone().into(),
                stop_on_arrival: stop,
                approach_radius: 1.0,
            };
            let mut p = planner();
            let (trace, end) = drive(&mut p, &v, agent(0.5, 2.5, 0.0), &goal, 100);
            // Planning until next to the table, then reached (and STOP).
            let (last, before) = trace.split_last().unwrap();
            assert_eq!(*last, (Action::Stop, PlanStatus::Reached), "stop {stop}");
            assert!(before.len() >= 4, "{trace:?}");
            assert!(before.iter().all(|&(_, s)| s == PlanStatus::Planning));
            let g = centre([65, 50]);
            let d = ((end.x - g[0]).powi(2) + (end.y - g[1]).powi(2)).sqrt();
            assert!(d <= 1.0 + 0.8, "ended {d} m from the goal at {end:?}");
            assert!(end.x < 3.0, "on the near side of the table: {end:?}");
            runs.push(trace);
        }
        // The same drive for a stop and a non-stop goal.
        assert_eq!(runs[0], runs[1]);
        // An explore goal (approach_radius 0) is the cells themselves, as before:
        // on the table, out of reach.
        let goal = Goal {
            cells: cells.into(),
            stop_on_arrival: false,
            approach_radius: 0.0,
        };
        let plan = planner().plan(&v, &agent(0.5, 2.5, 0.0), &goal).unwrap();
        assert_eq!(plan.status, PlanStatus::Unreachable);
    }

    #[test]
    fn a_goal_seen_only_from_an_enclosed_pocket_is_approached_as_close_as_the_map_allows() {
        // The table of the test above inside a closed ring of chairs 2 cells away:
        // only the gap between them sees the goal, and the gap cannot be entered.
        let table = |i: usize, j: usize| (60..70).contains(&i) && (45..55).contains(&j);
        let ring = |i: usize, j: usize| {
            (57..73).contains(&i)
                && (42..58).contains(&j)
                && (i == 57 || i == 72 || j == 42 || j == 57)
        };
        let (o, e) = map(&|i, j| table(i, j) || ring(i, j));
        let v = view(&o, &e);
        let goal = Goal {
            cells: vec![[65, 50]].into(),
            stop_on_arrival: true,
            approach_radius: 1.0,
        };
        let mut p = planner();
        let (trace, end) = drive(&mut p, &v, agent(0.5, 2.5, 0.0), &goal, 100);
        assert_eq!(
            trace.last().copied(),
            Some((Action::Stop, PlanStatus::Reached)),
            "{trace:?}"
        );
        assert!(!trace.iter().any(|&(_, s)| s == PlanStatus::Unreachable));
        let g = centre([65, 50]);
        let d = ((end.x - g[0]).powi(2) + (end.y - g[1]).powi(2)).sqrt();
        assert!(d <= 1.0 + 0.8, "ended {d} m from the goal at {end:?}");
        assert!(end.x < 57.0 * 0.05, "outside the ring: {end:?}");
    }

    #[test]
    fn a_goal_behind_a_wall_is_approached_from_where_it_is_seen() {
        // A wall at x = 2.5 m from y = 0 to 4 m, open above; a table just behind it
        // at x 2.6–2.9 m with the goal cell on it, 0.6 m from the agent through the
        // wall but far around it.
        let (o, e) =
            map(&|i, j| i == 50 && j < 80 || (52..58).contains(&i) && (18..24).contains(&j));
        let v = view(&o, &e);
        for stop in [true, false] {
            let goal = Goal {
                cells: vec![[55, 20]].into(),
                stop_on_arrival: stop,
                approach_radius: 1.0,
            };
            let mut p = planner();
            // At the wall's back, within the radius: not arrived.
            let (trace, end) = drive(&mut p, &v, agent(2.2, 1.0, 0.0), &goal, 300);
            assert_eq!(trace[0].1, PlanStatus::Planning);
            assert_eq!(trace.last().unwrap().1, PlanStatus::Reached, "{trace:?}");
            // It drove around the wall to the goal's side.
            assert!(end.x > 2.55, "stop {stop}: ended at {end:?}");
            assert!(trace.len() > 30, "{}", trace.len());
        }
    }

    #[test]
    fn parameters_are_checked() {
        let e =
            navlab_plugin_api::parse_params::<PlannerParams>("fmm_planner", "stop_distance = -1.0")
                .unwrap_err();
        assert!(e.message.contains("stop_distance"), "{e}");
        let e =
            navlab_plugin_api::parse_params::<PlannerParams>("fmm_planner", "stop_distanse = 1.0")
                .unwrap_err();
        assert!(e.message.contains("stop_distanse"), "{e}");
        // The approach radius comes from the goal now, not from the planner.
        let e =
            navlab_plugin_api::parse_params::<PlannerParams>("fmm_planner", "goal_radius = 1.0")
                .unwrap_err();
        assert!(e.message.contains("goal_radius"), "{e}");
    }
}
