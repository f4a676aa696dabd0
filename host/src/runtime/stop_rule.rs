//! The stop rule: what the host does when a baseline's planner says STOP.
//!
//! * `paper` — the STOP is taken as it comes: the paper's rule, stop once the map
//!   shows the goal and the planner has reached it.
//! * `verified` — before the STOP the agent must see the goal again from where it
//!   stands: it turns to face the goal cells it stopped for (the claim) and looks at
//!   them in a few frames (faced, one turn aside, faced again). A frame confirms
//!   the claim when a goal-class label of the detector lies within
//!   [`MATCH_RADIUS`] of the claimed cells (its depth pixel, projected to the
//!   floor). Confirmed, the agent stops; not confirmed, the claim is rejected: the
//!   cells within [`REJECT_RADIUS`] of it are masked from the goal channel the
//!   script reads, and the script decides again with reason `"unverified"`.
//!
//! The rule is a field of the baseline (`stop_rule` in the experiment), applied by
//! `runtime::episode` to every planner STOP of every baseline: the same code,
//! whatever the mapper, planner or script. It uses only what the agent perceives
//! (detector labels, depth, its pose), never the ground truth. The detector draws
//! its misses, confusions and false positives afresh every frame
//! (`sim::detector`), so a second look rejects most wrong labels and keeps most
//! true ones; what it costs is the turns of the look.

use navlab_plugin_api as api;

use crate::scene::ClassId;
use crate::sim::camera::CameraConfig;
use crate::sim::detector::Detection;

/// Which stop rule a baseline follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StopRule {
    /// Stop when the planner says so (the paper's rule).
    #[default]
    Paper,
    /// Re-detect the goal at the claimed cells before stopping.
    Verified,
}

impl StopRule {
    pub const NAMES: [&'static str; 2] = ["paper", "verified"];

    pub fn parse(s: &str) -> Option<StopRule> {
        match s {
            "paper" => Some(StopRule::Paper),
            "verified" => Some(StopRule::Verified),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            StopRule::Paper => "paper",
            StopRule::Verified => "verified",
        }
    }
}

/// A goal-class label this close to a claimed cell (metres, on the floor plane)
/// confirms the claim: a few cells of slack for depth noise at object edges and
/// the mapper's own projection, far less than the spacing of distinct objects.
pub const MATCH_RADIUS: f32 = 0.5;

/// The claim: the goal cells within this distance of the one nearest the agent
/// (metres); a rejected claim masks every cell this close to that cell.
pub const REJECT_RADIUS: f32 = 1.0;

/// Without goal cells (a planner that stops on its own), the claim is the agent's
/// surroundings: a goal-class label within this distance of it confirms (metres).
pub const NO_CELLS_RANGE: f32 = 1.5;

/// After facing the claim, the look turns once aside and back (two more frames,
/// the claim still in view when the turn is smaller than half the field of view).
const LOOK_ASIDE: [api::Action; 2] = [api::Action::TurnLeft, api::Action::TurnRight];

/// A STOP under verification.
#[derive(Debug, Clone)]
pub struct Claim {
    /// The claimed goal cell nearest the agent, episode frame (metres); `None`
    /// without goal cells.
    pub target: Option<[f32; 2]>,
    /// Centres of the claimed cells (the agent's position without goal cells).
    cells: Vec<[f32; 2]>,
    radius: f32,
    turns: u32,
    faced: bool,
    aside: usize,
}

/// What the look decides this step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Verdict {
    /// Confirmed: STOP now.
    Stop,
    /// Not yet: take this turn and look again.
    Turn(api::Action),
    /// Looked and not seen: the claim is wrong.
    Rejected,
}

impl Claim {
    /// The claim of a STOP for `goal_cells` (empty: the planner stopped on its own)
    /// made at `pose`.
    pub fn new(map: &api::MapView<'_>, goal_cells: &[[u32; 2]], pose: &api::Pose2) -> Claim {
        let centres: Vec<[f32; 2]> = goal_cells
            .iter()
            .filter(|c| c[0] < map.width && c[1] < map.height)
            .map(|&c| map.center(c))
            .collect();
        let d = |q: &[f32; 2], p: [f32; 2]| (q[0] - p[0]).hypot(q[1] - p[1]);
        let here = [pose.x, pose.y];
        let target = centres
            .iter()
            .copied()
            .min_by(|a, b| d(a, here).total_cmp(&d(b, here)));
        match target {
            Some(t) => Claim {
                target,
                cells: centres
                    .into_iter()
                    .filter(|c| d(c, t) <= REJECT_RADIUS)
                    .collect(),
                radius: MATCH_RADIUS,
                turns: 0,
                faced: false,
                aside: 0,
            },
            None => Claim {
                target: None,
                cells: vec![here],
                radius: NO_CELLS_RANGE,
                turns: 0,
                // Nothing to face: the look starts where the agent looks.
                faced: true,
                aside: 0,
            },
        }
    }

    /// One step of the look: `frame` is this step's observation (seen at `pose`).
    pub fn look(
        &mut self,
        frame: &FrameView<'_>,
        pose: &api::Pose2,
        turn_deg: f32,
        near: f32,
    ) -> Verdict {
        if confirms(frame, pose, &self.cells, self.radius) {
            return Verdict::Stop;
        }
        if !self.faced {
            let hfov = frame.camera.hfov_deg as f32;
            let limit = (360.0 / turn_deg.max(1.0)).ceil() as u32;
            match self
                .target
                .and_then(|t| super::episode::face_turn(pose, t, hfov, turn_deg, near))
            {
                Some(a) if self.turns < limit => {
                    self.turns += 1;
                    return Verdict::Turn(a);
                }
                _ => self.faced = true,
            }
        }
        match LOOK_ASIDE.get(self.aside) {
            Some(&a) => {
                self.aside += 1;
                Verdict::Turn(a)
            }
            None => Verdict::Rejected,
        }
    }
}

/// One frame as the stop rule reads it: the detector's labels, depth, and the
/// camera that took them.
#[derive(Debug, Clone, Copy)]
pub struct FrameView<'a> {
    pub width: usize,
    pub height: usize,
    /// Class index + 1 per pixel, 0 = nothing (`sim::detector::Detections::labels`).
    pub labels: &'a [u16],
    /// Z-depth per pixel, metres.
    pub depth: &'a [f32],
    /// The detector's detections (their boxes bound the pixels read).
    pub detections: &'a [Detection],
    pub goal: ClassId,
    pub camera: &'a CameraConfig,
}

/// Whether a goal-class label of `frame`, seen from `pose`, lies within `radius`
/// of one of `cells` on the floor plane. Only pixels inside the goal class's boxes
/// are read; a pixel at the far clip saw nothing and does not count.
pub fn confirms(frame: &FrameView<'_>, pose: &api::Pose2, cells: &[[f32; 2]], radius: f32) -> bool {
    let label = frame.goal.label();
    let (w, h) = (frame.width, frame.height);
    if frame.labels.len() < w * h || frame.depth.len() < w * h {
        return false;
    }
    let (c, s) = (pose.yaw.cos(), pose.yaw.sin());
    let far = frame.camera.max_depth as f32;
    let r2 = radius * radius;
    for b in frame
        .detections
        .iter()
        .filter(|d| d.class == frame.goal)
        .map(|d| d.bbox)
    {
        let (u1, v1) = ((b[2] as usize).min(w - 1), (b[3] as usize).min(h - 1));
        for v in b[1] as usize..=v1 {
            for u in b[0] as usize..=u1 {
                let k = v * w + u;
                let z = frame.depth[k];
                // NaN depth counts as nothing seen, like the far clip.
                if frame.labels[k] != label || z.is_nan() || z >= far {
                    continue;
                }
                // Forward z, to the right z·slope: the episode frame has y to the left.
                let x = z * frame.camera.column_slope(u) as f32;
                let p = [pose.x + z * c + x * s, pose.y + z * s - x * c];
                if cells
                    .iter()
                    .any(|q| (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2) <= r2)
                {
                    return true;
                }
            }
        }
    }
    false
}

/// The cells whose goal-channel value the script no longer sees: every cell
/// within [`REJECT_RADIUS`] of a rejected claim. Row-major indices, ascending.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RejectedCells {
    pub cells: Vec<u32>,
}

impl RejectedCells {
    /// Masks the cells around `target`.
    pub fn reject(&mut self, map: &api::MapView<'_>, target: [f32; 2]) {
        let r = (REJECT_RADIUS / map.resolution).ceil() as i64;
        let Some(c) = map.cell(target[0], target[1]) else {
            return;
        };
        let (ci, cj) = (c[0] as i64, c[1] as i64);
        for j in (cj - r).max(0)..=(cj + r).min(map.height as i64 - 1) {
            for i in (ci - r).max(0)..=(ci + r).min(map.width as i64 - 1) {
                let q = map.center([i as u32, j as u32]);
                if (q[0] - target[0]).hypot(q[1] - target[1]) <= REJECT_RADIUS {
                    self.cells.push(j as u32 * map.width + i as u32);
                }
            }
        }
        self.cells.sort_unstable();
        self.cells.dedup();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const W: usize = 40;
    const H: usize = 30;

    fn camera() -> CameraConfig {
        CameraConfig {
            width: W,
            height: H,
            ..CameraConfig::default()
        }
    }

    /// A frame with the goal label on a 3×3 patch at column `u` of depth `z` (all
    /// else 3 m of wall, no label).
    type Frame = (Vec<u16>, Vec<f32>, Vec<Detection>);

    fn frame(u: usize, z: f32, goal: ClassId) -> Frame {
        let mut labels = vec![0u16; W * H];
        let mut depth = vec![3.0f32; W * H];
        for v in 14..17 {
            for du in 0..3 {
                labels[v * W + u + du] = goal.label();
                depth[v * W + u + du] = z;
            }
        }
        let det = Detection {
            instance: 1,
            class: goal,
            confidence: 0.9,
            pixels: 9,
            bbox: [u as u16, 14, u as u16 + 2, 16],
        };
        (labels, depth, vec![det])
    }

    fn view<'a>(f: &'a Frame, goal: ClassId, cam: &'a CameraConfig) -> FrameView<'a> {
        FrameView {
            width: W,
            height: H,
            labels: &f.0,
            depth: &f.1,
            detections: &f.2,
            goal,
            camera: cam,
        }
    }

    #[test]
    fn a_label_at_the_claimed_cells_confirms_and_one_elsewhere_does_not() {
        let cam = camera();
        let goal = ClassId(3);
        // The patch at the image centre, 1 m ahead of an agent at the origin facing +x.
        let f = frame(W / 2 - 1, 1.0, goal);
        let pose = api::Pose2 {
            x: 0.0,
            y: 0.0,
            yaw: 0.0,
        };
        let v = view(&f, goal, &cam);
        assert!(confirms(&v, &pose, &[[1.0, 0.0]], MATCH_RADIUS));
        assert!(!confirms(&v, &pose, &[[1.0, 1.0]], MATCH_RADIUS));
        // Facing +y the same pixels lie at (0, 1).
        let left = api::Pose2 {
            yaw: std::f32::consts::FRAC_PI_2,
            ..pose
        };
        assert!(confirms(&v, &left, &[[0.0, 1.0]], MATCH_RADIUS));
        assert!(!confirms(&v, &left, &[[1.0, 0.0]], MATCH_RADIUS));
        // A label of another class, or at the far clip, confirms nothing.
        let other = view(&f, ClassId(4), &cam);
        assert!(!confirms(&other, &pose, &[[1.0, 0.0]], MATCH_RADIUS));
        let far = frame(W / 2 - 1, cam.max_depth as f32, goal);
        assert!(!confirms(
            &view(&far, goal, &cam),
            &pose,
            &[[cam.max_depth as f32, 0.0]],
            1.0
        ));
    }

    #[test]
    fn the_rule_names_parse_both_ways() {
        for n in StopRule::NAMES {
            assert_eq!(StopRule::parse(n).unwrap().name(), n);
        }
        assert_eq!(StopRule::parse("strict"), None);
    }
}

#[cfg(test)]
mod mask_tests {
    use super::*;
    use crate::script::map_snapshot::{MapSnapshot, Masked};
    use abi_stable::std_types::RSlice;

    #[test]
    fn a_rejected_claim_hides_the_cells_around_it_from_the_goal_channel_only() {
        // 40 × 40 cells of 0.1 m from the origin; goal channel 1 has a blob at
        // (1.0, 1.0) and one at (3.0, 3.0), channel 0 a cell at (1.0, 1.0).
        let (w, h, res) = (40u32, 40u32, 0.1f32);
        let n = (w * h) as usize;
        let mut sem = vec![0.0f32; 2 * n];
        let k = |x: f32, y: f32| ((y / res) as usize) * w as usize + (x / res) as usize;
        sem[k(1.0, 1.0)] = 1.0;
        for (x, y) in [(1.0, 1.0), (1.1, 1.0), (3.0, 3.0)] {
            sem[n + k(x, y)] = 1.0;
        }
        let zeros = vec![0.0f32; n];
        let map = api::MapView {
            width: w,
            height: h,
            channels: 2,
            resolution: res,
            origin: [0.0, 0.0],
            obstacle: RSlice::from_slice(&zeros),
            explored: RSlice::from_slice(&zeros),
            semantic: RSlice::from_slice(&sem),
            bounds: [0, 0, w, h],
        };
        let mut rejected = RejectedCells::default();
        rejected.reject(&map, [1.05, 1.05]);
        // Every cell within REJECT_RADIUS, no more: a disc of about π r² / res² cells.
        let disc = std::f32::consts::PI * (REJECT_RADIUS / res).powi(2);
        let got = rejected.cells.len() as f32;
        assert!((got - disc).abs() < 0.1 * disc, "{got} cells, disc {disc}");
        let snap = MapSnapshot::owned(w, h, res, [0.0, 0.0], 2, sem).with_masked(Masked {
            channel: 1,
            cells: std::sync::Arc::new(rejected.cells.clone()),
        });
        let goal: Vec<u32> = snap.channel(1).unwrap().iter().map(|e| e.0).collect();
        assert_eq!(goal, vec![k(3.0, 3.0) as u32], "only the far blob is left");
        assert_eq!(
            snap.channel(0).unwrap().len(),
            1,
            "other channels untouched"
        );
    }
}
