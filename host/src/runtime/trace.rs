//! What a traced episode keeps for pictures and replays (`navlab episode`, the
//! report's thumbnails): poses, actions, decisions with their context, the goal's
//! true instances, the final map and, with `--gif`, evenly spaced snapshots of the
//! view and the map. `runtime::episode` fills it; `imaging` draws it.

use navlab_plugin_api as api;

use crate::scene::ClassId;
use crate::script::Decision;
use crate::world::LoadedScene;

/// What a traced episode keeps for pictures (see `navlab episode`).
#[derive(Debug, Clone, Default)]
pub struct Trace {
    /// Agent poses in the episode frame, one per step.
    pub poses: Vec<api::Pose2>,
    /// The action taken at each step (a replay of them in a fresh `SimEpisode`
    /// gives the same observations).
    pub actions: Vec<api::Action>,
    /// Goals chosen, with the step they were chosen at.
    pub goals: Vec<(u32, Decision, Vec<[u32; 2]>)>,
    /// Why and from where each goal of `goals` was chosen, and what the exploration
    /// policy proposed then: one note per entry of `goals`, in the same order.
    pub notes: Vec<DecisionNote>,
    /// Detections of the goal class: (step, class, confidence).
    pub detections: Vec<(u32, u16, f32)>,
    /// The goal class's instances (ground truth, never shown to plugins), in the
    /// episode frame.
    pub goal_instances: Vec<GoalInstance>,
    /// The final map: width, height, resolution, origin, obstacle, explored, goal channel.
    pub final_map: Option<FinalMap>,
    /// Set before the run (`Some(Snapshots::new(max))`) to keep the agent's view
    /// and the map every few steps, for a replay (`navlab episode --gif`); `None`
    /// (the default) keeps nothing per step.
    pub snapshots: Option<Snapshots>,
}

/// The context of one decision of a traced episode.
#[derive(Debug, Clone, PartialEq)]
pub struct DecisionNote {
    pub step: u32,
    /// What asked for it: `start`, `periodic`, `reached`, `unreachable`, `faced`.
    pub reason: String,
    /// The agent's pose then.
    pub pose: api::Pose2,
    /// Every frontier the exploration policy proposed for this decision.
    pub proposed: Vec<api::Frontier>,
    /// The frontier chosen by `explore`.
    pub frontier: Option<api::Frontier>,
    /// The approach radius of the goal (metres; 0: reach the cells themselves).
    pub approach_radius: f32,
    /// Of a `go_to`'s cells: how many held a goal-channel value ≥ 0.5 then, and the
    /// centre of the one nearest the agent (episode frame, metres).
    pub goal_channel_cells: usize,
    pub nearest: Option<[f32; 2]>,
}

/// One instance of the goal class: its footprint in the episode frame, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoalInstance {
    pub center: [f32; 2],
    /// The footprint rectangle's corners, in order around it.
    pub corners: [[f32; 2]; 4],
}

/// Evenly spaced [`Snapshot`]s of an episode, at most `max` (plus the last step's):
/// one every `every` steps, `every` doubling (and every other snapshot dropped)
/// whenever there would be more.
#[derive(Debug, Clone)]
pub struct Snapshots {
    pub every: u32,
    pub max: usize,
    pub frames: Vec<Snapshot>,
}

impl Snapshots {
    pub fn new(max: usize) -> Self {
        Snapshots {
            every: 1,
            max: max.max(2),
            frames: Vec::new(),
        }
    }

    /// Keeps `make()` if `step` is due (`last`: the episode's last step, always kept).
    pub(super) fn record(&mut self, step: u32, last: bool, make: impl FnOnce() -> Snapshot) {
        if self.frames.last().is_some_and(|f| f.step == step)
            || !(last || step.is_multiple_of(self.every))
        {
            return;
        }
        self.frames.push(make());
        if !last && self.frames.len() > self.max {
            self.every *= 2;
            let every = self.every;
            self.frames.retain(|f| f.step.is_multiple_of(every));
        }
    }
}

/// The agent's view and the map at one step (see [`Trace::snapshots`]).
#[derive(Debug, Clone)]
pub struct Snapshot {
    pub step: u32,
    /// The RGB frame, `width × height × 3`.
    pub width: u32,
    pub height: u32,
    pub rgb: Vec<u8>,
    /// The map then, cropped to its written window.
    pub map: SnapshotMap,
}

/// A map cropped to its written window, one byte a cell: bit 7 obstacle (≥ 0.5),
/// bit 6 explored (≥ 0.5), bits 0–5 the goal channel's value × 63, rounded.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SnapshotMap {
    pub width: u32,
    pub height: u32,
    /// The mapper's cell of this map's cell (0, 0).
    pub offset: [u32; 2],
    pub cells: Vec<u8>,
}

impl SnapshotMap {
    pub const OBSTACLE: u8 = 0x80;
    pub const EXPLORED: u8 = 0x40;
    pub const GOAL: u8 = 0x3f;

    pub(super) fn of(map: &api::MapView<'_>, goal: ClassId, pad: u32) -> SnapshotMap {
        let (w, h) = (map.width, map.height);
        let (cols, rows) = map.bounds_ranges();
        let [i0, j0, i1, j1] = if cols.is_empty() || rows.is_empty() {
            [0, 0, 0, 0]
        } else {
            [
                cols.start.saturating_sub(pad),
                rows.start.saturating_sub(pad),
                (cols.end + pad).min(w),
                (rows.end + pad).min(h),
            ]
        };
        let n = w as usize * h as usize;
        let g = goal.index();
        let channel = map.semantic.get(g * n..(g + 1) * n);
        let mut cells = Vec::with_capacity((i1 - i0) as usize * (j1 - j0) as usize);
        for j in j0..j1 {
            for i in i0..i1 {
                let k = map.index(i, j);
                let v = channel.map_or(0.0, |c| c[k]).clamp(0.0, 1.0);
                let mut c = (v * Self::GOAL as f32).round() as u8;
                if map.obstacle[k] >= 0.5 {
                    c |= Self::OBSTACLE;
                }
                if map.explored[k] >= 0.5 {
                    c |= Self::EXPLORED;
                }
                cells.push(c);
            }
        }
        SnapshotMap {
            width: i1 - i0,
            height: j1 - j0,
            offset: [i0, j0],
            cells,
        }
    }
}

#[derive(Debug, Clone, Default)]
pub struct FinalMap {
    pub width: u32,
    pub height: u32,
    pub resolution: f32,
    /// Episode-frame coordinates of the corner of cell (0, 0).
    pub origin: [f32; 2],
    pub obstacle: Vec<f32>,
    pub explored: Vec<f32>,
    pub goal_channel: Vec<f32>,
    /// The map's `bounds` (the written window), `[i0, j0, i1, j1)`.
    pub bounds: [u32; 4],
}

impl FinalMap {
    pub(super) fn of(map: &api::MapView<'_>, goal: ClassId) -> FinalMap {
        let n = map.width as usize * map.height as usize;
        let g = goal.index();
        FinalMap {
            width: map.width,
            height: map.height,
            resolution: map.resolution,
            origin: map.origin,
            obstacle: map.obstacle.to_vec(),
            explored: map.explored.to_vec(),
            goal_channel: map
                .semantic
                .get(g * n..(g + 1) * n)
                .map(|s| s.to_vec())
                .unwrap_or_default(),
            bounds: map.bounds,
        }
    }
}

/// The instances of `goal` in the scene, in the frame of an episode starting at
/// `start` (the frame of the poses and maps: x ahead of the start pose, y left).
pub(super) fn goal_instances(
    scene: &LoadedScene,
    goal: ClassId,
    start: crate::world::EpisodeStart,
) -> Vec<GoalInstance> {
    let yaw = start.yaw_deg.to_radians();
    let (c0, s0) = (yaw.cos(), yaw.sin());
    let to_episode = |wx: f64, wy: f64| {
        let (dx, dy) = (wx - start.position[0], wy - start.position[1]);
        [(c0 * dx + s0 * dy) as f32, (-s0 * dx + c0 * dy) as f32]
    };
    scene
        .house
        .objects
        .iter()
        .zip(&scene.object_classes)
        .filter(|(_, &c)| c == goal)
        .map(|(o, _)| {
            let r = o.rotation.to_radians();
            let (c, s) = (r.cos(), r.sin());
            let (hx, hy) = (o.size[0] / 2.0, o.size[1] / 2.0);
            let corner = |u: f64, v: f64| {
                to_episode(o.position[0] + c * u - s * v, o.position[1] + s * u + c * v)
            };
            GoalInstance {
                center: to_episode(o.position[0], o.position[1]),
                corners: [
                    corner(-hx, -hy),
                    corner(hx, -hy),
                    corner(hx, hy),
                    corner(-hx, hy),
                ],
            }
        })
        .collect()
}

/// The snapshot of a step: its frame and the map cropped to the written window.
pub(super) fn snapshot(
    map: &api::MapView<'_>,
    goal: ClassId,
    view: &(u32, u32, u32, Vec<u8>),
) -> Snapshot {
    Snapshot {
        step: view.0,
        width: view.1,
        height: view.2,
        rgb: view.3.clone(),
        map: SnapshotMap::of(map, goal, SNAPSHOT_PAD),
    }
}

/// Cells kept around the written window in a snapshot's map.
const SNAPSHOT_PAD: u32 = 10;
