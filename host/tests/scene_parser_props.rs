//! Property tests of the house parser: `House::parse` never panics, whatever the
//! text, and when it rejects a text its error says where (line and column) or what
//! (a field or an id).
//!
//! Three sources of text: arbitrary strings; token soup made of the format's own
//! words (it gets past the TOML syntax into the shape and value checks); and real
//! house files with random edits (the most realistic way files go wrong).

use std::path::{Path, PathBuf};

use navlab::scene::{ClassTable, House, SceneError};
use proptest::prelude::*;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn classes() -> ClassTable {
    ClassTable::load(&root().join("scenes/classes.toml")).unwrap()
}

/// Valid house files to mutate: the hand-written fixture and a generated house.
fn valid_texts() -> Vec<String> {
    [
        "tests/fixtures/two_rooms.toml",
        "scenes/train/train_00.toml",
    ]
    .iter()
    .map(|p| std::fs::read_to_string(root().join(p)).unwrap())
    .collect()
}

/// Words an error may name to say what is wrong: the format's fields and tables.
const FIELDS: &[&str] = &[
    "name",
    "split",
    "seed",
    "wall_height",
    "wall_thickness",
    "room",
    "wall",
    "object",
    "outline",
    "doorway",
    "size",
    "position",
    "rotation",
    "class",
    "id",
    "type",
    "from",
    "to",
    "width",
    "height",
    "at",
];

fn names_something(message: &str) -> bool {
    // A backtick-quoted id or field, or one of the format's words.
    message.matches('`').count() >= 2
        || FIELDS.iter().any(|f| {
            message
                .split(|c: char| !(c.is_alphanumeric() || c == '_'))
                .any(|w| w == *f)
        })
}

/// The property every rejection must have.
fn check_error(e: &SceneError, text: &str) -> Result<(), TestCaseError> {
    let shown = e.to_string();
    prop_assert!(shown.contains("props.toml"), "no file name in: {shown}");
    match e {
        SceneError::Parse {
            line,
            column,
            message,
            ..
        } => {
            let located = *line >= 1 && *column >= 1 && *line <= text.lines().count() + 1;
            prop_assert!(
                located || names_something(message),
                "neither a position nor a field in: {shown}"
            );
        }
        SceneError::Invalid { what, .. } => {
            prop_assert!(names_something(what), "names nothing: {shown}")
        }
        SceneError::UnknownClass { object, class, .. } => {
            prop_assert!(shown.contains(object.as_str()) && shown.contains(class.as_str()))
        }
        SceneError::Io { .. } => prop_assert!(false, "parse does no I/O: {shown}"),
    }
    Ok(())
}

fn parse_checked(text: &str, classes: &ClassTable) -> Result<(), TestCaseError> {
    match House::parse(Path::new("props.toml"), text, classes) {
        Ok(house) => {
            // What parses must serialise and parse again to the same thing.
            let again = House::parse(Path::new("props.toml"), &house.to_toml(), classes);
            prop_assert!(again.is_ok(), "round trip failed: {:?}", again.err());
            Ok(())
        }
        Err(e) => check_error(&e, text),
    }
}

/// One edit of a text.
#[derive(Debug, Clone)]
enum Edit {
    Delete { at: usize, len: usize },
    Insert { at: usize, what: String },
    ReplaceNumber { nth: usize, with: String },
    ReplaceString { nth: usize, with: String },
    DropLine(usize),
    DuplicateLine(usize),
    SwapLines(usize, usize),
    Truncate(usize),
}

fn token() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("=".to_string()),
        Just("[".to_string()),
        Just("]".to_string()),
        Just("[[object]]\n".to_string()),
        Just("[[room]]\n".to_string()),
        Just("\"".to_string()),
        Just(",".to_string()),
        Just("\n".to_string()),
        Just("on = \"nowhere\"\n".to_string()),
        Just("class = \"unicorn\"\n".to_string()),
        Just("é".to_string()),
        "[a-z_]{1,8}",
        "-?[0-9]{1,4}(\\.[0-9]{1,3})?",
    ]
}

fn weird_number() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("-1.0".to_string()),
        Just("0".to_string()),
        Just("0.0".to_string()),
        Just("1e400".to_string()),
        Just("99999999999999999999".to_string()),
        Just("\"3\"".to_string()),
        Just("[]".to_string()),
        Just("".to_string()),
        "-?[0-9]{1,3}\\.[0-9]{1,3}",
    ]
}

fn other_string() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("\"chair_0\"".to_string()),
        Just("\"mug_0\"".to_string()),
        Just("\"dining_table_0\"".to_string()),
        Just("\"kitchen_0\"".to_string()),
        Just("\"unicorn\"".to_string()),
        Just("\"train\"".to_string()),
        Just("\"bedroom\"".to_string()),
        Just("\"\"".to_string()),
        Just("42".to_string()),
    ]
}

// Value-level edits are weighted up: they get past the TOML syntax to the checks
// of shapes, numbers, ids and receptacles.
fn edit() -> impl Strategy<Value = Edit> {
    let n = 0usize..100_000;
    prop_oneof![
        1 => (n.clone(), 1usize..40).prop_map(|(at, len)| Edit::Delete { at, len }),
        1 => (n.clone(), token()).prop_map(|(at, what)| Edit::Insert { at, what }),
        4 => (n.clone(), weird_number()).prop_map(|(nth, with)| Edit::ReplaceNumber { nth, with }),
        3 => (n.clone(), other_string()).prop_map(|(nth, with)| Edit::ReplaceString { nth, with }),
        2 => n.clone().prop_map(Edit::DropLine),
        1 => n.clone().prop_map(Edit::DuplicateLine),
        1 => (n.clone(), n.clone()).prop_map(|(a, b)| Edit::SwapLines(a, b)),
        1 => n.prop_map(Edit::Truncate),
    ]
}

/// The largest char boundary at or before `i`.
fn boundary(text: &str, i: usize) -> usize {
    let mut i = i.min(text.len());
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn apply(text: &str, e: &Edit) -> String {
    let mut t = text.to_string();
    let len = t.len().max(1);
    match e {
        Edit::Delete { at, len: n } => {
            let a = boundary(&t, at % len);
            let b = boundary(&t, a + n);
            t.replace_range(a..b, "");
        }
        Edit::Insert { at, what } => {
            let a = boundary(&t, at % len);
            t.insert_str(a, what);
        }
        Edit::ReplaceNumber { nth, with } => {
            // Spans of numeric literals: digits, '.', '-' and 'e' runs that start
            // with a digit or a minus sign.
            let bytes = t.as_bytes();
            let mut spans = Vec::new();
            let mut i = 0;
            while i < bytes.len() {
                if bytes[i].is_ascii_digit() || bytes[i] == b'-' {
                    let s = i;
                    while i < bytes.len()
                        && (bytes[i].is_ascii_digit() || b".-e".contains(&bytes[i]))
                    {
                        i += 1;
                    }
                    spans.push((s, i));
                } else {
                    i += 1;
                }
            }
            if !spans.is_empty() {
                let (a, b) = spans[nth % spans.len()];
                t.replace_range(a..b, with);
            }
        }
        Edit::ReplaceString { nth, with } => {
            // Spans of "..." literals (the format has no escaped quotes).
            let quotes: Vec<usize> = t.match_indices('"').map(|(i, _)| i).collect();
            let spans: Vec<(usize, usize)> =
                quotes.chunks_exact(2).map(|q| (q[0], q[1] + 1)).collect();
            if !spans.is_empty() {
                let (a, b) = spans[nth % spans.len()];
                t.replace_range(a..b, with);
            }
        }
        Edit::DropLine(k) | Edit::DuplicateLine(k) => {
            let mut lines: Vec<&str> = t.lines().collect();
            if !lines.is_empty() {
                let k = k % lines.len();
                if matches!(e, Edit::DropLine(_)) {
                    lines.remove(k);
                } else {
                    lines.insert(k, lines[k]);
                }
            }
            t = lines.join("\n");
        }
        Edit::SwapLines(a, b) => {
            let mut lines: Vec<&str> = t.lines().collect();
            if !lines.is_empty() {
                let n = lines.len();
                lines.swap(a % n, b % n);
            }
            t = lines.join("\n");
        }
        Edit::Truncate(at) => {
            let a = boundary(&t, at % len);
            t.truncate(a);
        }
    }
    t
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn arbitrary_strings_never_panic(text in any::<String>()) {
        parse_checked(&text, &classes())?;
    }

    #[test]
    fn token_soup_never_panics(parts in proptest::collection::vec(token(), 0..60)) {
        let text: String = parts.join(" ");
        parse_checked(&text, &classes())?;
    }

    #[test]
    fn edited_houses_never_panic(
        which in 0usize..2,
        edits in proptest::collection::vec(edit(), 1..4),
    ) {
        let texts = valid_texts();
        let mut text = texts[which % texts.len()].clone();
        for e in &edits {
            text = apply(&text, e);
        }
        parse_checked(&text, &classes())?;
    }
}

/// The unedited bases parse (so the edited cases start from valid files).
#[test]
fn bases_are_valid() {
    let classes = classes();
    for t in valid_texts() {
        House::parse(Path::new("props.toml"), &t, &classes).unwrap();
    }
}

/// A few edits whose errors are worth pinning down.
#[test]
fn typical_edits_give_located_errors() {
    let classes = classes();
    let base = &valid_texts()[0];
    let err = |t: &str| {
        House::parse(Path::new("props.toml"), t, &classes)
            .unwrap_err()
            .to_string()
    };
    // A misspelt field: toml names it and its line.
    let e = err(&base.replace("rotation = 30.0", "rotaton = 30.0"));
    assert!(e.starts_with("props.toml:") && e.contains("rotaton"), "{e}");
    // A string where a number belongs.
    let e = err(&base.replace(
        "split = \"other\"",
        "split = \"other\"\nwall_height = \"tall\"",
    ));
    assert!(e.starts_with("props.toml:5:"), "{e}");
    // A negative size is a value error naming the object.
    let e = err(&base.replace("size = [0.5, 0.5, 0.9]", "size = [0.5, -0.5, 0.9]"));
    assert!(e.contains("`chair_0`") && e.contains("size"), "{e}");
}
