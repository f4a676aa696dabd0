//! `{{name}}`: a navlab exploration policy. A frontier cell is an explored free
//! cell next to an unexplored one; 8-connected frontier cells form a group; each
//! group is proposed with its cell nearest (by path) to the agent as the target
//! and that path length as its distance. Paths are found by a breadth-first search
//! over free cells (obstacle < 0.5, unknown free, as the host's planner reads the
//! map). Replace `propose` with your own idea.

use std::collections::VecDeque;

use navlab_plugin_api::prelude::*;

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(crate = "navlab_plugin_api::serde", default, deny_unknown_fields)]
pub struct {{Name}}Params {
    pub min_size: u32,
    pub reject_radius: f64,
}

impl Default for {{Name}}Params {
    fn default() -> Self {
        {{Name}}Params { min_size: 3, reject_radius: 0.5 }
    }
}

impl Params for {{Name}}Params {
    const DOCS: &'static [ParamDoc] = &[
        ("min_size", "integer", "frontier groups with fewer cells are dropped"),
        ("reject_radius", "float", "a rejected frontier blacklists targets this close to it, metres"),
    ];
}

pub struct {{Name}} {
    params: {{Name}}Params,
    /// Centroids of the frontiers the host gave up on this episode (episode frame, metres).
    rejected: Vec<[f32; 2]>,
}

impl Component for {{Name}} {
    type Params = {{Name}}Params;
    const NAME: &'static str = "{{name}}";
    const DESCRIPTION: &'static str = "nearest frontier groups by breadth-first path length";
    fn new(params: {{Name}}Params) -> Result<Self, PluginError> {
        Ok({{Name}} { params, rejected: Vec::new() })
    }
}

/// Path length in cells from `start` to every cell of the window (u32::MAX: not reached).
fn distances(map: &MapView<'_>, start: [u32; 2]) -> Vec<u32> {
    let (w, h) = (map.width as usize, map.height as usize);
    let mut dist = vec![u32::MAX; w * h];
    let (ri, rj) = map.bounds_ranges();
    let free = |i: u32, j: u32| ri.contains(&i) && rj.contains(&j) && map.obstacle[map.index(i, j)] < 0.5;
    let mut queue = VecDeque::from([start]);
    dist[map.index(start[0], start[1])] = 0;
    while let Some([i, j]) = queue.pop_front() {
        let d = dist[map.index(i, j)];
        for (di, dj) in [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)] {
            let (ni, nj) = (i as i64 + di, j as i64 + dj);
            if ni < 0 || nj < 0 || !free(ni as u32, nj as u32) {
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

impl ExplorationPolicy for {{Name}} {
    fn reset(&mut self, _episode: &EpisodeInfo) -> Result<(), PluginError> {
        self.rejected.clear();
        Ok(())
    }

    fn propose(&mut self, map: &MapView<'_>, agent: &AgentState) -> Result<RVec<Frontier>, PluginError> {
        let Some(start) = map.cell(agent.pose.x, agent.pose.y) else {
            return Err(PluginError::failed("the agent is outside the map"));
        };
        if map.bounds_empty() {
            return Ok(RVec::new());
        }
        let (ri, rj) = map.bounds_ranges();
        let at = |i: u32, j: u32| map.index(i, j);
        // Beyond the map's edge there is nothing to explore; beyond the written
        // window (inside the map) nothing is explored yet.
        let unexplored = |i: i64, j: i64| {
            let inside_map = i >= 0 && j >= 0 && i < map.width as i64 && j < map.height as i64;
            let (i, j) = (i as u32, j as u32);
            inside_map
                && !(ri.contains(&i) && rj.contains(&j) && map.explored[at(i, j)] >= 0.5)
        };
        let dist = distances(map, start);
        let is_frontier = |i: u32, j: u32| {
            let k = at(i, j);
            map.explored[k] >= 0.5 && map.obstacle[k] < 0.5 && dist[k] != u32::MAX
                && [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)]
                    .iter()
                    .any(|(di, dj)| unexplored(i as i64 + di, j as i64 + dj))
        };
        let mut seen = vec![false; map.width as usize * map.height as usize];
        let mut out = RVec::new();
        for j in rj.clone() {
            for i in ri.clone() {
                if seen[at(i, j)] || !is_frontier(i, j) {
                    continue;
                }
                // One 8-connected group of frontier cells.
                let (mut cells, mut queue) = (Vec::new(), VecDeque::from([[i, j]]));
                seen[at(i, j)] = true;
                while let Some([a, b]) = queue.pop_front() {
                    cells.push([a, b]);
                    for (da, db) in [(1i64, 0i64), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)] {
                        let (na, nb) = (a as i64 + da, b as i64 + db);
                        if na < 0 || nb < 0 || !ri.contains(&(na as u32)) || !rj.contains(&(nb as u32)) {
                            continue;
                        }
                        let (na, nb) = (na as u32, nb as u32);
                        if !seen[at(na, nb)] && is_frontier(na, nb) {
                            seen[at(na, nb)] = true;
                            queue.push_back([na, nb]);
                        }
                    }
                }
                if (cells.len() as u32) < self.params.min_size {
                    continue;
                }
                let target = *cells.iter().min_by_key(|c| dist[at(c[0], c[1])]).expect("a group has cells");
                let n = cells.len() as f32;
                let centre = cells.iter().fold([0.0f32; 2], |s, &c| {
                    let p = map.center(c);
                    [s[0] + p[0] / n, s[1] + p[1] / n]
                });
                let r = self.params.reject_radius as f32;
                if self.rejected.iter().any(|p| (p[0] - centre[0]).hypot(p[1] - centre[1]) <= r) {
                    continue;
                }
                out.push(Frontier {
                    centroid: centre,
                    target,
                    size: cells.len() as u32,
                    distance: dist[at(target[0], target[1])] as f32 * map.resolution,
                });
            }
        }
        out.sort_by(|a, b| a.distance.total_cmp(&b.distance));
        Ok(out)
    }

    fn reject(&mut self, frontier: &Frontier) {
        self.rejected.push(frontier.centroid);
    }
}

export_plugin! {
    description: "{{name}}: a navlab exploration plugin",
    mappers: [],
    explorations: [{{Name}}],
    planners: [],
}
