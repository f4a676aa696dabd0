//! The boundary itself: abi_stable trait objects for the three roles, the guards
//! that turn panics into errors, the root module, and [`export_plugin!`].
//!
//! abi_stable aborts the process when a panic unwinds across an `extern "C"`
//! function. Every call from the host into a plugin therefore goes through a
//! [`Guarded`] wrapper that runs the plugin's code under `catch_unwind` and returns
//! [`ErrorKind::Panicked`] instead.

// abi_stable's derives name generated types `Foo_Ref`, `Foo_TO` and emit impls the
// newer lints dislike; neither is ours to change.
#![allow(non_camel_case_types, non_local_definitions)]

use std::panic::{catch_unwind, AssertUnwindSafe};

use abi_stable::library::RootModule;
use abi_stable::prefix_type::PrefixTypeTrait;
use abi_stable::sabi_trait;
use abi_stable::sabi_types::VersionStrings;
use abi_stable::std_types::{RBox, ROption, RResult, RStr, RString, RVec};
use abi_stable::{declare_root_module_statics, package_version_strings, StableAbi};

use crate::params::{default_values, parse_params, Params};
use crate::roles::{Component, ExplorationPolicy, Mapper, Planner};
use crate::types::*;

/// FFI face of [`Mapper`].
#[sabi_trait]
pub trait MapperFfi: Send {
    fn reset(&mut self, episode: &EpisodeInfo) -> RResult<(), PluginError>;
    fn update(&mut self, obs: &Observation<'_>) -> RResult<(), PluginError>;
    fn map(&self) -> RResult<MapView<'_>, PluginError>;
}

/// FFI face of [`ExplorationPolicy`].
#[sabi_trait]
pub trait ExplorationFfi: Send {
    fn reset(&mut self, episode: &EpisodeInfo) -> RResult<(), PluginError>;
    fn propose(
        &mut self,
        map: &MapView<'_>,
        agent: &AgentState,
    ) -> RResult<RVec<Frontier>, PluginError>;
    fn reject(&mut self, frontier: &Frontier) -> RResult<(), PluginError>;
}

/// FFI face of [`Planner`].
#[sabi_trait]
pub trait PlannerFfi: Send {
    fn reset(&mut self, episode: &EpisodeInfo) -> RResult<(), PluginError>;
    fn plan(
        &mut self,
        map: &MapView<'_>,
        agent: &AgentState,
        goal: &Goal,
    ) -> RResult<Plan, PluginError>;
}

pub type MapperBox = MapperFfi_TO<'static, RBox<()>>;
pub type ExplorationBox = ExplorationFfi_TO<'static, RBox<()>>;
pub type PlannerBox = PlannerFfi_TO<'static, RBox<()>>;

/// Runs `f`, turning a panic into an [`ErrorKind::Panicked`] error that carries the
/// panic message.
pub fn guard<T>(what: &str, f: impl FnOnce() -> Result<T, PluginError>) -> RResult<T, PluginError> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r.into(),
        Err(payload) => {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a non-string panic payload".into());
            RResult::RErr(PluginError::new(
                ErrorKind::Panicked,
                format!("{what} panicked: {msg}"),
            ))
        }
    }
}

/// A component behind the boundary: every call is guarded.
pub struct Guarded<T>(pub T);

impl<T: Mapper> MapperFfi for Guarded<T> {
    fn reset(&mut self, episode: &EpisodeInfo) -> RResult<(), PluginError> {
        guard(T::NAME, || self.0.reset(episode))
    }
    fn update(&mut self, obs: &Observation<'_>) -> RResult<(), PluginError> {
        guard(T::NAME, || self.0.update(obs))
    }
    fn map(&self) -> RResult<MapView<'_>, PluginError> {
        guard(T::NAME, || Ok(self.0.map()))
    }
}

impl<T: ExplorationPolicy> ExplorationFfi for Guarded<T> {
    fn reset(&mut self, episode: &EpisodeInfo) -> RResult<(), PluginError> {
        guard(T::NAME, || self.0.reset(episode))
    }
    fn propose(
        &mut self,
        map: &MapView<'_>,
        agent: &AgentState,
    ) -> RResult<RVec<Frontier>, PluginError> {
        guard(T::NAME, || self.0.propose(map, agent))
    }
    fn reject(&mut self, frontier: &Frontier) -> RResult<(), PluginError> {
        guard(T::NAME, || {
            self.0.reject(frontier);
            Ok(())
        })
    }
}

impl<T: Planner> PlannerFfi for Guarded<T> {
    fn reset(&mut self, episode: &EpisodeInfo) -> RResult<(), PluginError> {
        guard(T::NAME, || self.0.reset(episode))
    }
    fn plan(
        &mut self,
        map: &MapView<'_>,
        agent: &AgentState,
        goal: &Goal,
    ) -> RResult<Plan, PluginError> {
        guard(T::NAME, || self.0.plan(map, agent, goal))
    }
}

fn build<T: Component>(params: &str) -> Result<T, PluginError> {
    let p: T::Params = parse_params(T::NAME, params)?;
    T::new(p)
}

pub fn make_mapper<T: Mapper>(params: &str) -> Result<MapperBox, PluginError> {
    let c = build::<T>(params)?;
    Ok(MapperFfi_TO::from_value(
        Guarded(c),
        abi_stable::sabi_trait::TD_Opaque,
    ))
}

pub fn make_exploration<T: ExplorationPolicy>(params: &str) -> Result<ExplorationBox, PluginError> {
    let c = build::<T>(params)?;
    Ok(ExplorationFfi_TO::from_value(
        Guarded(c),
        abi_stable::sabi_trait::TD_Opaque,
    ))
}

pub fn make_planner<T: Planner>(params: &str) -> Result<PlannerBox, PluginError> {
    let c = build::<T>(params)?;
    Ok(PlannerFfi_TO::from_value(
        Guarded(c),
        abi_stable::sabi_trait::TD_Opaque,
    ))
}

/// The manifest entry of one component.
pub fn component_info<T: Component>(role: Role) -> ComponentInfo {
    let defaults = default_values::<T::Params>();
    let params = <T::Params as Params>::DOCS
        .iter()
        .zip(defaults)
        .map(|((name, kind, doc), (_, default))| ParamDoc {
            name: RString::from(*name),
            kind: RString::from(*kind),
            default: RString::from(default),
            doc: RString::from(*doc),
        })
        .collect();
    ComponentInfo {
        name: RString::from(T::NAME),
        role,
        description: RString::from(T::DESCRIPTION),
        params,
    }
}

/// What [`export_plugin!`] generates for a library: its identity and constructors.
pub trait PluginDef: 'static {
    const NAME: &'static str;
    const VERSION: &'static str;
    const DESCRIPTION: &'static str;
    fn components() -> Vec<ComponentInfo>;
    fn new_mapper(name: &str, params: &str) -> Option<Result<MapperBox, PluginError>>;
    fn new_exploration(name: &str, params: &str) -> Option<Result<ExplorationBox, PluginError>>;
    fn new_planner(name: &str, params: &str) -> Option<Result<PlannerBox, PluginError>>;
    /// [`crate::Mapper::READS_RGB`] of the mapper called `name`, `None` when
    /// there is none.
    fn mapper_reads_rgb(name: &str) -> Option<bool>;
}

/// The root module of a plugin library.
#[repr(C)]
#[derive(StableAbi)]
#[sabi(kind(Prefix(prefix_ref = PluginMod_Ref)))]
#[sabi(missing_field(panic))]
pub struct PluginMod {
    pub manifest: extern "C" fn() -> RResult<Manifest, PluginError>,
    pub new_mapper: extern "C" fn(RStr<'_>, RStr<'_>) -> RResult<MapperBox, PluginError>,
    pub new_exploration: extern "C" fn(RStr<'_>, RStr<'_>) -> RResult<ExplorationBox, PluginError>,
    /// New fields go after this one, so that libraries built against an older
    /// interface keep loading.
    #[sabi(last_prefix_field)]
    pub new_planner: extern "C" fn(RStr<'_>, RStr<'_>) -> RResult<PlannerBox, PluginError>,
    /// Whether the named mapper reads the colour image ([`crate::Mapper::READS_RGB`];
    /// `RNone` when the library has no mapper of that name). Missing in
    /// libraries built before it: the host then assumes it does.
    #[sabi(missing_field(option))]
    pub mapper_reads_rgb: extern "C" fn(RStr<'_>) -> ROption<bool>,
}

impl RootModule for PluginMod_Ref {
    declare_root_module_statics! {PluginMod_Ref}
    const BASE_NAME: &'static str = "navlab_plugin";
    const NAME: &'static str = "navlab_plugin";
    const VERSION_STRINGS: VersionStrings = package_version_strings!();
}

fn unknown(role: Role, name: &str, components: &[ComponentInfo]) -> PluginError {
    let known: Vec<&str> = components
        .iter()
        .filter(|c| c.role == role)
        .map(|c| c.name.as_str())
        .collect();
    PluginError::new(
        ErrorKind::UnknownComponent,
        format!(
            "no {} named `{name}` in this library; it has: {}",
            role.name(),
            if known.is_empty() {
                "none".to_string()
            } else {
                known.join(", ")
            }
        ),
    )
}

extern "C" fn manifest_impl<P: PluginDef>() -> RResult<Manifest, PluginError> {
    guard(P::NAME, || {
        Ok(Manifest {
            name: RString::from(P::NAME),
            version: RString::from(P::VERSION),
            description: RString::from(P::DESCRIPTION),
            components: P::components().into(),
        })
    })
}

extern "C" fn new_mapper_impl<P: PluginDef>(
    name: RStr<'_>,
    params: RStr<'_>,
) -> RResult<MapperBox, PluginError> {
    guard(P::NAME, || {
        P::new_mapper(name.as_str(), params.as_str())
            .unwrap_or_else(|| Err(unknown(Role::Mapper, name.as_str(), &P::components())))
    })
}

extern "C" fn new_exploration_impl<P: PluginDef>(
    name: RStr<'_>,
    params: RStr<'_>,
) -> RResult<ExplorationBox, PluginError> {
    guard(P::NAME, || {
        P::new_exploration(name.as_str(), params.as_str())
            .unwrap_or_else(|| Err(unknown(Role::Exploration, name.as_str(), &P::components())))
    })
}

extern "C" fn mapper_reads_rgb_impl<P: PluginDef>(name: RStr<'_>) -> ROption<bool> {
    P::mapper_reads_rgb(name.as_str()).into()
}

extern "C" fn new_planner_impl<P: PluginDef>(
    name: RStr<'_>,
    params: RStr<'_>,
) -> RResult<PlannerBox, PluginError> {
    guard(P::NAME, || {
        P::new_planner(name.as_str(), params.as_str())
            .unwrap_or_else(|| Err(unknown(Role::Planner, name.as_str(), &P::components())))
    })
}

/// The root module of the library described by `P` (what the exported header
/// hands to the host; also usable in a plugin's own tests through
/// `PluginMod_Ref::load_module_with`).
pub fn root_module<P: PluginDef>() -> PluginMod_Ref {
    PluginMod {
        manifest: manifest_impl::<P>,
        new_mapper: new_mapper_impl::<P>,
        new_exploration: new_exploration_impl::<P>,
        new_planner: new_planner_impl::<P>,
        mapper_reads_rgb: mapper_reads_rgb_impl::<P>,
    }
    .leak_into_prefix()
}

/// The symbol abi_stable looks up in a library (checked against abi_stable's own
/// constant by a test, since `#[export_name]` needs a literal).
#[doc(hidden)]
pub const LIB_HEADER_SYMBOL: &str = "_1as_0lib_1header_0root_bmodule_bloader";

/// Exports a plugin library: its description and its components by role.
///
/// ```ignore
/// navlab_plugin_api::export_plugin! {
///     description: "Frontier-based exploration (Yamauchi 1997)",
///     mappers: [],
///     explorations: [Frontier],
///     planners: [],
/// }
/// ```
#[macro_export]
macro_rules! export_plugin {
    (
        description: $desc:expr,
        mappers: [$($m:ty),* $(,)?],
        explorations: [$($e:ty),* $(,)?],
        planners: [$($p:ty),* $(,)?] $(,)?
    ) => {
        /// This library's plugin definition (generated by `export_plugin!`).
        pub struct NavlabPlugin;

        impl $crate::ffi::PluginDef for NavlabPlugin {
            const NAME: &'static str = env!("CARGO_PKG_NAME");
            const VERSION: &'static str = env!("CARGO_PKG_VERSION");
            const DESCRIPTION: &'static str = $desc;
            fn components() -> Vec<$crate::ComponentInfo> {
                #[allow(unused_mut)]
                let mut v = Vec::new();
                $( v.push($crate::ffi::component_info::<$m>($crate::Role::Mapper)); )*
                $( v.push($crate::ffi::component_info::<$e>($crate::Role::Exploration)); )*
                $( v.push($crate::ffi::component_info::<$p>($crate::Role::Planner)); )*
                v
            }
            #[allow(unused_variables)]
            fn new_mapper(name: &str, params: &str)
                -> Option<Result<$crate::MapperBox, $crate::PluginError>> {
                $( if name == <$m as $crate::Component>::NAME {
                    return Some($crate::ffi::make_mapper::<$m>(params));
                } )*
                None
            }
            #[allow(unused_variables)]
            fn new_exploration(name: &str, params: &str)
                -> Option<Result<$crate::ExplorationBox, $crate::PluginError>> {
                $( if name == <$e as $crate::Component>::NAME {
                    return Some($crate::ffi::make_exploration::<$e>(params));
                } )*
                None
            }
            #[allow(unused_variables)]
            fn mapper_reads_rgb(name: &str) -> Option<bool> {
                $( if name == <$m as $crate::Component>::NAME {
                    return Some(<$m as $crate::Mapper>::READS_RGB);
                } )*
                None
            }
            #[allow(unused_variables)]
            fn new_planner(name: &str, params: &str)
                -> Option<Result<$crate::PlannerBox, $crate::PluginError>> {
                $( if name == <$p as $crate::Component>::NAME {
                    return Some($crate::ffi::make_planner::<$p>(params));
                } )*
                None
            }
        }

        /// The header abi_stable's loader looks for.
        #[doc(hidden)]
        #[export_name = "_1as_0lib_1header_0root_bmodule_bloader"]
        pub static NAVLAB_LIB_HEADER: $crate::abi_stable::library::LibHeader = {
            extern "C" fn erased_root() -> $crate::abi_stable::library::RootModuleResult {
                $crate::abi_stable::library::__call_root_module_loader(
                    $crate::ffi::root_module::<NavlabPlugin>,
                )
            }
            unsafe {
                $crate::abi_stable::library::LibHeader::from_constructor::<$crate::PluginMod_Ref>(
                    erased_root,
                    $crate::abi_stable::library::CheckTypeLayout::Yes,
                )
            }
        };
    };
}

#[cfg(test)]
mod tests {
    #[test]
    fn header_symbol_is_abi_stables() {
        assert_eq!(
            super::LIB_HEADER_SYMBOL,
            abi_stable::library::ROOT_MODULE_LOADER_NAME
        );
    }
}
