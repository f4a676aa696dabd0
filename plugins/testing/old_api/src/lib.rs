//! `navlab_test_old_api` — a test fixture: a library whose root module claims an
//! older navlab plugin interface.
//!
//! The root module mirrors `navlab_plugin_api::PluginMod` (same BASE_NAME and NAME,
//! same fields of the same types) but its `VERSION_STRINGS` is this crate's own
//! package version, 0.0.7, where the host expects 0.1.0. abi_stable checks the
//! version before the layout, so the host must report a version mismatch naming
//! both numbers — the situation of a plugin built against an old plugin_api.
//!
//! It has a real abi_stable header, so it is *not* the "not a plugin" case (that is
//! `navlab_test_no_header`). Its functions are never reached by a conforming host;
//! they answer with errors in case one calls them anyway.

// abi_stable's derives name generated types `Foo_Ref` and emit impls the newer
// lints dislike.
#![allow(non_camel_case_types, non_local_definitions)]

use abi_stable::library::RootModule;
use abi_stable::prefix_type::PrefixTypeTrait;
use abi_stable::sabi_types::VersionStrings;
use abi_stable::std_types::{RResult, RStr};
use abi_stable::StableAbi;
use abi_stable::{declare_root_module_statics, export_root_module, package_version_strings};
use navlab_plugin_api::{ExplorationBox, Manifest, MapperBox, PlannerBox, PluginError};

/// The root module, field for field the host's `PluginMod`.
#[repr(C)]
#[derive(StableAbi)]
#[sabi(kind(Prefix(prefix_ref = PluginMod_Ref)))]
#[sabi(missing_field(panic))]
pub struct PluginMod {
    pub manifest: extern "C" fn() -> RResult<Manifest, PluginError>,
    pub new_mapper: extern "C" fn(RStr<'_>, RStr<'_>) -> RResult<MapperBox, PluginError>,
    pub new_exploration: extern "C" fn(RStr<'_>, RStr<'_>) -> RResult<ExplorationBox, PluginError>,
    #[sabi(last_prefix_field)]
    pub new_planner: extern "C" fn(RStr<'_>, RStr<'_>) -> RResult<PlannerBox, PluginError>,
}

impl RootModule for PluginMod_Ref {
    declare_root_module_statics! {PluginMod_Ref}
    const BASE_NAME: &'static str = "navlab_plugin";
    const NAME: &'static str = "navlab_plugin";
    // This crate's version (0.0.7), not navlab_plugin_api's: the whole point.
    const VERSION_STRINGS: VersionStrings = package_version_strings!();
}

fn refused() -> PluginError {
    PluginError::failed("navlab_test_old_api is a load-failure fixture and has no components")
}

extern "C" fn manifest() -> RResult<Manifest, PluginError> {
    RResult::RErr(refused())
}

extern "C" fn new_mapper(_: RStr<'_>, _: RStr<'_>) -> RResult<MapperBox, PluginError> {
    RResult::RErr(refused())
}

extern "C" fn new_exploration(_: RStr<'_>, _: RStr<'_>) -> RResult<ExplorationBox, PluginError> {
    RResult::RErr(refused())
}

extern "C" fn new_planner(_: RStr<'_>, _: RStr<'_>) -> RResult<PlannerBox, PluginError> {
    RResult::RErr(refused())
}

#[export_root_module]
pub fn root_module() -> PluginMod_Ref {
    PluginMod {
        manifest,
        new_mapper,
        new_exploration,
        new_planner,
    }
    .leak_into_prefix()
}
