//! Loading one plugin library.
//!
//! Each file is loaded once with `lib_header_from_path(..).init_root_module()`, not
//! `load_from_file`: abi_stable's `load_from_file` caches one module per interface
//! type, which would make every navlab plugin after the first resolve to the first.
//! Libraries are never unloaded (abi_stable leaks them by design).

use std::path::{Path, PathBuf};

use abi_stable::library::{
    lib_header_from_path, LibraryError, RootModule, ROOT_MODULE_LOADER_NAME_WITH_NUL,
};
use navlab_plugin_api::{Manifest, PluginMod_Ref, ABI_VERSION};

/// Why a file is not a usable navlab plugin.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    #[error("{path}: not a loadable shared library: {reason}")]
    NotALibrary { path: PathBuf, reason: String },
    #[error("{path}: not a navlab plugin (it exports no abi_stable root module; build it with `navlab_plugin_api::export_plugin!`)")]
    NotAPlugin { path: PathBuf },
    #[error("{path}: plugin interface version mismatch: the host uses navlab_plugin_api {host}, the library was built against {library}; rebuild the plugin against this host's plugin_api")]
    VersionMismatch {
        path: PathBuf,
        host: String,
        library: String,
    },
    #[error("{path}: plugin ABI mismatch (the library's types differ from the host's navlab_plugin_api {host}): {detail}")]
    AbiMismatch {
        path: PathBuf,
        host: String,
        detail: String,
    },
    #[error("{path}: the plugin's manifest call failed: {message}")]
    Manifest { path: PathBuf, message: String },
    #[error("{path}: {detail}")]
    Other { path: PathBuf, detail: String },
}

/// A loaded library: its root module and manifest.
#[derive(Clone)]
pub struct LoadedLibrary {
    pub path: PathBuf,
    pub module: PluginMod_Ref,
    pub manifest: Manifest,
}

impl std::fmt::Debug for LoadedLibrary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LoadedLibrary")
            .field("path", &self.path)
            .field("manifest", &self.manifest)
            .finish()
    }
}

/// Loads a plugin library file.
pub fn load(path: &Path) -> Result<LoadedLibrary, LoadError> {
    let p = path.to_path_buf();
    if !path.is_file() {
        return Err(LoadError::NotALibrary {
            path: p,
            reason: if path.exists() {
                "not a file".into()
            } else {
                "no such file".into()
            },
        });
    }
    // dlopen searches the library path for a name without a slash (`libx.so`)
    // instead of opening the file in the working directory; an absolute path is
    // always opened as given.
    let abs = std::path::absolute(path).unwrap_or_else(|_| p.clone());
    let path = abs.as_path();
    // Probe with libloading first so that "not a library" and "not a navlab plugin"
    // get messages of their own instead of abi_stable's generic ones.
    {
        // SAFETY: loading a library runs its initialisers; plugin folders are trusted
        // the way any executable code on the search path is.
        let lib =
            unsafe { libloading::Library::new(path) }.map_err(|e| LoadError::NotALibrary {
                path: p.clone(),
                reason: e.to_string(),
            })?;
        let sym: Result<libloading::Symbol<'_, *const u8>, _> =
            unsafe { lib.get(ROOT_MODULE_LOADER_NAME_WITH_NUL.as_bytes()) };
        if sym.is_err() {
            return Err(LoadError::NotAPlugin { path: p });
        }
    }
    let header = lib_header_from_path(path).map_err(|e| classify(&p, e))?;
    let module = header
        .init_root_module::<PluginMod_Ref>()
        .map_err(|e| match e {
            // abi_stable hands the layout report over as text; check again for the
            // structured errors, to say just what differs.
            LibraryError::AbiInstability(text) => LoadError::AbiMismatch {
                path: p.clone(),
                host: ABI_VERSION.to_string(),
                detail: header
                    .layout()
                    .and_then(abi_differences)
                    .unwrap_or_else(|| first_lines(&text.to_string(), 12)),
            },
            e => classify(&p, e),
        })?;
    let manifest = match (module.manifest())() {
        abi_stable::std_types::RResult::ROk(m) => m,
        abi_stable::std_types::RResult::RErr(e) => {
            return Err(LoadError::Manifest {
                path: p,
                message: e.to_string(),
            })
        }
    };
    Ok(LoadedLibrary {
        path: p,
        module,
        manifest,
    })
}

fn classify(path: &Path, e: LibraryError) -> LoadError {
    let path = path.to_path_buf();
    match e {
        LibraryError::OpenError { err, .. } => LoadError::NotALibrary {
            path,
            reason: err.to_string(),
        },
        LibraryError::GetSymbolError { .. } => LoadError::NotAPlugin { path },
        LibraryError::IncompatibleVersionNumber { actual_version, .. } => {
            LoadError::VersionMismatch {
                path,
                host: ABI_VERSION.to_string(),
                library: actual_version.to_string(),
            }
        }
        LibraryError::ParseVersionError(v) => LoadError::VersionMismatch {
            path,
            host: ABI_VERSION.to_string(),
            library: format!("an unparsable version ({v})"),
        },
        LibraryError::AbiInstability(detail) => LoadError::AbiMismatch {
            path,
            host: ABI_VERSION.to_string(),
            detail: first_lines(&detail.to_string(), 12),
        },
        LibraryError::InvalidAbiHeader(h) => LoadError::AbiMismatch {
            path,
            host: ABI_VERSION.to_string(),
            detail: format!("the library was built with an incompatible abi_stable (header {h:?})"),
        },
        other => LoadError::Other {
            path,
            detail: first_lines(&other.to_string(), 12),
        },
    }
}

/// What differs between the host's root module and a library's, one entry per
/// mismatch: where (the field path from the root module) and what was expected
/// and found. abi_stable's own message opens with the full layouts of both root
/// modules, hundreds of lines in which the actual difference is easy to miss.
/// `None` when the layouts turn out compatible (then the caller falls back to
/// abi_stable's text).
fn abi_differences(library: &'static abi_stable::type_layout::TypeLayout) -> Option<String> {
    use abi_stable::abi_stability::abi_checking::{
        check_layout_compatibility, AbiInstability as AI,
    };
    use abi_stable::type_layout::TLFieldOrFunction;
    use abi_stable::StableAbi;

    let errors = check_layout_compatibility(<PluginMod_Ref as StableAbi>::LAYOUT, library).err()?;
    let one_line = |s: String| -> String {
        let s = s.split_whitespace().collect::<Vec<_>>().join(" ");
        if s.chars().count() > 160 {
            s.chars().take(160).collect::<String>() + "…"
        } else {
            s
        }
    };
    let mut out = Vec::new();
    for err in errors.errors.iter() {
        let path: Vec<String> = err
            .stack_trace
            .iter()
            .map(|ef| match &ef.found {
                // Tuple-like fields (a PrefixRef's pointer) are named by index;
                // the type says more than `0`.
                TLFieldOrFunction::Field(f) if f.name().parse::<usize>().is_ok() => {
                    f.full_type().to_string()
                }
                TLFieldOrFunction::Field(f) => format!("{}: {}", f.name(), f.full_type()),
                TLFieldOrFunction::Function(f) => one_line(f.to_string()),
            })
            .collect();
        let at = if path.is_empty() {
            "the root module".to_string()
        } else {
            path.join(" > ")
        };
        for ai in err.errs.iter() {
            let (what, ef) = match ai {
                AI::Name(v) => ("type", v.display_str()),
                AI::Package(v) => ("declaring package", v.display_str()),
                AI::PackageVersion(v) => ("package version", v.display_str()),
                AI::Size(v) => ("size", v.display_str()),
                AI::Alignment(v) => ("alignment", v.display_str()),
                AI::FieldCountMismatch(v) => ("field count", v.display_str()),
                AI::UnexpectedField(v) => ("field", v.display_str()),
                AI::MismatchedPrefixSize(v) => ("prefix size", v.display_str()),
                AI::MismatchedPrimitive(v) => ("primitive", v.debug_str()),
                AI::TLDataDiscriminant(v) => ("kind of type", v.debug_str()),
                AI::NonZeroness(v) => ("non-zeroness", v.display_str()),
                AI::GenericParamCount(v) => ("generic parameters", v.display_str()),
                other => {
                    out.push(format!("at {at}: {}", one_line(format!("{other:?}"))));
                    continue;
                }
            };
            match ef {
                Some(ef) => out.push(format!(
                    "at {at}: {what} differs: the host expects `{}`, the library has `{}`",
                    one_line(ef.expected),
                    one_line(ef.found)
                )),
                None => out.push(format!("at {at}: {what} differs")),
            }
        }
    }
    (!out.is_empty()).then(|| out.join("; "))
}

fn first_lines(s: &str, n: usize) -> String {
    let lines: Vec<&str> = s.lines().filter(|l| !l.trim().is_empty()).collect();
    let mut out = lines
        .iter()
        .take(n)
        .copied()
        .collect::<Vec<_>>()
        .join(" | ");
    if lines.len() > n {
        out.push_str(" | …");
    }
    out
}

/// The root module's registered name, for messages.
pub fn interface_name() -> &'static str {
    <PluginMod_Ref as RootModule>::NAME
}
