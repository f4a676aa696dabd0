//! The house file format (one TOML file per house; see `scenes/README.md`).
//!
//! World frame: x east, y north, z up, metres; the floor is z = 0. Angles in files
//! are degrees, counter-clockwise from +x.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::classes::{ClassId, ClassTable, Group};
use super::error::{read, SceneError};
use super::limits;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Split {
    Train,
    Test,
    /// Hand-written or freshly generated houses outside the paper's split.
    Other,
}

impl Split {
    pub fn name(self) -> &'static str {
        match self {
            Split::Train => "train",
            Split::Test => "test",
            Split::Other => "other",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RoomKind {
    Kitchen,
    DiningRoom,
    LivingRoom,
    Bedroom,
    Bathroom,
    Study,
    Hallway,
}

impl RoomKind {
    pub fn name(self) -> &'static str {
        match self {
            RoomKind::Kitchen => "kitchen",
            RoomKind::DiningRoom => "dining_room",
            RoomKind::LivingRoom => "living_room",
            RoomKind::Bedroom => "bedroom",
            RoomKind::Bathroom => "bathroom",
            RoomKind::Study => "study",
            RoomKind::Hallway => "hallway",
        }
    }
}

fn default_wall_height() -> f64 {
    2.5
}
fn default_wall_thickness() -> f64 {
    0.1
}
fn default_door_height() -> f64 {
    2.0
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct House {
    pub name: String,
    pub split: Split,
    /// The generator seed this house came from, if generated.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// The generator settings it was generated with (`v2` for
    /// `scenes/generator/v2.toml`); absent in houses of `v1`, which predate it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settings: Option<String>,
    #[serde(default = "default_wall_height")]
    pub wall_height: f64,
    #[serde(default = "default_wall_thickness")]
    pub wall_thickness: f64,
    #[serde(default, rename = "room")]
    pub rooms: Vec<Room>,
    #[serde(default, rename = "wall")]
    pub walls: Vec<Wall>,
    #[serde(default, rename = "object")]
    pub objects: Vec<Object>,
}

/// A room: its type and its floor outline, a simple polygon (counter-clockwise or
/// clockwise) in world metres. The union of the outlines is the inside of the house.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Room {
    pub id: String,
    #[serde(rename = "type")]
    pub kind: RoomKind,
    pub outline: Vec<[f64; 2]>,
}

/// A straight wall from `from` to `to` (the centre line), `house.wall_thickness`
/// thick and `house.wall_height` tall, with openings.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wall {
    pub from: [f64; 2],
    pub to: [f64; 2],
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub doorways: Vec<Doorway>,
}

/// An opening in a wall: centred `at` metres from the wall's `from` end, `width` wide,
/// open from the floor up to `height` (a lintel closes it above).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Doorway {
    pub at: f64,
    pub width: f64,
    #[serde(default = "default_door_height")]
    pub height: f64,
}

/// One object: a box of `size` = [x, y, z] metres in its own frame, whose footprint
/// centre is `position[0..2]` and whose bottom face is at `position[2]`, rotated by
/// `rotation` degrees about the vertical axis.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Object {
    pub id: String,
    pub class: String,
    pub size: [f64; 3],
    pub position: [f64; 3],
    #[serde(default)]
    pub rotation: f64,
    /// The receptacle (object id) a small object stands on; required for small goals.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub on: Option<String>,
}

impl House {
    /// Reads and parses a house file and checks what can be checked without geometry:
    /// the size limits of [`limits`] (before anything is compiled or allocated),
    /// classes, ids, receptacles, finite numbers, simple room outlines. Geometric
    /// checks (overlaps, bounds, reachability) are in `scene::validate`.
    pub fn load(path: &Path, classes: &ClassTable) -> Result<Self, SceneError> {
        let text = read(path)?;
        Self::parse(path, &text, classes)
    }

    pub fn parse(path: &Path, text: &str, classes: &ClassTable) -> Result<Self, SceneError> {
        limits::check_file_size(path, text)?;
        let house: House =
            toml::from_str(text).map_err(|e| SceneError::from_toml(path, text, e))?;
        house.check(path, classes)?;
        Ok(house)
    }

    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a house always serialises")
    }

    /// The class of each object, in object order (valid after [`House::load`]).
    pub fn object_classes(&self, classes: &ClassTable) -> Vec<ClassId> {
        self.objects
            .iter()
            .map(|o| classes.id(&o.class).expect("checked at load"))
            .collect()
    }

    pub fn object_index(&self, id: &str) -> Option<usize> {
        self.objects.iter().position(|o| o.id == id)
    }

    /// The counts and extent limits of [`limits`] alone, for a house built in code
    /// rather than parsed (`House::parse` checks them already): call it before
    /// building `Solids` or a grid of a house of unknown origin.
    pub fn check_limits(&self, path: &Path) -> Result<(), SceneError> {
        limits::check_counts(path, self)?;
        limits::check_extent(path, self)
    }

    fn check(&self, path: &Path, classes: &ClassTable) -> Result<(), SceneError> {
        // Counts first, before any per-item check: a 100,000-object file stops here
        // (and the outline crossing test below is quadratic in the outline's points).
        limits::check_counts(path, self)?;
        let bad = |what: String| SceneError::invalid(PathBuf::from(path), what);
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !positive(self.wall_height) || !positive(self.wall_thickness) {
            return Err(bad(format!(
                "wall_height and wall_thickness must be positive, got {} and {}",
                self.wall_height, self.wall_thickness
            )));
        }
        if self.rooms.is_empty() {
            return Err(bad("a house needs at least one [[room]]".into()));
        }
        let mut ids: HashMap<&str, &str> = HashMap::new();
        for r in &self.rooms {
            if ids.insert(&r.id, "room").is_some() {
                return Err(bad(format!("id `{}` is used twice", r.id)));
            }
            if r.outline.len() < 3 || r.outline.iter().flatten().any(|v| !v.is_finite()) {
                return Err(bad(format!(
                    "room `{}`: outline needs at least 3 finite [x, y] points",
                    r.id
                )));
            }
            // Before the area test: a figure-eight's lobes cancel to "zero area".
            if let Some((i, j)) = self_crossing(&r.outline) {
                let n = r.outline.len();
                let edge = |k: usize| format!("{:?} → {:?}", r.outline[k], r.outline[(k + 1) % n]);
                return Err(bad(format!(
                    "room `{}`'s outline crosses itself between edge {i} ({}) and edge {j} ({}); an outline must be a simple polygon (edge k runs from point k to point k + 1)",
                    r.id,
                    edge(i),
                    edge(j)
                )));
            }
            if polygon_area(&r.outline).abs() < 1e-6 {
                return Err(bad(format!("room `{}`: outline has zero area", r.id)));
            }
        }
        for (i, w) in self.walls.iter().enumerate() {
            let len = dist(w.from, w.to);
            if w.from.iter().chain(&w.to).any(|v| !v.is_finite()) || len < 1e-6 {
                return Err(bad(format!(
                    "wall {i} (from {:?} to {:?}): needs two distinct finite end points",
                    w.from, w.to
                )));
            }
            for d in &w.doorways {
                let ok = positive(d.width)
                    && positive(d.height)
                    && d.at.is_finite()
                    && d.at - d.width / 2.0 >= -1e-9
                    && d.at + d.width / 2.0 <= len + 1e-9;
                if !ok {
                    return Err(bad(format!(
                        "wall {i} (from {:?} to {:?}, {len:.2} m long): doorway at {} width {} height {} must lie within the wall with positive width and height",
                        w.from, w.to, d.at, d.width, d.height
                    )));
                }
            }
        }
        for o in &self.objects {
            if ids.insert(&o.id, "object").is_some() {
                return Err(bad(format!("id `{}` is used twice", o.id)));
            }
            let Some(cid) = classes.id(&o.class) else {
                return Err(SceneError::UnknownClass {
                    path: path.to_path_buf(),
                    object: o.id.clone(),
                    class: o.class.clone(),
                    known: classes.known_names(),
                });
            };
            if !o.size.iter().all(|&v| positive(v)) {
                return Err(bad(format!(
                    "object `{}`: size must be three positive numbers, got {:?}",
                    o.id, o.size
                )));
            }
            if !o.position.iter().all(|v| v.is_finite()) || o.position[2] < 0.0 {
                return Err(bad(format!(
                    "object `{}`: position must be finite with z >= 0, got {:?}",
                    o.id, o.position
                )));
            }
            if !o.rotation.is_finite() {
                return Err(bad(format!("object `{}`: rotation must be finite", o.id)));
            }
            if classes.group(cid) == Group::Small && o.on.is_none() {
                return Err(bad(format!(
                    "object `{}` ({}) is a small goal and needs `on = \"<receptacle id>\"`",
                    o.id, o.class
                )));
            }
        }
        for o in &self.objects {
            if let Some(rec) = &o.on {
                let Some(r) = self.objects.iter().find(|r| &r.id == rec) else {
                    return Err(bad(format!(
                        "object `{}` stands on `{rec}`, which is not an object of this house",
                        o.id
                    )));
                };
                let top = r.position[2] + r.size[2];
                if (o.position[2] - top).abs() > 0.01 {
                    return Err(bad(format!(
                        "object `{}` stands on `{rec}` whose top is at z = {top:.3}, but its bottom is at z = {:.3}",
                        o.id, o.position[2]
                    )));
                }
            }
        }
        // Last: it needs the finite coordinates and sizes checked above.
        limits::check_extent(path, self)
    }
}

pub fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// Signed area (shoelace); positive for counter-clockwise outlines.
pub fn polygon_area(p: &[[f64; 2]]) -> f64 {
    let n = p.len();
    (0..n)
        .map(|i| {
            let (a, b) = (p[i], p[(i + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f64>()
        / 2.0
}

/// Even-odd point-in-polygon test.
pub fn point_in_polygon(p: [f64; 2], poly: &[[f64; 2]]) -> bool {
    let mut inside = false;
    let n = poly.len();
    let mut j = n - 1;
    for i in 0..n {
        let (a, b) = (poly[i], poly[j]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
            if p[0] < x {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

/// The first pair of edges `(i, j)`, `i < j`, of the closed polygon `p` that cross
/// or touch, where edge `k` runs from point `k` to point `k + 1` (the last edge back
/// to point 0); `None` for a simple polygon.
///
/// Non-adjacent edges may not meet at all (touching counts: the outline would pinch
/// the room into two); adjacent edges share their common point only, so one that
/// folds back along the other counts too. Repeated consecutive points (zero-length
/// edges) are skipped, not reported. Exact orientation tests, no tolerance: O(n²),
/// fine for the outline sizes [`MAX_OUTLINE_POINTS`](super::limits::MAX_OUTLINE_POINTS)
/// allows.
pub fn self_crossing(p: &[[f64; 2]]) -> Option<(usize, usize)> {
    // Edges as (index of the edge in `p`, start, end), without zero-length ones.
    let n = p.len();
    let edges: Vec<(usize, [f64; 2], [f64; 2])> = (0..n)
        .map(|k| (k, p[k], p[(k + 1) % n]))
        .filter(|(_, a, b)| a != b)
        .collect();
    let m = edges.len();
    for x in 0..m {
        for y in x + 1..m {
            let (i, a, b) = edges[x];
            let (j, c, d) = edges[y];
            let adjacent = y == x + 1 || (x == 0 && y == m - 1);
            let meet = if !adjacent {
                segments_meet(a, b, c, d)
            } else if y == x + 1 {
                folds_back(a, b, d)
            } else {
                folds_back(c, d, b)
            };
            if meet && m > 2 {
                return Some((i, j));
            }
        }
    }
    None
}

/// Twice the signed area of triangle a, b, c: > 0 when counter-clockwise, 0 when
/// collinear.
fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// Whether `q`, collinear with segment a–b, lies within its bounding box (so on it).
fn on_segment(a: [f64; 2], b: [f64; 2], q: [f64; 2]) -> bool {
    q[0] >= a[0].min(b[0])
        && q[0] <= a[0].max(b[0])
        && q[1] >= a[1].min(b[1])
        && q[1] <= a[1].max(b[1])
}

/// Whether closed segments a–b and c–d have a point in common (crossing, touching
/// or overlapping).
fn segments_meet(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let (d1, d2) = (orient(c, d, a), orient(c, d, b));
    let (d3, d4) = (orient(a, b, c), orient(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    (d1 == 0.0 && on_segment(c, d, a))
        || (d2 == 0.0 && on_segment(c, d, b))
        || (d3 == 0.0 && on_segment(a, b, c))
        || (d4 == 0.0 && on_segment(a, b, d))
}

/// For consecutive edges a → b → c: whether b → c runs back along a → b (collinear,
/// turning by 180°), so the two overlap beyond their shared point.
fn folds_back(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> bool {
    orient(a, b, c) == 0.0 && (a[0] - b[0]) * (c[0] - b[0]) + (a[1] - b[1]) * (c[1] - b[1]) > 0.0
}

#[cfg(test)]
mod tests {
    use super::self_crossing;

    #[test]
    fn simple_outlines_do_not_cross() {
        let square = [[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]];
        assert_eq!(self_crossing(&square), None);
        // An L, a point in the middle of an edge (a T-junction), a repeated point.
        let l = [
            [0.0, 0.0],
            [4.0, 0.0],
            [4.0, 2.0],
            [2.0, 2.0],
            [2.0, 4.0],
            [0.0, 4.0],
        ];
        assert_eq!(self_crossing(&l), None);
        let t = [[0.0, 0.0], [2.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]];
        assert_eq!(self_crossing(&t), None);
        let dup = [
            [0.0, 0.0],
            [4.0, 0.0],
            [4.0, 0.0],
            [4.0, 4.0],
            [0.0, 4.0],
            [0.0, 0.0],
        ];
        assert_eq!(self_crossing(&dup), None);
    }

    #[test]
    fn crossings_touches_and_folds_are_found() {
        // A figure-eight: edges 0 and 2 cross in the middle.
        let eight = [[0.0, 0.0], [4.0, 4.0], [4.0, 0.0], [0.0, 4.0]];
        assert_eq!(self_crossing(&eight), Some((0, 2)));
        // Two triangles pinched at (2, 2), visited twice: non-adjacent edges touch
        // there without crossing, which still cuts the room in two.
        let pinch = [
            [0.0, 0.0],
            [2.0, 2.0],
            [4.0, 0.0],
            [4.0, 4.0],
            [2.0, 2.0],
            [0.0, 4.0],
        ];
        assert!(self_crossing(&pinch).is_some());
        // A spike: edge 2 runs back along edge 1.
        let spike = [[0.0, 0.0], [4.0, 0.0], [6.0, 0.0], [5.0, 0.0], [4.0, 4.0]];
        assert_eq!(self_crossing(&spike), Some((1, 2)));
        // The last edge (back to point 0) crossing an earlier one is found too.
        let wrap = [[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0], [0.1, 4.1]];
        assert_eq!(self_crossing(&wrap), Some((2, 4)));
    }
}
