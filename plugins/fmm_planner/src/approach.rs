//! Approach goals: the seeds of a goal that is reached within a radius with a
//! line of sight (goal objects stand on furniture that is obstacle), the box they
//! lie in, and the key that keeps their distances from step to step.

use navlab_plugin_api::{Goal, MapView};

use crate::FmmPlanner;

/// Whether a goal is approached (within its radius, with a line of sight) rather
/// than reached cell by cell.
pub(crate) fn approach_goal(goal: &Goal) -> bool {
    goal.approach_radius.is_finite() && goal.approach_radius > 0.0
}

impl FmmPlanner {
    /// Seeds of an approach goal: goal objects stand on or in furniture that is
    /// obstacle. Every cell of the window within `radius` cells of a goal cell, not
    /// itself an obstacle (nor a collision mark) and with a line of sight to it on
    /// the map, is a seed carrying its straight-line distance to the goal cell
    /// (reaching over the table), and passable even inside the dilation band.
    pub(crate) fn approach_seeds(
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
    pub(crate) fn approach_seeds_unsighted(
        &mut self,
        goals: &[[u32; 2]],
        radius: f32,
        win: [usize; 4],
        res: f32,
    ) {
        let bx = approach_box(goals, radius, win);
        // Without sight lines the distances depend on the goal cells, the radius
        // and the box alone: kept while those stay (a goal the agent cannot see
        // from anywhere reachable is re-planned step after step).
        if !self.unsighted_key.matches(goals, radius, bx) {
            nav_common::approach::approach_distances(
                goals,
                radius,
                bx,
                |_, _| false,
                &mut self.approach_unsighted,
                &mut self.approach_scratch,
            );
            self.unsighted_key.set(goals, radius, bx);
        }
        // Its own buffer: the sighted distances stay what their key says.
        self.push_approach_seeds(bx, win, res, true);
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

/// The goal cells, the radius and the box a goal's distances were computed for:
/// all the fallback's distances depend on (`approach_unsighted`), and the sighted
/// ones' key apart from the box's obstacles ([`ApproachKey`]).
#[derive(Debug, Default)]
pub(crate) struct GoalKey {
    valid: bool,
    goals: Vec<[u32; 2]>,
    radius: u32,
    bx: [usize; 4],
}

impl GoalKey {
    /// Whether the key holds these inputs (the radius bit for bit).
    pub(crate) fn matches(&self, goals: &[[u32; 2]], radius: f32, bx: [usize; 4]) -> bool {
        self.valid && self.radius == radius.to_bits() && self.bx == bx && self.goals == goals
    }

    /// Rewrites the key to these inputs in place.
    pub(crate) fn set(&mut self, goals: &[[u32; 2]], radius: f32, bx: [usize; 4]) {
        self.valid = true;
        self.goals.clear();
        self.goals.extend_from_slice(goals);
        self.radius = radius.to_bits();
        self.bx = bx;
    }

    /// Forgets the inputs: the next [`GoalKey::matches`] is false.
    pub(crate) fn forget(&mut self) {
        self.valid = false;
    }
}

/// What the approach distances of a goal depend on: the goal cells, the radius,
/// the box and the obstacles in it.
#[derive(Debug, Default)]
pub(crate) struct ApproachKey {
    pub(crate) goal: GoalKey,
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
        if self.goal.matches(goals, radius, bx) {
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
        self.goal.set(goals, radius, bx);
        self.obstacles.clear();
        self.obstacles
            .extend(cells.map(|(i, j)| obstacle(j * w + i)));
        KeyMatch::New
    }
}
