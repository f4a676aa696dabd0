//! `frontier` — frontier-based exploration (Yamauchi 1997) as an exploration policy.
//!
//! Frontier cells are known-free cells (explored, not obstacle after dilation by
//! the agent's size) next to unknown ones; they are grouped into 8-connected
//! regions and regions smaller than `min_size` cells are dropped. Each region is
//! reported with its geodesic distance from the agent, computed by fast marching
//! over the known-free cells, nearest first; unreachable regions are dropped.
//! Only the `max_proposals` nearest usable regions are reported: the distance
//! field is marched only as far as they are (cells are accepted in increasing
//! distance), or as far as the last region it can still reach when fewer are
//! reachable (`targets`), which is what keeps a proposal cheap on a large map.
//! With `report` set, only the nearest few of those are reported, and the march
//! stops as soon as they are settled (a goal policy that reads the nearest
//! proposal alone needs about a fifth of the march).
//! Regions the host gave up on (`reject`) are blacklisted for the episode: any
//! later region whose target lies within `blacklist_radius` of a rejected one is
//! not proposed again.

use nav_common::dilation::IncrementalDilation;
use nav_common::frontier::FrontierSet;
use navlab_plugin_api::abi_stable::std_types::RVec;
use navlab_plugin_api::{
    export_plugin, AgentState, Component, EpisodeInfo, ExplorationPolicy, Frontier, MapView,
    Params, PluginError,
};
use serde::{Deserialize, Serialize};
use targets::{Candidate, Query, TargetSearch};

mod targets;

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
    /// Report only the nearest this many of them (0: all). They are the first
    /// ones of the whole list, tie for tie, and the march stops once they are
    /// settled: for goal policies that read only the first proposals.
    pub report: u32,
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
            max_proposals: 8,
            report: 0,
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
            "report",
            "integer",
            "report only the nearest this many proposals, the first of the whole \
             list (0: all); for goal policies that read only the first",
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
    /// The map's obstacles grown by the body, updated from the cells that
    /// changed since the last proposal; it logs the cells whose dilated state
    /// flipped, for `frontier`.
    dilation: IncrementalDilation,
    /// The frontier cells over the dilated map, updated from the cells that
    /// changed (explored, or the dilation's flips).
    frontier: FrontierSet,
    flips: Vec<u32>,
    /// The march from the agent that gives each region its target.
    search: TargetSearch,
    /// The window's cells the body can stand on (the march's passable mask).
    passable: Vec<bool>,
    /// The regions' cells, as the search takes them.
    candidates: Vec<Candidate>,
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
            dilation: IncrementalDilation::with_flips(params.obstacle_dilation),
            params,
            frontier: FrontierSet::default(),
            flips: Vec::new(),
            search: TargetSearch::default(),
            passable: Vec::new(),
            candidates: Vec::new(),
            blacklist: Vec::new(),
            last_geom: [0.0, 0.0, 1.0],
        })
    }
}

impl ExplorationPolicy for FrontierExploration {
    fn reset(&mut self, _episode: &EpisodeInfo) -> Result<(), PluginError> {
        self.blacklist.clear();
        self.dilation.clear();
        self.frontier.clear();
        self.search.clear();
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
        // Work on the written window (`MapView::bounds`, outside it nothing is
        // explored or an obstacle) plus the dilation radius and one cell: every
        // free, frontier or passable cell lies in it, and every obstacle that can
        // block one. The results equal a whole-map pass (row-major order kept).
        let r = self.params.obstacle_dilation as usize;
        let (cols, rows) = map.bounds_ranges();
        let margin = r + 1;
        let (ci, cj) = (agent_cell[0] as usize, agent_cell[1] as usize);
        let (mut x0, mut y0, mut x1, mut y1) = (ci, cj, ci + 1, cj + 1);
        if !map.bounds_empty() {
            x0 = x0.min(cols.start as usize);
            y0 = y0.min(rows.start as usize);
            x1 = x1.max(cols.end as usize);
            y1 = y1.max(rows.end as usize);
        }
        let (x0, y0) = (x0.saturating_sub(margin), y0.saturating_sub(margin));
        let (x1, y1) = ((x1 + margin).min(w), (y1 + margin).min(h));
        let (lw, lh) = (x1 - x0, y1 - y0);
        let global = |l: usize| (y0 + l / lw) * w + x0 + l % lw;
        // Obstacles lie inside the bounds, and the window holds the bounds plus
        // the dilation radius: its part of the whole-map dilation is what a
        // dilation of the window alone gives.
        let obstacle = map.obstacle.as_slice();
        let bounds = [
            cols.start as usize,
            rows.start as usize,
            cols.end as usize,
            rows.end as usize,
        ];
        self.dilation.update_rows(w, h, bounds, |cells, row| {
            row.extend(obstacle[cells].iter().map(|&o| o >= 0.5))
        });
        // Frontier regions over the dilated map, so that targets are cells the
        // agent can stand on; only the cells that changed are looked at again.
        self.dilation.take_flips(&mut self.flips);
        let explored = map.explored.as_slice();
        let dilation = &self.dilation;
        self.frontier
            .update(w, h, bounds, explored, |k| dilation.blocked(k), &self.flips);
        self.dilation
            .free_into(w, [x0, y0, x1, y1], explored, &mut self.passable);
        // The agent stands where it stands, even if dilation covered it.
        let (ai, aj) = ((ci - x0) as i64, (cj - y0) as i64);
        let r = r as i64;
        for dj in -r..=r {
            for di in -r..=r {
                let (i, j) = (ai + di, aj + dj);
                if i >= 0
                    && j >= 0
                    && (i as usize) < lw
                    && (j as usize) < lh
                    && !self.dilation.obstacle(global(j as usize * lw + i as usize))
                {
                    self.passable[j as usize * lw + i as usize] = true;
                }
            }
        }
        let start = aj as usize * lw + ai as usize;
        // Centroids in the window's cells, as an extraction over the window gives.
        let regions = self
            .frontier
            .regions(self.params.min_size as usize, [x0, y0]);
        // A frontier cell's window cell.
        let local = |k: u32| (k as usize / w - y0) * lw + k as usize % w - x0;
        // Frontier cells are explored, so inside the bounds and the window, as
        // long as the mapper keeps its contract (bounds only grow, nothing
        // explored outside them); say so rather than index out of the window.
        let inside = |k: u32| {
            let (i, j) = (k as usize % w, k as usize / w);
            (x0..x1).contains(&i) && (y0..y1).contains(&j)
        };
        if let Some(&k) = regions.iter().flat_map(|r| &r.cells).find(|&&k| !inside(k)) {
            return Err(PluginError::failed(format!(
                "frontier cell ({}, {}) lies outside the map's bounds {:?}: the bounds \
                 shrank or a cell outside them is explored",
                k as usize % w,
                k as usize / w,
                map.bounds
            )));
        }
        // Geodesic distances from the agent, marching only until the nearest
        // `max_proposals` usable regions have a target (`targets`).
        let br2 = (self.params.blacklist_radius as f32).powi(2);
        let blacklisted = |k: usize| {
            if self.blacklist.is_empty() {
                return false;
            }
            let k = global(k);
            let c = map.center([(k % w) as u32, (k / w) as u32]);
            self.blacklist
                .iter()
                .any(|b| (b[0] - c[0]).powi(2) + (b[1] - c[1]).powi(2) <= br2)
        };
        self.candidates.clear();
        for (r, reg) in regions.iter().enumerate() {
            for &k in &reg.cells {
                let l = local(k);
                self.candidates.push((l as u32, r as u32, !blacklisted(l)));
            }
        }
        let target = self
            .search
            .targets(&Query {
                passable: &self.passable,
                width: lw,
                height: lh,
                cell_size: map.resolution,
                start,
                candidates: &self.candidates,
                regions: regions.len(),
                want: (self.params.max_proposals as usize).min(regions.len()),
                report: self.params.report as usize,
                min_distance: self.params.min_distance as f32,
            })
            .map_err(|e| PluginError::failed(e.to_string()))?;
        let mut out: Vec<Frontier> = regions
            .iter()
            .zip(&target)
            .filter_map(|(r, t)| {
                let (k, d) = (*t)?;
                let k = global(k as usize) as u32;
                Some(Frontier {
                    centroid: [
                        map.origin[0] + (r.centroid[0] + x0 as f32 + 0.5) * map.resolution,
                        map.origin[1] + (r.centroid[1] + y0 as f32 + 0.5) * map.resolution,
                    ],
                    target: [k % w as u32, k / w as u32],
                    size: r.cells.len() as u32,
                    distance: d,
                })
            })
            .collect();
        out.sort_by(|a, b| {
            a.distance
                .total_cmp(&b.distance)
                .then(a.target.cmp(&b.target))
        });
        if self.params.report > 0 {
            out.truncate(self.params.report as usize);
        }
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

#[cfg(test)]
mod tests {
    //! The incremental dilation must not change a proposal: a policy kept across a
    //! drive proposes exactly what a fresh one proposes on each map.
    use super::*;
    use navlab_plugin_api::abi_stable::std_types::RSlice;
    use navlab_plugin_api::{Action, Pose2};

    /// A 60 × 60 map of 0.1 m cells: explored grows as a disc around the centre,
    /// with a wall, and clutter that comes and goes (a mapper's votes flip).
    fn maps() -> Vec<(Vec<f32>, Vec<f32>, [u32; 4])> {
        let (w, h) = (60usize, 60usize);
        let mut out = Vec::new();
        let mut rng = 12345u64;
        let mut next = move || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            rng
        };
        let mut obstacle = vec![0f32; w * h];
        for step in 0..12usize {
            let r = 6.0 + 2.0 * step as f32;
            let mut explored = vec![0f32; w * h];
            let (mut i0, mut j0, mut i1, mut j1) = (w, h, 0, 0);
            for j in 0..h {
                for i in 0..w {
                    let (di, dj) = (i as f32 - 30.0, j as f32 - 30.0);
                    if di.hypot(dj) <= r {
                        explored[j * w + i] = 1.0;
                        if i == 40 && j > 10 {
                            obstacle[j * w + i] = 1.0;
                        }
                        (i0, j0, i1, j1) = (i0.min(i), j0.min(j), i1.max(i + 1), j1.max(j + 1));
                    }
                }
            }
            for _ in 0..4 {
                let k = (next() % (w * h) as u64) as usize;
                if explored[k] >= 0.5 {
                    obstacle[k] = if obstacle[k] >= 0.5 { 0.0 } else { 1.0 };
                }
            }
            // A barrier right of the agent, there on even steps only: the field
            // must go round it, then straight again once it has gone.
            for j in 22..38 {
                obstacle[j * w + 34] = if step % 2 == 0 { 1.0 } else { 0.0 };
            }
            out.push((
                obstacle.clone(),
                explored,
                [i0 as u32, j0 as u32, i1 as u32, j1 as u32],
            ));
        }
        out
    }

    fn view<'a>(o: &'a [f32], e: &'a [f32], bounds: [u32; 4]) -> MapView<'a> {
        MapView {
            width: 60,
            height: 60,
            channels: 0,
            resolution: 0.1,
            origin: [-3.0, -3.0],
            obstacle: RSlice::from_slice(o),
            explored: RSlice::from_slice(e),
            semantic: RSlice::from_slice(&[]),
            bounds,
        }
    }

    /// The parameters the drive is proposed on: a small body and regions, for
    /// the small map.
    fn drive_params() -> FrontierParams {
        FrontierParams {
            obstacle_dilation: 2,
            min_size: 3,
            ..FrontierParams::default()
        }
    }

    fn agent_at(x: f32, y: f32, step: usize) -> AgentState {
        AgentState {
            pose: Pose2 { x, y, yaw: 0.0 },
            step: step as u32,
            collided: false,
            last_action: Action::MoveForward,
        }
    }

    /// The same proposals, field for field, in the same order.
    fn assert_same(got: &[Frontier], want: &[Frontier], what: &str) {
        assert_eq!(got.len(), want.len(), "{what}");
        for (x, y) in got.iter().zip(want) {
            assert_eq!(
                (x.target, x.size, x.distance, x.centroid),
                (y.target, y.size, y.distance, y.centroid),
                "{what}"
            );
        }
    }

    #[test]
    fn a_policy_kept_across_a_drive_proposes_what_a_fresh_one_does() {
        let params = drive_params();
        let mut kept = FrontierExploration::new(params.clone()).unwrap();
        let mut proposed = 0;
        for (step, (o, e, b)) in maps().iter().enumerate() {
            let map = view(o, e, *b);
            let agent = agent_at(0.02 * step as f32, 0.0, step);
            let a = kept.propose(&map, &agent).unwrap();
            let fresh = FrontierExploration::new(params.clone())
                .unwrap()
                .propose(&map, &agent)
                .unwrap();
            assert_same(&a, &fresh, &format!("step {step}"));
            proposed += a.len();
        }
        assert!(proposed >= 12, "the drive should see frontiers: {proposed}");
    }

    /// Reporting fewer gives the first proposals of the whole list, on a policy
    /// kept across the drive.
    #[test]
    fn reporting_fewer_gives_the_first_of_the_whole_list() {
        let all = drive_params();
        let mut full = FrontierExploration::new(all.clone()).unwrap();
        let mut fewer: Vec<FrontierExploration> = (1..=3)
            .map(|report| {
                FrontierExploration::new(FrontierParams {
                    report,
                    ..all.clone()
                })
                .unwrap()
            })
            .collect();
        let mut cut = 0;
        for (step, (o, e, b)) in maps().iter().enumerate() {
            let map = view(o, e, *b);
            let agent = agent_at(0.05 * step as f32 - 0.3, 0.02 * step as f32, step);
            let want = full.propose(&map, &agent).unwrap();
            for (n, policy) in fewer.iter_mut().enumerate() {
                let got = policy.propose(&map, &agent).unwrap();
                let first = &want[..want.len().min(n + 1)];
                assert_same(&got, first, &format!("step {step}, report {}", n + 1));
                cut += want.len() - got.len();
            }
        }
        assert!(
            cut > 0,
            "the drive should have more proposals than reported"
        );
    }
}
