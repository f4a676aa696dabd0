//! `fmm_planner` — SemExp's planner: a geodesic distance map to the goal cells by
//! fast marching over the dilated obstacle map, a short-term goal a little way along
//! it, and the discrete action toward that.
//!
//! * Passable cells: not within `obstacle_dilation` cells of an obstacle (unknown
//!   counts as free, as in SemExp), plus the cells around the agent (it is standing
//!   there), plus the goal region: for a stop goal, every cell within `goal_radius`
//!   of a goal cell (goal objects stand on or inside furniture that is obstacle);
//!   for an explore goal, the goal cells themselves.
//! * The distance field is solved only in the window spanning the explored area,
//!   the agent and the goal, plus a margin: nothing outside can shorten a path.
//! * Arrival: the field at the agent is within `stop_distance` (stop goals) or
//!   `arrive_distance` (explore goals). A stop goal then returns STOP.
//! * Action: of the forward steps along the headings the agent can turn to, the one
//!   whose end has the least distance and whose swept disc touches no obstacle;
//!   forward if that is straight ahead, else a turn toward it. With no such step, a
//!   stop goal within `goal_radius` counts as reached (as close as the body allows),
//!   and a full turn without one reports the goal unreachable.
//! * A blocked forward step marks the cells just ahead as obstacles in the planner's
//!   own collision layer for the rest of the episode.

use nav_common::fmm::Fmm;
use nav_common::morph::{bbox, dilate_into, disc_offsets, grow_window};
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
    /// Radius around stop-goal cells that counts as goal region, metres.
    pub goal_radius: f64,
    /// Stop goals are reached within this geodesic distance, metres.
    pub stop_distance: f64,
    /// Explore goals are reached within this geodesic distance, metres.
    pub arrive_distance: f64,
    /// Extra cells around the planning window.
    pub window_margin: u32,
}

impl Default for PlannerParams {
    fn default() -> Self {
        PlannerParams {
            obstacle_dilation: 3,
            goal_radius: 1.0,
            stop_distance: 0.8,
            arrive_distance: 0.4,
            window_margin: 20,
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
            "goal_radius",
            "float",
            "metres around stop-goal cells that count as the goal region",
        ),
        (
            "stop_distance",
            "float",
            "stop goals are reached within this geodesic distance, metres",
        ),
        (
            "arrive_distance",
            "float",
            "explore goals are reached within this geodesic distance, metres",
        ),
        (
            "window_margin",
            "integer",
            "cells of margin around the planning window",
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
        nonneg("goal_radius", self.goal_radius)?;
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
    fmm: Fmm,
    offsets: Vec<(i32, i32)>,
    /// Collision marks of this episode, map-sized.
    collisions: Vec<bool>,
    raw: Vec<bool>,
    blocked: Vec<bool>,
    passable: Vec<bool>,
    seeds: Vec<(usize, f32)>,
    agent_radius: f32,
    /// Width of the map of the current call.
    map_width: usize,
    offsets_seed: Vec<(usize, f32)>,
    forward_step: f32,
    /// Consecutive calls with no clear step closer to the goal.
    stuck: u32,
}

impl Component for FmmPlanner {
    type Params = PlannerParams;
    const NAME: &'static str = "fmm_planner";
    const DESCRIPTION: &'static str =
        "fast-marching planner over the dilated obstacle map (SemExp)";
    fn new(params: PlannerParams) -> Result<Self, PluginError> {
        Ok(FmmPlanner {
            offsets: disc_offsets(params.obstacle_dilation as i32),
            params,
            turn: 30f32.to_radians(),
            fmm: Fmm::new(),
            collisions: Vec::new(),
            raw: Vec::new(),
            blocked: Vec::new(),
            passable: Vec::new(),
            seeds: Vec::new(),
            agent_radius: 0.18,
            map_width: 0,
            offsets_seed: Vec::new(),
            forward_step: 0.25,
            stuck: 0,
        })
    }
}

impl Planner for FmmPlanner {
    fn reset(&mut self, ep: &EpisodeInfo) -> Result<(), PluginError> {
        self.turn = ep.turn_deg.to_radians();
        self.forward_step = ep.forward_step;
        self.agent_radius = ep.agent_radius;
        self.collisions.clear();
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
        self.map_width = w;
        if self.collisions.len() != n {
            self.collisions = vec![false; n];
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
        let known = bbox(w, h, |k| explored[k] >= 0.5).unwrap_or([
            ac[0] as usize,
            ac[1] as usize,
            ac[0] as usize + 1,
            ac[1] as usize + 1,
        ]);
        let mut extra = goals.clone();
        extra.push(ac);
        let win = grow_window(known, self.params.window_margin as usize, &extra, w, h);

        // Obstacles (map + collision marks), dilated, within the window.
        self.raw.clear();
        self.raw.resize(n, false);
        self.blocked.clear();
        self.blocked.resize(n, false);
        for j in win[1]..win[3] {
            for i in win[0]..win[2] {
                let k = j * w + i;
                self.raw[k] = obstacle[k] >= 0.5 || self.collisions[k];
            }
        }
        dilate_into(&self.raw, w, win, &self.offsets, &mut self.blocked);
        self.passable.clear();
        self.passable.resize(n, false);
        for j in win[1]..win[3] {
            for i in win[0]..win[2] {
                let k = j * w + i;
                self.passable[k] = !self.blocked[k];
            }
        }
        // The agent's own disc is passable unless an obstacle is really there.
        let ar = (self.agent_radius / res).ceil() as i64;
        self.for_disc(ac, ar, win, |k, s| {
            if !s.raw[k] {
                s.passable[k] = true;
            }
        });
        self.seeds.clear();
        if goal.stop_on_arrival {
            // Goal objects stand on or in furniture that is obstacle. Every cell within
            // goal_radius of a goal cell that is not itself an obstacle is a seed
            // carrying its straight-line distance to the nearest goal cell (reaching
            // over the table), and passable even inside the dilation band.
            let gr = (self.params.goal_radius as f32 / res).round() as i64;
            self.offsets_seed.clear();
            for &g in &goals {
                self.for_disc(g, gr, win, |k, s| {
                    if !s.raw[k] {
                        s.passable[k] = true;
                        let (i, j) = ((k % s.map_width) as f32, (k / s.map_width) as f32);
                        let e =
                            ((i - g[0] as f32).powi(2) + (j - g[1] as f32).powi(2)).sqrt() * res;
                        s.offsets_seed.push((k, e));
                    }
                });
            }
            self.seeds.append(&mut self.offsets_seed);
        } else {
            for &g in &goals {
                let k = g[1] as usize * w + g[0] as usize;
                self.passable[k] = true;
                self.seeds.push((k, 0.0));
            }
        }
        let field = self
            .fmm
            .solve(&self.passable, w, h, res, &self.seeds)
            .map_err(|e| PluginError::failed(e.to_string()))?;
        let a = ac[1] as usize * w + ac[0] as usize;
        let d_agent = field[a];
        if !d_agent.is_finite() {
            return Ok(Plan {
                action: Action::Stop,
                status: PlanStatus::Unreachable,
            });
        }
        let reach = if goal.stop_on_arrival {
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
        for &k in &order {
            let hd = agent.pose.yaw + k as f32 * self.turn;
            let (sy, cy) = hd.sin_cos();
            let end = [agent.pose.x + cy * step, agent.pose.y + sy * step];
            let Some(ec) = map.cell(end[0], end[1]) else {
                continue;
            };
            let v = field[map.index(ec[0], ec[1])];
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
            }
        }
        if best.is_none() {
            self.stuck += 1;
            // As close as the body allows: a stop goal within its radius is reached.
            if goal.stop_on_arrival && d_agent <= self.params.goal_radius as f32 {
                return Ok(Plan {
                    action: Action::Stop,
                    status: PlanStatus::Reached,
                });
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

impl FmmPlanner {
    fn for_disc(
        &mut self,
        c: [u32; 2],
        r: i64,
        win: [usize; 4],
        mut f: impl FnMut(usize, &mut Self),
    ) {
        for dj in -r..=r {
            for di in -r..=r {
                if di * di + dj * dj > r * r {
                    continue;
                }
                let (i, j) = (c[0] as i64 + di, c[1] as i64 + dj);
                if i < win[0] as i64
                    || j < win[1] as i64
                    || i >= win[2] as i64
                    || j >= win[3] as i64
                {
                    continue;
                }
                let k = j as usize * self.map_width + i as usize;
                f(k, self);
            }
        }
    }

    fn mark_collision(&mut self, map: &MapView<'_>, agent: &AgentState) {
        let (s, c) = agent.pose.yaw.sin_cos();
        let ahead = self.agent_radius + map.resolution;
        let half = self.agent_radius;
        let steps = (2.0 * half / map.resolution).ceil() as i32;
        for k in -steps..=steps {
            let lat = k as f32 * map.resolution * 0.25;
            let x = agent.pose.x + c * ahead + s * lat;
            let y = agent.pose.y + s * ahead - c * lat;
            if let Some(cell) = map.cell(x, y) {
                self.collisions[map.index(cell[0], cell[1])] = true;
            }
        }
    }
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
