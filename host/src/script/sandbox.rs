//! The sandbox every script runs in.
//!
//! The crate is built with rhai's `no_module` feature, so `import` does not exist
//! and no script can read a file; `eval` is disabled here; `print` and `debug` go to
//! the log sink, never to stdout. Each call into a script is bounded in operations
//! (so an endless loop ends that episode with an error, not the run), call depth,
//! expression depth and the sizes of strings, arrays and maps.
//!
//! rhai reports a limit it hits (operations, call depth, data sizes) with the
//! position of the outermost call only — a "system" error is re-positioned at
//! each function boundary, and a call from Rust has no position. So a call that
//! ends in such an error is run again on a [`tracing_engine`], which records the
//! position of every expression it evaluates ([`last_position`]): the last one
//! is where the limit was hit. Calls are deterministic, so the re-run stops at the
//! same place; tracing is several times slower, so only failed calls pay for it.

use std::cell::Cell;

use rhai::debugger::{DebuggerCommand, DebuggerEvent};
use rhai::{Engine, EvalAltResult, Position};

/// Bounds of one script call.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    pub max_operations: u64,
    pub max_call_levels: usize,
    pub max_expr_depth: usize,
    pub max_string_size: usize,
    pub max_array_size: usize,
    pub max_map_size: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_operations: 2_000_000,
            max_call_levels: 32,
            max_expr_depth: 64,
            max_string_size: 64 * 1024,
            max_array_size: 1_000_000,
            max_map_size: 10_000,
        }
    }
}

/// A sandboxed engine.
pub fn engine(limits: Limits) -> Engine {
    let mut e = Engine::new();
    e.set_max_operations(limits.max_operations)
        .set_max_call_levels(limits.max_call_levels)
        .set_max_expr_depths(limits.max_expr_depth, limits.max_expr_depth)
        .set_max_string_size(limits.max_string_size)
        .set_max_array_size(limits.max_array_size)
        .set_max_map_size(limits.max_map_size);
    e.disable_symbol("eval");
    e.on_print(|_| {});
    e.on_debug(|_, _, _| {});
    e
}

/// A sandboxed engine that records where it is (see the module doc).
pub fn tracing_engine(limits: Limits) -> Engine {
    let mut e = engine(limits);
    // Steps into every expression. The debugger API is marked volatile, not
    // deprecated. A function's exit is reported at the end of its body, which is
    // not where anything went wrong, so only steps count.
    #[allow(deprecated)]
    e.register_debugger(
        |_, d| d,
        |_, event, _, _, pos| {
            if matches!(event, DebuggerEvent::Step) && !pos.is_none() {
                LAST_POSITION.with(|c| c.set(pos));
            }
            Ok(DebuggerCommand::StepInto)
        },
    );
    e
}

thread_local! {
    /// The last position a tracing engine of this thread evaluated.
    static LAST_POSITION: Cell<Position> = const { Cell::new(Position::NONE) };
}

/// Runs `call` (on a [`tracing_engine`]) and returns the position of the last
/// expression it evaluated. A call runs on one thread from start to end, so the
/// thread's record is this call's.
pub fn last_position<R>(call: impl FnOnce() -> R) -> Position {
    LAST_POSITION.with(|c| c.set(Position::NONE));
    call();
    LAST_POSITION.with(|c| c.get())
}

/// Whether an error is one of the limits whose place rhai loses (see the module
/// doc), so that a traced re-run is worth it.
pub fn is_limit(e: &EvalAltResult) -> bool {
    let mut e = e;
    while let EvalAltResult::ErrorInFunctionCall(_, _, inner, _) = e {
        e = inner;
    }
    matches!(
        e,
        EvalAltResult::ErrorTooManyOperations(_)
            | EvalAltResult::ErrorStackOverflow(_)
            | EvalAltResult::ErrorDataTooLarge(..)
            | EvalAltResult::ErrorTooManyVariables(_)
    )
}
