//! Finding and starting ONNX Runtime.
//!
//! `ort` is built with `load-dynamic`: nothing is linked at build time and the
//! shared library is opened at run time. Which one:
//!
//! 1. `$ORT_DYLIB_PATH`, when set (it is an error if that file does not exist);
//! 2. else the path recorded by `scripts/setup.sh` in the checkout's
//!    `.navlab/onnxruntime-path` (the library of the project-local `.venv`; it is an
//!    error if the recorded file has gone) — so a venv never has to be activated;
//! 3. else the pip package `onnxruntime` of `python3`: `capi/libonnxruntime.so*` in
//!    the package folder (the 1.32.0 wheel ships `libonnxruntime.so.1.32.0`).
//!
//! If neither is there, the error says how to install it ([`INSTALL_HINT`]).
//! [`find_library`] is the discovery as a pure function (the environment and the
//! Python answer injected), [`library_path`] runs it on the real ones.
//!
//! ONNX Runtime has one environment per process, and `ort` keeps it global;
//! [`environment`] builds it once (`OnceLock`) and every session of the process
//! shares it. A failure is kept too: the process will not find the library later.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use ort::environment::Environment;
use ort::session::Session;

/// The ONNX Runtime release the plugin is built and tested against.
pub const ORT_VERSION: &str = "1.32.0";

/// How to get ONNX Runtime.
pub const INSTALL_HINT: &str = "run `scripts/setup.sh` in the navlab checkout (a project-local \
     venv; works where the system Python refuses pip, PEP 668), or `pip install \
     onnxruntime==1.32.0` into the python3 on PATH, or set ORT_DYLIB_PATH to the path of a \
     libonnxruntime shared library";

/// Where `scripts/setup.sh` records the library it installed (this checkout's
/// `.navlab/onnxruntime-path`, found from where the plugin was built).
pub fn record_file() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../.navlab/onnxruntime-path")
}

/// The environment variable naming the library explicitly.
pub const ENV_VAR: &str = "ORT_DYLIB_PATH";

/// The discovery (see the module doc) given the value of `$ORT_DYLIB_PATH` and a
/// way to ask Python for the `onnxruntime` package folder (called only when the
/// variable is unset or empty).
pub fn find_library(
    env_value: Option<&OsStr>,
    python_package_dir: impl FnOnce() -> Result<PathBuf, String>,
) -> Result<PathBuf, String> {
    find_library_with(env_value, None, python_package_dir)
}

/// [`find_library`] with the record of `scripts/setup.sh`: its file and contents,
/// if the file exists.
pub fn find_library_with(
    env_value: Option<&OsStr>,
    record: Option<(&Path, &str)>,
    python_package_dir: impl FnOnce() -> Result<PathBuf, String>,
) -> Result<PathBuf, String> {
    if env_value.filter(|v| !v.is_empty()).is_none() {
        if let Some((file, text)) = record {
            let p = PathBuf::from(text.trim());
            return if !text.trim().is_empty() && p.is_file() {
                Ok(p)
            } else {
                Err(format!(
                    "ONNX Runtime not found: {} names {:?}, which is not a file (was .venv \
                     removed?); rerun `scripts/setup.sh`, or delete the record to use python3's \
                     package, or set {ENV_VAR}",
                    file.display(),
                    text.trim()
                ))
            };
        }
    }
    if let Some(v) = env_value.filter(|v| !v.is_empty()) {
        let p = PathBuf::from(v);
        return if p.is_file() {
            Ok(p)
        } else {
            Err(format!(
                "{ENV_VAR} is set to {}, but there is no such file; {INSTALL_HINT}",
                p.display()
            ))
        };
    }
    let dir = python_package_dir().map_err(|why| {
        format!("ONNX Runtime not found: {ENV_VAR} is not set and {why}; {INSTALL_HINT}")
    })?;
    let capi = dir.join("capi");
    library_in(&capi).ok_or_else(|| {
        format!(
            "ONNX Runtime not found: {ENV_VAR} is not set and the onnxruntime package at {} \
             has no capi/libonnxruntime.so*; {INSTALL_HINT}",
            dir.display()
        )
    })
}

/// `libonnxruntime.so*` in `dir` (not the providers' libraries), the highest name
/// first when there are several.
fn library_in(dir: &Path) -> Option<PathBuf> {
    let mut found: Vec<PathBuf> = std::fs::read_dir(dir)
        .ok()?
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| {
            p.is_file()
                && p.file_name().and_then(|n| n.to_str()).is_some_and(|n| {
                    n == "libonnxruntime.so" || n.starts_with("libonnxruntime.so.")
                })
        })
        .collect();
    found.sort();
    found.pop()
}

/// The `onnxruntime` package folder of `python3`.
pub fn python_package_dir() -> Result<PathBuf, String> {
    let out = Command::new("python3")
        .args([
            "-c",
            "import onnxruntime, os; print(os.path.dirname(onnxruntime.__file__))",
        ])
        .output()
        .map_err(|e| format!("python3 could not be run ({e})"))?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        let last = err.lines().last().unwrap_or("").trim().to_string();
        return Err(format!(
            "python3 cannot import onnxruntime ({})",
            if last.is_empty() {
                format!("exit status {}", out.status)
            } else {
                last
            }
        ));
    }
    let dir = String::from_utf8_lossy(&out.stdout).trim().to_string();
    if dir.is_empty() {
        return Err("python3 printed no onnxruntime folder".into());
    }
    Ok(PathBuf::from(dir))
}

/// The ONNX Runtime library of this process (see the module doc).
pub fn library_path() -> Result<PathBuf, String> {
    let file = record_file();
    let text = std::fs::read_to_string(&file).ok();
    find_library_with(
        std::env::var_os(ENV_VAR).as_deref(),
        text.as_deref().map(|t| (file.as_path(), t)),
        python_package_dir,
    )
}

static ENVIRONMENT: OnceLock<Result<Environment, String>> = OnceLock::new();

/// The process's ONNX Runtime environment, loading the library on first use.
pub fn environment() -> Result<&'static Environment, String> {
    ENVIRONMENT
        .get_or_init(|| {
            let path = library_path()?;
            let builder = ort::init_from(&path).map_err(|e| {
                format!(
                    "cannot load ONNX Runtime from {}: {e}; {INSTALL_HINT}",
                    path.display()
                )
            })?;
            builder
                .with_name("navlab")
                .build()
                .map_err(|e| format!("ONNX Runtime ({}) failed to start: {e}", path.display()))
        })
        .as_ref()
        .map_err(Clone::clone)
}

/// A session of the model at `path` with `threads` intra-op threads (and one
/// inter-op thread: nodes run in sequence). Errors name the file and carry ONNX
/// Runtime's message.
pub fn session(path: &Path, threads: usize) -> Result<Session, String> {
    let env = environment()?;
    let fail = |e: String| format!("ONNX Runtime cannot load {}: {e}", path.display());
    Session::builder(env)
        .map_err(|e| fail(e.to_string()))?
        .with_intra_threads(threads)
        .map_err(|e| fail(e.to_string()))?
        .with_inter_threads(1)
        .map_err(|e| fail(e.to_string()))?
        .commit_from_file(path)
        .map_err(|e| fail(e.to_string()))
}
