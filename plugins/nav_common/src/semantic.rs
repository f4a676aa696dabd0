//! Per-class voting of detector-labelled depth points into binary semantic channels,
//! as SemExp builds its semantic map (`cat_pred_threshold`).
//!
//! A cell of channel c becomes 1 once, in a single frame, at least `class_votes`
//! points labelled c (label = c + 1; 0 = nothing) and no higher than `max_height`
//! fall into it; the channels keep the maximum over frames. The semantic map is
//! `channels × geom.len()`, channel-major.

use crate::projection::{MapGeom, Projector};

/// One frame's labelled-point counts, reused across frames (reset through the
/// cells touched, not by clearing the whole buffer).
#[derive(Debug, Clone, Default)]
pub struct SemanticVotes {
    votes: Vec<u16>,
    touched: Vec<u32>,
}

/// What one frame's voting needs besides the frame.
#[derive(Debug, Clone, Copy)]
pub struct VoteRule<'a> {
    pub channels: usize,
    /// `label_ok[l]`: whether label l (class l − 1) is trusted in this frame;
    /// `channels + 1` entries.
    pub label_ok: &'a [bool],
    /// Points above this height (metres above the floor) are ignored.
    pub max_height: f32,
    /// Labelled points per cell per frame needed to mark it.
    pub class_votes: u16,
}

impl SemanticVotes {
    /// Votes the labelled points of one frame (depth + per-pixel labels, taken at
    /// `pose` in the map's frame) and sets the cells that reach the threshold to 1
    /// in `semantic`.
    #[allow(clippy::too_many_arguments)]
    pub fn integrate(
        &mut self,
        projector: &Projector,
        depth: &[f32],
        labels: &[u16],
        pose: [f32; 3],
        geom: &MapGeom,
        rule: VoteRule<'_>,
        semantic: &mut [f32],
    ) {
        let n = geom.len();
        let c = rule.channels;
        debug_assert_eq!(semantic.len(), n * c);
        if self.votes.len() != n * c {
            self.votes = vec![0; n * c];
            self.touched.clear();
        }
        for &k in &self.touched {
            self.votes[k as usize] = 0;
        }
        self.touched.clear();
        let w = projector.cfg.width;
        let (votes, touched) = (&mut self.votes, &mut self.touched);
        projector.for_each_point(depth, pose, |u, v, x, y, ht| {
            let l = labels[v * w + u] as usize;
            if l == 0 || l > c || !rule.label_ok[l] || ht > rule.max_height {
                return;
            }
            if let Some(k) = geom.index_of(x, y) {
                let idx = (l - 1) * n + k;
                if votes[idx] == 0 {
                    touched.push(idx as u32);
                }
                votes[idx] = votes[idx].saturating_add(1);
            }
        });
        for &idx in &self.touched {
            if self.votes[idx as usize] >= rule.class_votes {
                semantic[idx as usize] = 1.0;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::projection::ProjectionConfig;

    #[test]
    fn labelled_points_mark_their_channel_once_over_threshold() {
        let cfg = ProjectionConfig {
            width: 8,
            height: 6,
            hfov_deg: 79.0,
            camera_height: 0.88,
            min_depth: 0.5,
            max_depth: 5.0,
            obstacle_min_h: 0.25,
            obstacle_max_h: 1.88,
            obstacle_votes: 1,
            explored_votes: 1,
            ray_fill: false,
        };
        let p = Projector::new(cfg);
        let geom = MapGeom::centered(100, 0.05);
        // Every pixel 1 m ahead, all labelled class 1 (label 2).
        let depth = vec![1.0f32; 48];
        let labels = vec![2u16; 48];
        let ok = [false, true, true];
        let mut sem = vec![0.0f32; 2 * geom.len()];
        let mut v = SemanticVotes::default();
        let rule = VoteRule {
            channels: 2,
            label_ok: &ok,
            max_height: 1.88,
            class_votes: 1,
        };
        v.integrate(&p, &depth, &labels, [0.0, 0.0, 0.0], &geom, rule, &mut sem);
        let n = geom.len();
        assert!(sem[..n].iter().all(|&x| x == 0.0));
        assert!(sem[n..].contains(&1.0));
        // Untrusted labels vote for nothing; a huge threshold marks nothing.
        let mut sem2 = vec![0.0f32; 2 * n];
        let never = VoteRule {
            class_votes: 1000,
            ..rule
        };
        v.integrate(
            &p,
            &depth,
            &labels,
            [0.0, 0.0, 0.0],
            &geom,
            never,
            &mut sem2,
        );
        assert!(sem2.iter().all(|&x| x == 0.0));
    }
}
