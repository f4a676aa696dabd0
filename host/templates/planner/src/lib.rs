//! `{{name}}`: a navlab planner. A breadth-first distance field is grown from the
//! goal (the goal cells, or for an approach goal the free cells within
//! `approach_radius` of a goal cell that see it over at most the furniture it
//! stands on) over free cells (obstacle < 0.5, unknown free — as the host's
//! planners read the map), with obstacles grown by `inflation` metres so that the
//! agent's body clears corners; the agent turns toward a cell `look_ahead` metres
//! down the field and steps, and turns away after a blocked step. Replace `plan`
//! with your own idea.

use std::collections::VecDeque;

use navlab_plugin_api::prelude::*;

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(crate = "navlab_plugin_api::serde", default, deny_unknown_fields)]
pub struct {{Name}}Params {
    pub look_ahead: f64,
    pub inflation: f64,
}

impl Default for {{Name}}Params {
    fn default() -> Self {
        {{Name}}Params { look_ahead: 0.5, inflation: 0.25 }
    }
}

impl Params for {{Name}}Params {
    const DOCS: &'static [ParamDoc] = &[
        ("look_ahead", "float", "steer toward the cell this many metres down the distance field"),
        ("inflation", "float", "metres by which obstacles are grown for the path (the agent's radius and a margin)"),
    ];
    fn check(&self) -> Result<(), String> {
        if !(self.look_ahead > 0.0 && self.look_ahead <= 5.0) {
            return Err(format!("look_ahead = {} m: expected more than 0, at most 5", self.look_ahead));
        }
        if !(0.0..=1.0).contains(&self.inflation) {
            return Err(format!("inflation = {} m: expected 0 to 1", self.inflation));
        }
        Ok(())
    }
}

pub struct {{Name}} {
    params: {{Name}}Params,
    turn: f32,
}

impl Component for {{Name}} {
    type Params = {{Name}}Params;
    const NAME: &'static str = "{{name}}";
    const DESCRIPTION: &'static str = "breadth-first distance field to the goal, turn then step";
    fn new(params: {{Name}}Params) -> Result<Self, PluginError> {
        Ok({{Name}} { params, turn: 30f32.to_radians() })
    }
}

const NEIGHBOURS: [(i64, i64); 8] = [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)];

fn obstacle(map: &MapView<'_>, i: i64, j: i64) -> bool {
    i >= 0 && j >= 0 && (i as u32) < map.width && (j as u32) < map.height
        && map.obstacle[map.index(i as u32, j as u32)] >= 0.5
}

/// Whether an obstacle lies within `r` cells (a square) of (i, j).
fn near_obstacle(map: &MapView<'_>, i: i64, j: i64, r: i64) -> bool {
    (-r..=r).any(|dj| (-r..=r).any(|di| obstacle(map, i + di, j + dj)))
}

/// Whether `from` sees `goal`: the segment crosses free cells, then at most one
/// run of obstacle cells that ends at the goal (the furniture under the object).
fn sees(map: &MapView<'_>, from: [u32; 2], goal: [u32; 2]) -> bool {
    let (di, dj) = (goal[0] as i64 - from[0] as i64, goal[1] as i64 - from[1] as i64);
    let n = di.abs().max(dj.abs()).max(1);
    let mut in_run = false;
    for s in 1..n {
        let (i, j) = (from[0] as i64 + di * s / n, from[1] as i64 + dj * s / n);
        match (obstacle(map, i, j), in_run) {
            (true, _) => in_run = true,
            (false, true) => return false, // obstacle, then free: a wall in between
            (false, false) => {}
        }
    }
    true
}

impl {{Name}} {
    /// Breadth-first path lengths (cells) to the goal's arrival cells over the
    /// cells that are not obstacles grown by `inflation`; `u32::MAX` = no path.
    fn field(
        &self,
        map: &MapView<'_>,
        goal: &Goal,
        me: [u32; 2],
        inflation: i64,
        r: i64,
        inside: &dyn Fn(i64, i64) -> bool,
    ) -> Vec<u32> {
        // Sources of the field: where arrival is.
        let mut dist = vec![u32::MAX; map.width as usize * map.height as usize];
        let mut queue = VecDeque::new();
        for &g in goal.cells.iter() {
            for dj in -r..=r {
                for di in -r..=r {
                    let (i, j) = (g[0] as i64 + di, g[1] as i64 + dj);
                    if !inside(i, j) || ((di * di + dj * dj) as f32).sqrt() > r as f32 {
                        continue;
                    }
                    let c = [i as u32, j as u32];
                    let k = map.index(c[0], c[1]);
                    let ok = if r == 0 { true } else { !obstacle(map, i, j) && sees(map, c, g) };
                    if ok && dist[k] == u32::MAX {
                        dist[k] = 0;
                        queue.push_back(c);
                    }
                }
            }
        }
        // The agent's own cell is never blocked by the growth (an agent grazing a
        // wall can still be reached by the field); the caller falls back to no
        // growth when that is not enough.
        let blocked = |i: i64, j: i64| {
            obstacle(map, i, j)
                || ([i, j] != [me[0] as i64, me[1] as i64] && near_obstacle(map, i, j, inflation))
        };
        while let Some([i, j]) = queue.pop_front() {
            let d = dist[map.index(i, j)];
            for (di, dj) in NEIGHBOURS {
                let (ni, nj) = (i as i64 + di, j as i64 + dj);
                if !inside(ni, nj) || blocked(ni, nj) {
                    continue;
                }
                let k = map.index(ni as u32, nj as u32);
                if dist[k] == u32::MAX {
                    dist[k] = d + 1;
                    queue.push_back([ni as u32, nj as u32]);
                }
            }
        }
        dist
    }
}

impl Planner for {{Name}} {
    fn reset(&mut self, episode: &EpisodeInfo) -> Result<(), PluginError> {
        self.turn = episode.turn_deg.to_radians();
        Ok(())
    }

    fn plan(&mut self, map: &MapView<'_>, agent: &AgentState, goal: &Goal) -> Result<Plan, PluginError> {
        let Some(me) = map.cell(agent.pose.x, agent.pose.y) else {
            return Err(PluginError::failed("the agent is outside the map"));
        };
        let (w, h) = (map.width as i64, map.height as i64);
        let r = (goal.approach_radius / map.resolution).ceil() as i64;
        // The field covers the written window plus a margin (beyond it all is
        // unknown, hence free: no shorter path leaves it far), not the whole map.
        let [i0, j0, i1, j1] = map.bounds.map(|v| v as i64);
        let m = r + 2;
        let (i0, j0, i1, j1) = ((i0 - m).max(0), (j0 - m).max(0), (i1 + m).min(w), (j1 + m).min(h));
        let inside = |i: i64, j: i64| i >= i0 && j >= j0 && i < i1 && j < j1;
        // The field with obstacles grown by `inflation`; without growth if that
        // leaves the agent cut off (a doorway narrower than the growth, a goal
        // against a wall), so that a tight path is still a path.
        let mut dist = Vec::new();
        let grow = (self.params.inflation as f32 / map.resolution).ceil() as i64;
        for inflation in [grow, 0] {
            dist = self.field(map, goal, me, inflation, r, &inside);
            if dist[map.index(me[0], me[1])] != u32::MAX {
                break;
            }
        }
        let here = dist[map.index(me[0], me[1])];
        if here == 0 {
            let action = if goal.stop_on_arrival { Action::Stop } else { Action::TurnLeft };
            return Ok(Plan { action, status: PlanStatus::Reached });
        }
        if here == u32::MAX {
            return Ok(Plan { action: Action::TurnLeft, status: PlanStatus::Unreachable });
        }
        if agent.collided && agent.last_action == Action::MoveForward {
            // Blocked by something the map does not show yet: turn, look again.
            return Ok(Plan { action: Action::TurnRight, status: PlanStatus::Planning });
        }
        // Follow the field downhill for `look_ahead` metres, then head there.
        let mut at = me;
        let ahead = (self.params.look_ahead as f32 / map.resolution).ceil().max(1.0) as u32;
        for _ in 0..ahead {
            let next = NEIGHBOURS
                .iter()
                .map(|(di, dj)| (at[0] as i64 + di, at[1] as i64 + dj))
                .filter(|&(i, j)| inside(i, j))
                .map(|(i, j)| [i as u32, j as u32])
                .min_by_key(|c| dist[map.index(c[0], c[1])]);
            match next {
                Some(c) if dist[map.index(c[0], c[1])] < dist[map.index(at[0], at[1])] => at = c,
                _ => break,
            }
        }
        let [tx, ty] = map.center(at);
        let bearing = (ty - agent.pose.y).atan2(tx - agent.pose.x) - agent.pose.yaw;
        let bearing = bearing.sin().atan2(bearing.cos()); // to (−π, π]
        let action = if bearing.abs() <= self.turn / 2.0 {
            Action::MoveForward
        } else if bearing > 0.0 {
            Action::TurnLeft
        } else {
            Action::TurnRight
        };
        Ok(Plan { action, status: PlanStatus::Planning })
    }
}

export_plugin! {
    description: "{{name}}: a navlab planner plugin",
    mappers: [],
    explorations: [],
    planners: [{{Name}}],
}
