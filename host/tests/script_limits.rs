//! Goal scripts that hit a sandbox limit, or return the wrong thing, fail with an
//! error that names the script, the line and column of the offending code, and the
//! limit that stopped it with its value (issue 8, hardening item 1).
//!
//! The fixtures run under the default limits — the ones `navlab run` uses — so
//! these are the messages a user sees.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use navlab::script::sandbox::Limits;
use navlab::script::{CloseView, DecisionState, GoalPolicy, MapSnapshot, Memory, ScriptError};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/fixtures/scripts/goal_policies")
        .join(name)
}

fn state() -> DecisionState {
    DecisionState {
        goal: "mug".into(),
        goal_class: 0,
        step: 0,
        pose: [0.0; 3],
        reason: "start".into(),
        current: "none".into(),
        explored_fraction: 0.0,
        explored_m2: 0.0,
        frontiers: vec![],
        detections: vec![],
        class_names: Arc::new(vec!["mug".into()]),
        map: Arc::new(MapSnapshot::owned(4, 4, 0.5, [0.0, 0.0], 1, vec![0.0; 16])),
        params: rhai::Map::new(),
        memory: Memory::default(),
        hfov_deg: 79.0,
        close_view: Some(Arc::new(CloseView::new(4, 4, 0.5, [0.0, 0.0]))),
    }
}

/// Runs a fixture's `decide` once; it must fail.
fn fail(name: &str) -> ScriptError {
    let policy = GoalPolicy::load(&fixture(name)).unwrap();
    match policy.decide(state()) {
        Ok(d) => panic!("{name} returned {d:?}"),
        Err(e) => e,
    }
}

/// The error points at `line` of the fixture (any column) and says so in its text.
fn assert_at(e: &ScriptError, name: &str, line: usize) {
    let shown = e.to_string();
    assert!(
        e.script.ends_with(name) && shown.contains(name),
        "no script name: {shown}"
    );
    assert_eq!(e.line, line, "{shown}");
    assert!(e.column >= 1, "{shown}");
    assert!(
        shown.contains(&format!("{name}:{}:{}: ", e.line, e.column)),
        "no script:line:column in {shown}"
    );
}

#[test]
fn endless_loop_names_the_operations_limit_and_the_loop() {
    let e = fail("endless.rhai");
    assert_at(&e, "endless.rhai", 4);
    let limit = Limits::default().max_operations;
    assert!(
        e.message.contains("too many operations")
            && e.message.contains(&format!("{limit} operations")),
        "{e}"
    );
}

#[test]
fn deep_recursion_names_the_call_depth_limit_and_the_call() {
    let e = fail("deep_recursion.rhai");
    // The recursive call inside `dive`, not the first call from `decide`.
    assert_at(&e, "deep_recursion.rhai", 4);
    let limit = Limits::default().max_call_levels;
    assert!(
        e.message.contains("recursed too deeply")
            && e.message.contains(&format!("at most {limit} levels"))
            && e.message.contains("call depth limit"),
        "{e}"
    );
    assert!(e.message.contains("dive"), "{e}");
}

#[test]
fn growing_array_names_the_array_limit_not_the_string_limit() {
    let e = fail("growing_array.rhai");
    assert_at(&e, "growing_array.rhai", 6);
    let limit = Limits::default().max_array_size;
    assert!(
        e.message.contains("array size limit") && e.message.contains(&format!("{limit} elements")),
        "{e}"
    );
    assert!(!e.message.contains("string"), "{e}");
}

#[test]
fn growing_string_names_the_string_limit() {
    let e = fail("growing_string.rhai");
    assert_at(&e, "growing_string.rhai", 5);
    let limit = Limits::default().max_string_size;
    assert!(
        e.message.contains("string size limit") && e.message.contains(&format!("{limit} bytes")),
        "{e}"
    );
}

#[test]
fn growing_map_names_the_map_limit() {
    let e = fail("growing_map.rhai");
    assert_at(&e, "growing_map.rhai", 6);
    let limit = Limits::default().max_map_size;
    assert!(
        e.message.contains("map size limit") && e.message.contains(&format!("{limit} entries")),
        "{e}"
    );
}

#[test]
fn wrong_return_type_points_at_decide() {
    let e = fail("wrong_return.rhai");
    // rhai checks nothing about the value; it is found wrong after `decide`
    // returned, so the error points at the definition of `decide`.
    assert_at(&e, "wrong_return.rhai", 2);
    assert_eq!(e.column, 1, "{e}");
    assert!(
        e.message.contains("decide returned a i64") && e.message.contains("go_to(cells, stop)"),
        "{e}"
    );
}

/// Smaller limits are named with their own values: the message reads the limits
/// the policy was compiled with, not the defaults.
#[test]
fn messages_quote_the_limits_in_force() {
    let limits = Limits {
        max_operations: 10_000,
        max_call_levels: 8,
        max_array_size: 100,
        max_string_size: 100,
        max_map_size: 10,
        ..Limits::default()
    };
    let run = |name: &str| {
        let path = fixture(name);
        let text = std::fs::read_to_string(&path).unwrap();
        GoalPolicy::compile_with(&path, &text, limits)
            .unwrap()
            .decide(state())
            .unwrap_err()
            .to_string()
    };
    for (name, says) in [
        ("endless.rhai", "limited to 10000 operations"),
        ("deep_recursion.rhai", "at most 8 levels"),
        ("growing_array.rhai", "array size limit (100 elements"),
        ("growing_string.rhai", "string size limit (100 bytes)"),
        ("growing_map.rhai", "map size limit (10 entries"),
    ] {
        let e = run(name);
        assert!(e.contains(says) && e.contains(name), "{name}: {e}");
    }
}
