//! Plugin libraries: finding them, loading them through abi_stable, and the registry
//! of components by name.
//!
//! * [`loader`] — loads one library file and reports exactly why it is not a usable
//!   navlab plugin when it is not.
//! * [`registry`] — every library found in the plugin folders, components by
//!   (role, name), and constructors that report unknown names with the known ones.
//! * [`listing`] — a registry as text (components, shadowed ones, load failures).

mod listing;
pub mod loader;
pub mod registry;

pub use listing::{component_card, listing};
pub use loader::{LoadError, LoadedLibrary};
pub use registry::{Registry, RegistryError};
