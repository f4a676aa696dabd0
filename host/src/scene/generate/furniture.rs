//! Stage 4, *furniture*, room by room in the order of the room's list. Every
//! candidate (from [`placement`](super::placement)) must stay inside the room, clear
//! of doorways and of other pieces, and pass a local check on the room's own
//! traversability grid: the free space stays one piece that reaches every doorway,
//! and every piece keeps a free cell within reach.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::config::{FurnitureSpec, Place};
use super::doors::DoorZones;
use super::numbers::cm;
use super::rooms::PlanRoom;
use super::Gen;
use crate::scene::classes::ClassId;
use crate::scene::house::{House, Object, Room, Split, Wall};
use crate::scene::solids::{Solid, SolidKind, Solids};
use crate::scene::traversability::Traversability;
use crate::scene::validate::{
    nearest_reachable, overlap_depth, z_overlap, MIN_ISLAND_AREA, REACH_DISTANCE, TOUCH_TOLERANCE,
};

/// Times a room is furnished afresh before the attempt is given up.
pub(super) const ROOM_TRIES: usize = 6;
/// Candidate placements tried per furniture instance.
const TRIES: usize = 40;
/// Least gap between two pieces of furniture (and between small objects on a top).
pub(super) const MIN_GAP: f64 = 0.01;
/// Furniture keeps this far from the wall faces.
const WALL_GAP: f64 = 0.01;

/// Wall a piece stands against; its front faces into the room.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Side {
    South,
    East,
    North,
    West,
}

impl Side {
    pub(super) const ALL: [Side; 4] = [Side::South, Side::East, Side::North, Side::West];

    /// The rotation that turns an object's local +y (its front) into the room.
    pub(super) fn rotation(self) -> f64 {
        match self {
            Side::South => 0.0,
            Side::East => 90.0,
            Side::North => 180.0,
            Side::West => 270.0,
        }
    }

    pub(super) fn opposite(self) -> Side {
        match self {
            Side::South => Side::North,
            Side::East => Side::West,
            Side::North => Side::South,
            Side::West => Side::East,
        }
    }
}

/// A piece of furniture placed (or proposed) in a room.
pub(super) struct Piece {
    pub(super) obj: Object,
    pub(super) solid: Solid,
    pub(super) side: Option<Side>,
    /// Piece index (within the room) this one is placed relative to.
    pub(super) anchor: Option<usize>,
    /// It stands on its anchor (`on = ...` in the file).
    pub(super) on: bool,
    /// Slots around a table already taken by chairs.
    pub(super) slots: Vec<usize>,
    /// Something stands on it already (one tv per stand).
    pub(super) carries: bool,
}

impl Gen<'_> {
    /// The room's usable rectangle: inside the wall faces, with a little gap.
    pub(super) fn interior(&self, room: &PlanRoom) -> [f64; 4] {
        let m = self.t / 2.0 + WALL_GAP;
        let [x0, y0, x1, y1] = room.rect.map(cm);
        [x0 + m, y0 + m, x1 - m, y1 - m]
    }

    /// The room's pieces, entry by entry of its furniture list; an error when a
    /// required entry could not be placed as often as its minimum count.
    pub(super) fn furnish(
        &self,
        rng: &mut ChaCha8Rng,
        room: &PlanRoom,
        zones: &DoorZones,
    ) -> Result<Vec<Piece>, String> {
        let mut pieces: Vec<Piece> = Vec::new();
        for spec in &self.cfg.spec(room.kind).furniture {
            if rng.random::<f64>() >= spec.prob {
                continue;
            }
            let cid = self.classes.id(&spec.class).expect("checked at load");
            if let Some(of) = &spec.of {
                if !pieces.iter().any(|p| &p.obj.class == of) {
                    continue; // no anchor in this room: the entry does not apply
                }
            }
            let n = rng.random_range(spec.count[0]..=spec.count[1]);
            let mut placed = 0;
            for _ in 0..n {
                if self.place_piece(rng, room, spec, cid, &mut pieces, zones) {
                    placed += 1;
                }
            }
            if spec.required() && placed < spec.count[0] {
                return Err(format!(
                    "{}: could not place `{}` ({placed} of at least {})",
                    room.id, spec.class, spec.count[0]
                ));
            }
        }
        self.add_clutter(rng, room, zones, &mut pieces);
        Ok(pieces)
    }

    /// `house.clutter` pieces after the room's list, each of a class drawn from the
    /// room type's `clutter` list and placed against a wall; a piece that does not
    /// fit is left out (clutter fills what room is left). Draws nothing when the
    /// setting is [0, 0] or the list is empty, so houses of settings without clutter
    /// come out as before it existed.
    fn add_clutter(
        &self,
        rng: &mut ChaCha8Rng,
        room: &PlanRoom,
        zones: &DoorZones,
        pieces: &mut Vec<Piece>,
    ) {
        let [lo, hi] = self.cfg.house.clutter;
        let list = &self.cfg.spec(room.kind).clutter;
        if hi == 0 || list.is_empty() {
            return;
        }
        let n = rng.random_range(lo..=hi);
        for _ in 0..n {
            let class = &list[rng.random_range(0..list.len())];
            let cid = self.classes.id(class).expect("checked at load");
            let spec = FurnitureSpec {
                class: class.clone(),
                count: [1, 1],
                prob: 1.0,
                place: Place::Wall,
                of: None,
                facing: None,
                gap: None,
                margin: 0.0,
                jitter: 0.0,
            };
            self.place_piece(rng, room, &spec, cid, pieces, zones);
        }
    }

    /// Up to [`TRIES`] candidates for one instance of `spec`; the first that fits is
    /// added to `pieces` (and marks its anchor as carrying it or its slot as taken).
    fn place_piece(
        &self,
        rng: &mut ChaCha8Rng,
        room: &PlanRoom,
        spec: &FurnitureSpec,
        cid: ClassId,
        pieces: &mut Vec<Piece>,
        zones: &DoorZones,
    ) -> bool {
        for attempt in 0..TRIES {
            // `beside` falls back to any wall for the second half of the tries.
            let place = if spec.place == Place::Beside && attempt >= TRIES / 2 {
                Place::Wall
            } else {
                spec.place
            };
            let Some(piece) = self.propose(rng, room, spec, place, cid, pieces) else {
                continue;
            };
            if self.fits(room, &piece, pieces, &zones.keepouts)
                && self.room_ok(room, pieces, &piece, &zones.approaches)
            {
                if let Some(a) = piece.anchor {
                    match spec.place {
                        Place::On => pieces[a].carries = true,
                        Place::Around => pieces[a].slots.extend(piece.slots.first()),
                        _ => {}
                    }
                }
                pieces.push(piece);
                return true;
            }
        }
        false
    }

    /// Cheap geometric checks: inside the room, clear of doorways and other pieces.
    fn fits(&self, room: &PlanRoom, cand: &Piece, pieces: &[Piece], keepouts: &[Solid]) -> bool {
        let inner = self.interior(room);
        let b = cand.solid.bounds();
        let eps = 1e-6;
        if b[0] < inner[0] - eps
            || b[1] < inner[1] - eps
            || b[2] > inner[2] + eps
            || b[3] > inner[3] + eps
        {
            return false;
        }
        if !cand.on && keepouts.iter().any(|k| overlap_depth(&cand.solid, k) > 0.0) {
            return false;
        }
        pieces.iter().enumerate().all(|(i, p)| {
            (cand.on && Some(i) == cand.anchor)
                || z_overlap(&cand.solid, &p.solid) <= TOUCH_TOLERANCE
                || overlap_depth(&cand.solid, &p.solid) <= -MIN_GAP
        })
    }

    /// The room on its own, as a house with the pieces placed so far plus `cand`:
    /// its free space must be one piece (no cut-off part over [`MIN_ISLAND_AREA`])
    /// that holds every doorway's approach point and reaches every piece.
    fn room_ok(
        &self,
        room: &PlanRoom,
        pieces: &[Piece],
        cand: &Piece,
        approaches: &[[f64; 2]],
    ) -> bool {
        let mini = self.room_alone(room, pieces, cand);
        let solids = Solids::build(&mini, self.classes);
        let trav = Traversability::build(&mini, &solids);
        let (labels, count) = trav.components();
        if count == 0 {
            return false;
        }
        let g = &trav.geom;
        let main = |p: [f64; 2]| g.cell(p).is_some_and(|(i, j)| labels[g.index(i, j)] == 0);
        if !approaches.iter().all(|&p| main(p)) {
            return false;
        }
        let mut sizes = vec![0usize; count];
        for &l in labels.iter().filter(|&&l| l != u32::MAX) {
            sizes[l as usize] += 1;
        }
        if sizes[1..]
            .iter()
            .any(|&s| s as f64 * g.res * g.res > MIN_ISLAND_AREA)
        {
            return false;
        }
        solids
            .solids
            .iter()
            .filter(|s| !s.is_structure())
            .all(|s| nearest_reachable(&trav, &labels, &solids, s, REACH_DISTANCE).is_some())
    }

    /// A one-room house: the room's outline walled all round (no doorways; their
    /// approach points stand in for them), the pieces so far and `cand`, without
    /// `on` links (ids are not final yet).
    fn room_alone(&self, room: &PlanRoom, pieces: &[Piece], cand: &Piece) -> House {
        let outline = room.outline();
        let walls = (0..4)
            .map(|i| Wall {
                from: outline[i],
                to: outline[(i + 1) % 4],
                doorways: Vec::new(),
            })
            .collect();
        let objects = pieces
            .iter()
            .map(|p| &p.obj)
            .chain(std::iter::once(&cand.obj))
            .map(|o| Object {
                on: None,
                ..o.clone()
            })
            .collect();
        House {
            name: room.id.clone(),
            split: Split::Other,
            seed: None,
            settings: None,
            wall_height: self.cfg.house.wall_height,
            wall_thickness: self.t,
            rooms: vec![Room {
                id: room.id.clone(),
                kind: room.kind,
                outline,
            }],
            walls,
            objects,
        }
    }
}

/// The solid of object `o` (object number `index` of its house) of class `class`.
pub(super) fn solid_of(o: &Object, class: ClassId, index: usize) -> Solid {
    let mut s = Solid::new(
        [o.position[0], o.position[1]],
        [o.size[0], o.size[1]],
        o.rotation.to_radians(),
        [o.position[2], o.position[2] + o.size[2]],
        SolidKind::Object(index),
    );
    s.class = Some(class);
    s
}
