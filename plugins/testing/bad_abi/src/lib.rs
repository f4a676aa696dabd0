//! `navlab_test_bad_abi` — a test fixture: a library that claims the host's plugin
//! interface version (0.1.0) but whose root module has a different layout.
//!
//! Its `PluginMod` has the host's BASE_NAME, NAME and version, but `manifest`
//! returns a plain `u32` instead of `RResult<Manifest, PluginError>` — the kind of
//! change a plugin built against an edited copy of plugin_api would carry. The
//! version check passes and abi_stable's layout check must refuse it, so the host
//! reports an ABI mismatch and never calls into the library.
//!
//! abi_stable identifies a type by its name *and* the package that declares it,
//! and stops comparing a type at the first of those that differs: what the host
//! reports for this library is that `PluginMod` is declared by
//! `navlab_test_bad_abi`, not `navlab_plugin_api`. The wrong field type is there so
//! that the library would be refused even if the packages matched.

#![allow(non_camel_case_types, non_local_definitions)]

use abi_stable::library::RootModule;
use abi_stable::prefix_type::PrefixTypeTrait;
use abi_stable::sabi_types::VersionStrings;
use abi_stable::std_types::{RResult, RStr};
use abi_stable::StableAbi;
use abi_stable::{declare_root_module_statics, export_root_module};
use navlab_plugin_api::{ExplorationBox, MapperBox, PlannerBox, PluginError};

#[repr(C)]
#[derive(StableAbi)]
#[sabi(kind(Prefix(prefix_ref = PluginMod_Ref)))]
#[sabi(missing_field(panic))]
pub struct PluginMod {
    /// The host's is `extern "C" fn() -> RResult<Manifest, PluginError>`.
    pub manifest: extern "C" fn() -> u32,
    pub new_mapper: extern "C" fn(RStr<'_>, RStr<'_>) -> RResult<MapperBox, PluginError>,
    pub new_exploration: extern "C" fn(RStr<'_>, RStr<'_>) -> RResult<ExplorationBox, PluginError>,
    #[sabi(last_prefix_field)]
    pub new_planner: extern "C" fn(RStr<'_>, RStr<'_>) -> RResult<PlannerBox, PluginError>,
}

impl RootModule for PluginMod_Ref {
    declare_root_module_statics! {PluginMod_Ref}
    const BASE_NAME: &'static str = "navlab_plugin";
    const NAME: &'static str = "navlab_plugin";
    // The host's interface version, so that only the layout differs.
    const VERSION_STRINGS: VersionStrings = VersionStrings::new(navlab_plugin_api::ABI_VERSION);
}

fn refused() -> PluginError {
    PluginError::failed("navlab_test_bad_abi is a load-failure fixture and has no components")
}

extern "C" fn manifest() -> u32 {
    0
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
