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
    /// One line first (which library, both interface versions, what to do), then
    /// the differences, deduplicated and at most [`MAX_DETAIL_LINES`], one per line.
    #[error("{}", abi_message(.path, .host, .library, .details))]
    AbiMismatch {
        path: PathBuf,
        /// The host's navlab_plugin_api version.
        host: String,
        /// The interface version the library says it was built against.
        library: String,
        /// What differs, one entry per kind of difference (see [`summarise`]).
        details: Vec<String>,
    },
    #[error("{path}: the plugin's manifest call failed: {message}")]
    Manifest { path: PathBuf, message: String },
    #[error("{path}: {detail}")]
    Other { path: PathBuf, detail: String },
}

impl LoadError {
    /// The first line of the message: enough for a warning at the start of a run
    /// (`navlab plugins` prints the whole message).
    pub fn summary(&self) -> String {
        self.to_string()
            .lines()
            .next()
            .unwrap_or_default()
            .to_string()
    }
}

/// Most lines of details in an ABI mismatch message; the rest are counted.
pub const MAX_DETAIL_LINES: usize = 20;

fn abi_message(path: &Path, host: &str, library: &str, details: &[String]) -> String {
    let p = path.display();
    let mut out = if host == library {
        format!(
            "{p}: plugin ABI mismatch: the library says it uses navlab_plugin_api {library} like \
             the host, but its types differ (it was built against another copy of the plugin \
             API); rebuild the plugin against this host's plugin_api"
        )
    } else {
        format!(
            "{p}: plugin ABI mismatch: the host uses navlab_plugin_api {host}, the library was \
             built against {library}; rebuild the plugin against this host's plugin_api"
        )
    };
    for d in details {
        out.push_str("\n    ");
        out.push_str(d);
    }
    out
}

/// Deduplicates differences and caps them at [`MAX_DETAIL_LINES`] lines. Each
/// item is (what differs, where); a difference found in many places (a plugin
/// built against another plugin_api release differs in the package version of
/// every type) becomes one line naming the first place and counting the others.
pub fn summarise(items: impl IntoIterator<Item = (String, Option<String>)>) -> Vec<String> {
    let mut order: Vec<String> = Vec::new();
    let mut places: std::collections::HashMap<String, (Option<String>, usize)> =
        std::collections::HashMap::new();
    for (what, at) in items {
        match places.get_mut(&what) {
            Some((_, n)) => *n += 1,
            None => {
                places.insert(what.clone(), (at, 0));
                order.push(what);
            }
        }
    }
    let total = order.len();
    let mut out: Vec<String> = order
        .into_iter()
        .take(MAX_DETAIL_LINES)
        .map(|what| {
            let (at, more) = &places[&what];
            let at = at.as_ref().map(|a| format!(" at {a}")).unwrap_or_default();
            match more {
                0 => format!("{what}{at}"),
                1 => format!("{what}{at} (and 1 more place)"),
                n => format!("{what}{at} (and {n} more places)"),
            }
        })
        .collect();
    if total > MAX_DETAIL_LINES {
        out.push(format!("… {} more", total - MAX_DETAIL_LINES));
    }
    out
}

/// A loaded library: its root module and manifest.
#[derive(Clone)]
pub struct LoadedLibrary {
    pub path: PathBuf,
    pub module: PluginMod_Ref,
    pub manifest: Manifest,
}

impl LoadedLibrary {
    /// Whether this library's mapper `name` reads the colour image
    /// (`Mapper::READS_RGB`). A library built before it could say so, or one
    /// without that mapper, is taken to read it.
    pub fn mapper_reads_rgb(&self, name: &str) -> bool {
        self.module.mapper_reads_rgb().is_none_or(|f| {
            f(abi_stable::std_types::RStr::from_str(name))
                .into_option()
                .unwrap_or(true)
        })
    }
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
                library: header.version_strings().version.to_string(),
                details: header
                    .layout()
                    .and_then(abi_differences)
                    .unwrap_or_else(|| text_lines(&text.to_string())),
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
            library: "an unknown version".into(),
            details: text_lines(&detail.to_string()),
        },
        LibraryError::InvalidAbiHeader(h) => LoadError::AbiMismatch {
            path,
            host: ABI_VERSION.to_string(),
            library: "an unknown version".into(),
            details: vec![format!(
                "the library was built with an incompatible abi_stable (header {h:?})"
            )],
        },
        other => LoadError::Other {
            path,
            detail: text_lines(&other.to_string()).join("\n    "),
        },
    }
}

/// What differs between the host's root module and a library's, one entry per
/// mismatch: where (the field path from the root module) and what was expected
/// and found. abi_stable's own message opens with the full layouts of both root
/// modules, hundreds of lines in which the actual difference is easy to miss.
/// `None` when the layouts turn out compatible (then the caller falls back to
/// abi_stable's text). Summarised by [`summarise`].
fn abi_differences(library: &'static abi_stable::type_layout::TypeLayout) -> Option<Vec<String>> {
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
                    out.push((one_line(format!("{other:?}")), Some(at.clone())));
                    continue;
                }
            };
            let what = match ef {
                Some(ef) => format!(
                    "{what} differs: the host expects `{}`, the library has `{}`",
                    one_line(ef.expected),
                    one_line(ef.found)
                ),
                None => format!("{what} differs"),
            };
            out.push((what, Some(at.clone())));
        }
    }
    (!out.is_empty()).then(|| summarise(out))
}

/// abi_stable's own text, when there is nothing structured: its non-blank lines,
/// deduplicated and capped like the structured differences.
fn text_lines(s: &str) -> Vec<String> {
    summarise(
        s.lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .map(|l| (l.to_string(), None)),
    )
}

/// The root module's registered name, for messages.
pub fn interface_name() -> &'static str {
    <PluginMod_Ref as RootModule>::NAME
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What a plugin built against another plugin_api release produces: the same
    /// package-version difference at every type of the root module.
    #[test]
    fn abi_mismatch_says_it_in_one_line_then_deduplicated_capped_details() {
        let mut items: Vec<(String, Option<String>)> = (0..28)
            .map(|i| {
                (
                    "package version differs: the host expects `0.1.0`, the library has `0.1.1`"
                        .to_string(),
                    Some(format!("PluginMod > field_{i}")),
                )
            })
            .collect();
        items.extend((0..30).map(|i| (format!("size differs #{i}"), None)));
        let details = summarise(items);
        assert_eq!(details.len(), MAX_DETAIL_LINES + 1, "{details:#?}");
        assert_eq!(
            details[0],
            "package version differs: the host expects `0.1.0`, the library has `0.1.1` at \
             PluginMod > field_0 (and 27 more places)"
        );
        assert_eq!(details[MAX_DETAIL_LINES], "… 11 more");

        let e = LoadError::AbiMismatch {
            path: PathBuf::from("plugins/libmy_mapper.so"),
            host: "0.1.0".into(),
            library: "0.1.1".into(),
            details,
        };
        let msg = e.to_string();
        let first = msg.lines().next().unwrap();
        assert_eq!(first, e.summary());
        assert!(first.contains("plugins/libmy_mapper.so"), "{first}");
        assert!(
            first.contains("host uses navlab_plugin_api 0.1.0")
                && first.contains("built against 0.1.1")
                && first.contains("rebuild the plugin"),
            "{first}"
        );
        assert_eq!(msg.matches("package version differs").count(), 1, "{msg}");
        assert_eq!(msg.lines().count(), 1 + MAX_DETAIL_LINES + 1, "{msg}");
        assert!(msg.len() < 2000, "{} bytes:\n{msg}", msg.len());
    }
}
