//! The data that crosses the plugin boundary. Everything is `#[repr(C)]` and
//! [`StableAbi`]; images and maps are borrowed [`RSlice`]s with their shapes.
//!
//! Frames and units: poses are in the **episode frame** (GPS + compass: origin at
//! the start position, x along the start heading, y to its left, yaw radians
//! counter-clockwise), metres. Map cell (i, j) covers x ∈ [ox + i·res, ox + (i+1)·res),
//! y likewise; map arrays are row-major with j the row: `index = j·width + i`.

use abi_stable::std_types::{RSlice, RStr, RString, RVec};
use abi_stable::StableAbi;

/// A planar pose in the episode frame.
#[repr(C)]
#[derive(StableAbi, Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose2 {
    pub x: f32,
    pub y: f32,
    /// Radians, counter-clockwise from the episode's x axis.
    pub yaw: f32,
}

/// The camera, as a mapper needs it to project depth.
///
/// The camera is **level** (no pitch or roll) at `height_m` above the floor, looking
/// along the agent's heading; square pixels, principal point at the image centre
/// ([`CameraInfo::focal`]). Pixel (u, v) with depth d is the point
/// `forward = d`, `left = −(u + 0.5 − w/2)·d/f`, `up = −(v + 0.5 − h/2)·d/f` from the
/// camera (image rows grow downward).
#[repr(C)]
#[derive(StableAbi, Debug, Clone, Copy, PartialEq)]
pub struct CameraInfo {
    pub width: u32,
    pub height: u32,
    pub hfov_deg: f32,
    /// Camera height above the floor, metres.
    pub height_m: f32,
    /// Nearer surfaces read `min_depth`.
    pub min_depth: f32,
    /// Farther surfaces read `max_depth`: a pixel at (or within 1 mm of) the far
    /// clip means "nothing seen within range", not a surface there — a mapper must
    /// not mark an obstacle at it (it may still mark the ray's free cells explored).
    pub max_depth: f32,
}

impl CameraInfo {
    /// Focal length in pixels (square pixels, principal point at the image centre).
    pub fn focal(&self) -> f32 {
        (self.width as f32 / 2.0) / (self.hfov_deg.to_radians() / 2.0).tan()
    }
}

/// What a component learns at the start of each episode.
#[repr(C)]
#[derive(StableAbi, Debug, Clone)]
pub struct EpisodeInfo {
    /// Class names in channel order (`labels` store index + 1).
    pub classes: RVec<RString>,
    /// Goal group of each class: 0 big, 1 small, 2 context.
    pub class_groups: RVec<u8>,
    pub goal_class: u16,
    pub camera: CameraInfo,
    /// Forward step and turn angle of the agent's actions.
    pub forward_step: f32,
    pub turn_deg: f32,
    pub agent_radius: f32,
    pub max_steps: u32,
    /// Seed for any randomness in the component (episodes are reproducible).
    pub seed: u64,
}

/// One detection of the simulated detector.
#[repr(C)]
#[derive(StableAbi, Debug, Clone, Copy, PartialEq)]
pub struct Detection {
    pub class: u16,
    pub confidence: f32,
    pub pixels: u32,
    /// [u_min, v_min, u_max, v_max], inclusive.
    pub bbox: [u16; 4],
}

/// One step's sensors. `rgb` is `height × width × 3`, `depth` and `labels` are
/// `height × width`, all row-major from the top-left pixel.
///
/// * `depth` is **z-depth**: metres along the optical axis, not the Euclidean range
///   (a wall facing the camera reads the same in every pixel), clipped to
///   [`CameraInfo::min_depth`, `CameraInfo::max_depth`]; the far clip means nothing
///   was seen within range (see [`CameraInfo::max_depth`]). There is no other
///   "no return" value.
/// * `labels` is the simulated detector's per-pixel class: class index + 1, 0 =
///   none (a detector, not ground truth: it misses, confuses and hallucinates at
///   the baseline's rates); `detections` are its boxes.
/// * `rgb` is the colour image, 8 bits per channel, row-major, `3 * width *
///   height` bytes — or empty for a mapper that declared it does not read it
///   ([`crate::Mapper::READS_RGB`]).
#[repr(C)]
#[derive(StableAbi, Debug, Clone, Copy)]
pub struct Observation<'a> {
    pub width: u32,
    pub height: u32,
    pub rgb: RSlice<'a, u8>,
    pub depth: RSlice<'a, f32>,
    pub labels: RSlice<'a, u16>,
    pub detections: RSlice<'a, Detection>,
    /// GPS + compass reading (episode frame).
    pub pose: Pose2,
    pub goal_class: u16,
    pub step: u32,
}

/// How far from the episode start any reachable point of a house can be, metres:
/// the host refuses houses whose bounding-box diagonal exceeds 40 m
/// (`scene::limits::MAX_HOUSE_DIAGONAL`), so every point of an accepted house lies
/// within 40 m of any start, whatever the start heading (the episode frame is the
/// start pose's frame). A mapper whose map reaches this far from the start in every
/// direction (plus a margin for the sensor range) never loses a goal instance off
/// its edge.
pub const HOUSE_REACH_M: f32 = 40.0;

/// A mapper's maps, borrowed from the mapper. `obstacle` and `explored` are
/// `height × width` in [0, 1]; `semantic` is `channels × height × width`: detector
/// counts or probabilities, by mapper (see its manifest).
///
/// **Readers threshold at 0.5**: the planner, the frontier policy, the scripts'
/// map queries and `plugins check` read a cell as obstacle (explored) when its
/// value is ≥ 0.5 — a mapper may keep soft values, but 0.49 is free. The map must
/// contain the agent's cell ([`MapView::cell`] of its pose) for the whole episode,
/// and `explored` should grow as the agent looks around (`plugins check` asserts
/// both).
///
/// `bounds` = `[i0, j0, i1, j1]`, half-open (`i0 ≤ i < i1`, `j0 ≤ j < j1`, with
/// `i1 ≤ width`, `j1 ≤ height`): the window the mapper has written. **Outside it,
/// `obstacle` and `explored` are 0 and every semantic channel holds one constant,
/// its background** (0 for detector channels; a learned mapper's prior belief for
/// a belief channel): the value [`MapView::background`] reads. An empty window
/// (`i0 == i1` or `j0 == j1`, e.g. `[0; 4]` before the first update) means the
/// whole map is background. Within an episode the window only grows (each step's
/// contains the previous step's). Readers scan the window instead of the whole map;
/// the host checks the rule on a sample every step.
#[repr(C)]
#[derive(StableAbi, Debug, Clone, Copy)]
pub struct MapView<'a> {
    pub width: u32,
    pub height: u32,
    pub channels: u32,
    /// Cell edge, metres.
    pub resolution: f32,
    /// Episode-frame coordinates of the corner of cell (0, 0).
    pub origin: [f32; 2],
    pub obstacle: RSlice<'a, f32>,
    pub explored: RSlice<'a, f32>,
    pub semantic: RSlice<'a, f32>,
    /// `[i0, j0, i1, j1)`: outside it, the map is background (see the type's doc).
    pub bounds: [u32; 4],
}

impl<'a> MapView<'a> {
    /// Whether `bounds` holds no cell.
    pub fn bounds_empty(&self) -> bool {
        let [i0, j0, i1, j1] = self.bounds;
        i0 >= i1 || j0 >= j1
    }
    /// Whether cell (i, j) lies inside `bounds`.
    #[inline]
    pub fn in_bounds(&self, i: u32, j: u32) -> bool {
        let [i0, j0, i1, j1] = self.bounds;
        i >= i0 && i < i1 && j >= j0 && j < j1
    }
    /// A cell outside `bounds` (the first of (0, 0), (width − 1, height − 1) that is),
    /// or `None` when the window covers the whole map.
    pub fn outside_cell(&self) -> Option<[u32; 2]> {
        if self.width == 0 || self.height == 0 {
            return None;
        }
        let last = [self.width - 1, self.height - 1];
        // A rectangle that holds both corners holds the whole map.
        [[0, 0], last]
            .into_iter()
            .find(|c| !self.in_bounds(c[0], c[1]))
    }
    /// The value of semantic channel `c` outside `bounds` (read at
    /// [`MapView::outside_cell`]), or `None` when the window covers the whole map.
    pub fn background(&self, c: u32) -> Option<f32> {
        let o = self.outside_cell()?;
        self.channel(c).get(self.index(o[0], o[1])).copied()
    }
    /// `bounds` as column and row ranges, clipped to the map.
    pub fn bounds_ranges(&self) -> (std::ops::Range<u32>, std::ops::Range<u32>) {
        let [i0, j0, i1, j1] = self.bounds;
        let (i1, j1) = (i1.min(self.width), j1.min(self.height));
        (i0.min(i1)..i1, j0.min(j1)..j1)
    }
    pub fn index(&self, i: u32, j: u32) -> usize {
        j as usize * self.width as usize + i as usize
    }
    /// The cell holding an episode-frame point, if inside the map.
    pub fn cell(&self, x: f32, y: f32) -> Option<[u32; 2]> {
        let i = ((x - self.origin[0]) / self.resolution).floor();
        let j = ((y - self.origin[1]) / self.resolution).floor();
        (i >= 0.0 && j >= 0.0 && i < self.width as f32 && j < self.height as f32)
            .then_some([i as u32, j as u32])
    }
    /// Centre of a cell in the episode frame.
    pub fn center(&self, c: [u32; 2]) -> [f32; 2] {
        [
            self.origin[0] + (c[0] as f32 + 0.5) * self.resolution,
            self.origin[1] + (c[1] as f32 + 0.5) * self.resolution,
        ]
    }
    /// Channel `c` of the semantic map.
    pub fn channel(&self, c: u32) -> &'a [f32] {
        let n = self.width as usize * self.height as usize;
        let s = self.semantic.as_slice();
        &s[c as usize * n..(c as usize + 1) * n]
    }
}

/// The agent as components see it.
#[repr(C)]
#[derive(StableAbi, Debug, Clone, Copy, PartialEq)]
pub struct AgentState {
    pub pose: Pose2,
    pub step: u32,
    /// Whether the last forward step was blocked.
    pub collided: bool,
    pub last_action: Action,
}

/// A discrete action.
#[repr(u8)]
#[derive(StableAbi, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Action {
    Stop = 0,
    MoveForward = 1,
    TurnLeft = 2,
    TurnRight = 3,
}

/// An exploration target proposed by an exploration policy.
#[repr(C)]
#[derive(StableAbi, Debug, Clone, Copy, PartialEq)]
pub struct Frontier {
    /// Episode-frame centroid, metres.
    pub centroid: [f32; 2],
    /// The cell of the group nearest to the agent (the one to drive to).
    pub target: [u32; 2],
    /// Cells in the group.
    pub size: u32,
    /// Geodesic distance from the agent to `target` over the map, metres.
    pub distance: f32,
}

/// What the planner is asked to reach.
///
/// `approach_radius` says what arrival means, the same for stop and non-stop goals:
///
/// * `0` — reach the goal cells themselves (a frontier or exploration target).
/// * `> 0` — approach them: arrive at a non-obstacle cell within `approach_radius`
///   metres (centre to centre) of a goal cell that has a **line of sight** to that
///   goal cell on the map. Goal objects stand on furniture, which the map shows as
///   obstacle, and which is lower than the camera; walls look the same on a 2-D map.
///   So the straight segment from the approach cell to the goal cell may cross only
///   non-obstacle cells, then at most one contiguous run of obstacle cells ending at
///   the goal cell (the furniture under the object): obstacle, free, obstacle (a
///   wall in between) blocks. Unknown cells count as free (as in SemExp).
///   `nav_common::approach` implements the rule for planners.
#[repr(C)]
#[derive(StableAbi, Debug, Clone, PartialEq)]
pub struct Goal {
    /// Goal cells (map coordinates); reaching (or approaching) any one of them is
    /// arrival.
    pub cells: RVec<[u32; 2]>,
    /// Call STOP on arrival (a target goal) rather than reporting it (a frontier).
    pub stop_on_arrival: bool,
    /// Metres within which the goal cells are approached with a line of sight; 0 =
    /// reach the cells themselves (see the type's doc).
    pub approach_radius: f32,
}

/// The planner's answer.
#[repr(u8)]
#[derive(StableAbi, Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlanStatus {
    /// Moving toward the goal.
    Planning = 0,
    /// Within reach of the goal.
    Reached = 1,
    /// No path to any goal cell on the current map.
    Unreachable = 2,
}

#[repr(C)]
#[derive(StableAbi, Debug, Clone, Copy, PartialEq)]
pub struct Plan {
    pub action: Action,
    pub status: PlanStatus,
}

/// Which roles a library provides.
#[derive(StableAbi, Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Role {
    Mapper = 0,
    Exploration = 1,
    Planner = 2,
}

impl Role {
    pub fn name(self) -> &'static str {
        match self {
            Role::Mapper => "mapper",
            Role::Exploration => "exploration",
            Role::Planner => "planner",
        }
    }
}

/// One documented parameter of a component.
#[repr(C)]
#[derive(StableAbi, Debug, Clone, PartialEq)]
pub struct ParamDoc {
    pub name: RString,
    /// The TOML type: "integer", "float", "bool", "string", …
    pub kind: RString,
    /// The default, as TOML.
    pub default: RString,
    pub doc: RString,
}

/// One component of a library: a role implemented by a named type.
#[repr(C)]
#[derive(StableAbi, Debug, Clone, PartialEq)]
pub struct ComponentInfo {
    pub name: RString,
    pub role: Role,
    pub description: RString,
    pub params: RVec<ParamDoc>,
}

/// What a plugin library says about itself.
#[repr(C)]
#[derive(StableAbi, Debug, Clone, PartialEq)]
pub struct Manifest {
    /// The library's name (its crate name).
    pub name: RString,
    /// The library's own version.
    pub version: RString,
    pub description: RString,
    pub components: RVec<ComponentInfo>,
}

/// An error from a plugin: its kind and a message that says what went wrong.
#[repr(C)]
#[derive(StableAbi, Debug, Clone, PartialEq)]
pub struct PluginError {
    pub kind: ErrorKind,
    pub message: RString,
}

#[repr(u8)]
#[derive(StableAbi, Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// Parameters were rejected (unknown field, wrong type, out of range).
    BadParams = 0,
    /// The component failed while working.
    Failed = 1,
    /// The component panicked; the panic was caught at the boundary.
    Panicked = 2,
    /// No component of that name and role in the library.
    UnknownComponent = 3,
}

impl PluginError {
    pub fn new(kind: ErrorKind, message: impl Into<String>) -> Self {
        PluginError {
            kind,
            message: RString::from(message.into()),
        }
    }
    pub fn failed(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::Failed, message)
    }
    pub fn bad_params(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::BadParams, message)
    }
}

impl std::fmt::Display for PluginError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let kind = match self.kind {
            ErrorKind::BadParams => "bad parameters",
            ErrorKind::Failed => "failed",
            ErrorKind::Panicked => "panicked",
            ErrorKind::UnknownComponent => "unknown component",
        };
        write!(f, "{kind}: {}", self.message)
    }
}

impl std::error::Error for PluginError {}

/// Borrowed string helper for manifests.
pub fn rstr(s: &str) -> RStr<'_> {
    RStr::from_str(s)
}
