//! Geodesic distance to every goal class of a house, on the traversability grid.
//!
//! # Definitions
//!
//! Everything lives on the free cells of [`Traversability`] (5 cm cells whose centre
//! the agent's 0.18 m disc may occupy); a world point means the cell containing it.
//! `geo(p, q)` is the fast-marching geodesic distance between free cells through
//! 4-connected free cells ([`nav_common::fmm`], second order).
//!
//! * **Reach seeds of an instance.** For a goal instance with footprint `F` (its
//!   rectangle in the floor plane), the seeds are the free cells `q` with
//!   `e(q) = dist(q, F) ≤ 1.5 m` (Euclidean, floor plane, from the cell centre) whose
//!   straight segment from `q` to its nearest point of `F` crosses no wall or lintel
//!   solid ([`Solid::is_structure`]; touching a face does not count, 1 mm
//!   tolerance). Furniture does not block this last leg: one can reach over a table.
//! * **Instance distance** `d_i(p) = min over seeds q of (geo(p, q) + e(q))`.
//! * **Class distance** `d(p) = min over instances i of the class of d_i(p)` — the
//!   geodesic distance from `p` to the nearest instance. It is computed as one
//!   multi-source march from the seeds of all instances. This is the distance Success
//!   and DTS use. A mug in the middle of a table is thus at
//!   `d ≈ 0.18 m + (table edge to mug)` from the nearest free cell beside the table.
//! * **Success region** `S = { free cells p : d(p) ≤ d_s }`, `d_s` =
//!   [`SUCCESS_DISTANCE`] = 1.0 m.
//! * **Shortest path** `l(p) = min over s in S of geo(p, s)` (a second march seeded
//!   with 0 on `S`): the length of the shortest walk from `p` to where stopping would
//!   succeed, SPL's `l`. `l ≥ d − d_s` always; they are equal when the optimal path
//!   for `d` walks into `S`, and `l` is larger when `d` is made small by a reach over
//!   furniture that cannot be walked.
//! * **Instance reachability.** An instance is reachable iff some free cell of the
//!   largest free component ([`Traversability::components`], label 0) has
//!   `d_i ≤ d_s`. Since `d_i` only grows away from its seeds, the smallest `d_i` over a
//!   component is the smallest `e(q)` of a seed in it, which is what
//!   [`GoalDistances::instance_min_distance`] reports.
//!
//! Values are `f32` metres; unreachable and blocked cells are `f32::INFINITY`, which
//! the query functions turn into `None`.

use std::collections::BTreeMap;

use nav_common::{Fmm, GridGeom, Order};

use super::Traversability;
use crate::scene::{ClassId, ClassTable, Group, House, Solid, SolidKind, Solids};

/// ObjectNav success distance `d_s`, metres (SemExp; habitat ObjectNav).
pub const SUCCESS_DISTANCE: f64 = 1.0;
/// Largest Euclidean reach from a free cell to a goal footprint, metres.
pub const REACH_DISTANCE: f64 = 1.5;
/// Slack when deciding whether the reach segment crosses a wall: a segment that only
/// grazes a wall face (an object standing flush against the wall) is not blocked.
const WALL_TOLERANCE: f64 = 1e-3;

/// The fields of one goal class present in the house.
#[derive(Debug, Clone)]
pub struct ClassGoal {
    pub class: ClassId,
    /// Object indices (into `house.objects`) of the instances of the class.
    pub instances: Vec<usize>,
    /// `d`, row-major over the grid, metres.
    pub distance: Vec<f32>,
    /// `l`, row-major over the grid, metres.
    pub shortest_path: Vec<f32>,
}

/// The reach seeds of one goal instance.
#[derive(Debug, Clone)]
pub struct InstanceGoal {
    /// Object index into `house.objects`.
    pub object: usize,
    pub class: ClassId,
    /// `(row-major cell index, e(q) metres)`.
    pub seeds: Vec<(usize, f32)>,
    /// Smallest `e(q)` over seeds in the largest free component.
    min_distance: Option<f64>,
}

/// Ground-truth goal distances of one house (see the module documentation).
#[derive(Debug, Clone)]
pub struct GoalDistances {
    pub geom: GridGeom,
    success_distance: f64,
    free: Vec<bool>,
    /// Sorted by class.
    classes: Vec<ClassGoal>,
    /// Indexed by object index; `None` for non-goal objects.
    instances: Vec<Option<InstanceGoal>>,
}

impl GoalDistances {
    /// Computes every goal class's fields with `d_s` = [`SUCCESS_DISTANCE`].
    pub fn build(
        house: &House,
        classes: &ClassTable,
        solids: &Solids,
        trav: &Traversability,
    ) -> Self {
        let geom = trav.geom;
        let structure: Vec<&Solid> = solids.solids.iter().filter(|s| s.is_structure()).collect();
        let (labels, _) = trav.components();

        let mut instances: Vec<Option<InstanceGoal>> = vec![None; house.objects.len()];
        for s in &solids.solids {
            let SolidKind::Object(oi) = s.kind else {
                continue;
            };
            // Looked up with `get` so that solids built from another class table
            // cannot make this panic.
            let is_goal = |c: &ClassId| {
                classes
                    .classes
                    .get(c.index())
                    .is_some_and(|d| d.group != Group::Context)
            };
            let Some(class) = s.class.filter(is_goal) else {
                continue;
            };
            let Some(slot) = instances.get_mut(oi) else {
                continue;
            };
            let seeds = reach_seeds(s, &structure, trav);
            let min_distance = seeds
                .iter()
                .filter(|&&(k, _)| labels.get(k) == Some(&0))
                .map(|&(_, e)| e as f64)
                .min_by(f64::total_cmp);
            *slot = Some(InstanceGoal {
                object: oi,
                class,
                seeds,
                min_distance,
            });
        }

        let mut by_class: BTreeMap<ClassId, Vec<usize>> = BTreeMap::new();
        for inst in instances.iter().flatten() {
            by_class.entry(inst.class).or_default().push(inst.object);
        }
        let mut fmm = Fmm::with_order(Order::Second);
        let mut seeds = Vec::new();
        let class_goals = by_class
            .into_iter()
            .map(|(class, objs)| {
                seeds.clear();
                for &o in &objs {
                    if let Some(inst) = &instances[o] {
                        seeds.extend_from_slice(&inst.seeds);
                    }
                }
                let distance = march(&mut fmm, trav, &seeds);
                seeds.clear();
                let ds = SUCCESS_DISTANCE as f32;
                seeds.extend(
                    distance
                        .iter()
                        .enumerate()
                        .filter(|&(_, &d)| d <= ds)
                        .map(|(k, _)| (k, 0.0)),
                );
                let shortest_path = march(&mut fmm, trav, &seeds);
                ClassGoal {
                    class,
                    instances: objs,
                    distance,
                    shortest_path,
                }
            })
            .collect();

        GoalDistances {
            geom,
            success_distance: SUCCESS_DISTANCE,
            free: trav.free.clone(),
            classes: class_goals,
            instances,
        }
    }

    /// `d_s`, metres.
    pub fn success_distance(&self) -> f64 {
        self.success_distance
    }

    /// `d(p)` for `class`: `None` if the class is not in the house, `p` is not on a
    /// free cell, or no instance can be reached from `p`.
    pub fn distance(&self, class: ClassId, p: [f64; 2]) -> Option<f64> {
        self.sample(&self.class_goal(class)?.distance, p)
    }

    /// `l(p)` for `class`: the shortest walk from `p` into the success region; `None`
    /// as for [`Self::distance`], or when the success region is empty or unreachable.
    pub fn shortest_path(&self, class: ClassId, p: [f64; 2]) -> Option<f64> {
        self.sample(&self.class_goal(class)?.shortest_path, p)
    }

    /// Whether stopping at `p` would succeed for `class` (`d(p) ≤ d_s`).
    pub fn in_success_region(&self, class: ClassId, p: [f64; 2]) -> bool {
        self.distance(class, p)
            .is_some_and(|d| d <= self.success_distance)
    }

    /// Whether goal instance `object_index` can be reached: some cell of the largest
    /// free component is within `d_s` of it. `false` for non-goal objects and bad
    /// indices.
    pub fn instance_reachable(&self, object_index: usize) -> bool {
        self.instance_min_distance(object_index)
            .is_some_and(|d| d <= self.success_distance)
    }

    /// The smallest `d_i` over the largest free component (= the smallest reach
    /// `e(q)` of a seed there); `None` if there is no such seed or the object is not a
    /// goal instance.
    pub fn instance_min_distance(&self, object_index: usize) -> Option<f64> {
        self.instance(object_index)?.min_distance
    }

    /// The reach seeds of a goal instance.
    pub fn instance(&self, object_index: usize) -> Option<&InstanceGoal> {
        self.instances.get(object_index)?.as_ref()
    }

    /// The full field `d_i` of one instance, row-major. Computed on demand (one
    /// march) rather than stored: houses hold dozens of instances and only drawing
    /// and debugging need the whole field.
    pub fn instance_distance_field(&self, object_index: usize) -> Option<Vec<f32>> {
        let inst = self.instance(object_index)?;
        let mut fmm = Fmm::with_order(Order::Second);
        Some(march_on(&mut fmm, &self.geom, &self.free, &inst.seeds))
    }

    /// The fields of `class`, if it is present.
    pub fn class_goal(&self, class: ClassId) -> Option<&ClassGoal> {
        self.classes
            .binary_search_by_key(&class, |c| c.class)
            .ok()
            .map(|i| &self.classes[i])
    }

    /// All goal classes present, sorted by class.
    pub fn class_goals(&self) -> &[ClassGoal] {
        &self.classes
    }

    /// Raw `d` field of `class` (row-major over [`Self::geom`]), for drawing.
    pub fn distance_field(&self, class: ClassId) -> Option<&[f32]> {
        self.class_goal(class).map(|c| c.distance.as_slice())
    }

    /// Raw `l` field of `class`, for drawing.
    pub fn shortest_path_field(&self, class: ClassId) -> Option<&[f32]> {
        self.class_goal(class).map(|c| c.shortest_path.as_slice())
    }

    /// The centre of the free cell nearest to `p` within `max_dist` metres (`p`'s own
    /// cell if it is free). A continuous agent pressed against an obstacle can have
    /// its centre in a cell whose centre is not free; callers that must score such a
    /// position snap it first.
    pub fn snap_to_free(&self, p: [f64; 2], max_dist: f64) -> Option<[f64; 2]> {
        let g = &self.geom;
        if !(p[0].is_finite() && p[1].is_finite() && max_dist.is_finite() && max_dist >= 0.0) {
            return None;
        }
        if let Some((i, j)) = g.cell(p) {
            if self.free.get(g.index(i, j)).copied().unwrap_or(false) {
                return Some(g.center(i, j));
            }
        }
        let (is, js) = g.cells_in([
            p[0] - max_dist,
            p[1] - max_dist,
            p[0] + max_dist,
            p[1] + max_dist,
        ]);
        let mut best: Option<(f64, [f64; 2])> = None;
        for j in js {
            for i in is.clone() {
                if !self.free.get(g.index(i, j)).copied().unwrap_or(false) {
                    continue;
                }
                let c = g.center(i, j);
                let d2 = (c[0] - p[0]).powi(2) + (c[1] - p[1]).powi(2);
                if d2 <= max_dist * max_dist && best.is_none_or(|(b, _)| d2 < b) {
                    best = Some((d2, c));
                }
            }
        }
        best.map(|(_, c)| c)
    }

    fn sample(&self, field: &[f32], p: [f64; 2]) -> Option<f64> {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return None;
        }
        let (i, j) = self.geom.cell(p)?;
        let k = self.geom.index(i, j);
        if !self.free.get(k).copied().unwrap_or(false) {
            return None;
        }
        let v = *field.get(k)?;
        v.is_finite().then_some(v as f64)
    }
}

/// The reach seeds of one instance (see the module documentation).
fn reach_seeds(s: &Solid, structure: &[&Solid], trav: &Traversability) -> Vec<(usize, f32)> {
    let g = &trav.geom;
    let b = s.bounds();
    let r = REACH_DISTANCE;
    let window = [b[0] - r, b[1] - r, b[2] + r, b[3] + r];
    // Only walls near the instance can cut a reach segment.
    let walls: Vec<&Solid> = structure
        .iter()
        .copied()
        .filter(|w| overlaps(w.bounds(), window))
        .collect();
    let (is, js) = g.cells_in(window);
    let mut seeds = Vec::new();
    for j in js {
        for i in is.clone() {
            let k = g.index(i, j);
            if !trav.free.get(k).copied().unwrap_or(false) {
                continue;
            }
            let q = g.center(i, j);
            let e = s.footprint_distance(q);
            if e > r {
                continue;
            }
            let target = nearest_footprint_point(s, q);
            if walls.iter().any(|w| segment_crosses(w, q, target)) {
                continue;
            }
            seeds.push((k, e as f32));
        }
    }
    seeds
}

fn march(fmm: &mut Fmm, trav: &Traversability, seeds: &[(usize, f32)]) -> Vec<f32> {
    march_on(fmm, &trav.geom, &trav.free, seeds)
}

fn march_on(fmm: &mut Fmm, g: &GridGeom, free: &[bool], seeds: &[(usize, f32)]) -> Vec<f32> {
    match fmm.solve(free, g.width, g.height, g.res as f32, seeds) {
        Ok(d) => d.to_vec(),
        // Only a malformed grid gets here (mask and geometry disagree, zero cell size):
        // then nothing is reachable.
        Err(_) => vec![f32::INFINITY; free.len()],
    }
}

fn overlaps(a: [f64; 4], b: [f64; 4]) -> bool {
    a[0] <= b[2] && b[0] <= a[2] && a[1] <= b[3] && b[1] <= a[3]
}

/// The point of `s`'s footprint nearest to `p` (`p` itself if inside).
pub fn nearest_footprint_point(s: &Solid, p: [f64; 2]) -> [f64; 2] {
    let [lx, ly] = s.to_local(p);
    let (x, y) = (
        lx.clamp(-s.half[0], s.half[0]),
        ly.clamp(-s.half[1], s.half[1]),
    );
    [
        s.center[0] + s.cos * x - s.sin * y,
        s.center[1] + s.sin * x + s.cos * y,
    ]
}

/// Whether segment `a`–`b` passes through the interior of `s`'s footprint shrunk by
/// [`WALL_TOLERANCE`] (Liang–Barsky clipping in the solid's frame).
pub fn segment_crosses(s: &Solid, a: [f64; 2], b: [f64; 2]) -> bool {
    s.segment_crosses(a, b, WALL_TOLERANCE)
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;
    use crate::truth::AGENT_RADIUS;

    fn classes() -> ClassTable {
        ClassTable::load(Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../scenes/classes.toml"
        )))
        .unwrap()
    }

    fn build(house: &House, ct: &ClassTable) -> (Solids, Traversability, GoalDistances) {
        let solids = Solids::build(house, ct);
        let trav = Traversability::build(house, &solids);
        let goals = GoalDistances::build(house, ct, &solids, &trav);
        (solids, trav, goals)
    }

    fn two_rooms(ct: &ClassTable) -> House {
        House::load(
            Path::new(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../tests/fixtures/two_rooms.toml"
            )),
            ct,
        )
        .unwrap()
    }

    /// Length of the taut string from `p` round a disc (centre `c`, radius `r`),
    /// leaving it at angle `leave` (radians), wrapping counter-clockwise (`ccw`) or
    /// clockwise: tangent length plus arc.
    fn wrap_in(p: [f64; 2], c: [f64; 2], r: f64, leave: f64, ccw: bool) -> f64 {
        let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
        let dist = (dx * dx + dy * dy).sqrt();
        let tangent_angle = dy.atan2(dx) + if ccw { 1.0 } else { -1.0 } * (r / dist).acos();
        let arc = if ccw {
            leave - tangent_angle
        } else {
            tangent_angle - leave
        };
        let arc = arc.rem_euclid(std::f64::consts::TAU);
        (dist * dist - r * r).sqrt() + r * arc
    }

    #[test]
    fn mug_on_the_table_through_the_doorway() {
        let ct = classes();
        let house = two_rooms(&ct);
        let (_, _, goals) = build(&house, &ct);
        let mug = ct.id("mug").unwrap();
        // Start in the living room at the centre of a cell, (6.025, 1.025). The taut
        // string to the mug's nearest corner (2.345, 1.145) wraps the doorway's lower
        // jamb: the wall piece ends at y = 2.55 with faces x = 3.95 and x = 4.05. It
        // runs round the corner (4.05, 2.55) counter-clockwise to the top of its
        // clearance disc, straight along the top for 0.1 m, and round (3.95, 2.55) down
        // to the mug; the reach to the mug passes over the table, which is allowed.
        //
        // The clearance the grid realises here is not the agent radius 0.18 m but
        // 0.225 m: cell centres lie on x, y ≡ 0.025 (mod 0.05), and the rows and
        // columns 0.175 m from the jamb are (rightly) blocked, so the first free
        // centres are y = 2.775 and x = 3.725 / 4.275. Hand value with r = 0.225:
        // 2.6533 + 0.1 + 2.3067 = 5.0601 m (with r = 0.18 it would be 4.9902 m).
        let start = [6.025, 1.025];
        let corner = [2.345, 1.145];
        let half_pi = std::f64::consts::FRAC_PI_2;
        let taut = |r: f64| {
            wrap_in(start, [4.05, 2.55], r, half_pi, true)
                + 0.1
                + wrap_in(corner, [3.95, 2.55], r, half_pi, false)
        };
        let (want_d, continuum) = (taut(0.225), taut(AGENT_RADIUS));
        assert!((want_d - 5.0601).abs() < 1e-3 && (continuum - 4.9902).abs() < 1e-3);
        let d = goals.distance(mug, start).unwrap();
        // Fast marching adds about 3 cm here (the corner acts as a new point source).
        assert!((d - want_d).abs() < 0.05, "d {d} vs {want_d}");
        assert!(
            d >= continuum && d < continuum + 0.12,
            "d {d} vs continuum {continuum}"
        );
        // The optimal path walks into S (it reaches d = 1 m well clear of the table),
        // so l = d − d_s.
        let l = goals.shortest_path(mug, start).unwrap();
        assert!(
            (l - (want_d - 1.0)).abs() < 0.05,
            "l {l} vs {}",
            want_d - 1.0
        );

        // Beside the table, straight above the mug: the cell (2.325, 1.675) is the
        // first free row above the table edge y = 1.45 (1.625 is 0.175 m from it), so
        // d = 1.675 − 1.145 = 0.53 m, a pure reach.
        let d = goals.distance(mug, [2.31, 1.69]).unwrap();
        assert!((d - 0.53).abs() < 0.01, "{d}");
        assert_eq!(goals.shortest_path(mug, [2.31, 1.69]), Some(0.0));
        assert!(goals.in_success_region(mug, [2.31, 1.69]));

        // West of the table the reach over it is 2.255 − 1.075 = 1.18 m: d is that,
        // but walking into S means going round the table's corner, so l is far more
        // than d − d_s.
        let p = [1.07, 1.11];
        let d = goals.distance(mug, p).unwrap();
        let l = goals.shortest_path(mug, p).unwrap();
        assert!((d - 1.18).abs() < 0.01, "{d}");
        assert!(l > d - 1.0 + 0.3, "l {l} d {d}");
    }

    #[test]
    fn chair_within_reach_is_the_footprint_distance() {
        let ct = classes();
        let house = two_rooms(&ct);
        let (solids, _, goals) = build(&house, &ct);
        let chair = ct.id("chair").unwrap();
        let ci = house.object_index("chair_0").unwrap();
        let start = [6.0, 1.0];
        let g = goals.geom;
        let (i, j) = g.cell(start).unwrap();
        let e = solids
            .object(ci)
            .unwrap()
            .footprint_distance(g.center(i, j));
        assert!(e < REACH_DISTANCE);
        let d = goals.distance(chair, start).unwrap();
        assert!((d - e).abs() < 0.005, "{d} vs {e}");
        assert!(goals.instance_reachable(ci));
        let m = goals.instance_min_distance(ci).unwrap();
        assert!(m > 0.18 && m < 0.25, "{m}");
    }

    #[test]
    fn queries_outside_the_goal_set_are_none() {
        let ct = classes();
        let house = two_rooms(&ct);
        let (_, _, goals) = build(&house, &ct);
        let mug = ct.id("mug").unwrap();
        let bed = ct.id("bed").unwrap();
        let table = house.object_index("dining_table_0").unwrap();
        assert!(goals.distance(bed, [6.0, 1.0]).is_none());
        assert!(goals.shortest_path(bed, [6.0, 1.0]).is_none());
        // On the table (blocked), inside a wall, off the grid, not a number.
        for p in [[2.0, 1.0], [4.0, 1.0], [-50.0, 0.0], [f64::NAN, 1.0]] {
            assert!(goals.distance(mug, p).is_none(), "{p:?}");
        }
        assert!(!goals.instance_reachable(table));
        assert!(goals.instance_min_distance(table).is_none());
        assert!(!goals.instance_reachable(999));
        assert!(goals.instance_distance_field(999).is_none());
        let classes: Vec<_> = goals.class_goals().iter().map(|c| c.class).collect();
        assert_eq!(classes, vec![ct.id("chair").unwrap(), mug]);
    }

    #[test]
    fn instance_field_matches_class_field_for_a_single_instance() {
        let ct = classes();
        let house = two_rooms(&ct);
        let (_, _, goals) = build(&house, &ct);
        let mi = house.object_index("mug_0").unwrap();
        let field = goals.instance_distance_field(mi).unwrap();
        assert_eq!(
            field.as_slice(),
            goals.distance_field(ct.id("mug").unwrap()).unwrap()
        );
        let min = field.iter().copied().fold(f32::INFINITY, f32::min) as f64;
        assert!((min - goals.instance_min_distance(mi).unwrap()).abs() < 1e-6);
        assert!(goals.instance_reachable(mi));
    }

    /// A 3 m closet west of a 5 m room, separated by a wall with no doorway; a chair
    /// in each, the east one 0.25 m from the wall.
    const SEALED: &str = r#"
name = "sealed"
split = "other"
[[room]]
id = "closet"
type = "study"
outline = [[1.0, 0.0], [4.0, 0.0], [4.0, 3.0], [1.0, 3.0]]
[[room]]
id = "main"
type = "living_room"
outline = [[4.0, 0.0], [9.0, 0.0], [9.0, 3.0], [4.0, 3.0]]
[[wall]]
from = [1.0, 0.0]
to = [9.0, 0.0]
[[wall]]
from = [9.0, 0.0]
to = [9.0, 3.0]
[[wall]]
from = [9.0, 3.0]
to = [1.0, 3.0]
[[wall]]
from = [1.0, 3.0]
to = [1.0, 0.0]
[[wall]]
from = [4.0, 0.0]
to = [4.0, 3.0]
[[object]]
id = "east_chair"
class = "chair"
size = [0.5, 0.5, 0.9]
position = [4.55, 1.5, 0.0]
[[object]]
id = "west_chair"
class = "chair"
size = [0.5, 0.5, 0.9]
position = [2.0, 1.5, 0.0]
"#;

    #[test]
    fn walls_cut_the_reach_and_sealed_instances_are_unreachable() {
        let ct = classes();
        let house = House::parse(Path::new("sealed.toml"), SEALED, &ct).unwrap();
        let (_, _, goals) = build(&house, &ct);
        let chair = ct.id("chair").unwrap();
        let east = house.object_index("east_chair").unwrap();
        let west = house.object_index("west_chair").unwrap();
        // (3.7, 1.5) is 0.6 m from the east chair but behind the wall: no seed there.
        let g = goals.geom;
        let (i, j) = g.cell([3.7, 1.5]).unwrap();
        let k = g.index(i, j);
        assert!(goals
            .instance(east)
            .unwrap()
            .seeds
            .iter()
            .all(|&(s, _)| s != k));
        // The closet's distance comes from its own chair only: 3.7 − 2.25 = 1.45 m
        // (cell centre 3.725 → 1.475).
        let d = goals.distance(chair, [3.7, 1.5]).unwrap();
        assert!((d - 1.475).abs() < 0.01, "{d}");
        assert!(goals.instance_reachable(east));
        assert!(!goals.instance_reachable(west));
        assert!(goals.instance_min_distance(west).is_none());
        // Yet the field is defined inside the closet (agents never start there).
        assert!(goals.instance_distance_field(west).unwrap()[k].is_finite());
    }

    #[test]
    fn segment_and_nearest_point_geometry() {
        let s = Solid::new([0.0, 0.0], [2.0, 0.2], 0.0, [0.0, 2.5], SolidKind::Wall(0));
        assert!(segment_crosses(&s, [0.0, -1.0], [0.0, 1.0]));
        assert!(!segment_crosses(&s, [2.0, -1.0], [2.0, 1.0]));
        // Ending on the face is touching, not crossing.
        assert!(!segment_crosses(&s, [0.0, -1.0], [0.0, -0.1]));
        assert!(!segment_crosses(&s, [-3.0, 0.1], [3.0, 0.1]));
        let r = Solid::new(
            [1.0, 1.0],
            [2.0, 1.0],
            std::f64::consts::FRAC_PI_2,
            [0.0, 1.0],
            SolidKind::Object(0),
        );
        let n = nearest_footprint_point(&r, [3.0, 1.0]);
        assert!(
            (n[0] - 1.5).abs() < 1e-9 && (n[1] - 1.0).abs() < 1e-9,
            "{n:?}"
        );
    }

    #[test]
    fn snapping_finds_the_nearest_free_cell() {
        let ct = classes();
        let house = two_rooms(&ct);
        let (_, trav, goals) = build(&house, &ct);
        // 0.17 m from the east wall's inner face (x = 7.95): not free.
        let p = [7.78, 2.0];
        assert!(!trav.is_free(p));
        assert!(goals.snap_to_free(p, 0.05).is_none());
        // The nearest free cell centre is x = 7.725, 0.055 m west.
        let q = goals.snap_to_free(p, 0.1).unwrap();
        assert!(trav.is_free(q) && (q[0] - 7.725).abs() < 1e-9, "{q:?}");
        let (i, j) = goals.geom.cell([6.0, 1.0]).unwrap();
        assert_eq!(
            goals.snap_to_free([6.0, 1.0], 0.1),
            Some(goals.geom.center(i, j))
        );
        assert!(goals.snap_to_free([2.0, 1.0], 0.05).is_none());
        assert!(goals.snap_to_free([f64::NAN, 1.0], 1.0).is_none());
    }
}
