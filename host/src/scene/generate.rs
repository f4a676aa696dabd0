//! The procedural house generator.
//!
//! [`generate_house`] turns a seed into a [`House`]: deterministic (ChaCha8), and always
//! valid — every attempt is checked with [`validate`](super::validate::validate) and a
//! failed attempt is retried with a seed derived from the first, a bounded number of
//! times. The data it works from is `scenes/rooms.toml` ([`RoomsConfig`]), the class
//! list (sizes) and the affinity table (which receptacles small objects stand on).
//!
//! An attempt:
//! 1. *Plan.* Pick the room types (8–12 rooms with the checked-in data), draw a target area for each, and lay
//!    them out in three bands — public rooms, a full-width hallway, private rooms —
//!    each band a row of columns of one room or two stacked small rooms. The layout is
//!    on a 5 cm lattice in integer centimetres, so shared edges compare exactly.
//! 2. *Walls.* Every room edge becomes wall, each stretch between the same two rooms
//!    (or a room and the outside) exactly once.
//! 3. *Doors.* A randomised minimum spanning tree over adjacent rooms (hallway edges
//!    cheapest, so most rooms open onto it), plus open-plan openings between rooms that
//!    list each other in `open_to` and between consecutive hallway rooms, plus a few
//!    extra doors.
//! 4. *Furniture*, room by room, in the order of the room's list. Every candidate must
//!    stay inside the room, clear of doorways and of other pieces, and pass a local
//!    check on the room's own traversability grid: the free space stays one piece that
//!    reaches every doorway, and every piece keeps a free cell within reach. A room
//!    whose required pieces do not all fit is furnished again from scratch a few
//!    times before the attempt is abandoned.
//! 5. *Small objects*, several per small class, each on a receptacle drawn by affinity
//!    weight, on its top face, not overlapping what else is there and within reach.
//! 6. *Validation* of the whole house as it will be written (after a TOML round trip).

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::{Path, PathBuf};

use rand::seq::{IndexedRandom, SliceRandom};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;

use super::affinity::AffinityTable;
use super::classes::{ClassDef, ClassId, ClassTable, Group};
use super::error::{read, SceneError};
use super::house::{Doorway, House, Object, Room, RoomKind, Split, Wall};
use super::solids::{Solid, SolidKind, Solids};
use super::validate::{
    footprint_within, nearest_reachable, overlap_depth, validate, z_overlap, MIN_ISLAND_AREA,
    REACH_DISTANCE, TOUCH_TOLERANCE,
};
use crate::truth::Traversability;

/// Attempts per house before [`GenerateError::Exhausted`].
pub const MAX_ATTEMPTS: usize = 40;
/// Times a room is furnished afresh before the attempt is given up.
const ROOM_TRIES: usize = 6;
/// Candidate placements tried per furniture instance.
const TRIES: usize = 40;
/// Candidate placements tried per small object.
const SMALL_TRIES: usize = 80;
/// Least gap between two pieces of furniture (and between small objects on a top).
const MIN_GAP: f64 = 0.01;
/// Furniture keeps this far from the wall faces.
const WALL_GAP: f64 = 0.01;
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
/// Hard limits on a band's depth, whatever the areas say.
const BAND_DEPTH_LIMITS: [f64; 2] = [2.8, 6.6];

const ALL_KINDS: [RoomKind; 7] = [
    RoomKind::Kitchen,
    RoomKind::DiningRoom,
    RoomKind::LivingRoom,
    RoomKind::Bedroom,
    RoomKind::Bathroom,
    RoomKind::Study,
    RoomKind::Hallway,
];

// ---------------------------------------------------------------------------------
// Configuration: scenes/rooms.toml
// ---------------------------------------------------------------------------------

/// Which band of the layout a room type goes in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Zone {
    Public,
    Private,
    Hall,
}

/// Placement hint of a furniture entry (see `scenes/rooms.toml`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Place {
    Wall,
    Free,
    Beside,
    Around,
    Front,
    On,
}

impl Place {
    fn needs_anchor(self) -> bool {
        matches!(
            self,
            Place::Beside | Place::Around | Place::Front | Place::On
        )
    }
}

fn one_one() -> [usize; 2] {
    [1, 1]
}
fn one() -> f64 {
    1.0
}
fn default_wall_height() -> f64 {
    2.5
}
fn default_wall_thickness() -> f64 {
    0.1
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FurnitureSpec {
    pub class: String,
    #[serde(default = "one_one")]
    pub count: [usize; 2],
    #[serde(default = "one")]
    pub prob: f64,
    pub place: Place,
    #[serde(default)]
    pub of: Option<String>,
    #[serde(default)]
    pub facing: Option<String>,
    #[serde(default)]
    pub gap: Option<[f64; 2]>,
    #[serde(default)]
    pub margin: f64,
    #[serde(default)]
    pub jitter: f64,
}

impl FurnitureSpec {
    /// Entries that must be placed (when their anchor, if any, is present).
    fn required(&self) -> bool {
        self.prob >= 1.0 && self.count[0] >= 1
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoomSpec {
    pub zone: Zone,
    pub count: [usize; 2],
    /// Target floor area; unused for hallways, whose size follows from the house.
    #[serde(default)]
    pub area: Option<[f64; 2]>,
    pub min_side: f64,
    #[serde(default)]
    pub stackable: bool,
    #[serde(default)]
    pub open_to: Vec<RoomKind>,
    #[serde(default)]
    pub furniture: Vec<FurnitureSpec>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HouseParams {
    pub rooms: [usize; 2],
    pub area: [f64; 2],
    pub band_depth: [f64; 2],
    pub hallway_width: [f64; 2],
    pub door_width: [f64; 2],
    pub open_door_width: [f64; 2],
    pub extra_doors: [usize; 2],
    pub door_clearance: f64,
    pub small_per_class: [usize; 2],
    pub stack_prob: f64,
    #[serde(default = "default_wall_height")]
    pub wall_height: f64,
    #[serde(default = "default_wall_thickness")]
    pub wall_thickness: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RoomsFile {
    house: HouseParams,
    room: BTreeMap<String, RoomSpec>,
}

/// `scenes/rooms.toml`, checked against the class list.
#[derive(Debug, Clone)]
pub struct RoomsConfig {
    pub house: HouseParams,
    /// Room types absent from the file get no rooms.
    pub rooms: BTreeMap<RoomKind, RoomSpec>,
}

impl RoomsConfig {
    pub fn load(path: &Path, classes: &ClassTable) -> Result<Self, SceneError> {
        let text = read(path)?;
        Self::parse(path, &text, classes)
    }

    pub fn parse(path: &Path, text: &str, classes: &ClassTable) -> Result<Self, SceneError> {
        let file: RoomsFile =
            toml::from_str(text).map_err(|e| SceneError::from_toml(path, text, e))?;
        let bad = |what: String| SceneError::invalid(PathBuf::from(path), what);
        let mut rooms = BTreeMap::new();
        for (name, spec) in file.room {
            let Some(kind) = ALL_KINDS.into_iter().find(|k| k.name() == name) else {
                let known: Vec<&str> = ALL_KINDS.iter().map(|k| k.name()).collect();
                return Err(bad(format!(
                    "`[room.{name}]`: unknown room type; known types: {}",
                    known.join(", ")
                )));
            };
            rooms.insert(kind, spec);
        }
        let cfg = RoomsConfig {
            house: file.house,
            rooms,
        };
        cfg.check(classes).map_err(bad)?;
        Ok(cfg)
    }

    fn check(&self, classes: &ClassTable) -> Result<(), String> {
        let h = &self.house;
        let range = |field: &str, r: [f64; 2]| -> Result<(), String> {
            if !(r[0].is_finite() && r[1].is_finite() && 0.0 < r[0] && r[0] <= r[1]) {
                return Err(format!(
                    "`house.{field}` must be [min, max] with 0 < min <= max, got {r:?}"
                ));
            }
            Ok(())
        };
        range("area", h.area)?;
        range("band_depth", h.band_depth)?;
        range("hallway_width", h.hallway_width)?;
        range("door_width", h.door_width)?;
        range("open_door_width", h.open_door_width)?;
        for (field, r) in [
            ("rooms", h.rooms),
            ("extra_doors", h.extra_doors),
            ("small_per_class", h.small_per_class),
        ] {
            if r[0] > r[1] {
                return Err(format!(
                    "`house.{field}` must be [min, max] with min <= max, got {r:?}"
                ));
            }
        }
        if h.rooms[0] == 0 {
            return Err("`house.rooms` must ask for at least one room".into());
        }
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !(h.door_clearance.is_finite() && h.door_clearance >= 0.0) {
            return Err(format!(
                "`house.door_clearance` must be >= 0, got {}",
                h.door_clearance
            ));
        }
        if !(0.0..=1.0).contains(&h.stack_prob) {
            return Err(format!(
                "`house.stack_prob` must be in [0, 1], got {}",
                h.stack_prob
            ));
        }
        if !positive(h.wall_height) || !positive(h.wall_thickness) {
            return Err(format!(
                "`house.wall_height` and `house.wall_thickness` must be positive, got {} and {}",
                h.wall_height, h.wall_thickness
            ));
        }
        let (mut lo, mut hi, mut halls) = (0, 0, 0);
        for (kind, spec) in &self.rooms {
            let room = kind.name();
            if spec.count[0] > spec.count[1] {
                return Err(format!(
                    "`room.{room}.count` must be [min, max] with min <= max, got {:?}",
                    spec.count
                ));
            }
            lo += spec.count[0];
            hi += spec.count[1];
            if spec.zone == Zone::Hall {
                halls += spec.count[0];
            } else {
                match spec.area {
                    Some(a)
                        if a[0].is_finite() && a[1].is_finite() && 0.0 < a[0] && a[0] <= a[1] => {}
                    Some(a) => {
                        return Err(format!(
                            "`room.{room}.area` must be [min, max] with 0 < min <= max, got {a:?}"
                        ))
                    }
                    None => {
                        return Err(format!(
                            "`room.{room}` needs `area = [min, max]` (only hallways may omit it)"
                        ))
                    }
                }
            }
            if !positive(spec.min_side) {
                return Err(format!(
                    "`room.{room}.min_side` must be positive, got {}",
                    spec.min_side
                ));
            }
            if classes.id(room).is_some() {
                return Err(format!(
                    "room type `{room}` is also a class name; room and object ids would clash"
                ));
            }
            for (n, f) in spec.furniture.iter().enumerate() {
                let at = format!("`room.{room}.furniture` entry {n} (`{}`)", f.class);
                let Some(cid) = classes.id(&f.class) else {
                    return Err(format!(
                        "{at}: unknown class; known classes: {}",
                        classes.known_names()
                    ));
                };
                if classes.group(cid) == Group::Small {
                    return Err(format!(
                        "{at}: small goal classes are placed on receptacles by the affinity table, not listed as furniture"
                    ));
                }
                if f.count[0] > f.count[1] {
                    return Err(format!(
                        "{at}: `count` must be [min, max] with min <= max, got {:?}",
                        f.count
                    ));
                }
                if !(0.0..=1.0).contains(&f.prob) {
                    return Err(format!("{at}: `prob` must be in [0, 1], got {}", f.prob));
                }
                if !(f.margin.is_finite() && f.margin >= 0.0) {
                    return Err(format!("{at}: `margin` must be >= 0, got {}", f.margin));
                }
                if !(f.jitter.is_finite() && (0.0..=180.0).contains(&f.jitter)) {
                    return Err(format!(
                        "{at}: `jitter` must be in [0, 180] degrees, got {}",
                        f.jitter
                    ));
                }
                if let Some(g) = f.gap {
                    if !(g[0].is_finite() && g[1].is_finite() && 0.0 <= g[0] && g[0] <= g[1]) {
                        return Err(format!(
                            "{at}: `gap` must be [min, max] with 0 <= min <= max, got {g:?}"
                        ));
                    }
                }
                let earlier = |name: &str| spec.furniture[..n].iter().any(|e| e.class == name);
                match (&f.of, f.place.needs_anchor()) {
                    (None, true) => {
                        return Err(format!(
                            "{at}: place = \"{:?}\" needs `of = \"<class>\"`",
                            f.place
                        )
                        .to_lowercase())
                    }
                    (Some(_), false) => {
                        return Err(format!(
                            "{at}: `of` only applies to place = beside / around / front / on"
                        ))
                    }
                    (Some(of), true) if !earlier(of) => {
                        return Err(format!(
                            "{at}: `of = \"{of}\"` must name a class listed earlier in the room"
                        ))
                    }
                    (Some(of), true)
                        if f.place == Place::On
                            && !classes.id(of).is_some_and(|c| classes.get(c).receptacle) =>
                    {
                        return Err(format!(
                            "{at}: `of = \"{of}\"` must be a receptacle class to stand on"
                        ));
                    }
                    _ => {}
                }
                if let Some(facing) = &f.facing {
                    if f.place != Place::Wall || !earlier(facing) {
                        return Err(format!(
                            "{at}: `facing = \"{facing}\"` needs place = \"wall\" and a class listed earlier in the room"
                        ));
                    }
                }
            }
        }
        if halls == 0 {
            return Err(
                "the house needs a room type with zone = \"hall\" and count[0] >= 1".into(),
            );
        }
        if lo > h.rooms[1] || hi < h.rooms[0] {
            return Err(format!(
                "room counts add up to between {lo} and {hi} rooms, which cannot meet `house.rooms` = {:?}",
                h.rooms
            ));
        }
        Ok(())
    }

    fn spec(&self, kind: RoomKind) -> &RoomSpec {
        &self.rooms[&kind]
    }

    fn is_open_pair(&self, a: RoomKind, b: RoomKind) -> bool {
        let lists =
            |x: RoomKind, y: RoomKind| self.rooms.get(&x).is_some_and(|s| s.open_to.contains(&y));
        lists(a, b) || lists(b, a)
    }
}

// ---------------------------------------------------------------------------------
// Errors and entry points
// ---------------------------------------------------------------------------------

#[derive(Debug, thiserror::Error)]
pub enum GenerateError {
    #[error("house `{name}`: seed {seed} does not fit a TOML integer (at most 2^63 - 1)")]
    SeedTooLarge { name: String, seed: u64 },
    #[error("the generator data cannot produce a house: {0}")]
    Config(String),
    #[error("house `{name}` (seed {seed}): no valid house in {attempts} attempts; the last failed with: {last}")]
    Exhausted {
        name: String,
        seed: u64,
        attempts: usize,
        last: String,
    },
}

/// SplitMix64: a good 64-bit mix, used to derive per-attempt and per-house seeds.
fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of house `index` of a batch generated from `seed`; 63 bits so that it
/// can be recorded in the house file.
pub fn house_seed(seed: u64, index: usize) -> u64 {
    splitmix64(seed ^ splitmix64(index as u64 + 1)) & (i64::MAX as u64)
}

/// `count` houses named `{name_prefix}_{i:02}`, house i generated from
/// [`house_seed`]`(seed, i)` (recorded in the file, so each can be regenerated alone).
pub fn generate_houses(
    seed: u64,
    count: usize,
    split: Split,
    name_prefix: &str,
    classes: &ClassTable,
    affinity: &AffinityTable,
    rooms: &RoomsConfig,
) -> Result<Vec<House>, GenerateError> {
    (0..count)
        .map(|i| {
            generate_house(
                &format!("{name_prefix}_{i:02}"),
                split,
                house_seed(seed, i),
                classes,
                affinity,
                rooms,
            )
        })
        .collect()
}

/// The text of a house file as checked in: a comment saying where it came from, then
/// the TOML. Regenerating from the recorded seed gives the same text byte for byte.
pub fn house_file_text(house: &House) -> String {
    let origin = match house.seed {
        Some(seed) => format!(
            "# Generated by navlab's house generator (scene::generate) from seed {seed}, with\n\
             # scenes/rooms.toml, classes.toml and affinity.toml; regenerate, do not edit.\n"
        ),
        None => String::new(),
    };
    format!("{origin}{}", house.to_toml())
}

/// One house from `seed` (at most `i64::MAX`, since the file records it). The same
/// arguments always give the same house.
pub fn generate_house(
    name: &str,
    split: Split,
    seed: u64,
    classes: &ClassTable,
    affinity: &AffinityTable,
    rooms: &RoomsConfig,
) -> Result<House, GenerateError> {
    if seed > i64::MAX as u64 {
        return Err(GenerateError::SeedTooLarge {
            name: name.into(),
            seed,
        });
    }
    feasible(classes, affinity, rooms).map_err(GenerateError::Config)?;
    let gen = Gen {
        classes,
        affinity,
        cfg: rooms,
        t: rooms.house.wall_thickness,
    };
    let mut last = String::new();
    for attempt in 0..MAX_ATTEMPTS {
        let mut rng = ChaCha8Rng::seed_from_u64(splitmix64(seed ^ splitmix64(attempt as u64)));
        match gen.attempt(&mut rng, name, split, seed) {
            Ok(house) => return Ok(house),
            Err(why) => last = why,
        }
    }
    Err(GenerateError::Exhausted {
        name: name.into(),
        seed,
        attempts: MAX_ATTEMPTS,
        last,
    })
}

/// Problems no retry can fix: a small class none of whose receptacles is ever placed.
fn feasible(
    classes: &ClassTable,
    affinity: &AffinityTable,
    rooms: &RoomsConfig,
) -> Result<(), String> {
    let furniture: BTreeSet<&str> = rooms
        .rooms
        .values()
        .filter(|s| s.count[1] > 0)
        .flat_map(|s| s.furniture.iter().map(|f| f.class.as_str()))
        .collect();
    for small in classes.in_group(Group::Small) {
        if !affinity
            .receptacles(small)
            .iter()
            .any(|&(r, _)| furniture.contains(classes.name(r)))
        {
            return Err(format!(
                "small class `{}`: none of its receptacles in the affinity table is furniture of any room",
                classes.name(small)
            ));
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------
// Small helpers
// ---------------------------------------------------------------------------------

fn uniform(rng: &mut ChaCha8Rng, r: [f64; 2]) -> f64 {
    if r[1] > r[0] {
        rng.random_range(r[0]..r[1])
    } else {
        r[0]
    }
}

fn round_to(v: f64, step: f64) -> f64 {
    let r = (v / step).round() * step;
    // Strip the noise of the multiplication so files hold 1.23, not 1.2300000000000002.
    (r * 1e6).round() / 1e6
}

/// Metres to centimetres on the 5 cm layout lattice.
fn lattice(m: f64) -> i64 {
    (m * 20.0).round() as i64 * 5
}

fn cm(v: i64) -> f64 {
    v as f64 / 100.0
}

fn normalize_deg(d: f64) -> f64 {
    let r = round_to(d.rem_euclid(360.0), 0.1);
    if r >= 360.0 {
        0.0
    } else {
        r
    }
}

fn solid_of(o: &Object, class: ClassId, index: usize) -> Solid {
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

fn rect_solid(b: [f64; 4]) -> Solid {
    Solid::new(
        [(b[0] + b[2]) / 2.0, (b[1] + b[3]) / 2.0],
        [b[2] - b[0], b[3] - b[1]],
        0.0,
        [0.0, f64::MAX],
        SolidKind::Wall(usize::MAX),
    )
}

/// A size within the class's range, on a centimetre step.
fn draw_size(rng: &mut ChaCha8Rng, def: &ClassDef) -> [f64; 3] {
    std::array::from_fn(|k| {
        let (lo, hi) = (def.size_min[k], def.size_max[k]);
        round_to(uniform(rng, [lo, hi]), 0.01).clamp(lo, hi)
    })
}

/// Rotates local offset `l` by `deg` degrees.
fn rotate(l: [f64; 2], deg: f64) -> [f64; 2] {
    let (s, c) = deg.to_radians().sin_cos();
    [c * l[0] - s * l[1], s * l[0] + c * l[1]]
}

// ---------------------------------------------------------------------------------
// Layout
// ---------------------------------------------------------------------------------

struct PlanRoom {
    id: String,
    kind: RoomKind,
    /// [x0, y0, x1, y1] in centimetres.
    rect: [i64; 4],
}

impl PlanRoom {
    fn outline(&self) -> Vec<[f64; 2]> {
        let [x0, y0, x1, y1] = self.rect.map(cm);
        vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
    }
}

/// A straight wall on a lattice line between two regions (rooms or the outside).
struct PlanWall {
    vertical: bool,
    /// x of a vertical wall, y of a horizontal one (cm).
    line: i64,
    start: i64,
    end: i64,
    /// The room west / south of the wall and the room east / north of it.
    sides: [Option<usize>; 2],
}

impl PlanWall {
    fn len(&self) -> f64 {
        cm(self.end - self.start)
    }
    /// The world point of lattice coordinate `a` (cm) along the wall; exact, unlike
    /// `point(len)`, which would write 6.3999999999999995 for 6.4.
    fn lattice_point(&self, a: i64) -> [f64; 2] {
        if self.vertical {
            [cm(self.line), cm(a)]
        } else {
            [cm(a), cm(self.line)]
        }
    }
    /// World point `s` metres along the wall from its start.
    fn point(&self, s: f64) -> [f64; 2] {
        let (l, a) = (cm(self.line), cm(self.start) + s);
        if self.vertical {
            [l, a]
        } else {
            [a, l]
        }
    }
}

struct PlanDoor {
    wall: usize,
    /// Centre, metres from the wall's start; width, metres.
    at: f64,
    width: f64,
}

/// A room to be laid out, with its target area.
#[derive(Clone, Copy)]
struct Want {
    kind: RoomKind,
    area: f64,
}

struct Gen<'a> {
    classes: &'a ClassTable,
    affinity: &'a AffinityTable,
    cfg: &'a RoomsConfig,
    t: f64,
}

impl Gen<'_> {
    fn attempt(
        &self,
        rng: &mut ChaCha8Rng,
        name: &str,
        split: Split,
        seed: u64,
    ) -> Result<House, String> {
        let plan = self.plan_rooms(rng)?;
        let walls = plan_walls(&plan);
        let doors = self.plan_doors(rng, &plan, &walls)?;
        let mut house = House {
            name: name.into(),
            split,
            seed: Some(seed),
            wall_height: self.cfg.house.wall_height,
            wall_thickness: self.t,
            rooms: plan
                .iter()
                .map(|r| Room {
                    id: r.id.clone(),
                    kind: r.kind,
                    outline: r.outline(),
                })
                .collect(),
            walls: walls
                .iter()
                .enumerate()
                .map(|(wi, w)| Wall {
                    from: w.lattice_point(w.start),
                    to: w.lattice_point(w.end),
                    doorways: doors
                        .iter()
                        .filter(|d| d.wall == wi)
                        .map(|d| Doorway {
                            at: d.at,
                            width: d.width,
                            height: 2.0,
                        })
                        .collect(),
                })
                .collect(),
            objects: Vec::new(),
        };
        let mut counters: HashMap<String, usize> = HashMap::new();
        for (ri, room) in plan.iter().enumerate() {
            let (keepouts, approaches) = self.door_zones(ri, &walls, &doors);
            // Furnishing one room again is far cheaper than a new house, and most
            // failures (a desk where its chair cannot follow) are local.
            let mut pieces = self.furnish(rng, room, &keepouts, &approaches);
            for _ in 1..ROOM_TRIES {
                if pieces.is_ok() {
                    break;
                }
                pieces = self.furnish(rng, room, &keepouts, &approaches);
            }
            let pieces = pieces?;
            // `anchor` indexes the room's pieces, pushed in order from `base`, so an
            // anchor's final id is known before anything that stands on it.
            let base = house.objects.len();
            for mut p in pieces {
                let k = counters.entry(p.obj.class.clone()).or_default();
                p.obj.id = format!("{}_{k}", p.obj.class);
                *k += 1;
                if let (true, Some(a)) = (p.on, p.anchor) {
                    p.obj.on = Some(house.objects[base + a].id.clone());
                }
                house.objects.push(p.obj);
            }
        }
        for big in self.classes.in_group(Group::Big) {
            let name = self.classes.name(big);
            let listed = self
                .cfg
                .rooms
                .values()
                .any(|s| s.count[1] > 0 && s.furniture.iter().any(|f| f.class == name));
            if listed && !house.objects.iter().any(|o| o.class == name) {
                return Err(format!("no `{name}` was placed"));
            }
        }
        self.place_small(rng, &mut house, &mut counters)?;
        // Validate exactly what will be written and read back.
        let text = house.to_toml();
        let house = House::parse(Path::new(name), &text, self.classes)
            .map_err(|e| format!("the generated file does not load: {e}"))?;
        let solids = Solids::build(&house, self.classes);
        let trav = Traversability::build(&house, &solids);
        validate(&house, self.classes, &solids, &trav).map_err(|issues| {
            issues
                .iter()
                .map(|i| i.to_string())
                .collect::<Vec<_>>()
                .join("; ")
        })?;
        let area: f64 = plan
            .iter()
            .map(|r| cm(r.rect[2] - r.rect[0]) * cm(r.rect[3] - r.rect[1]))
            .sum();
        let [lo, hi] = self.cfg.house.area;
        if !(lo..=hi).contains(&area) {
            return Err(format!("the house is {area:.1} m², outside {lo}–{hi} m²"));
        }
        Ok(house)
    }

    /// Room types and counts, target areas, bands, columns, and the lattice layout.
    fn plan_rooms(&self, rng: &mut ChaCha8Rng) -> Result<Vec<PlanRoom>, String> {
        let hp = &self.cfg.house;
        let n = rng.random_range(hp.rooms[0]..=hp.rooms[1]);
        let mut counts: BTreeMap<RoomKind, usize> = self
            .cfg
            .rooms
            .iter()
            .map(|(k, s)| (*k, s.count[0]))
            .collect();
        let mut total: usize = counts.values().sum();
        while total < n {
            let open: Vec<RoomKind> = self
                .cfg
                .rooms
                .iter()
                .filter(|(k, s)| counts[k] < s.count[1])
                .map(|(k, _)| *k)
                .collect();
            let Some(&k) = open.choose(rng) else { break };
            *counts
                .get_mut(&k)
                .expect("every configured kind is counted") += 1;
            total += 1;
        }

        let mut halls = Vec::new();
        let mut public = Vec::new();
        let mut private = Vec::new();
        for (&kind, &c) in &counts {
            let spec = self.cfg.spec(kind);
            for _ in 0..c {
                match spec.zone {
                    Zone::Hall => halls.push(kind),
                    zone => {
                        let area = uniform(rng, spec.area.expect("checked at load"));
                        let w = Want { kind, area };
                        if zone == Zone::Public {
                            public.push(w)
                        } else {
                            private.push(w)
                        }
                    }
                }
            }
        }
        // Public rooms in a chain so that open-plan pairs are neighbours: start from
        // the one with the fewest open-plan partners, always continue with a partner.
        let mut chain: Vec<Want> = Vec::new();
        let partners = |w: &Want, rest: &[Want]| {
            rest.iter()
                .filter(|o| self.cfg.is_open_pair(w.kind, o.kind))
                .count()
        };
        while !public.is_empty() {
            let pick = match chain.last() {
                Some(last) => public
                    .iter()
                    .position(|w| self.cfg.is_open_pair(last.kind, w.kind)),
                None => None,
            }
            .unwrap_or_else(|| {
                (0..public.len())
                    .min_by_key(|&i| partners(&public[i], &public))
                    .expect("not empty")
            });
            chain.push(public.remove(pick));
        }
        if rng.random_bool(0.5) {
            chain.reverse();
        }
        let mut public = chain;
        private.shuffle(rng);
        // Balance the bands: move private rooms to an end of the public band while
        // that brings the two areas closer.
        let sum = |v: &[Want]| v.iter().map(|w| w.area).sum::<f64>();
        loop {
            let diff = sum(&private) - sum(&public);
            let best = (0..private.len())
                .filter(|&i| (diff - 2.0 * private[i].area).abs() < diff.abs() - 1.0)
                .min_by(|&a, &b| {
                    (diff / 2.0 - private[a].area)
                        .abs()
                        .total_cmp(&(diff / 2.0 - private[b].area).abs())
                });
            let Some(i) = best else { break };
            let w = private.remove(i);
            if rng.random_bool(0.5) {
                public.insert(0, w)
            } else {
                public.push(w)
            }
        }
        let mut bands = [public, private];
        if rng.random_bool(0.5) {
            bands.swap(0, 1);
        }
        // Coin flips for stacking, drawn up front so that the shape loop below is a
        // pure function of them.
        let coins = bands.clone().map(|b| {
            (0..b.len() / 2)
                .map(|_| {
                    (
                        rng.random_bool(self.cfg.house.stack_prob),
                        rng.random_bool(0.5),
                    )
                })
                .collect::<Vec<_>>()
        });

        // Widths and depths in metres; scale the target areas when the house would
        // come out too small or too large.
        let hall_w = uniform(rng, hp.hallway_width);
        let mean_depth = uniform(rng, hp.band_depth);
        let mut scale = 1.0;
        let mut shape = None;
        for _ in 0..4 {
            let band_area = bands
                .clone()
                .map(|b| b.iter().map(|w| w.area * scale).sum::<f64>());
            let width = (band_area[0] + band_area[1]) / (2.0 * mean_depth);
            let depths =
                band_area.map(|a| (a / width).clamp(BAND_DEPTH_LIMITS[0], BAND_DEPTH_LIMITS[1]));
            let cols = [0, 1].map(|b| self.columns(&bands[b], depths[b], &coins[b]));
            let mut widths: [Vec<f64>; 2] = [0, 1].map(|b| {
                cols[b]
                    .iter()
                    .map(|col| {
                        let area: f64 = col.iter().map(|w| w.area * scale).sum();
                        let min = col
                            .iter()
                            .map(|w| self.cfg.spec(w.kind).min_side)
                            .fold(0.0, f64::max);
                        (area / depths[b]).max(min)
                    })
                    .collect()
            });
            let house_w = widths
                .iter()
                .map(|w| w.iter().sum::<f64>())
                .fold(0.0, f64::max);
            for w in widths.iter_mut() {
                let s = house_w / w.iter().sum::<f64>();
                w.iter_mut().for_each(|x| *x *= s);
            }
            let house_area = house_w * (depths[0] + depths[1] + hall_w);
            let [lo, hi] = hp.area;
            let target = house_area.clamp(lo + 0.15 * (hi - lo), hi - 0.15 * (hi - lo));
            shape = Some((cols, widths, depths, house_w));
            if (house_area - target).abs() < 0.5 {
                break;
            }
            scale *= target / house_area;
        }
        let (bands, widths, depths, house_w) = shape.expect("the loop runs");

        // Lattice: band 0 at the bottom, then the hallway, then band 1.
        let y_hall0 = lattice(depths[0]);
        let y_hall1 = y_hall0 + lattice(hall_w);
        let y_top = y_hall1 + lattice(depths[1]);
        let x_end = lattice(house_w);
        let mut rooms: Vec<(RoomKind, [i64; 4])> = Vec::new();
        for b in 0..2 {
            let mut x = 0.0;
            let (y_out, y_in) = if b == 0 {
                (0, y_hall0)
            } else {
                (y_top, y_hall1)
            };
            for (c, col) in bands[b].iter().enumerate() {
                let x0 = lattice(x);
                x += widths[b][c];
                let x1 = if c + 1 == bands[b].len() {
                    x_end
                } else {
                    lattice(x)
                };
                let span = |ya: i64, yb: i64| [x0, ya.min(yb), x1, ya.max(yb)];
                match col.as_slice() {
                    [one] => rooms.push((one.kind, span(y_out, y_in))),
                    [inner, outer] => {
                        // The inner room touches the hallway.
                        let depth = cm((y_in - y_out).abs());
                        let share = depth * inner.area / (inner.area + outer.area);
                        let (lo, hi) = (
                            self.cfg.spec(inner.kind).min_side,
                            depth - self.cfg.spec(outer.kind).min_side,
                        );
                        if lo > hi {
                            return Err(format!(
                                "a {depth:.2} m band is too shallow to stack {} and {}",
                                inner.kind.name(),
                                outer.kind.name()
                            ));
                        }
                        let d_in = lattice(share.clamp(lo, hi));
                        let y_mid = if b == 0 { y_in - d_in } else { y_in + d_in };
                        rooms.push((inner.kind, span(y_mid, y_in)));
                        rooms.push((outer.kind, span(y_out, y_mid)));
                    }
                    _ => unreachable!("columns hold one or two rooms"),
                }
            }
        }
        let mut x = 0;
        for (h, &kind) in halls.iter().enumerate() {
            let x1 = if h + 1 == halls.len() {
                x_end
            } else {
                let share = x_end / halls.len() as i64;
                x + lattice(cm(share) * uniform(rng, [0.8, 1.2]))
            };
            rooms.push((kind, [x, y_hall0, x1, y_hall1]));
            x = x1;
        }
        let mut per_kind: HashMap<RoomKind, usize> = HashMap::new();
        let mut out = Vec::new();
        for (kind, rect) in rooms {
            let k = per_kind.entry(kind).or_default();
            let (w, d) = (cm(rect[2] - rect[0]), cm(rect[3] - rect[1]));
            let min = self.cfg.spec(kind).min_side;
            if w.min(d) < min - 0.05 {
                return Err(format!(
                    "{}_{k} came out {w:.2} m × {d:.2} m, below its min_side {min}",
                    kind.name()
                ));
            }
            out.push(PlanRoom {
                id: format!("{}_{k}", kind.name()),
                kind,
                rect,
            });
            *k += 1;
        }
        Ok(out)
    }

    /// Groups a band's rooms into columns: for each coin that says so, the first two
    /// single stackable rooms whose `min_side`s fit one behind the other in `depth`
    /// share a column (in the order the coin's second half says).
    fn columns(&self, band: &[Want], depth: f64, coins: &[(bool, bool)]) -> Vec<Vec<Want>> {
        let mut cols: Vec<Vec<Want>> = band.iter().map(|&w| vec![w]).collect();
        let min = |w: &Want| self.cfg.spec(w.kind).min_side;
        for &(stack, swap) in coins {
            if !stack {
                continue;
            }
            let single: Vec<usize> = (0..cols.len())
                .filter(|&c| cols[c].len() == 1 && self.cfg.spec(cols[c][0].kind).stackable)
                .collect();
            let pair = single.iter().enumerate().find_map(|(n, &a)| {
                single[n + 1..]
                    .iter()
                    .find(|&&b| min(&cols[a][0]) + min(&cols[b][0]) + 0.2 <= depth)
                    .map(|&b| (a, b))
            });
            let Some((a, b)) = pair else { break };
            let moved = cols.remove(b);
            cols[a].extend(moved);
            if swap {
                cols[a].reverse();
            }
        }
        cols
    }

    /// Doorways: a randomised minimum spanning tree over adjacent rooms, open-plan
    /// openings, and a few extra doors.
    fn plan_doors(
        &self,
        rng: &mut ChaCha8Rng,
        plan: &[PlanRoom],
        walls: &[PlanWall],
    ) -> Result<Vec<PlanDoor>, String> {
        let hp = &self.cfg.house;
        struct Edge {
            wall: usize,
            a: usize,
            b: usize,
            weight: f64,
            width: f64,
            jamb: f64,
            open: bool,
        }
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
        // Prim from the first hallway.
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
        Ok(edges
            .iter()
            .zip(&chosen)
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
            .collect())
    }

    /// Keep-out rectangles in front of room `ri`'s doorways and a point just inside
    /// each doorway that must stay connected to the room's free space.
    fn door_zones(
        &self,
        ri: usize,
        walls: &[PlanWall],
        doors: &[PlanDoor],
    ) -> (Vec<Solid>, Vec<[f64; 2]>) {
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
        (keepouts, approaches)
    }
}

/// Walls on every room edge: per lattice line, the elementary stretches between
/// breakpoints, merged while the regions on both sides stay the same.
fn plan_walls(plan: &[PlanRoom]) -> Vec<PlanWall> {
    let mut walls = Vec::new();
    for vertical in [true, false] {
        // For vertical lines the line coordinate is x (rect[0] / rect[2]) and the
        // extent is y (rect[1]..rect[3]); horizontal is the transpose.
        let (lo, hi, s0, s1) = if vertical { (0, 2, 1, 3) } else { (1, 3, 0, 2) };
        let lines: BTreeSet<i64> = plan.iter().flat_map(|r| [r.rect[lo], r.rect[hi]]).collect();
        for line in lines {
            let mut cuts: BTreeSet<i64> = BTreeSet::new();
            for r in plan {
                if r.rect[lo] == line || r.rect[hi] == line {
                    cuts.insert(r.rect[s0]);
                    cuts.insert(r.rect[s1]);
                }
            }
            let cuts: Vec<i64> = cuts.into_iter().collect();
            let mut current: Option<PlanWall> = None;
            for seg in cuts.windows(2) {
                let (a, b) = (seg[0], seg[1]);
                let covers = |r: &PlanRoom| r.rect[s0] <= a && r.rect[s1] >= b;
                let before = plan.iter().position(|r| r.rect[hi] == line && covers(r));
                let after = plan.iter().position(|r| r.rect[lo] == line && covers(r));
                let sides = [before, after];
                match &mut current {
                    Some(w) if w.sides == sides && w.end == a => w.end = b,
                    _ => {
                        if let Some(w) = current.take() {
                            walls.push(w);
                        }
                        if before.is_some() || after.is_some() {
                            current = Some(PlanWall {
                                vertical,
                                line,
                                start: a,
                                end: b,
                                sides,
                            });
                        }
                    }
                }
            }
            walls.extend(current);
        }
    }
    walls
}

// ---------------------------------------------------------------------------------
// Furniture
// ---------------------------------------------------------------------------------

/// Wall a piece stands against; its front faces into the room.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Side {
    South,
    East,
    North,
    West,
}

impl Side {
    const ALL: [Side; 4] = [Side::South, Side::East, Side::North, Side::West];

    /// The rotation that turns an object's local +y (its front) into the room.
    fn rotation(self) -> f64 {
        match self {
            Side::South => 0.0,
            Side::East => 90.0,
            Side::North => 180.0,
            Side::West => 270.0,
        }
    }

    fn opposite(self) -> Side {
        match self {
            Side::South => Side::North,
            Side::East => Side::West,
            Side::North => Side::South,
            Side::West => Side::East,
        }
    }
}

struct Piece {
    obj: Object,
    solid: Solid,
    side: Option<Side>,
    /// Piece index (within the room) this one is placed relative to.
    anchor: Option<usize>,
    /// It stands on its anchor (`on = ...` in the file).
    on: bool,
    /// Slots around a table already taken by chairs.
    slots: Vec<usize>,
    /// Something stands on it already (one tv per stand).
    carries: bool,
}

impl Gen<'_> {
    /// The room's usable rectangle: inside the wall faces, with a little gap.
    fn interior(&self, room: &PlanRoom) -> [f64; 4] {
        let m = self.t / 2.0 + WALL_GAP;
        let [x0, y0, x1, y1] = room.rect.map(cm);
        [x0 + m, y0 + m, x1 - m, y1 - m]
    }

    fn furnish(
        &self,
        rng: &mut ChaCha8Rng,
        room: &PlanRoom,
        keepouts: &[Solid],
        approaches: &[[f64; 2]],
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
                for attempt in 0..TRIES {
                    // `beside` falls back to any wall for the second half of the tries.
                    let place = if spec.place == Place::Beside && attempt >= TRIES / 2 {
                        Place::Wall
                    } else {
                        spec.place
                    };
                    let Some(piece) = self.propose(rng, room, spec, place, cid, &pieces) else {
                        continue;
                    };
                    if self.fits(room, &piece, &pieces, keepouts)
                        && self.room_ok(room, &pieces, &piece, approaches)
                    {
                        if let Some(a) = piece.anchor {
                            match spec.place {
                                Place::On => pieces[a].carries = true,
                                Place::Around => pieces[a].slots.extend(piece.slots.first()),
                                _ => {}
                            }
                        }
                        pieces.push(piece);
                        placed += 1;
                        break;
                    }
                }
            }
            if spec.required() && placed < spec.count[0] {
                return Err(format!(
                    "{}: could not place `{}` ({placed} of at least {})",
                    room.id, spec.class, spec.count[0]
                ));
            }
        }
        Ok(pieces)
    }

    /// A candidate position for one instance of `spec`, or `None` if this try has
    /// no possible position (no anchor, no free slot, piece too large).
    fn propose(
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
        let mut side = None;
        let mut anchor = None;
        let mut slots = Vec::new();
        let mut z = 0.0;
        let (center, rotation) = match place {
            Place::Wall => {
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
                side = Some(s);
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
                (c, rot)
            }
            Place::Free => {
                let (w, d) = (inner[2] - inner[0], inner[3] - inner[1]);
                // Long side along the room's long side, mostly.
                let along_x = (w >= d) == rng.random_bool(0.85);
                let rot = if along_x { 0.0 } else { 90.0 }
                    + if rng.random_bool(0.5) { 180.0 } else { 0.0 }
                    + jitter;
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
                (c, rot)
            }
            Place::Beside | Place::Front | Place::Around | Place::On => {
                let &a = anchors.choose(rng)?;
                anchor = Some(a);
                let p = &pieces[a];
                let (aw, ad) = (p.obj.size[0], p.obj.size[1]);
                let arot = p.obj.rotation;
                let ac = [p.obj.position[0], p.obj.position[1]];
                let local = match place {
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
                        // Slots along both long sides, 0.6 m apart, and one at each end.
                        let m = ((aw / 0.6).floor() as usize).max(1);
                        let free: Vec<usize> =
                            (0..2 * m + 2).filter(|s| !p.slots.contains(s)).collect();
                        let &slot = free.choose(rng)?;
                        slots.push(slot);
                        let off = gap + size[1] / 2.0;
                        if slot < 2 * m {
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
                        }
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
                    _ => unreachable!(),
                };
                let (off, turn) = local;
                let w = rotate(off, arot);
                let extra = if place == Place::On || place == Place::Beside {
                    0.0
                } else {
                    jitter
                };
                ([ac[0] + w[0], ac[1] + w[1]], arot + turn + extra)
            }
        };
        let obj = Object {
            id: "candidate".into(),
            class: spec.class.clone(),
            size,
            position: [
                round_to(center[0], 0.001),
                round_to(center[1], 0.001),
                round_to(z, 0.001),
            ],
            rotation: normalize_deg(rotation),
            on: None,
        };
        let solid = solid_of(&obj, cid, 0);
        Some(Piece {
            obj,
            solid,
            side,
            anchor,
            on: place == Place::On,
            slots,
            carries: false,
        })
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
        let mini = House {
            name: room.id.clone(),
            split: Split::Other,
            seed: None,
            wall_height: self.cfg.house.wall_height,
            wall_thickness: self.t,
            rooms: vec![Room {
                id: room.id.clone(),
                kind: room.kind,
                outline,
            }],
            walls,
            objects,
        };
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

    // -----------------------------------------------------------------------------
    // Small objects
    // -----------------------------------------------------------------------------

    fn place_small(
        &self,
        rng: &mut ChaCha8Rng,
        house: &mut House,
        counters: &mut HashMap<String, usize>,
    ) -> Result<(), String> {
        // Small objects stand inside their receptacle's footprint, whose blocked
        // cells already cover theirs, so the grid of the furnished house stays right.
        let solids = Solids::build(house, self.classes);
        let trav = Traversability::build(house, &solids);
        let (labels, _) = trav.components();
        let mut placed: Vec<Solid> = solids
            .solids
            .iter()
            .filter(|s| !s.is_structure())
            .copied()
            .collect();
        let furniture = house.objects.len();
        let [lo, hi] = self.cfg.house.small_per_class;
        // Scarcest first: the class whose receptacles offer the least top area (fry
        // pans: stoves and counters) chooses before the others fill those tops.
        let top_area = |small: ClassId| -> f64 {
            let recs = self.affinity.receptacles(small);
            house.objects[..furniture]
                .iter()
                .filter(|o| recs.iter().any(|&(r, _)| self.classes.name(r) == o.class))
                .map(|o| o.size[0] * o.size[1])
                .sum()
        };
        let mut order: Vec<(f64, ClassId)> = self
            .classes
            .in_group(Group::Small)
            .map(|c| (top_area(c), c))
            .collect();
        order.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (_, small) in order {
            let def = self.classes.get(small);
            let weights: HashMap<ClassId, f64> =
                self.affinity.receptacles(small).iter().copied().collect();
            // Every receptacle instance of the house with its class's weight.
            let recs: Vec<(usize, f64)> = (0..furniture)
                .filter_map(|i| {
                    let c = self.classes.id(&house.objects[i].class)?;
                    weights.get(&c).map(|&w| (i, w))
                })
                .collect();
            if recs.is_empty() {
                return Err(format!("no receptacle for `{}` in the house", def.name));
            }
            let total: f64 = recs.iter().map(|r| r.1).sum();
            let n = rng.random_range(lo..=hi);
            for _ in 0..n {
                let mut done = false;
                for _ in 0..SMALL_TRIES {
                    let mut x = rng.random_range(0.0..total);
                    let &(ri, _) = recs
                        .iter()
                        .find(|r| {
                            x -= r.1;
                            x < 0.0
                        })
                        .unwrap_or(recs.last().expect("not empty"));
                    let rec = &house.objects[ri];
                    let rs = &placed[ri];
                    let size = draw_size(rng, def);
                    let turn = 90.0 * rng.random_range(0..4) as f64 + uniform(rng, [-20.0, 20.0]);
                    let (sn, cs) = turn.to_radians().sin_cos();
                    let ex = (cs.abs() * size[0] + sn.abs() * size[1]) / 2.0;
                    let ey = (sn.abs() * size[0] + cs.abs() * size[1]) / 2.0;
                    let (mx, my) = (rs.half[0] - ex - 0.01, rs.half[1] - ey - 0.01);
                    if mx < 0.0 || my < 0.0 {
                        continue;
                    }
                    let l = [uniform(rng, [-mx, mx]), uniform(rng, [-my, my])];
                    let w = rotate(l, rec.rotation);
                    let obj = Object {
                        id: String::new(),
                        class: def.name.clone(),
                        size,
                        position: [
                            round_to(rec.position[0] + w[0], 0.001),
                            round_to(rec.position[1] + w[1], 0.001),
                            round_to(rec.position[2] + rec.size[2], 0.001),
                        ],
                        rotation: normalize_deg(rec.rotation + turn),
                        on: Some(rec.id.clone()),
                    };
                    let s = solid_of(&obj, small, house.objects.len());
                    let clear = footprint_within(&s, rs, 0.0)
                        && placed.iter().enumerate().all(|(i, p)| {
                            i == ri
                                || z_overlap(&s, p) <= TOUCH_TOLERANCE
                                || overlap_depth(&s, p) <= -MIN_GAP
                        });
                    if !clear
                        || nearest_reachable(&trav, &labels, &solids, &s, REACH_DISTANCE).is_none()
                    {
                        continue;
                    }
                    let k = counters.entry(def.name.clone()).or_default();
                    let obj = Object {
                        id: format!("{}_{k}", def.name),
                        ..obj
                    };
                    *k += 1;
                    house.objects.push(obj);
                    placed.push(s);
                    done = true;
                    break;
                }
                if !done {
                    return Err(format!("no receptacle had room for another `{}`", def.name));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::stats::HouseStats;

    /// Seeds of the checked-in houses: `generate_houses(TRAIN_SEED, 8, Split::Train,
    /// "train", ..)` and `generate_houses(TEST_SEED, 2, Split::Test, "test", ..)`.
    const TRAIN_SEED: u64 = 1;
    const TEST_SEED: u64 = 2;
    const CHECKED_IN: [(Split, &str, u64, usize); 2] = [
        (Split::Train, "train", TRAIN_SEED, 8),
        (Split::Test, "test", TEST_SEED, 2),
    ];

    struct Data {
        classes: ClassTable,
        affinity: AffinityTable,
        rooms: RoomsConfig,
    }

    fn scenes() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes")
    }

    fn data() -> Data {
        let dir = scenes();
        let classes = ClassTable::load(&dir.join("classes.toml")).unwrap();
        let affinity = AffinityTable::load(&dir.join("affinity.toml"), &classes).unwrap();
        let rooms = RoomsConfig::load(&dir.join("rooms.toml"), &classes).unwrap();
        Data {
            classes,
            affinity,
            rooms,
        }
    }

    fn generate(d: &Data, seed: u64) -> House {
        generate_house("g", Split::Other, seed, &d.classes, &d.affinity, &d.rooms)
            .unwrap_or_else(|e| panic!("{e}"))
    }

    /// What every generated house must satisfy beyond `validate`.
    fn check_generated(h: &House, d: &Data) {
        let n = h.rooms.len();
        assert!((8..=12).contains(&n), "{}: {n} rooms", h.name);
        let count = |k: RoomKind| h.rooms.iter().filter(|r| r.kind == k).count();
        assert_eq!(count(RoomKind::Kitchen), 1);
        assert_eq!(count(RoomKind::DiningRoom), 1);
        assert_eq!(count(RoomKind::LivingRoom), 1);
        assert!((2..=3).contains(&count(RoomKind::Bedroom)));
        assert!(count(RoomKind::Bathroom) >= 1);
        assert!(count(RoomKind::Study) >= 1);
        assert!(count(RoomKind::Hallway) >= 1);
        let solids = Solids::build(h, &d.classes);
        let trav = Traversability::build(h, &solids);
        let stats = HouseStats::of(h, &d.classes, &trav);
        assert!(
            (100.0..=200.0).contains(&stats.total_area),
            "{}: {} m²",
            h.name,
            stats.total_area
        );
        for big in d.classes.in_group(Group::Big) {
            assert!(
                stats.count(d.classes.name(big)) >= 1,
                "{}: no {}",
                h.name,
                d.classes.name(big)
            );
        }
        for small in d.classes.in_group(Group::Small) {
            let c = stats.count(d.classes.name(small));
            assert!(
                (3..=6).contains(&c),
                "{}: {c} {}",
                h.name,
                d.classes.name(small)
            );
        }
        // Small objects stand on receptacles their affinity row lists.
        for o in &h.objects {
            let c = d.classes.id(&o.class).unwrap();
            if d.classes.group(c) != Group::Small {
                continue;
            }
            let rec = &h.objects[h.object_index(o.on.as_deref().unwrap()).unwrap()];
            let rc = d.classes.id(&rec.class).unwrap();
            assert!(
                d.affinity.receptacles(c).iter().any(|&(r, _)| r == rc),
                "{} on {}",
                o.id,
                rec.id
            );
        }
        // Every room edge is covered by walls: the exterior is closed.
        for r in &h.rooms {
            for i in 0..4 {
                let (a, b) = (r.outline[i], r.outline[(i + 1) % 4]);
                let mid = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
                for t in [0.05, 0.5, 0.95] {
                    let p = [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t];
                    let covered = h.walls.iter().any(|w| {
                        (w.from[0] == w.to[0]
                            && w.from[0] == p[0]
                            && p[1] >= w.from[1].min(w.to[1])
                            && p[1] <= w.from[1].max(w.to[1]))
                            || (w.from[1] == w.to[1]
                                && w.from[1] == p[1]
                                && p[0] >= w.from[0].min(w.to[0])
                                && p[0] <= w.from[0].max(w.to[0]))
                    });
                    assert!(
                        covered,
                        "{}: edge of {} near {mid:?} has no wall",
                        h.name, r.id
                    );
                }
            }
        }
        validate(h, &d.classes, &solids, &trav).unwrap_or_else(|issues| {
            panic!(
                "{}: {}",
                h.name,
                issues
                    .iter()
                    .map(|i| i.to_string())
                    .collect::<Vec<_>>()
                    .join("\n")
            )
        });
    }

    #[test]
    fn rooms_config_loads() {
        let d = data();
        assert_eq!(d.rooms.rooms.len(), 7);
        assert_eq!(d.rooms.house.rooms, [8, 12]);
    }

    #[test]
    fn generated_houses_meet_the_bounds() {
        let d = data();
        for seed in [3, 11, 12345] {
            let h = generate(&d, seed);
            check_generated(&h, &d);
        }
    }

    #[test]
    fn generation_is_deterministic() {
        let d = data();
        let a = generate(&d, 77);
        let b = generate(&d, 77);
        assert_eq!(house_file_text(&a), house_file_text(&b));
        assert_eq!(a.seed, Some(77));
        let c = generate(&d, 78);
        assert_ne!(a.to_toml(), c.to_toml());
    }

    #[test]
    fn batch_seeds_are_recorded_and_fit_toml() {
        let d = data();
        let hs =
            generate_houses(9, 2, Split::Test, "t", &d.classes, &d.affinity, &d.rooms).unwrap();
        assert_eq!(hs[0].name, "t_00");
        assert_eq!(hs[1].name, "t_01");
        assert_eq!(hs[1].seed, Some(house_seed(9, 1)));
        assert!(house_seed(u64::MAX, 3) <= i64::MAX as u64);
        let e = generate_house(
            "big",
            Split::Other,
            u64::MAX,
            &d.classes,
            &d.affinity,
            &d.rooms,
        )
        .unwrap_err();
        assert!(matches!(e, GenerateError::SeedTooLarge { .. }), "{e}");
    }

    #[test]
    fn a_config_that_cannot_work_is_an_error() {
        let d = data();
        let mut rooms = d.rooms.clone();
        // No stoves or counters anywhere: fry pans have nowhere to go.
        for spec in rooms.rooms.values_mut() {
            spec.furniture
                .retain(|f| f.class != "stove" && f.class != "kitchen_counter");
        }
        let e = generate_house("x", Split::Other, 1, &d.classes, &d.affinity, &rooms).unwrap_err();
        assert!(e.to_string().contains("fry_pan"), "{e}");
    }

    fn config_error(text: &str) -> String {
        let d = data();
        RoomsConfig::parse(Path::new("rooms.toml"), text, &d.classes)
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn config_errors_name_the_field() {
        let good = std::fs::read_to_string(scenes().join("rooms.toml")).unwrap();
        let e = config_error(&good.replace(r#"class = "couch""#, r#"class = "sofa""#));
        assert!(
            e.contains("room.living_room.furniture")
                && e.contains("`sofa`")
                && e.contains("known classes"),
            "{e}"
        );
        let e = config_error(&good.replace("[room.study]", "[room.office]"));
        assert!(
            e.contains("`[room.office]`") && e.contains("known types"),
            "{e}"
        );
        let e =
            config_error(&good.replace(r#"place = "front", of = "couch""#, r#"place = "front""#));
        assert!(e.contains("coffee_table") && e.contains("needs `of"), "{e}");
        let e = config_error(&good.replace(r#"of = "tv_stand""#, r#"of = "bookshelf""#));
        assert!(e.contains("listed earlier"), "{e}");
        let e = config_error(&good.replace("stack_prob = 0.5", "stack_prob = 1.5"));
        assert!(e.contains("house.stack_prob"), "{e}");
        let e = config_error(&good.replace("door_clearance = 0.6", "door_clearence = 0.6"));
        assert!(
            e.starts_with("rooms.toml:") && e.contains("door_clearence"),
            "{e}"
        );
        let e = config_error(&good.replace(
            r#"{ class = "toilet", place = "wall" },"#,
            r#"{ class = "mug", place = "wall" },"#,
        ));
        assert!(e.contains("small goal classes"), "{e}");
    }

    /// Every checked-in house loads, passes `validate` and the generator's own bounds,
    /// and is exactly what its recorded seed regenerates.
    #[test]
    fn checked_in_houses_are_valid_and_reproducible() {
        let d = data();
        for (split, dir, seed, count) in CHECKED_IN {
            let mut names: Vec<String> = std::fs::read_dir(scenes().join(dir))
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .filter(|n| n.ends_with(".toml"))
                .collect();
            names.sort();
            let expected: Vec<String> = (0..count).map(|i| format!("{dir}_{i:02}.toml")).collect();
            assert_eq!(names, expected, "scenes/{dir}");
            for (i, file) in expected.iter().enumerate() {
                let path = scenes().join(dir).join(file);
                let text = std::fs::read_to_string(&path).unwrap();
                let house = House::load(&path, &d.classes).unwrap_or_else(|e| panic!("{e}"));
                assert_eq!(house.split, split);
                assert_eq!(house.seed, Some(house_seed(seed, i)), "{file}");
                check_generated(&house, &d);
                let again = generate_house(
                    &house.name,
                    split,
                    house.seed.unwrap(),
                    &d.classes,
                    &d.affinity,
                    &d.rooms,
                )
                .unwrap();
                assert!(house_file_text(&again) == text, "{file} differs from what its seed generates; rerun `regenerate_checked_in_houses`");
            }
        }
    }

    /// Rewrites `scenes/train` and `scenes/test` from the fixed seeds:
    /// `cargo test -p navlab --lib regenerate_checked_in_houses -- --ignored`.
    #[test]
    #[ignore = "writes scenes/train and scenes/test"]
    fn regenerate_checked_in_houses() {
        let d = data();
        let mut all = Vec::new();
        for (split, dir, seed, count) in CHECKED_IN {
            let out = scenes().join(dir);
            std::fs::create_dir_all(&out).unwrap();
            let houses =
                generate_houses(seed, count, split, dir, &d.classes, &d.affinity, &d.rooms)
                    .unwrap();
            for h in houses {
                std::fs::write(out.join(format!("{}.toml", h.name)), house_file_text(&h)).unwrap();
                let solids = Solids::build(&h, &d.classes);
                let trav = Traversability::build(&h, &solids);
                all.push(HouseStats::of(&h, &d.classes, &trav));
            }
        }
        println!("{}", HouseStats::markdown_table(&all, &d.classes));
    }
}
