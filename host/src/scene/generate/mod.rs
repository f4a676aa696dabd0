//! The procedural house generator.
//!
//! [`generate_house`] turns a seed into a [`House`]: deterministic (ChaCha8), and always
//! valid — every attempt is checked with [`validate`](super::validate::validate) and a
//! failed attempt is retried with a seed derived from the first, a bounded number of
//! times. The data it works from is a settings file of `scenes/generator/`
//! ([`RoomsConfig`]: `v1.toml` made the checked-in houses, `v2.toml` adds the
//! difficulty settings), the class list (sizes) and the affinity table (which
//! receptacles small objects stand on).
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
//! 4. *Furniture*, room by room, in the order of the room's list, then the room's
//!    clutter (`house.clutter`), best effort. Every candidate must
//!    stay inside the room, clear of doorways and of other pieces, and pass a local
//!    check on the room's own traversability grid: the free space stays one piece that
//!    reaches every doorway, and every piece keeps a free cell within reach. A room
//!    whose required pieces do not all fit is furnished again from scratch a few
//!    times before the attempt is abandoned.
//! 5. *Small objects*: a fraction of the receptacles is kept empty
//!    (`house.empty_receptacles`), then several per small class, each on one of the
//!    others drawn by affinity weight, on its top face, not overlapping what else is there and within reach.
//! 6. *Validation* of the whole house as it will be written (after a TOML round trip).
//!
//! Modules, in stage order: `config` (the data, [`RoomsConfig`]), `rooms` (1),
//! `walls` (2), `doors` (3), `furniture` and `placement` (4), `small_objects` (5);
//! `numbers` holds the rounding and random-draw helpers they share. This file holds
//! the entry points and the attempt that runs the stages in order (6 included).
//!
//! Every stage draws from one ChaCha8 stream in a fixed order; a house file records
//! its seed (and, from `v2` on, its settings' name), so any change to what is drawn
//! when changes every generated house (`checked_in_houses_are_valid_and_reproducible`
//! catches that). Settings at their neutral values (no clutter, no empty
//! receptacles) draw nothing, so `v1` houses come out as they always did.

mod config;
mod doors;
mod furniture;
mod numbers;
mod placement;
mod rooms;
mod small_objects;
#[cfg(test)]
mod tests;
mod walls;

use std::collections::{BTreeSet, HashMap};
use std::path::Path;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::affinity::AffinityTable;
use super::classes::{ClassTable, Group};
use super::house::{Doorway, House, Room, Split, Wall};
use super::solids::Solids;
use super::traversability::Traversability;
use super::validate::{describe_issues, validate};
pub use config::{FurnitureSpec, HouseParams, Place, RoomSpec, RoomsConfig, Zone};
use doors::PlanDoor;
use furniture::ROOM_TRIES;
use numbers::cm;
use rooms::PlanRoom;
use walls::{plan_walls, PlanWall};

/// Attempts per house before [`GenerateError::Exhausted`].
pub const MAX_ATTEMPTS: usize = 40;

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
    let origin = match (house.seed, &house.settings) {
        // Houses of the v1 settings keep the words they were checked in with
        // (`scenes/rooms.toml` is now `scenes/generator/v1.toml`), byte for byte.
        (Some(seed), None) => format!(
            "# Generated by navlab's house generator (scene::generate) from seed {seed}, with\n\
             # scenes/rooms.toml, classes.toml and affinity.toml; regenerate, do not edit.\n"
        ),
        (Some(seed), Some(settings)) => format!(
            "# Generated by navlab's house generator (scene::generate) from seed {seed}, with\n\
             # scenes/generator/{settings}.toml, classes.toml and affinity.toml; regenerate,\n\
             # do not edit.\n"
        ),
        (None, _) => String::new(),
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

/// Problems no retry can fix: a small class none of whose receptacles is ever placed,
/// or whose `house.small_per_class` minimum could not fit on the tops of all the
/// receptacles for it the largest house of the settings can hold.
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
        // The most top area its receptacles can offer: every room type at its
        // largest count, every entry at its largest count and size.
        let hosts = affinity.receptacles(small);
        let top: f64 = rooms
            .rooms
            .values()
            .map(|s| {
                let per_room: f64 = s
                    .furniture
                    .iter()
                    .filter_map(|f| {
                        let c = classes.id(&f.class)?;
                        hosts.iter().any(|&(r, _)| r == c).then(|| {
                            let m = classes.get(c).size_max;
                            f.count[1] as f64 * m[0] * m[1]
                        })
                    })
                    .sum();
                s.count[1] as f64 * per_room
            })
            .sum();
        let def = classes.get(small);
        let need = rooms.house.small_per_class[0] as f64 * def.size_min[0] * def.size_min[1];
        if need > top {
            return Err(format!(
                "`house.small_per_class` = {:?}: {} `{}` need at least {need:.1} m² of receptacle top, but its receptacles offer at most {top:.1} m² in any house these settings make",
                rooms.house.small_per_class,
                rooms.house.small_per_class[0],
                def.name
            ));
        }
    }
    Ok(())
}

/// What every stage works from.
struct Gen<'a> {
    classes: &'a ClassTable,
    affinity: &'a AffinityTable,
    cfg: &'a RoomsConfig,
    /// Wall thickness, metres.
    t: f64,
}

impl Gen<'_> {
    /// One attempt at a house: the stages in order, then validation of the house as
    /// it will be written. An error says which stage gave up and why.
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
        let mut house = self.shell(name, split, seed, &plan, &walls, &doors);
        let mut counters: HashMap<String, usize> = HashMap::new();
        self.furnish_rooms(rng, &plan, &walls, &doors, &mut house, &mut counters)?;
        self.check_big_placed(&house)?;
        self.place_small(rng, &mut house, &mut counters)?;
        let house = self.validate_as_written(name, &house)?;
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

    /// The house without objects: the planned rooms, and the walls with their
    /// doorways.
    fn shell(
        &self,
        name: &str,
        split: Split,
        seed: u64,
        plan: &[PlanRoom],
        walls: &[PlanWall],
        doors: &[PlanDoor],
    ) -> House {
        House {
            name: name.into(),
            split,
            seed: Some(seed),
            settings: self.cfg.name.clone(),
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
        }
    }

    /// Furnishes every room in plan order and adds its pieces to `house`, numbering
    /// ids per class from `counters`.
    fn furnish_rooms(
        &self,
        rng: &mut ChaCha8Rng,
        plan: &[PlanRoom],
        walls: &[PlanWall],
        doors: &[PlanDoor],
        house: &mut House,
        counters: &mut HashMap<String, usize>,
    ) -> Result<(), String> {
        for (ri, room) in plan.iter().enumerate() {
            let zones = self.door_zones(ri, walls, doors);
            // Furnishing one room again is far cheaper than a new house, and most
            // failures (a desk where its chair cannot follow) are local.
            let mut pieces = self.furnish(rng, room, &zones);
            for _ in 1..ROOM_TRIES {
                if pieces.is_ok() {
                    break;
                }
                pieces = self.furnish(rng, room, &zones);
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
        Ok(())
    }

    /// Every big goal class listed as furniture of some room type got at least one
    /// instance (optional entries may all have been skipped).
    fn check_big_placed(&self, house: &House) -> Result<(), String> {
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
        Ok(())
    }

    /// Validates exactly what will be written and read back: the house after a TOML
    /// round trip, through `House::parse` and `validate`.
    fn validate_as_written(&self, name: &str, house: &House) -> Result<House, String> {
        let text = house.to_toml();
        let house = House::parse(Path::new(name), &text, self.classes)
            .map_err(|e| format!("the generated file does not load: {e}"))?;
        let solids = Solids::build(&house, self.classes);
        let trav = Traversability::build(&house, &solids);
        validate(&house, self.classes, &solids, &trav)
            .map_err(|issues| describe_issues(&issues))?;
        Ok(house)
    }
}
