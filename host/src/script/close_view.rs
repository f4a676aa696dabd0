//! Close views: for every cell of the mapper's map, the shortest horizontal distance
//! from which the camera has seen the surface in that cell during the episode. It is
//! what lets a goal policy tell a receptacle it has looked at from within detection
//! range from one it has only mapped from afar (`state.seen_within(cells, range)`).
//!
//! Why the host keeps it, not the policy: a policy decides every few steps, but the
//! camera sees at every step, and what it saw between decisions (a table passed on
//! the way to a frontier) is exactly what a search should not repeat. A policy could
//! only remember the places it chose to look at.
//!
//! Computed from the depth frame the mappers get, point by point as
//! `nav_common::projection` projects it: a cell counts as seen from distance `d`
//! when a depth pixel's point lands in it `d` metres (horizontally) from the camera.
//! A surface behind a wall or under a table top puts no point in its cell, so it is
//! not seen; a point on a receptacle's side counts for that cell, as the top of a
//! receptacle below the camera's height is in view from where its side is.

use nav_common::projection::Projector;

/// What the camera has seen from how close, per cell of one episode's map.
#[derive(Debug, Clone, PartialEq)]
pub struct CloseView {
    width: u32,
    height: u32,
    resolution: f32,
    origin: [f32; 2],
    /// Per cell (row-major, `j · width + i`), the nearest horizontal distance the
    /// cell's surface was seen from, centimetres; [`CloseView::NEVER`] if never.
    nearest_cm: Vec<u16>,
}

impl CloseView {
    /// The value of a cell never seen.
    pub const NEVER: u16 = u16::MAX;

    /// Nothing seen yet on a `width × height` map of `resolution`-metre cells, cell
    /// (0, 0)'s corner at `origin` (the episode frame).
    pub fn new(width: u32, height: u32, resolution: f32, origin: [f32; 2]) -> Self {
        CloseView {
            width,
            height,
            resolution,
            origin,
            nearest_cm: vec![Self::NEVER; width as usize * height as usize],
        }
    }

    /// Whether this covers a map of that shape (a mapper keeps its shape for an
    /// episode; the runtime checks it every step).
    pub fn fits(&self, width: u32, height: u32, resolution: f32, origin: [f32; 2]) -> bool {
        self.width == width
            && self.height == height
            && self.resolution == resolution
            && self.origin == origin
    }

    /// Adds one depth frame taken at `pose` (x, y, yaw in the episode frame, as
    /// given to the mapper); `projector` has the camera's geometry and depth range
    /// (the runtime builds it from the camera: this module knows no simulator).
    pub fn record(&mut self, projector: &Projector, depth: &[f32], pose: [f32; 3]) {
        let (w, h) = (self.width as f32, self.height as f32);
        let (ox, oy, res) = (self.origin[0], self.origin[1], self.resolution);
        let nearest = &mut self.nearest_cm;
        let stride = self.width as usize;
        projector.for_each_point(depth, pose, |_, _, x, y, _| {
            let i = ((x - ox) / res).floor();
            let j = ((y - oy) / res).floor();
            if !(i >= 0.0 && j >= 0.0 && i < w && j < h) {
                return;
            }
            let (dx, dy) = (x - pose[0], y - pose[1]);
            // Below NEVER: a cell seen from 655 m away is still seen.
            let cm = ((dx * dx + dy * dy).sqrt() * 100.0)
                .round()
                .min((Self::NEVER - 1) as f32) as u16;
            let k = j as usize * stride + i as usize;
            if cm < nearest[k] {
                nearest[k] = cm;
            }
        });
    }

    /// The nearest distance cell (i, j) was seen from, metres; `None` if never seen
    /// or off the map.
    pub fn nearest(&self, cell: [u32; 2]) -> Option<f32> {
        if cell[0] >= self.width || cell[1] >= self.height {
            return None;
        }
        let v = self.nearest_cm[cell[1] as usize * self.width as usize + cell[0] as usize];
        (v != Self::NEVER).then(|| v as f32 / 100.0)
    }

    /// The share of `cells` seen from within `range` metres (0 for no cells; cells
    /// off the map count as unseen).
    pub fn seen_within(&self, cells: &[[u32; 2]], range: f32) -> f64 {
        if cells.is_empty() {
            return 0.0;
        }
        let seen = cells
            .iter()
            .filter(|&&c| self.nearest(c).is_some_and(|d| d <= range))
            .count();
        seen as f64 / cells.len() as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nav_common::projection::ProjectionConfig;

    fn projector() -> Projector {
        Projector::new(ProjectionConfig {
            width: 9,
            height: 5,
            hfov_deg: 90.0,
            camera_height: 0.9,
            min_depth: 0.1,
            max_depth: 10.0,
            obstacle_min_h: 0.25,
            obstacle_max_h: 1.5,
            obstacle_votes: 1,
            explored_votes: 1,
            ray_fill: false,
        })
    }

    #[test]
    fn a_wall_ahead_is_seen_from_its_distance_and_nothing_beside_the_view_is() {
        // 10 m × 10 m of 0.1 m cells, the agent at (1.05, 5.05) facing +x, a flat
        // wall 2 m ahead: every pixel at z-depth 2 (points off the cell edges).
        let p = projector();
        let mut v = CloseView::new(100, 100, 0.1, [0.0, 0.0]);
        let depth = vec![2.0f32; 9 * 5];
        v.record(&p, &depth, [1.05, 5.05, 0.0]);
        // The centre column's point: (3.05, 5.05), seen from 2 m.
        let ahead = [30, 50];
        assert!((v.nearest(ahead).unwrap() - 2.0).abs() < 0.06);
        assert_eq!(v.seen_within(&[ahead], 2.1), 1.0);
        assert_eq!(v.seen_within(&[ahead], 1.5), 0.0);
        // Behind the agent, and beside the 90° view at the wall's distance: unseen.
        assert_eq!(v.nearest([5, 50]), None);
        assert_eq!(v.nearest([30, 80]), None);
        // The edge columns (lateral offset 2 · 4/4.5 m) are farther than the centre.
        for edge in [[30, 68], [30, 32]] {
            let d = v.nearest(edge).unwrap();
            assert!((d - (4.0f32 + 3.16).sqrt()).abs() < 0.06, "{d}");
        }
    }

    #[test]
    fn the_nearest_view_is_kept_and_far_clip_pixels_see_nothing() {
        let p = projector();
        let mut v = CloseView::new(100, 100, 0.1, [0.0, 0.0]);
        // From 3 m, then from 1 m (the agent moved up to the same wall at x = 4.05),
        // then from 3 m again.
        v.record(&p, &[3.0f32; 45], [1.05, 5.05, 0.0]);
        v.record(&p, &[1.0f32; 45], [3.05, 5.05, 0.0]);
        v.record(&p, &[3.0f32; 45], [1.05, 5.05, 0.0]);
        assert!((v.nearest([40, 50]).unwrap() - 1.0).abs() < 0.06);
        // The far clip means nothing was hit: no cell is seen.
        let mut far = CloseView::new(100, 100, 0.1, [0.0, 0.0]);
        far.record(&p, &[10.0f32; 45], [1.05, 5.05, 0.0]);
        assert!(far.nearest_cm.iter().all(|&c| c == CloseView::NEVER));
        // A share over several cells; no cells and off-map cells are unseen.
        assert_eq!(v.seen_within(&[[40, 50], [5, 5]], 1.1), 0.5);
        assert_eq!(v.seen_within(&[], 1.1), 0.0);
        assert_eq!(v.seen_within(&[[400, 50]], 100.0), 0.0);
    }
}
