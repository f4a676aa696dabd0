//! # navlab plugin API
//!
//! The only crate a navlab plugin depends on. It defines
//!
//! * the FFI-safe data that crosses the plugin boundary ([`types`]): observations,
//!   map views, agent state, goals, actions — all `#[repr(C)]` + [`StableAbi`],
//!   images and maps as borrowed slices with their shapes (nothing copied per step);
//! * the three role traits a plugin implements in plain Rust ([`roles`]):
//!   [`Mapper`], [`ExplorationPolicy`], [`Planner`];
//! * typed parameters from TOML text ([`params`]);
//! * the root module the host loads and the [`export_plugin!`] macro that builds it
//!   ([`ffi`]), wrapping every call in `catch_unwind` so that a panicking plugin
//!   returns an error instead of aborting the host.
//!
//! This crate knows nothing of the simulator, scripts, files or the CLI.
//!
//! [`StableAbi`]: abi_stable::StableAbi

pub mod ffi;
pub mod params;
pub mod roles;
pub mod types;

pub use abi_stable;
pub use ffi::{ExplorationBox, MapperBox, PlannerBox, PluginMod, PluginMod_Ref};
pub use params::{concat_docs, parse_params, ParamDoc, Params};
pub use roles::{Component, ExplorationPolicy, Mapper, Planner};
pub use types::*;

/// Version of the plugin interface, checked by abi_stable at load time: it is this
/// crate's package version (a 0.x minor bump is a breaking change).
pub const ABI_VERSION: &str = env!("CARGO_PKG_VERSION");
