//! `frontier` — frontier-based exploration (Yamauchi 1997) as an exploration policy.
//!
//! Frontier cells are known-free cells (explored, not obstacle after dilation by
//! the agent's size) next to unknown ones; they are grouped into 8-connected
//! regions and regions smaller than `min_size` cells are dropped. Each region is
//! reported with its geodesic distance from the agent, computed by fast marching
//! over the known-free cells, nearest first; unreachable regions are dropped.
//! Regions the host gave up on (`reject`) are blacklisted for the episode: any
//! later region whose target lies within `blacklist_radius` of a rejected one is
//! not proposed again.

use nav_common::fmm::Fmm;
use nav_common::frontier::FrontierExtractor;
use nav_common::morph::{dilate_into, disc_offsets};
use navlab_plugin_api::abi_stable::std_types::RVec;
use navlab_plugin_api::{
    export_plugin, AgentState, Component, EpisodeInfo, ExplorationPolicy, Frontier, MapView,
    Params, PluginError,
};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FrontierParams {
    /// Regions with fewer cells are ignored.
    pub min_size: u32,
    /// Obstacle dilation, cells (the agent's body).
    pub obstacle_dilation: u32,
    /// Rejected frontiers blacklist targets within this distance, metres.
    pub blacklist_radius: f64,
    /// At most this many proposals, nearest first.
    pub max_proposals: u32,
    /// Frontiers closer than this (geodesic, metres) are not proposed: the agent is
    /// already there.
    pub min_distance: f64,
}

impl Default for FrontierParams {
    fn default() -> Self {
        FrontierParams {
            min_size: 8,
            obstacle_dilation: 4,
            blacklist_radius: 0.5,
            max_proposals: 32,
            min_distance: 0.5,
        }
    }
}

impl Params for FrontierParams {
    const DOCS: &'static [(&'static str, &'static str, &'static str)] = &[
        (
            "min_size",
            "integer",
            "frontier regions with fewer cells are dropped",
        ),
        (
            "obstacle_dilation",
            "integer",
            "obstacle dilation in cells when judging free space",
        ),
        (
            "blacklist_radius",
            "float",
            "metres around a rejected frontier that stay blacklisted",
        ),
        (
            "max_proposals",
            "integer",
            "at most this many proposals, nearest first",
        ),
        (
            "min_distance",
            "float",
            "frontiers closer than this many metres are not proposed",
        ),
    ];
    fn check(&self) -> Result<(), String> {
        if self.obstacle_dilation > 20 {
            return Err(format!(
                "obstacle_dilation must be at most 20 cells, got {}",
                self.obstacle_dilation
            ));
        }
        if !(self.blacklist_radius.is_finite() && self.blacklist_radius >= 0.0) {
            return Err(format!(
                "blacklist_radius must be >= 0, got {}",
                self.blacklist_radius
            ));
        }
        if self.max_proposals == 0 {
            return Err("max_proposals must be at least 1".into());
        }
        Ok(())
    }
}

pub struct FrontierExploration {
    params: FrontierParams,
    extractor: FrontierExtractor,
    fmm: Fmm,
    passable: Vec<bool>,
    blocked: Vec<bool>,
    raw: Vec<bool>,
    offsets: Vec<(i32, i32)>,
    blacklist: Vec<[f32; 2]>,
    /// Origin and resolution of the last map proposed on.
    last_geom: [f32; 3],
}

impl Component for FrontierExploration {
    type Params = FrontierParams;
    const NAME: &'static str = "frontier";
    const DESCRIPTION: &'static str =
        "frontier-based exploration (Yamauchi 1997), nearest frontier first";
    fn new(params: FrontierParams) -> Result<Self, PluginError> {
        Ok(FrontierExploration {
            offsets: disc_offsets(params.obstacle_dilation as i32),
            params,
            extractor: FrontierExtractor::default(),
            fmm: Fmm::new(),
            passable: Vec::new(),
            blocked: Vec::new(),
            raw: Vec::new(),
            blacklist: Vec::new(),
            last_geom: [0.0, 0.0, 1.0],
        })
    }
}

impl ExplorationPolicy for FrontierExploration {
    fn reset(&mut self, _episode: &EpisodeInfo) -> Result<(), PluginError> {
        self.blacklist.clear();
        Ok(())
    }

    fn propose(
        &mut self,
        map: &MapView<'_>,
        agent: &AgentState,
    ) -> Result<RVec<Frontier>, PluginError> {
        let (w, h) = (map.width as usize, map.height as usize);
        let n = w * h;
        if map.obstacle.len() != n || map.explored.len() != n {
            return Err(PluginError::failed(format!(
                "map is {w}x{h} but has {} obstacle and {} explored cells",
                map.obstacle.len(),
                map.explored.len()
            )));
        }
        let Some(agent_cell) = map.cell(agent.pose.x, agent.pose.y) else {
            return Ok(RVec::new());
        };
        self.last_geom = [map.origin[0], map.origin[1], map.resolution];
        let (obstacle, explored) = (map.obstacle.as_slice(), map.explored.as_slice());
        self.raw.clear();
        self.raw.extend(obstacle.iter().map(|&o| o >= 0.5));
        self.blocked.clear();
        self.blocked.resize(n, false);
        dilate_into(&self.raw, w, [0, 0, w, h], &self.offsets, &mut self.blocked);
        self.passable.clear();
        self.passable
            .extend((0..n).map(|k| explored[k] >= 0.5 && !self.blocked[k]));
        // The agent stands where it stands, even if dilation covered it.
        let r = self.params.obstacle_dilation as i64;
        for dj in -r..=r {
            for di in -r..=r {
                let (i, j) = (agent_cell[0] as i64 + di, agent_cell[1] as i64 + dj);
                if i >= 0
                    && j >= 0
                    && (i as usize) < w
                    && (j as usize) < h
                    && !self.raw[j as usize * w + i as usize]
                {
                    self.passable[j as usize * w + i as usize] = true;
                }
            }
        }
        let start = agent_cell[1] as usize * w + agent_cell[0] as usize;
        let dist = self
            .fmm
            .solve(&self.passable, w, h, map.resolution, &[(start, 0.0)])
            .map_err(|e| PluginError::failed(e.to_string()))?;
        // Frontier regions over the dilated map, so that targets are cells the agent
        // can stand on.
        let blocked_f: Vec<f32> = self
            .blocked
            .iter()
            .map(|&b| if b { 1.0 } else { 0.0 })
            .collect();
        let regions = self.extractor.extract(
            w,
            h,
            &blocked_f,
            explored,
            self.params.min_size as usize,
            Some(dist),
        );
        let br2 = (self.params.blacklist_radius as f32).powi(2);
        let mut out: Vec<Frontier> = regions
            .into_iter()
            .filter(|r| r.distance.is_finite() && r.distance as f64 >= self.params.min_distance)
            .map(|r| {
                let t = [r.target % w as u32, r.target / w as u32];
                Frontier {
                    centroid: [
                        map.origin[0] + (r.centroid[0] + 0.5) * map.resolution,
                        map.origin[1] + (r.centroid[1] + 0.5) * map.resolution,
                    ],
                    target: t,
                    size: r.cells.len() as u32,
                    distance: r.distance,
                }
            })
            .filter(|f| {
                let c = map.center(f.target);
                !self
                    .blacklist
                    .iter()
                    .any(|b| (b[0] - c[0]).powi(2) + (b[1] - c[1]).powi(2) <= br2)
            })
            .collect();
        out.sort_by(|a, b| {
            a.distance
                .total_cmp(&b.distance)
                .then(a.target.cmp(&b.target))
        });
        out.truncate(self.params.max_proposals as usize);
        Ok(out.into())
    }

    fn reject(&mut self, frontier: &Frontier) {
        // Stored in metres (the target cell's centre on the last map seen).
        let [ox, oy, res] = self.last_geom;
        self.blacklist.push([
            ox + (frontier.target[0] as f32 + 0.5) * res,
            oy + (frontier.target[1] as f32 + 0.5) * res,
        ]);
    }
}

export_plugin! {
    description: "Frontier-based exploration (Yamauchi 1997)",
    mappers: [],
    explorations: [FrontierExploration],
    planners: [],
}
