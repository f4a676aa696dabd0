//! Stage 3, *doors*: a randomised minimum spanning tree over adjacent rooms (hallway
//! edges cheapest, so most rooms open onto it), plus open-plan openings between rooms
//! that list each other in `open_to` and between consecutive hallway rooms, plus a few
//! extra doors. Also the keep-out zones in front of each doorway that furniture must
//! leave clear.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::config::Zone;
use super::numbers::{round_to, uniform};
use super::rooms::PlanRoom;
use super::walls::PlanWall;
use super::Gen;
use crate::scene::house::RoomKind;
use crate::scene::solids::{Solid, SolidKind};

/// Doorways keep this far from the ends of their wall: the perpendicular wall's half
/// thickness plus a jamb.
const DOOR_JAMB: f64 = 0.35;
/// Jambs of the opening between two hallway rooms: the wall's half thickness plus a
/// little, since the corridor is only about one door wide.
const CORRIDOR_JAMB: f64 = 0.2;
/// The keep-out in front of a doorway reaches this far past each jamb.
const DOOR_SIDE_CLEARANCE: f64 = 0.25;
/// How far into the room a doorway's approach point is (from the wall centre line).
const DOOR_APPROACH: f64 = 0.35;

pub(super) struct PlanDoor {
    pub(super) wall: usize,
    /// Centre, metres from the wall's start; width, metres.
    pub(super) at: f64,
    pub(super) width: f64,
}

/// What furniture must respect around a room's doorways: keep-out boxes in front of
/// each, and a point just inside each that must stay connected to the room's free
/// space.
pub(super) struct DoorZones {
    pub(super) keepouts: Vec<Solid>,
    pub(super) approaches: Vec<[f64; 2]>,
}

/// A possible doorway: the wall between rooms `a` and `b`, the opening's width and
/// jambs, and its cost in the spanning tree.
struct Edge {
    wall: usize,
    a: usize,
    b: usize,
    weight: f64,
    width: f64,
    jamb: f64,
    open: bool,
}

impl Gen<'_> {
    /// Doorways: a randomised minimum spanning tree over adjacent rooms, open-plan
    /// openings, and a few extra doors.
    pub(super) fn plan_doors(
        &self,
        rng: &mut ChaCha8Rng,
        plan: &[PlanRoom],
        walls: &[PlanWall],
    ) -> Result<Vec<PlanDoor>, String> {
        let hp = &self.cfg.house;
        let edges = self.door_edges(rng, plan, walls);
        let mut chosen = self.spanning_tree(plan, &edges)?;
        for (e, edge) in edges.iter().enumerate() {
            if edge.open {
                chosen[e] = true;
            }
        }
        let mut rest: Vec<usize> = (0..edges.len()).filter(|&e| !chosen[e]).collect();
        rest.sort_by(|&x, &y| edges[x].weight.total_cmp(&edges[y].weight));
        let extra = rng.random_range(hp.extra_doors[0]..=hp.extra_doors[1]);
        for &e in rest.iter().take(extra) {
            chosen[e] = true;
        }
        Ok(place_doors(rng, &edges, &chosen, walls))
    }

    /// One candidate doorway per wall between two rooms whose wall is long enough for
    /// at least a normal door, with a random width and a random weight (hallway edges
    /// cheapest, open-plan next, other doors dearest).
    fn door_edges(&self, rng: &mut ChaCha8Rng, plan: &[PlanRoom], walls: &[PlanWall]) -> Vec<Edge> {
        let hp = &self.cfg.house;
        let mut edges = Vec::new();
        for (wi, w) in walls.iter().enumerate() {
            let [Some(a), Some(b)] = w.sides else {
                continue;
            };
            let (ka, kb) = (plan[a].kind, plan[b].kind);
            let is_hall = |k: RoomKind| self.cfg.spec(k).zone == Zone::Hall;
            let hall = is_hall(ka) || is_hall(kb);
            // Consecutive hallway rooms are one corridor: a wide opening with narrow
            // jambs across its short dividing wall, always present.
            let corridor = is_hall(ka) && is_hall(kb);
            let open = corridor || self.cfg.is_open_pair(ka, kb);
            let jamb = if corridor { CORRIDOR_JAMB } else { DOOR_JAMB };
            let width_range = if open {
                hp.open_door_width
            } else {
                hp.door_width
            };
            let mut width = round_to(uniform(rng, width_range), 0.05);
            let room = w.len() - 2.0 * jamb;
            if width > room {
                // An opening may shrink down to a normal door on a short wall.
                width = round_to(
                    (room.min(width_range[1]) / 0.05 - 1e-6).floor() * 0.05,
                    0.01,
                );
                if width < hp.door_width[0] - 1e-9 {
                    continue;
                }
            }
            let base = if hall {
                1.0
            } else if open {
                1.2
            } else {
                4.0
            };
            edges.push(Edge {
                wall: wi,
                a,
                b,
                weight: base * uniform(rng, [1.0, 1.6]),
                width,
                jamb,
                open,
            });
        }
        edges
    }

    /// Prim's minimum spanning tree from the first hallway: which edges connect every
    /// room; an error names the rooms no edge reaches.
    fn spanning_tree(&self, plan: &[PlanRoom], edges: &[Edge]) -> Result<Vec<bool>, String> {
        let start = plan
            .iter()
            .position(|r| self.cfg.spec(r.kind).zone == Zone::Hall)
            .unwrap_or(0);
        let mut reached = vec![false; plan.len()];
        reached[start] = true;
        let mut chosen = vec![false; edges.len()];
        for _ in 1..plan.len() {
            let next = (0..edges.len())
                .filter(|&e| reached[edges[e].a] != reached[edges[e].b])
                .min_by(|&x, &y| edges[x].weight.total_cmp(&edges[y].weight));
            let Some(e) = next else {
                let lost: Vec<&str> = (0..plan.len())
                    .filter(|&r| !reached[r])
                    .map(|r| plan[r].id.as_str())
                    .collect();
                return Err(format!(
                    "no wall long enough for a door to reach {}",
                    lost.join(", ")
                ));
            };
            chosen[e] = true;
            reached[edges[e].a] = true;
            reached[edges[e].b] = true;
        }
        Ok(chosen)
    }

    /// Keep-out rectangles in front of room `ri`'s doorways and a point just inside
    /// each doorway that must stay connected to the room's free space.
    pub(super) fn door_zones(
        &self,
        ri: usize,
        walls: &[PlanWall],
        doors: &[PlanDoor],
    ) -> DoorZones {
        let mut keepouts = Vec::new();
        let mut approaches = Vec::new();
        let depth = self.t / 2.0 + self.cfg.house.door_clearance;
        for d in doors {
            let w = &walls[d.wall];
            let Some(side) = w.sides.iter().position(|&s| s == Some(ri)) else {
                continue;
            };
            // Side 0 is west / south of the wall: into the room is negative.
            let sign = if side == 0 { -1.0 } else { 1.0 };
            let half = d.width / 2.0 + DOOR_SIDE_CLEARANCE;
            let c = w.point(d.at);
            let (along, normal) = if w.vertical { (1, 0) } else { (0, 1) };
            let mut b = [0.0; 4];
            b[along] = c[along] - half;
            b[along + 2] = c[along] + half;
            let far = c[normal] + sign * depth;
            b[normal] = c[normal].min(far);
            b[normal + 2] = c[normal].max(far);
            keepouts.push(rect_solid(b));
            let mut p = c;
            p[normal] += sign * DOOR_APPROACH;
            approaches.push(p);
        }
        DoorZones {
            keepouts,
            approaches,
        }
    }
}

/// Each chosen edge's doorway at a random position along its wall, clear of the jambs.
fn place_doors(
    rng: &mut ChaCha8Rng,
    edges: &[Edge],
    chosen: &[bool],
    walls: &[PlanWall],
) -> Vec<PlanDoor> {
    edges
        .iter()
        .zip(chosen)
        .filter(|(_, &c)| c)
        .map(|(e, _)| {
            let len = walls[e.wall].len();
            let lo = e.jamb + e.width / 2.0;
            let at = round_to(uniform(rng, [lo, len - lo]), 0.05).clamp(lo, len - lo);
            PlanDoor {
                wall: e.wall,
                at: round_to(at, 0.001),
                width: e.width,
            }
        })
        .collect()
}

/// An axis-aligned keep-out box `[x0, y0, x1, y1]`, as tall as anything, so that it
/// clashes with every piece whose footprint enters it.
fn rect_solid(b: [f64; 4]) -> Solid {
    Solid::new(
        [(b[0] + b[2]) / 2.0, (b[1] + b[3]) / 2.0],
        [b[2] - b[0], b[3] - b[1]],
        0.0,
        [0.0, f64::MAX],
        SolidKind::Wall(usize::MAX),
    )
}
