//! The generator's settings, a file of `scenes/generator/` (`v1.toml`, `v2.toml`, …):
//! house-wide parameters and, per room type, its zone, count, area, furniture list
//! and clutter classes ([`RoomsConfig`]), checked against the class list when loaded
//! so that the stages after it can rely on it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::scene::classes::{ClassTable, Group};
use crate::scene::error::{read, SceneError};
use crate::scene::house::RoomKind;

/// Every room type, for naming `[room.<type>]` tables.
const ALL_KINDS: [RoomKind; 7] = [
    RoomKind::Kitchen,
    RoomKind::DiningRoom,
    RoomKind::LivingRoom,
    RoomKind::Bedroom,
    RoomKind::Bathroom,
    RoomKind::Study,
    RoomKind::Hallway,
];

/// Which band of the layout a room type goes in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Zone {
    Public,
    Private,
    Hall,
}

/// Placement hint of a furniture entry (see `scenes/generator/v1.toml`).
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
    pub(super) fn required(&self) -> bool {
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
    /// Classes clutter pieces of this room type are drawn from (uniformly), each
    /// placed against a wall; how many per room is `house.clutter`. Context classes
    /// that are not receptacles.
    #[serde(default)]
    pub clutter: Vec<String>,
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
    /// Fraction of the house's receptacle instances (of the classes the affinity
    /// table lists) that hold no small object; 0 (the default) draws nothing.
    #[serde(default)]
    pub empty_receptacles: f64,
    /// [min, max] clutter pieces per room (from the room type's `clutter` list);
    /// [0, 0] (the default) draws nothing.
    #[serde(default)]
    pub clutter: [usize; 2],
    pub stack_prob: f64,
    #[serde(default = "default_wall_height")]
    pub wall_height: f64,
    #[serde(default = "default_wall_thickness")]
    pub wall_thickness: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RoomsFile {
    #[serde(default)]
    name: Option<String>,
    house: HouseParams,
    room: BTreeMap<String, RoomSpec>,
}

/// A generator settings file, checked against the class list.
#[derive(Debug, Clone)]
pub struct RoomsConfig {
    /// The settings' name (`name = "v2"`, the file's stem), recorded in every house
    /// generated from them; `None` for `v1`, whose houses predate the record.
    pub name: Option<String>,
    pub house: HouseParams,
    /// Room types absent from the file get no rooms.
    pub rooms: BTreeMap<RoomKind, RoomSpec>,
}

impl RoomsConfig {
    /// Reads and checks a settings file; its `name`, if any, must be the file's stem
    /// (so that a house's `settings = "v2"` says which file made it).
    pub fn load(path: &Path, classes: &ClassTable) -> Result<Self, SceneError> {
        let text = read(path)?;
        let cfg = Self::parse(path, &text, classes)?;
        let stem = path.file_stem().unwrap_or_default().to_string_lossy();
        if let Some(name) = &cfg.name {
            if *name != stem {
                return Err(SceneError::invalid(
                    PathBuf::from(path),
                    format!(
                        "`name = \"{name}\"` must be the file's stem (`{stem}`): houses record it to say which settings file made them"
                    ),
                ));
            }
        }
        Ok(cfg)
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
            name: file.name,
            house: file.house,
            rooms,
        };
        cfg.check(classes).map_err(bad)?;
        Ok(cfg)
    }

    /// Every field's range, and the cross-references between room types, furniture
    /// entries and classes; the message names the field (`house.area`,
    /// `room.bedroom.furniture` entry 2, …).
    fn check(&self, classes: &ClassTable) -> Result<(), String> {
        check_house(&self.house)?;
        if let Some(name) = &self.name {
            let plain = |c: char| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.';
            if name.is_empty() || !name.chars().all(plain) {
                return Err(format!(
                    "`name` must be a plain name (letters, digits, `_`, `-`, `.`), got {name:?}"
                ));
            }
        }
        let (mut lo, mut hi, mut halls) = (0, 0, 0);
        for (kind, spec) in &self.rooms {
            check_room(*kind, spec, classes)?;
            lo += spec.count[0];
            hi += spec.count[1];
            if spec.zone == Zone::Hall {
                halls += spec.count[0];
            }
        }
        if halls == 0 {
            return Err(
                "the house needs a room type with zone = \"hall\" and count[0] >= 1".into(),
            );
        }
        if self.house.clutter[1] > 0 && self.rooms.values().all(|s| s.clutter.is_empty()) {
            return Err(format!(
                "`house.clutter` = {:?} asks for clutter, but no room type lists `clutter` classes",
                self.house.clutter
            ));
        }
        let h = &self.house;
        if lo > h.rooms[1] || hi < h.rooms[0] {
            return Err(format!(
                "room counts add up to between {lo} and {hi} rooms, which cannot meet `house.rooms` = {:?}",
                h.rooms
            ));
        }
        Ok(())
    }

    pub(super) fn spec(&self, kind: RoomKind) -> &RoomSpec {
        &self.rooms[&kind]
    }

    pub(super) fn is_open_pair(&self, a: RoomKind, b: RoomKind) -> bool {
        let lists =
            |x: RoomKind, y: RoomKind| self.rooms.get(&x).is_some_and(|s| s.open_to.contains(&y));
        lists(a, b) || lists(b, a)
    }
}

fn positive(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

/// `[house]`: ranges are [min, max] with min <= max, probabilities in [0, 1].
fn check_house(h: &HouseParams) -> Result<(), String> {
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
        ("clutter", h.clutter),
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
    if !(h.door_clearance.is_finite() && h.door_clearance >= 0.0) {
        return Err(format!(
            "`house.door_clearance` must be >= 0, got {}",
            h.door_clearance
        ));
    }
    if !(0.0..1.0).contains(&h.empty_receptacles) {
        return Err(format!(
            "`house.empty_receptacles` must be a fraction in [0, 1), got {}",
            h.empty_receptacles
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
    Ok(())
}

/// `[room.<kind>]`: its count and area ranges, `min_side`, a name that is not also
/// a class, and every furniture entry.
fn check_room(kind: RoomKind, spec: &RoomSpec, classes: &ClassTable) -> Result<(), String> {
    let room = kind.name();
    if spec.count[0] > spec.count[1] {
        return Err(format!(
            "`room.{room}.count` must be [min, max] with min <= max, got {:?}",
            spec.count
        ));
    }
    if spec.zone != Zone::Hall {
        match spec.area {
            Some(a) if a[0].is_finite() && a[1].is_finite() && 0.0 < a[0] && a[0] <= a[1] => {}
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
        check_furniture(room, &spec.furniture[..n], n, f, classes)?;
    }
    for name in &spec.clutter {
        let at = format!("`room.{room}.clutter` class `{name}`");
        let Some(cid) = classes.id(name) else {
            return Err(format!(
                "{at}: unknown class; known classes: {}",
                classes.known_names()
            ));
        };
        let def = classes.get(cid);
        if def.group != Group::Context || def.receptacle {
            return Err(format!(
                "{at}: clutter must be a context class that is not a receptacle (goal classes would change what is to be found, receptacles where small objects stand)"
            ));
        }
    }
    Ok(())
}

/// Furniture entry `n` of room type `room`; `earlier` are the entries before it,
/// which are the only ones `of` and `facing` may refer to (pieces are placed in
/// list order, so an anchor must exist before what is placed relative to it).
fn check_furniture(
    room: &str,
    earlier: &[FurnitureSpec],
    n: usize,
    f: &FurnitureSpec,
    classes: &ClassTable,
) -> Result<(), String> {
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
    let listed_earlier = |name: &str| earlier.iter().any(|e| e.class == name);
    match (&f.of, f.place.needs_anchor()) {
        (None, true) => {
            return Err(
                format!("{at}: place = \"{:?}\" needs `of = \"<class>\"`", f.place).to_lowercase(),
            )
        }
        (Some(_), false) => {
            return Err(format!(
                "{at}: `of` only applies to place = beside / around / front / on"
            ))
        }
        (Some(of), true) if !listed_earlier(of) => {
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
        if f.place != Place::Wall || !listed_earlier(facing) {
            return Err(format!(
                "{at}: `facing = \"{facing}\"` needs place = \"wall\" and a class listed earlier in the room"
            ));
        }
    }
    Ok(())
}
