//! Houses: the data model, its TOML format, the class list and the affinity table.
//!
//! * [`classes`] — `scenes/classes.toml`: every class, its group (big / small /
//!   context), colour and size range. [`ClassId`] indexes it.
//! * [`affinity`] — `scenes/affinity.toml`: which receptacles each small class sits on.
//! * [`house`] — the house file format ([`House`]) and its loader.
//! * [`solids`] — a house compiled into oriented boxes ([`Solid`]): what the renderer,
//!   the traversability grid and validation all work on.
//! * [`traversability`] — the 5 cm grid of cells where the agent's disc fits
//!   ([`Traversability`]); `truth` builds goal distances on it.
//! * [`error`] — [`SceneError`], every way a scene file can be wrong.
//! * [`generate`] — the procedural house generator and its settings, `scenes/generator/v*.toml`.
//! * [`stats`] — per-house summaries (rooms, objects by group and class, areas).
//! * [`limits`] — how large a house may be (extent, counts), checked when it is
//!   parsed, before any grid is allocated.
//! * [`validate`] — geometric checks of a house (overlaps, bounds, reachability).

pub mod affinity;
pub mod classes;
pub mod error;
pub mod generate;
pub mod house;
pub mod limits;
pub mod solids;
pub mod stats;
pub mod traversability;
pub mod validate;

pub use affinity::AffinityTable;
pub use classes::{ClassDef, ClassId, ClassTable, Group};
pub use error::SceneError;
pub use generate::{generate_house, generate_houses, GenerateError, RoomsConfig};
pub use house::{Doorway, House, Object, Room, RoomKind, Split, Wall};
pub use solids::{Solid, SolidKind, Solids};
pub use stats::HouseStats;
pub use traversability::Traversability;
pub use validate::{describe_issues, validate, validate_file, ValidationIssue};
