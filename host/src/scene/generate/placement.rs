//! Candidate positions for one piece of furniture, by its entry's `place`: against a
//! wall (possibly facing an earlier piece), free-standing, or relative to an anchor
//! piece (beside it, in front of it, around it, on it). Whether a candidate is kept
//! is [`furniture`](super::furniture)'s business.

use rand::seq::IndexedRandom;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::config::{FurnitureSpec, Place};
use super::furniture::{solid_of, Piece, Side};
use super::numbers::{draw_size, normalize_deg, rotate, round_to, uniform};
use super::rooms::PlanRoom;
use super::Gen;
use crate::scene::classes::{ClassDef, ClassId};
use crate::scene::house::Object;

/// Where a candidate goes: footprint centre and rotation (degrees), and what the
/// piece records about how it got there.
struct Placement {
    center: [f64; 2],
    rotation: f64,
    /// The wall it stands against, if any.
    side: Option<Side>,
    /// The piece it was placed relative to.
    anchor: Option<usize>,
    /// The slot around its anchor it takes (`around`).
    slots: Vec<usize>,
    /// Bottom face height: the anchor's top for `on`, else the floor.
    z: f64,
}

impl Placement {
    fn on_floor(center: [f64; 2], rotation: f64, side: Option<Side>) -> Self {
        Placement {
            center,
            rotation,
            side,
            anchor: None,
            slots: Vec::new(),
            z: 0.0,
        }
    }
}

impl Gen<'_> {
    /// A candidate position for one instance of `spec`, or `None` if this try has
    /// no possible position (no anchor, no free slot, piece too large).
    ///
    /// Draws from `rng` in a fixed order (size, jitter, gap, then the placement's
    /// own draws): the generated houses depend on it.
    pub(super) fn propose(
        &self,
        rng: &mut ChaCha8Rng,
        room: &PlanRoom,
        spec: &FurnitureSpec,
        place: Place,
        cid: ClassId,
        pieces: &[Piece],
    ) -> Option<Piece> {
        let def = self.classes.get(cid);
        let mut size = draw_size(rng, def);
        let jitter = uniform(rng, [-spec.jitter, spec.jitter]);
        let gap = uniform(rng, spec.gap.unwrap_or([0.02, 0.06]));
        let anchors: Vec<usize> = spec
            .of
            .as_ref()
            .map(|of| {
                (0..pieces.len())
                    .filter(|&i| &pieces[i].obj.class == of)
                    .filter(|&i| place != Place::On || !pieces[i].carries)
                    .collect()
            })
            .unwrap_or_default();
        let inner = self.interior(room);
        let at = match place {
            Place::Wall => against_wall(rng, spec, inner, size, jitter, pieces)?,
            Place::Free => free_standing(rng, spec, inner, size, jitter)?,
            Place::Beside | Place::Front | Place::Around | Place::On => {
                let &a = anchors.choose(rng)?;
                let at = relative_to(rng, place, def, &mut size, jitter, gap, &pieces[a])?;
                Placement {
                    anchor: Some(a),
                    ..at
                }
            }
        };
        let obj = Object {
            id: "candidate".into(),
            class: spec.class.clone(),
            size,
            position: [
                round_to(at.center[0], 0.001),
                round_to(at.center[1], 0.001),
                round_to(at.z, 0.001),
            ],
            rotation: normalize_deg(at.rotation),
            on: None,
        };
        let solid = solid_of(&obj, cid, 0);
        Some(Piece {
            obj,
            solid,
            side: at.side,
            anchor: at.anchor,
            on: place == Place::On,
            slots: at.slots,
            carries: false,
        })
    }
}

/// Back against one of the room's walls: the wall facing an earlier piece named by
/// `facing` (mostly), else a wall drawn by length; anywhere along it.
fn against_wall(
    rng: &mut ChaCha8Rng,
    spec: &FurnitureSpec,
    inner: [f64; 4],
    size: [f64; 3],
    jitter: f64,
    pieces: &[Piece],
) -> Option<Placement> {
    let facing = spec.facing.as_ref().and_then(|f| {
        let c: Vec<Side> = pieces
            .iter()
            .filter(|p| &p.obj.class == f)
            .filter_map(|p| p.side)
            .collect();
        c.choose(rng).map(|s| s.opposite())
    });
    let s = match facing {
        Some(s) if rng.random_bool(0.85) => s,
        _ => {
            let len = |s: Side| match s {
                Side::South | Side::North => inner[2] - inner[0],
                _ => inner[3] - inner[1],
            };
            let total: f64 = Side::ALL.iter().map(|&s| len(s)).sum();
            if total.is_nan() || total <= 0.0 {
                return None; // a room thinner than its walls: nothing fits
            }
            let mut x = rng.random_range(0.0..total);
            *Side::ALL
                .iter()
                .find(|&&s| {
                    x -= len(s);
                    x < 0.0
                })
                .unwrap_or(&Side::West)
        }
    };
    let rot = s.rotation() + jitter;
    // World half extents of the rotated footprint.
    let (sn, cs) = rot.to_radians().sin_cos();
    let hx = (cs.abs() * size[0] + sn.abs() * size[1]) / 2.0;
    let hy = (sn.abs() * size[0] + cs.abs() * size[1]) / 2.0;
    let c = match s {
        Side::South | Side::North => {
            let x = uniform(rng, [inner[0] + hx, inner[2] - hx]);
            let y = if s == Side::South {
                inner[1] + hy
            } else {
                inner[3] - hy
            };
            [x, y]
        }
        Side::East | Side::West => {
            let y = uniform(rng, [inner[1] + hy, inner[3] - hy]);
            let x = if s == Side::West {
                inner[0] + hx
            } else {
                inner[2] - hx
            };
            [x, y]
        }
    };
    Some(Placement::on_floor(c, rot, Some(s)))
}

/// Anywhere in the room at least `margin` from the walls, its long side mostly
/// along the room's long side.
fn free_standing(
    rng: &mut ChaCha8Rng,
    spec: &FurnitureSpec,
    inner: [f64; 4],
    size: [f64; 3],
    jitter: f64,
) -> Option<Placement> {
    let (w, d) = (inner[2] - inner[0], inner[3] - inner[1]);
    // Long side along the room's long side, mostly.
    let along_x = (w >= d) == rng.random_bool(0.85);
    let rot =
        if along_x { 0.0 } else { 90.0 } + if rng.random_bool(0.5) { 180.0 } else { 0.0 } + jitter;
    let (sn, cs) = rot.to_radians().sin_cos();
    let hx = (cs.abs() * size[0] + sn.abs() * size[1]) / 2.0 + spec.margin;
    let hy = (sn.abs() * size[0] + cs.abs() * size[1]) / 2.0 + spec.margin;
    if inner[0] + hx > inner[2] - hx || inner[1] + hy > inner[3] - hy {
        return None;
    }
    let c = [
        uniform(rng, [inner[0] + hx, inner[2] - hx]),
        uniform(rng, [inner[1] + hy, inner[3] - hy]),
    ];
    Some(Placement::on_floor(c, rot, None))
}

/// Relative to anchor piece `p`: an offset and turn in the anchor's frame, by
/// `place`. `on` may narrow `size` to fit the anchor's top. The caller records which
/// piece the anchor was.
fn relative_to(
    rng: &mut ChaCha8Rng,
    place: Place,
    def: &ClassDef,
    size: &mut [f64; 3],
    jitter: f64,
    gap: f64,
    p: &Piece,
) -> Option<Placement> {
    let (aw, ad) = (p.obj.size[0], p.obj.size[1]);
    let mut side = None;
    let mut slots = Vec::new();
    let mut z = 0.0;
    let (off, turn) = match place {
        Place::Beside => {
            side = p.side;
            let dir = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            // Back faces aligned: both against the same wall.
            (
                [dir * (aw / 2.0 + gap + size[0] / 2.0), (size[1] - ad) / 2.0],
                0.0,
            )
        }
        Place::Front => {
            let lateral = uniform(rng, [-0.1, 0.1]) * aw;
            ([lateral, ad / 2.0 + gap + size[1] / 2.0], 180.0)
        }
        Place::Around => {
            let (slot, local) = around_slot(rng, p, *size, gap)?;
            slots.push(slot);
            local
        }
        Place::On => {
            z = p.obj.position[2] + p.obj.size[2];
            let max_w = round_to(aw - 0.04, 0.01);
            if max_w < def.size_min[0] || size[1] > ad - 0.04 {
                return None;
            }
            size[0] = size[0].min(max_w);
            let slack = (aw - size[0]) / 2.0 - 0.02;
            // Towards the back, where a tv stands.
            let back = (-ad / 2.0 + size[1] / 2.0 + 0.03).min(0.0);
            ([uniform(rng, [-slack, slack]), back], 0.0)
        }
        Place::Wall | Place::Free => unreachable!("not placed relative to an anchor"),
    };
    let arot = p.obj.rotation;
    let ac = [p.obj.position[0], p.obj.position[1]];
    let w = rotate(off, arot);
    let extra = if place == Place::On || place == Place::Beside {
        0.0
    } else {
        jitter
    };
    Some(Placement {
        center: [ac[0] + w[0], ac[1] + w[1]],
        rotation: arot + turn + extra,
        side,
        anchor: None,
        slots,
        z,
    })
}

/// A free slot around table `p` and the offset and turn (anchor frame) of a chair in
/// it: slots along both long sides, 0.6 m apart, and one at each end.
fn around_slot(
    rng: &mut ChaCha8Rng,
    p: &Piece,
    size: [f64; 3],
    gap: f64,
) -> Option<(usize, ([f64; 2], f64))> {
    let (aw, ad) = (p.obj.size[0], p.obj.size[1]);
    let m = ((aw / 0.6).floor() as usize).max(1);
    let free: Vec<usize> = (0..2 * m + 2).filter(|s| !p.slots.contains(s)).collect();
    let &slot = free.choose(rng)?;
    let off = gap + size[1] / 2.0;
    let local = if slot < 2 * m {
        let x = -aw / 2.0 + aw * ((slot % m) as f64 + 0.5) / m as f64;
        if slot < m {
            ([x, ad / 2.0 + off], 180.0)
        } else {
            ([x, -ad / 2.0 - off], 0.0)
        }
    } else if slot == 2 * m {
        ([aw / 2.0 + off, 0.0], 90.0)
    } else {
        ([-aw / 2.0 - off, 0.0], 270.0)
    };
    Some((slot, local))
}
