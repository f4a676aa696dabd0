//! The sandbox every script runs in.
//!
//! The crate is built with rhai's `no_module` feature, so `import` does not exist
//! and no script can read a file; `eval` is disabled here; `print` and `debug` go to
//! the log sink, never to stdout. Each call into a script is bounded in operations
//! (so an endless loop ends that episode with an error, not the run), call depth,
//! expression depth and the sizes of strings, arrays and maps.

use rhai::Engine;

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
