//! Property tests of the experiment-script loader (issue 8, hardening item 12):
//! `ExperimentSpec::parse` never panics, whatever the script, and when it rejects
//! one its error names the script and either a line and column or the field that
//! is wrong.
//!
//! Three sources of scripts: experiment maps built from random parts (unknown
//! keys, wrong types, missing fields, odd strings, huge numbers, deep nesting);
//! the shipped experiment scripts with random edits; and arbitrary bytes.

use std::path::{Path, PathBuf};

use navlab::runtime::baseline::ExperimentSpec;
use navlab::script::ScriptError;
use proptest::prelude::*;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The scripts root holding the shipped goal policies.
fn scripts() -> PathBuf {
    root().join("scripts")
}

const NAME: &str = "props.rhai";

/// The property every outcome must have.
fn check(text: &str) -> Result<(), TestCaseError> {
    match ExperimentSpec::parse(Path::new(NAME), text, &scripts()) {
        Ok(spec) => {
            prop_assert!(!spec.baselines.is_empty());
            for b in &spec.baselines {
                prop_assert!((1..=500).contains(&b.decide_every), "{}", b.decide_every);
                prop_assert!(b.goal_policy.is_file(), "{}", b.goal_policy.display());
            }
            Ok(())
        }
        Err(e) => check_error(&e, text),
    }
}

fn check_error(e: &ScriptError, text: &str) -> Result<(), TestCaseError> {
    let shown = e.to_string();
    prop_assert!(shown.starts_with(NAME), "no file name in: {shown}");
    if e.line > 0 {
        // rhai may point one past the last line (an unexpected end of input).
        prop_assert!(
            e.column >= 1 && e.line <= text.lines().count() + 1,
            "position {}:{} outside the script ({} lines): {shown}",
            e.line,
            e.column,
            text.lines().count()
        );
        prop_assert!(
            shown.starts_with(&format!("{NAME}:{}:{}: ", e.line, e.column)),
            "{shown}"
        );
    } else {
        // Without a position the message must say which field is wrong.
        prop_assert!(
            names_field(&e.message),
            "neither a line nor a field in: {shown}"
        );
    }
    prop_assert!(!e.message.trim().is_empty(), "empty message: {shown}");
    Ok(())
}

fn names_field(message: &str) -> bool {
    message.matches('`').count() >= 2
        || message.contains("baselines[")
        // The script's value as a whole is what is wrong.
        || message.contains("must evaluate to a map")
}

/// A rhai string literal holding `s` (printable ASCII).
fn quoted(s: &str) -> String {
    format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""))
}

fn odd_string() -> impl Strategy<Value = String> {
    prop_oneof![
        "[ -~]{0,16}",
        Just(String::new()),
        Just("../../etc/passwd".to_string()),
        Just("detected_or_frontier.rhai".to_string()),
        Just("sub/dir".to_string()),
        Just("with\\0nul".to_string()),
        Just(" semantic_mapper ".to_string()),
    ]
    .prop_map(|s| quoted(&s))
}

fn weird_number() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<i64>().prop_map(|i| i.to_string()),
        (-3i64..600).prop_map(|i| i.to_string()),
        Just(i64::MAX.to_string()),
        Just("9223372036854775808".to_string()),
        Just("-9223372036854775807".to_string()),
        Just("1e308".to_string()),
        Just("1e400".to_string()),
        Just("0.5".to_string()),
        Just("-0.0".to_string()),
        Just("(1.0 / 0.0)".to_string()),
        Just("(0.0 / 0.0)".to_string()),
        Just("(9223372036854775807 + 1)".to_string()),
    ]
}

/// Keys a map may have: the format's fields, plugin names and others.
fn key() -> impl Strategy<Value = String> {
    prop_oneof![
        prop::sample::select(vec![
            "episodes",
            "seed",
            "name",
            "baselines",
            "mapper",
            "exploration",
            "planner",
            "goal_policy",
            "decide_every",
            "params",
            "goal_params",
            "semantic_mapper",
            "frontier",
            "fmm_planner",
            "class_votes",
            "decide_evry",
        ])
        .prop_map(str::to_string),
        "[ -~]{0,10}",
    ]
    .prop_map(|k| quoted(&k))
}

/// Any rhai value, nested up to a few levels.
fn value() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        weird_number(),
        odd_string(),
        Just("true".to_string()),
        Just("()".to_string()),
        Just("'c'".to_string()),
        Just("|x| x".to_string()),
        Just("[]".to_string()),
        Just("#{}".to_string()),
    ];
    leaf.prop_recursive(4, 32, 4, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..4).prop_map(|v| format!("[{}]", v.join(", "))),
            prop::collection::vec((key(), inner), 0..4).prop_map(|v| {
                let e: Vec<String> = v.into_iter().map(|(k, v)| format!("{k}: {v}")).collect();
                format!("#{{{}}}", e.join(", "))
            }),
        ]
    })
}

/// A field of a map: left out, given a plausible value, or any value.
fn field(name: &'static str, good: Vec<&'static str>) -> impl Strategy<Value = Option<String>> {
    let good: Vec<String> = good.into_iter().map(str::to_string).collect();
    prop_oneof![
        1 => Just(None),
        4 => prop::sample::select(good).prop_map(Some),
        2 => value().prop_map(Some),
    ]
    .prop_map(move |v| v.map(|v| format!("{}: {v}", quoted(name))))
}

fn map_of(fields: Vec<Option<String>>, extra: Vec<(String, String)>) -> String {
    let mut parts: Vec<String> = fields.into_iter().flatten().collect();
    parts.extend(extra.into_iter().map(|(k, v)| format!("{k}: {v}")));
    format!("#{{ {} }}", parts.join(", "))
}

fn unknown_fields() -> impl Strategy<Value = Vec<(String, String)>> {
    // Mostly none: a map with an unknown key is rejected before its other fields
    // are looked at much.
    prop_oneof![
        3 => Just(vec![]),
        1 => prop::collection::vec((key(), value()), 1..3),
    ]
}

fn baseline() -> impl Strategy<Value = String> {
    (
        field("name", vec!["\"a\"", "\"b\"", "\"Neural SLAM + FBE\""]),
        field(
            "mapper",
            vec!["\"semantic_mapper\"", "\"contextual_mapper\""],
        ),
        field("exploration", vec!["\"frontier\""]),
        field("planner", vec!["\"fmm_planner\"", "\"random_walk\""]),
        field(
            "goal_policy",
            vec![
                "\"detected_or_frontier\"",
                "\"contextual\"",
                "\"no_such_policy\"",
            ],
        ),
        prop_oneof![
            Just(None),
            field("decide_every", vec!["1", "25", "500", "0", "501", "-1"])
        ],
        prop_oneof![
            Just(None),
            field(
                "params",
                vec![
                    "#{ semantic_mapper: #{ class_votes: 5 } }",
                    "#{ fmm_planner: #{ step: 0.25, names: [\"a\", 1] } }",
                    "#{ frontier: 3 }",
                    "#{ detector: #{} }",
                ],
            )
        ],
        prop_oneof![
            Just(None),
            field("goal_params", vec!["#{ threshold: 0.5 }", "#{}"])
        ],
        unknown_fields(),
    )
        .prop_map(|(a, b, c, d, e, f, g, h, extra)| map_of(vec![a, b, c, d, e, f, g, h], extra))
}

fn experiment() -> impl Strategy<Value = String> {
    let baselines = prop_oneof![
        6 => prop::collection::vec(baseline(), 0..4).prop_map(|v| format!("[{}]", v.join(", "))),
        1 => value(),
    ];
    (
        field("episodes", vec!["\"test\"", "\"train\""]),
        prop_oneof![Just(None), field("seed", vec!["0", "7", "-1"])],
        prop_oneof![Just(None), field("name", vec!["\"exp\""])],
        prop_oneof![
            1 => Just(None),
            6 => baselines.prop_map(|b| Some(format!("\"baselines\": {b}"))),
        ],
        unknown_fields(),
    )
        .prop_map(|(a, b, c, d, extra)| map_of(vec![a, b, c, d], extra))
}

/// Nesting deeper than the sandbox's expression depth, as a literal.
fn deep_nesting() -> impl Strategy<Value = String> {
    (1usize..200, any::<bool>()).prop_map(|(n, map)| {
        let (open, close) = if map { ("#{a: ", "}") } else { ("[", "]") };
        let inner = format!("{}1{}", open.repeat(n), close.repeat(n));
        format!("#{{ episodes: \"test\", baselines: [#{{ name: \"a\", mapper: \"semantic_mapper\", exploration: \"frontier\", planner: \"fmm_planner\", goal_policy: \"detected_or_frontier\", params: #{{ semantic_mapper: #{{ x: {inner} }} }} }}] }}")
    })
}

fn shipped() -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(root().join("scripts/experiments"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "rhai"))
        .map(|p| std::fs::read_to_string(p).unwrap())
        .collect();
    v.sort();
    v
}

#[derive(Debug, Clone)]
enum Edit {
    Delete(usize, usize),
    Insert(usize, String),
    Truncate(usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    let token = prop_oneof![
        prop::sample::select(vec![
            ",",
            "}",
            "{",
            "#{",
            "[",
            "]",
            "\"",
            ":",
            ";",
            "let",
            "()",
            "-",
            "x: 1,",
            "seed: -4,",
            "decide_every: 0,",
            "foo: 1,",
            "`${",
            "//",
            "/*",
            "\n",
            "fn",
            "+",
            ".call(",
        ])
        .prop_map(str::to_string),
        weird_number(),
        odd_string(),
    ];
    prop_oneof![
        (any::<usize>(), 1usize..12).prop_map(|(at, n)| Edit::Delete(at, n)),
        (any::<usize>(), token).prop_map(|(at, t)| Edit::Insert(at, t)),
        any::<usize>().prop_map(Edit::Truncate),
    ]
}

/// The nearest char boundary at or before `i % (len + 1)`.
fn boundary(text: &str, i: usize) -> usize {
    let mut i = i % (text.len() + 1);
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn apply(text: &str, e: &Edit) -> String {
    match e {
        Edit::Delete(at, n) => {
            let a = boundary(text, *at);
            let b = boundary(text, (a + n).min(text.len()));
            format!("{}{}", &text[..a], &text[b..])
        }
        Edit::Insert(at, t) => {
            let a = boundary(text, *at);
            format!("{}{t}{}", &text[..a], &text[a..])
        }
        Edit::Truncate(at) => text[..boundary(text, *at)].to_string(),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn random_experiment_maps_never_panic(text in experiment()) {
        check(&text)?;
    }

    #[test]
    fn deep_nesting_never_panics(text in deep_nesting()) {
        check(&text)?;
    }

    #[test]
    fn edited_shipped_scripts_never_panic(
        base in prop::sample::select(shipped()),
        edits in prop::collection::vec(edit(), 1..4),
    ) {
        let text = edits.iter().fold(base, |t, e| apply(&t, e));
        check(&text)?;
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..256)) {
        check(&String::from_utf8_lossy(&bytes))?;
    }
}

/// The unedited shipped scripts load (so the edited cases start from valid ones).
#[test]
fn shipped_scripts_load() {
    for entry in std::fs::read_dir(root().join("scripts/experiments")).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|x| x == "rhai") {
            ExperimentSpec::load(&p, &scripts()).unwrap();
        }
    }
}

/// Typical mistakes give errors naming the field and what was expected.
#[test]
fn typical_mistakes_name_the_field() {
    let base = |extra: &str| {
        format!(
            "#{{ episodes: \"test\", baselines: [#{{ name: \"a\", mapper: \"semantic_mapper\", exploration: \"frontier\", planner: \"fmm_planner\", goal_policy: \"detected_or_frontier\"{extra} }}] }}"
        )
    };
    let cases = [
        (base(", decide_every: 0"), "baselines[0].decide_every must be in 1..=500"),
        (base(", decide_every: 2.5"), "`baselines[0].decide_every` must be an integer"),
        (base(", colour: 1"), "unknown field `baselines[0].colour`"),
        (
            base(", approach_radius: 0.0"),
            "baselines[0].approach_radius must be a number of metres in (0, 3], got 0",
        ),
        (
            base(", approach_radius: 3.5"),
            "baselines[0].approach_radius must be a number of metres in (0, 3], got 3.5",
        ),
        (
            base(", approach_radius: \"far\""),
            "`baselines[0].approach_radius` must be a number",
        ),
        (base(", params: #{ detector: #{} }"), "baselines[0].params.detector"),
        (base(", params: #{ frontier: #{ f: || 1 } }"), "baselines[0].params.frontier: f:"),
        (
            "#{ episodes: \"test\", seed: -3, baselines: [] }".to_string(),
            "`seed` must be a non-negative integer, got -3",
        ),
        ("#{ episodes: 1 }".to_string(), "`episodes` must be a string"),
        ("#{ episodes: \"test\" }".to_string(), "missing field `baselines`"),
        ("42".to_string(), "the script's value is a i64"),
        (
            base(&format!(", goal_params: #{{ x: {}1{} }}", "[".repeat(80), "]".repeat(80))),
            "expression depth limit (64 levels)",
        ),
        (
            format!(
                "let a = []; for i in 0..40 {{ a = [a]; }}\n{}",
                base(", params: #{ frontier: #{ deep: a } }")
            ),
            "baselines[0].params.frontier: deep: the value nests arrays or maps deeper than 32 levels",
        ),
        (
            "fn g(n) {\n    g(n + 1)\n}\n#{ episodes: g(0) }".to_string(),
            "the script recursed too deeply: calls may nest at most 32 levels",
        ),
    ];
    for (text, says) in cases {
        let e = ExperimentSpec::parse(Path::new(NAME), &text, &scripts()).unwrap_err();
        assert!(e.to_string().contains(says), "{text}\n→ {e}");
    }
    // The recursive call's line, inside `g`, not the first call's at the bottom.
    let e = ExperimentSpec::parse(
        Path::new(NAME),
        "fn g(n) {\n    g(n + 1)\n}\n#{ episodes: g(0) }",
        &scripts(),
    )
    .unwrap_err();
    assert!(e.line == 2 && e.message.ends_with("(in g)"), "{e}");
    let two = base("").replace("}] }", "}, #{ name: \"a\", mapper: \"semantic_mapper\", exploration: \"frontier\", planner: \"fmm_planner\", goal_policy: \"contextual\" }] }");
    let e = ExperimentSpec::parse(Path::new(NAME), &two, &scripts()).unwrap_err();
    assert!(
        e.message
            .contains("baselines[1].name `a` is used twice (also baselines[0].name)"),
        "{e}"
    );
    for bad in [
        "../goal_policies/contextual",
        "goal_policies/contextual",
        "",
    ] {
        let text = base("").replace("\"detected_or_frontier\"", &format!("{bad:?}"));
        let e = ExperimentSpec::parse(Path::new(NAME), &text, &scripts()).unwrap_err();
        // With a `/` it is a path (relative to the experiment), which is not there.
        assert!(
            e.message.contains("baselines[0].goal_policy")
                && (e.message.contains("taken as a path") || e.message.contains("neither")),
            "{e}"
        );
    }
}
