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

//! A plugin's only dependency is this crate: `use navlab_plugin_api::prelude::*;`
//! brings the role traits, the types, the FFI slices and serde's derives. Because
//! serde arrives through this crate, a parameter struct names it:
//!
//! ```
//! use navlab_plugin_api::prelude::*;
//!
//! #[derive(Debug, Clone, Serialize, Deserialize)]
//! #[serde(crate = "navlab_plugin_api::serde", default, deny_unknown_fields)]
//! pub struct MyParams {
//!     pub threshold: f64,
//! }
//! impl Default for MyParams {
//!     fn default() -> Self {
//!         MyParams { threshold: 0.5 }
//!     }
//! }
//! impl Params for MyParams {
//!     const DOCS: &'static [ParamDoc] = &[("threshold", "float", "cells above it are goals")];
//! }
//! let p: MyParams = parse_params("my_mapper", "threshold = 0.7").unwrap();
//! assert_eq!(p.threshold, 0.7);
//! ```
//!
//! `docs/plugins.md` walks from an empty folder to a plugin compared in an
//! experiment; `navlab new mapper NAME` writes such a crate.

pub mod ffi;
pub mod params;
pub mod roles;
pub mod types;

pub use abi_stable;
pub use ffi::{ExplorationBox, MapperBox, PlannerBox, PluginMod, PluginMod_Ref};
pub use params::{concat_docs, parse_params, ParamDoc, Params};
pub use roles::{Component, ExplorationPolicy, Mapper, Planner};
pub use serde;
pub use toml;
pub use types::*;

/// Version of the plugin interface, checked by abi_stable at load time: it is this
/// crate's package version (a 0.x minor bump is a breaking change).
pub const ABI_VERSION: &str = env!("CARGO_PKG_VERSION");

/// Everything a plugin needs, in one `use`.
pub mod prelude {
    pub use crate::abi_stable::std_types::{ROption, RResult, RSlice, RStr, RString, RVec};
    pub use crate::export_plugin;
    pub use crate::params::{concat_docs, parse_params, ParamDoc, Params};
    pub use crate::roles::{Component, ExplorationPolicy, Mapper, Planner};
    pub use crate::types::*;
    pub use serde::{Deserialize, Serialize};
}
