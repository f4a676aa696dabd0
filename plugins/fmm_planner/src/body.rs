//! The body: the disc the agent stands in, the swept check of a forward step,
//! and the collision marks a blocked step leaves ahead.

use navlab_plugin_api::{AgentState, MapView};

use crate::FmmPlanner;

impl FmmPlanner {
    pub(crate) fn mark_collision(&mut self, map: &MapView<'_>, agent: &AgentState) {
        self.mark_ahead(map, [agent.pose.x, agent.pose.y], agent.pose.yaw);
    }

    /// Marks the cells just ahead of a body at `p` heading `yaw` (a line across the
    /// heading, the body's width) in the collision layer.
    pub(crate) fn mark_ahead(&mut self, map: &MapView<'_>, p: [f32; 2], yaw: f32) {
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

/// Local (window) indices of the cells of a disc of `r` cells around `c`, clipped
/// to the window `win` = [i0, j0, i1, j1).
pub(crate) fn disc_cells(c: [u32; 2], r: i64, win: [usize; 4]) -> impl Iterator<Item = usize> {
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
pub(crate) fn body_clear(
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
