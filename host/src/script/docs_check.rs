//! `docs/policies.md` against the code: the names a script can use (read from the
//! source of [`super::goal_policy::register`] and [`super::cells::register`], so a
//! new registration without a doc line fails here) equal the names of the page's
//! reference tables, the operators a region's cells answer are named in their
//! section, and the maps the page describes have exactly the keys the code builds.

use std::collections::BTreeSet;
use std::sync::Arc;

use rhai::{Array, Engine, Scope};

use super::close_view::CloseView;
use super::goal_policy::{register, DecisionState, MapSnapshot, Memory};

const PAGE: &str = include_str!("../../../docs/policies.md");
const CODE: &str = include_str!("goal_policy.rs");
const CELLS_CODE: &str = include_str!("cells.rs");

/// One `.register_KIND("name", …)` of a `register` function: its kind, name and
/// what follows the name.
struct Registration<'a> {
    kind: &'a str,
    name: &'a str,
    after: &'a str,
}

/// The named registrations in the body of `pub fn register` in `source` (`file`
/// for messages). rustfmt may break the line before the name. Kinds without a name
/// a script calls (the type, its iterator and indexer) are skipped; any other kind
/// is a panic, so that a new one cannot slip past the page.
fn registrations<'a>(source: &'a str, file: &str) -> Vec<Registration<'a>> {
    let body = source
        .split("pub fn register(engine: &mut Engine) {")
        .nth(1)
        .unwrap_or_else(|| panic!("{file} has no `register`"))
        .split("\n}\n")
        .next()
        .unwrap();
    let mut out = Vec::new();
    for (kind, rest) in body
        .split(".register_")
        .skip(1)
        .filter_map(|s| s.split_once('('))
    {
        let kind = kind.split("::<").next().unwrap();
        if matches!(kind, "type_with_name" | "iterator" | "indexer_get") {
            continue;
        }
        assert!(
            matches!(kind, "fn" | "get"),
            "{file}: docs_check does not know `.register_{kind}`"
        );
        let rest = rest.trim_start();
        let name = rest
            .strip_prefix('"')
            .and_then(|r| r.split('"').next())
            .unwrap_or_else(|| panic!("{file}: `.register_{kind}` without a string name"));
        let after = rest[name.len() + 2..].trim_start_matches([',', ' ', '\n']);
        out.push(Registration { kind, name, after });
    }
    out
}

/// `state.name` (a property), `state.name(` (a query), `name(` (a decision).
fn code_names() -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for r in registrations(CODE, "goal_policy.rs") {
        let method = r.after.starts_with("State::") || r.after.starts_with("|s: &mut State");
        out.insert(match (r.kind, method) {
            ("get", _) => format!("state.{}", r.name),
            (_, true) => format!("state.{}(", r.name),
            (_, false) => format!("{}(", r.name),
        });
    }
    out
}

/// What [`super::cells::register`] names: `cells.name(` and `cells.name`, and the
/// operators apart (the page's tables list names; it describes the operators).
fn cells_names() -> (BTreeSet<String>, BTreeSet<String>) {
    let (mut names, mut ops) = (BTreeSet::new(), BTreeSet::new());
    for r in registrations(CELLS_CODE, "cells.rs") {
        if !r.name.starts_with(|c: char| c.is_ascii_alphabetic()) {
            ops.insert(r.name.to_string());
        } else if r.kind == "get" {
            names.insert(format!("cells.{}", r.name));
        } else {
            names.insert(format!("cells.{}(", r.name));
        }
    }
    (names, ops)
}

/// The first cell of every row of the page's tables that names something.
fn page_names() -> BTreeSet<String> {
    PAGE.lines()
        .filter_map(|l| l.strip_prefix("| `"))
        .filter_map(|l| l.split('`').next())
        .map(|n| match n.find('(') {
            Some(p) => n[..=p].to_string(),
            None => n.to_string(),
        })
        .collect()
}

/// The keys the page lists for one kind of map: ``- kind: `#{a, b}` ``.
fn page_keys(kind: &str) -> BTreeSet<String> {
    let line = PAGE
        .lines()
        .find(|l| l.starts_with(&format!("- {kind}: `#{{")))
        .unwrap_or_else(|| panic!("docs/policies.md lists no keys for {kind}"));
    let inner = line.split("#{").nth(1).unwrap().split('}').next().unwrap();
    inner.split(',').map(|k| k.trim().to_string()).collect()
}

fn state() -> DecisionState {
    let names: Vec<String> = ["chair", "mug"].iter().map(|s| s.to_string()).collect();
    let mut sem = vec![0f32; 2 * 100];
    sem[100 + 55] = 0.9;
    DecisionState {
        goal: "mug".into(),
        goal_class: 1,
        step: 25,
        pose: [0.0, 0.0, 0.0],
        reason: "periodic".into(),
        current: "explore".into(),
        explored_fraction: 0.3,
        explored_m2: 7.5,
        frontiers: vec![([1.0, 2.0], 12, 3.5)],
        detections: vec![(1, 0.9, 40, 3)],
        class_names: Arc::new(names),
        map: Arc::new(MapSnapshot::owned(10, 10, 0.5, [-2.5, -2.5], 2, sem)),
        params: rhai::Map::new(),
        memory: Memory::default(),
        hfov_deg: 79.0,
        close_view: Some(Arc::new(CloseView::new(10, 10, 0.5, [-2.5, -2.5]))),
    }
}

/// The keys of the map `expr` (a rhai expression over `s`) evaluates to.
fn code_keys(expr: &str) -> BTreeSet<String> {
    let mut engine = Engine::new();
    register(&mut engine);
    let ast = engine
        .compile(format!("fn keys(s) {{ {expr}.keys() }}"))
        .unwrap();
    let keys: Array = engine
        .call_fn(
            &mut Scope::new(),
            &ast,
            "keys",
            (super::goal_policy::state_value(state()),),
        )
        .unwrap();
    keys.into_iter().map(|k| k.to_string()).collect()
}

#[test]
fn every_registered_name_is_documented_and_every_documented_name_exists() {
    let ((cells, ops), page) = (cells_names(), page_names());
    assert!(
        cells.len() >= 8,
        "the parser found too few names: {cells:?}"
    );
    // Each operator in backticks in the section on a region's cells.
    let section = PAGE
        .split("## A region's cells")
        .nth(1)
        .and_then(|s| s.split("\n## ").next())
        .expect("docs/policies.md has a section on a region's cells");
    for op in &ops {
        assert!(
            section.contains(&format!("`{op}`")),
            "docs/policies.md: the section on a region's cells does not name `{op}`"
        );
    }
    let mut code = code_names();
    assert!(code.len() > 25, "the parser found too few names: {code:?}");
    code.extend(cells);
    let undocumented: Vec<_> = code.difference(&page).collect();
    let unknown: Vec<_> = page.difference(&code).collect();
    assert!(
        undocumented.is_empty() && unknown.is_empty(),
        "docs/policies.md and goal_policy::register / cells::register disagree: not documented {undocumented:?}; \
         documented but not registered {unknown:?}"
    );
}

#[test]
fn the_documented_maps_have_the_keys_the_code_builds() {
    assert_eq!(page_keys("frontier"), code_keys("s.frontiers[0]"));
    assert_eq!(page_keys("detection"), code_keys("s.detections[0]"));
    assert_eq!(
        page_keys("region"),
        code_keys("s.regions_of(\"mug\", 0.5)[0]")
    );
    let mut belief = page_keys("region");
    belief.insert("distance".into());
    assert_eq!(belief, code_keys("s.belief_regions(\"mug\", 0.5, 1.0)[0]"));
}

#[test]
fn the_example_on_the_page_compiles_and_decides() {
    let src = PAGE
        .split("```rhai\n")
        .nth(1)
        .and_then(|s| s.split("```").next())
        .expect("docs/policies.md has an example");
    let policy = super::GoalPolicy::compile(std::path::Path::new("docs/policies.md"), src).unwrap();
    // The fixture's mug channel has one cell at 0.9: the example goes there.
    let d = policy.decide(state()).unwrap();
    assert_eq!(
        d,
        super::Decision::GoTo {
            cells: vec![[5, 5]],
            stop: true,
            radius: None
        }
    );
}
