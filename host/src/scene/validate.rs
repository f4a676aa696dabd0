//! Geometric validation of a house: what `House::load` cannot check without geometry.
//!
//! [`validate`] collects every problem it finds (it does not stop at the first), each
//! naming the object ids or the room involved:
//!
//! * objects interpenetrate (separating-axis test on the oriented footprints, with
//!   overlapping height ranges); an object standing on its receptacle and objects that
//!   merely touch (within [`TOUCH_TOLERANCE`]) do not count;
//! * an object lies outside the house (a footprint corner in no room outline) or
//!   crosses a wall;
//! * an object with `on = ...` is not within its receptacle's top face, or stands on
//!   a class that is not a receptacle;
//! * a goal instance (big or small class) has no free cell of the largest free
//!   component within [`REACH_DISTANCE`] of its footprint with no wall in between;
//! * the free space falls apart: a free component other than the largest is larger
//!   than [`MIN_ISLAND_AREA`].
//!
//! Error messages list the first [`MAX_LISTED_ISSUES`] issues and count the rest
//! ([`describe_issues`], [`validate_file`]).
//!
//! The generator uses the same predicates ([`overlap_depth`], [`nearest_reachable`])
//! while it places things, so what it produces and what this module accepts agree.

use std::fmt;
use std::path::Path;

use super::classes::{ClassTable, Group};
use super::error::SceneError;
use super::house::{point_in_polygon, House};
use super::solids::{Solid, SolidKind, Solids};
use super::traversability::{Traversability, AGENT_HEIGHT};

/// Penetrations (footprint or height) up to this many metres count as touching.
pub const TOUCH_TOLERANCE: f64 = 1e-3;
/// A goal counts as reachable when a free cell of the main component is this close
/// (metres, floor plane) to its footprint — the success radius of ObjectNav.
pub const REACH_DISTANCE: f64 = 1.0;
/// Free components other than the largest are reported when larger than this (m²);
/// smaller pockets (behind a chair, in a corner) are unavoidable and harmless.
pub const MIN_ISLAND_AREA: f64 = 0.5;

#[derive(Debug, Clone, PartialEq)]
pub enum ValidationIssue {
    /// Two objects interpenetrate by `depth` metres in the floor plane.
    Overlap { a: String, b: String, depth: f64 },
    /// A footprint corner of `object` is in no room.
    OutsideHouse { object: String, corner: [f64; 2] },
    /// `object`'s footprint intersects wall number `wall` of the house file.
    CrossesWall {
        object: String,
        wall: usize,
        from: [f64; 2],
        to: [f64; 2],
    },
    /// `object` says it stands on `receptacle` but is not within its top face.
    OffReceptacle { object: String, receptacle: String },
    /// `object` stands on `receptacle`, whose class is not a receptacle.
    NotAReceptacle {
        object: String,
        receptacle: String,
        class: String,
    },
    /// No free cell of the main component within [`REACH_DISTANCE`] of the goal;
    /// `nearest` is the distance of the nearest one within a wider search, if any.
    Unreachable {
        object: String,
        class: String,
        nearest: Option<f64>,
    },
    /// A free component other than the largest, `area` m², centred near `at`, in
    /// `room` (the room holding its centre, if any).
    Island {
        room: Option<String>,
        area: f64,
        at: [f64; 2],
    },
    /// The agent fits nowhere in the house.
    NoFreeSpace,
}

impl ValidationIssue {
    /// The object or room ids the issue names, for filtering in tests and tools.
    pub fn ids(&self) -> Vec<&str> {
        match self {
            ValidationIssue::Overlap { a, b, .. } => vec![a, b],
            ValidationIssue::OutsideHouse { object, .. }
            | ValidationIssue::CrossesWall { object, .. }
            | ValidationIssue::Unreachable { object, .. } => vec![object],
            ValidationIssue::OffReceptacle { object, receptacle }
            | ValidationIssue::NotAReceptacle {
                object, receptacle, ..
            } => vec![object, receptacle],
            ValidationIssue::Island { room, .. } => room.iter().map(|r| r.as_str()).collect(),
            ValidationIssue::NoFreeSpace => vec![],
        }
    }
}

impl fmt::Display for ValidationIssue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ValidationIssue::Overlap { a, b, depth } => write!(
                f,
                "objects `{a}` and `{b}` overlap (by {depth:.3} m in the floor plane)"
            ),
            ValidationIssue::OutsideHouse { object, corner } => write!(
                f,
                "object `{object}` is outside the house: its footprint corner ({:.3}, {:.3}) is in no room",
                corner[0], corner[1]
            ),
            ValidationIssue::CrossesWall {
                object,
                wall,
                from,
                to,
            } => write!(
                f,
                "object `{object}` crosses wall {wall} (from {from:?} to {to:?})"
            ),
            ValidationIssue::OffReceptacle { object, receptacle } => write!(
                f,
                "object `{object}` stands on `{receptacle}` but its footprint is not within `{receptacle}`'s top face"
            ),
            ValidationIssue::NotAReceptacle {
                object,
                receptacle,
                class,
            } => write!(
                f,
                "object `{object}` stands on `{receptacle}`, but class `{class}` is not marked `receptacle = true`"
            ),
            ValidationIssue::Unreachable {
                object,
                class,
                nearest,
            } => {
                write!(
                    f,
                    "goal `{object}` ({class}) cannot be reached: no free cell within {REACH_DISTANCE:.1} m"
                )?;
                match nearest {
                    Some(d) => write!(f, " (the nearest reachable one is {d:.2} m away)"),
                    None => Ok(()),
                }
            }
            ValidationIssue::Island { room, area, at } => {
                write!(f, "free space of {area:.2} m² around ({:.2}, {:.2})", at[0], at[1])?;
                if let Some(r) = room {
                    write!(f, " in room `{r}`")?;
                }
                write!(f, " is cut off from the rest of the house")
            }
            ValidationIssue::NoFreeSpace => write!(f, "the agent fits nowhere in the house"),
        }
    }
}

/// Checks `house` (which passed `House::load`'s checks) against its compiled solids
/// and traversability grid; returns every issue found.
pub fn validate(
    house: &House,
    classes: &ClassTable,
    solids: &Solids,
    trav: &Traversability,
) -> Result<(), Vec<ValidationIssue>> {
    let mut issues = Vec::new();
    let objects: Vec<&Solid> = solids
        .solids
        .iter()
        .filter(|s| matches!(s.kind, SolidKind::Object(_)))
        .collect();
    let oid = |s: &Solid| match s.kind {
        SolidKind::Object(i) => house.objects[i].id.as_str(),
        _ => unreachable!("only object solids are collected"),
    };

    // Interpenetration, every pair once.
    for (n, a) in objects.iter().enumerate() {
        for b in &objects[n + 1..] {
            if stands_on(house, a, b) || stands_on(house, b, a) {
                continue;
            }
            let depth = overlap_depth(a, b);
            if depth > TOUCH_TOLERANCE && z_overlap(a, b) > TOUCH_TOLERANCE {
                issues.push(ValidationIssue::Overlap {
                    a: oid(a).to_string(),
                    b: oid(b).to_string(),
                    depth,
                });
            }
        }
    }

    // Bounds: one issue per object, "outside" taking precedence over "crosses a wall".
    for s in &objects {
        if let Some(corner) = s.corners().into_iter().find(|&c| !in_house(house, c)) {
            issues.push(ValidationIssue::OutsideHouse {
                object: oid(s).to_string(),
                corner,
            });
            continue;
        }
        let hit = solids.solids.iter().find(|w| {
            w.is_structure()
                && z_overlap(s, w) > TOUCH_TOLERANCE
                && overlap_depth(s, w) > TOUCH_TOLERANCE
        });
        if let Some(w) = hit {
            let (SolidKind::Wall(wi) | SolidKind::Lintel(wi)) = w.kind else {
                unreachable!("structure solids are walls or lintels")
            };
            issues.push(ValidationIssue::CrossesWall {
                object: oid(s).to_string(),
                wall: wi,
                from: house.walls[wi].from,
                to: house.walls[wi].to,
            });
        }
    }

    // Receptacles.
    for (oi, o) in house.objects.iter().enumerate() {
        let Some(rec_id) = &o.on else { continue };
        let (Some(ri), Some(s)) = (house.object_index(rec_id), solids.object(oi)) else {
            continue; // a dangling `on` is rejected by House::load
        };
        let Some(r) = solids.object(ri) else { continue };
        let rec = &house.objects[ri];
        if classes
            .id(&rec.class)
            .is_some_and(|c| !classes.get(c).receptacle)
        {
            issues.push(ValidationIssue::NotAReceptacle {
                object: o.id.clone(),
                receptacle: rec.id.clone(),
                class: rec.class.clone(),
            });
        }
        if !footprint_within(s, r, TOUCH_TOLERANCE) {
            issues.push(ValidationIssue::OffReceptacle {
                object: o.id.clone(),
                receptacle: rec.id.clone(),
            });
        }
    }

    // Free space and reachability.
    let (labels, count) = trav.components();
    if count == 0 {
        issues.push(ValidationIssue::NoFreeSpace);
    } else {
        for s in &objects {
            let SolidKind::Object(oi) = s.kind else {
                continue;
            };
            let o = &house.objects[oi];
            let is_goal = classes
                .id(&o.class)
                .is_some_and(|c| classes.group(c) != Group::Context);
            if !is_goal || nearest_reachable(trav, &labels, solids, s, REACH_DISTANCE).is_some() {
                continue;
            }
            issues.push(ValidationIssue::Unreachable {
                object: o.id.clone(),
                class: o.class.clone(),
                nearest: nearest_reachable(trav, &labels, solids, s, 4.0),
            });
        }
        issues.extend(islands(house, trav, &labels, count));
    }

    if issues.is_empty() {
        Ok(())
    } else {
        Err(issues)
    }
}

/// At most this many validation issues are spelled out in an error message; the rest
/// are counted. A house with 2,000 objects piled on one spot has two million
/// overlapping pairs, and a message listing them all runs to 150 MB.
pub const MAX_LISTED_ISSUES: usize = 10;

/// The first [`MAX_LISTED_ISSUES`] issues, `; `-separated, then "… and N more" for
/// the rest: what an error message about a house's issues says.
pub fn describe_issues(issues: &[ValidationIssue]) -> String {
    let mut text = issues
        .iter()
        .take(MAX_LISTED_ISSUES)
        .map(|i| i.to_string())
        .collect::<Vec<_>>()
        .join("; ");
    if issues.len() > MAX_LISTED_ISSUES {
        text.push_str(&format!(
            "; … and {} more ({} issues in all)",
            issues.len() - MAX_LISTED_ISSUES,
            issues.len()
        ));
    }
    text
}

/// [`validate`], as the error a loader reports: the file's name and
/// [`describe_issues`].
pub fn validate_file(
    path: &Path,
    house: &House,
    classes: &ClassTable,
    solids: &Solids,
    trav: &Traversability,
) -> Result<(), SceneError> {
    validate(house, classes, solids, trav)
        .map_err(|issues| SceneError::invalid(path, describe_issues(&issues)))
}

/// Free components other than the largest that exceed [`MIN_ISLAND_AREA`].
fn islands(
    house: &House,
    trav: &Traversability,
    labels: &[u32],
    count: usize,
) -> Vec<ValidationIssue> {
    let g = &trav.geom;
    let mut cells = vec![0usize; count];
    let mut sum = vec![[0.0f64; 2]; count];
    for (k, &l) in labels.iter().enumerate() {
        if l == u32::MAX || l == 0 {
            continue;
        }
        let (i, j) = g.cell_of_index(k);
        let c = g.center(i, j);
        cells[l as usize] += 1;
        sum[l as usize][0] += c[0];
        sum[l as usize][1] += c[1];
    }
    let cell_area = g.res * g.res;
    (1..count)
        .filter(|&l| cells[l] as f64 * cell_area > MIN_ISLAND_AREA)
        .map(|l| {
            let at = [sum[l][0] / cells[l] as f64, sum[l][1] / cells[l] as f64];
            // The centroid of an L-shaped island may fall outside every room; then
            // name the room of any of its cells.
            let room = house
                .rooms
                .iter()
                .find(|r| point_in_polygon(at, &r.outline))
                .or_else(|| {
                    let k = labels.iter().position(|&x| x == l as u32)?;
                    let (i, j) = g.cell_of_index(k);
                    house
                        .rooms
                        .iter()
                        .find(|r| point_in_polygon(g.center(i, j), &r.outline))
                })
                .map(|r| r.id.clone());
            ValidationIssue::Island {
                room,
                area: cells[l] as f64 * cell_area,
                at,
            }
        })
        .collect()
}

/// Whether object solid `a` stands on object solid `b` (`a.on == b.id`).
fn stands_on(house: &House, a: &Solid, b: &Solid) -> bool {
    match (a.kind, b.kind) {
        (SolidKind::Object(ai), SolidKind::Object(bi)) => {
            house.objects[ai].on.as_deref() == Some(house.objects[bi].id.as_str())
        }
        _ => false,
    }
}

/// Length of the overlap of the two solids' height ranges (negative when apart).
pub fn z_overlap(a: &Solid, b: &Solid) -> f64 {
    a.z1.min(b.z1) - a.z0.max(b.z0)
}

/// Separating-axis test on the two oriented footprints: the smallest overlap of their
/// projections over the four edge normals. Positive means they interpenetrate by that
/// much; zero or negative means they touch or are that far apart along some axis.
pub fn overlap_depth(a: &Solid, b: &Solid) -> f64 {
    let axes = [
        [a.cos, a.sin],
        [-a.sin, a.cos],
        [b.cos, b.sin],
        [-b.sin, b.cos],
    ];
    let radius = |s: &Solid, u: [f64; 2]| {
        s.half[0] * (s.cos * u[0] + s.sin * u[1]).abs()
            + s.half[1] * (-s.sin * u[0] + s.cos * u[1]).abs()
    };
    let d = [b.center[0] - a.center[0], b.center[1] - a.center[1]];
    axes.iter()
        .map(|&u| radius(a, u) + radius(b, u) - (d[0] * u[0] + d[1] * u[1]).abs())
        .fold(f64::INFINITY, f64::min)
}

/// Whether every corner of `inner`'s footprint lies within `outer`'s footprint,
/// allowing `tol` metres of overhang.
pub fn footprint_within(inner: &Solid, outer: &Solid, tol: f64) -> bool {
    inner.corners().iter().all(|&c| {
        let [lx, ly] = outer.to_local(c);
        lx.abs() <= outer.half[0] + tol && ly.abs() <= outer.half[1] + tol
    })
}

/// Whether `p` is inside some room outline, or within [`TOUCH_TOLERANCE`] of one's
/// boundary (so that a footprint flush with an outline is not "outside").
pub fn in_house(house: &House, p: [f64; 2]) -> bool {
    house.rooms.iter().any(|r| {
        point_in_polygon(p, &r.outline) || {
            let n = r.outline.len();
            (0..n).any(|i| {
                point_segment_distance(p, r.outline[i], r.outline[(i + 1) % n]) <= TOUCH_TOLERANCE
            })
        }
    })
}

fn point_segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((p[0] - a[0] - t * dx).powi(2) + (p[1] - a[1] - t * dy).powi(2)).sqrt()
}

/// Whether the segment `p`–`q` passes through the interior of `s`'s footprint
/// (shrunk by [`TOUCH_TOLERANCE`], so grazing a face does not count). Liang–Barsky
/// clipping in the solid's frame.
pub fn segment_hits(s: &Solid, p: [f64; 2], q: [f64; 2]) -> bool {
    s.segment_crosses(p, q, TOUCH_TOLERANCE)
}

/// Distance from `target`'s footprint to the nearest free cell of the main component
/// (label 0 of `labels`, from [`Traversability::components`]) that is within `max`
/// metres and sees the footprint without a wall in between; `None` if there is none.
///
/// "In between" is the straight segment from the cell centre to the nearest footprint
/// point; only solids that block the agent (walls, not lintels) count, so a goal is
/// not reachable through a wall from the next room.
pub fn nearest_reachable(
    trav: &Traversability,
    labels: &[u32],
    solids: &Solids,
    target: &Solid,
    max: f64,
) -> Option<f64> {
    let b = target.bounds();
    let zone = [b[0] - max, b[1] - max, b[2] + max, b[3] + max];
    let walls: Vec<&Solid> = solids
        .solids
        .iter()
        .filter(|s| s.is_structure() && s.z0 < AGENT_HEIGHT)
        .filter(|s| {
            let w = s.bounds();
            w[0] <= zone[2] && w[2] >= zone[0] && w[1] <= zone[3] && w[3] >= zone[1]
        })
        .collect();
    let g = &trav.geom;
    let (is, js) = g.cells_in(zone);
    let mut candidates: Vec<(f64, [f64; 2])> = Vec::new();
    for j in js {
        for i in is.clone() {
            if labels[g.index(i, j)] != 0 {
                continue;
            }
            let c = g.center(i, j);
            let d = target.footprint_distance(c);
            if d <= max {
                candidates.push((d, c));
            }
        }
    }
    candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
    candidates.into_iter().find_map(|(d, c)| {
        let near = nearest_point(target, c);
        walls.iter().all(|w| !segment_hits(w, c, near)).then_some(d)
    })
}

/// The point of `s`'s footprint nearest to `p` (world coordinates).
fn nearest_point(s: &Solid, p: [f64; 2]) -> [f64; 2] {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Object, SceneError};
    use std::path::{Path, PathBuf};

    fn scenes_dir() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes")
    }

    fn classes() -> ClassTable {
        ClassTable::load(&scenes_dir().join("classes.toml")).unwrap()
    }

    fn fixture() -> String {
        std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/two_rooms.toml"),
        )
        .unwrap()
    }

    fn parse(text: &str) -> Result<House, SceneError> {
        House::parse(Path::new("test.toml"), text, &classes())
    }

    fn check(house: &House) -> Result<(), Vec<ValidationIssue>> {
        let classes = classes();
        let solids = Solids::build(house, &classes);
        let trav = Traversability::build(house, &solids);
        validate(house, &classes, &solids, &trav)
    }

    fn obj(id: &str, class: &str, size: [f64; 3], position: [f64; 3], rotation: f64) -> Object {
        Object {
            id: id.into(),
            class: class.into(),
            size,
            position,
            rotation,
            on: None,
        }
    }

    fn solid(center: [f64; 2], size: [f64; 2], yaw_deg: f64) -> Solid {
        Solid::new(
            center,
            size,
            yaw_deg.to_radians(),
            [0.0, 1.0],
            SolidKind::Object(0),
        )
    }

    #[test]
    fn the_fixture_is_valid() {
        let house = parse(&fixture()).unwrap();
        check(&house).unwrap();
    }

    #[test]
    fn separating_axis_handles_rotation() {
        let a = solid([0.0, 0.0], [1.0, 1.0], 0.0);
        // Axis-aligned boxes 1.2 apart do not touch; rotated by 45° the second box
        // reaches 0.707 towards the first and overlaps it.
        assert!(overlap_depth(&a, &solid([1.2, 0.0], [1.0, 1.0], 0.0)) < 0.0);
        assert!(overlap_depth(&a, &solid([1.2, 0.0], [1.0, 1.0], 45.0)) > 0.0);
        // Corner-to-corner near miss that an axis-aligned bounds test would call a hit.
        assert!(overlap_depth(&a, &solid([1.15, 1.15], [1.0, 1.0], 45.0)) < 0.0);
        // Exactly touching is depth 0.
        assert!(overlap_depth(&a, &solid([1.0, 0.0], [1.0, 1.0], 0.0)).abs() < 1e-12);
    }

    #[test]
    fn segment_test_sees_walls() {
        let w = solid([0.0, 0.0], [0.1, 4.0], 0.0);
        assert!(segment_hits(&w, [-1.0, 0.0], [1.0, 0.5]));
        assert!(!segment_hits(&w, [-1.0, 3.0], [1.0, 3.0]));
        assert!(!segment_hits(&w, [0.2, -1.0], [0.2, 1.0]));
    }

    #[test]
    fn overlap_is_named_by_both_ids() {
        let mut house = parse(&fixture()).unwrap();
        // A chair pushed into the table.
        house.objects.push(obj(
            "chair_9",
            "chair",
            [0.5, 0.5, 0.9],
            [2.5, 1.3, 0.0],
            10.0,
        ));
        let issues = check(&house).unwrap_err();
        let overlap = issues
            .iter()
            .find(|i| matches!(i, ValidationIssue::Overlap { .. }))
            .expect("an overlap issue");
        let mut ids = overlap.ids();
        ids.sort();
        assert_eq!(ids, ["chair_9", "dining_table_0"]);
        let text = overlap.to_string();
        assert!(
            text.contains("`chair_9`") && text.contains("`dining_table_0`"),
            "{text}"
        );
    }

    #[test]
    fn standing_on_and_touching_are_not_overlaps() {
        let mut house = parse(&fixture()).unwrap();
        // A second table touching the first one edge to edge (within a millimetre).
        house.objects.push(obj(
            "dining_table_1",
            "dining_table",
            [1.0, 0.9, 0.76],
            [3.2 - 0.0005, 1.0, 0.0],
            0.0,
        ));
        check(&house).unwrap();
    }

    #[test]
    fn out_of_bounds_and_wall_crossing_are_named() {
        let mut house = parse(&fixture()).unwrap();
        house.objects.push(obj(
            "plant_7",
            "plant",
            [0.4, 0.4, 1.0],
            [9.0, 2.0, 0.0],
            0.0,
        ));
        house.objects.push(obj(
            "cabinet_3",
            "cabinet",
            [0.8, 0.5, 1.0],
            [4.0, 1.0, 0.0],
            0.0,
        ));
        let issues = check(&house).unwrap_err();
        assert!(
            issues.iter().any(|i| matches!(i,
                ValidationIssue::OutsideHouse { object, .. } if object == "plant_7")),
            "{issues:?}"
        );
        let crossing = issues
            .iter()
            .find(|i| matches!(i, ValidationIssue::CrossesWall { object, .. } if object == "cabinet_3"))
            .unwrap_or_else(|| panic!("{issues:?}"));
        assert!(crossing.to_string().contains("wall 4"), "{crossing}");
    }

    #[test]
    fn off_receptacle_is_named() {
        let mut house = parse(&fixture()).unwrap();
        // Move the mug past the table's edge (it still claims to stand on it).
        house.objects[1].position[0] = 2.72;
        let issues = check(&house).unwrap_err();
        assert!(
            issues.iter().any(|i| matches!(i,
                ValidationIssue::OffReceptacle { object, receptacle }
                    if object == "mug_0" && receptacle == "dining_table_0")),
            "{issues:?}"
        );
    }

    #[test]
    fn unreachable_goal_is_named() {
        let mut house = parse(&fixture()).unwrap();
        // Wall the chair into the living room's north-east corner with two wardrobes:
        // the gaps left around it are too narrow for the agent, and the nearest free
        // cells beyond the wardrobes are more than 1 m away.
        house.objects.retain(|o| o.id != "chair_0");
        house.objects.push(obj(
            "chair_5",
            "chair",
            [0.5, 0.5, 0.9],
            [7.6, 3.6, 0.0],
            0.0,
        ));
        house.objects.push(obj(
            "wardrobe_0",
            "wardrobe",
            [1.1, 1.6, 2.0],
            [6.75, 3.1, 0.0],
            0.0,
        ));
        house.objects.push(obj(
            "wardrobe_1",
            "wardrobe",
            [0.6, 1.0, 2.0],
            [7.6, 2.8, 0.0],
            0.0,
        ));
        let issues = check(&house).unwrap_err();
        assert_eq!(issues.len(), 1, "{issues:?}");
        let text = issues[0].to_string();
        assert!(
            text.starts_with("goal `chair_5` (chair) cannot be reached: no free cell within 1.0 m"),
            "{text}"
        );
        assert_eq!(issues[0].ids(), ["chair_5"]);
    }

    #[test]
    fn goal_behind_a_wall_is_unreachable() {
        let mut house = parse(&fixture()).unwrap();
        // A chair pressed against the kitchen side of the dividing wall and boxed in
        // on the kitchen side: free living-room cells are 0.3 m away, but behind the
        // wall, so they do not count.
        house.objects.clear();
        house.objects.push(obj(
            "chair_5",
            "chair",
            [0.5, 0.5, 0.9],
            [3.7, 0.5, 0.0],
            0.0,
        ));
        house.objects.push(obj(
            "wardrobe_0",
            "wardrobe",
            [1.4, 0.9, 2.0],
            [2.7, 0.5, 0.0],
            0.0,
        ));
        house.objects.push(obj(
            "wardrobe_1",
            "wardrobe",
            [1.95, 0.95, 2.0],
            [2.975, 1.425, 0.0],
            0.0,
        ));
        let issues = check(&house).unwrap_err();
        assert_eq!(issues.len(), 1, "{issues:?}");
        assert!(
            matches!(&issues[0], ValidationIssue::Unreachable { object, .. } if object == "chair_5"),
            "{issues:?}"
        );
    }

    #[test]
    fn disconnected_free_space_names_the_room() {
        let mut house = parse(&fixture()).unwrap();
        // Close the doorway between the two rooms.
        house.walls[4].doorways.clear();
        let issues = check(&house).unwrap_err();
        let island = issues
            .iter()
            .find(|i| matches!(i, ValidationIssue::Island { .. }))
            .unwrap_or_else(|| panic!("{issues:?}"));
        // The two rooms are equally large; whichever is cut off is named.
        let ValidationIssue::Island { room, area, .. } = island else {
            unreachable!()
        };
        assert!(matches!(room.as_deref(), Some("kitchen_0" | "living_0")));
        assert!(*area > 5.0, "{island}");
        assert!(island.to_string().contains("is cut off"), "{island}");
        // Goals in the cut-off room are unreachable and reported as such, too.
        assert!(issues.len() >= 2, "{issues:?}");
    }

    #[test]
    fn long_issue_lists_show_the_first_few_and_count_the_rest() {
        let issue = |k: usize| ValidationIssue::OutsideHouse {
            object: format!("plant_{k}"),
            corner: [9.0, 2.0],
        };
        let few: Vec<ValidationIssue> = (0..2).map(issue).collect();
        assert_eq!(
            describe_issues(&few),
            format!("{}; {}", few[0], few[1]),
            "a short list is shown whole"
        );
        let many: Vec<ValidationIssue> = (0..MAX_LISTED_ISSUES + 5).map(issue).collect();
        let text = describe_issues(&many);
        assert_eq!(
            text.matches("is outside the house").count(),
            MAX_LISTED_ISSUES
        );
        assert!(
            text.contains("`plant_9`") && !text.contains("`plant_10`"),
            "{text}"
        );
        assert!(
            text.ends_with("; … and 5 more (15 issues in all)"),
            "{text}"
        );
    }

    #[test]
    fn all_issues_are_collected() {
        let mut house = parse(&fixture()).unwrap();
        house.objects.push(obj(
            "chair_9",
            "chair",
            [0.5, 0.5, 0.9],
            [2.5, 1.3, 0.0],
            10.0,
        ));
        house.objects.push(obj(
            "plant_7",
            "plant",
            [0.4, 0.4, 1.0],
            [9.0, 2.0, 0.0],
            0.0,
        ));
        house.walls[4].doorways.clear();
        let issues = check(&house).unwrap_err();
        assert!(issues
            .iter()
            .any(|i| matches!(i, ValidationIssue::Overlap { .. })));
        assert!(issues
            .iter()
            .any(|i| matches!(i, ValidationIssue::OutsideHouse { .. })));
        assert!(issues
            .iter()
            .any(|i| matches!(i, ValidationIssue::Island { .. })));
    }
}
