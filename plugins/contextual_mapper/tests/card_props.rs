//! Property tests of the model-card parser (issue 8, hardening item 12): random
//! mutations of the shipped card — a field dropped, a value of another type, an
//! out-of-range number, the text cut at any byte — never panic, and every
//! rejection names the card file and the field (or the TOML line holding it).

use std::path::{Path, PathBuf};

use contextual_mapper::card::ModelCard;
use proptest::prelude::*;

fn shipped() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("model/contextual.toml"))
        .unwrap()
}

/// A folder with an (empty) ONNX file, so that a card that parses gets past the
/// file check and only the card's text decides.
fn folder() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("navlab_card_props_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("contextual.onnx"), b"").unwrap();
    dir
}

/// The keys of the card, with the table each is in: what an error may name.
fn keys(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for line in text.lines() {
        let line = line.trim();
        if let Some(t) = line.strip_prefix('[') {
            out.extend(t.trim_end_matches(']').split('.').map(str::to_string));
        } else if let Some((k, v)) = line.split_once('=') {
            out.push(k.trim().to_string());
            // Inline tables: `rgb = { name = "rgb", shape = [..] }`.
            if v.contains('{') {
                out.extend(["name", "shape"].map(str::to_string));
            }
        }
    }
    out
}

/// One line of the card: (index of the line, its key, the value text).
fn fields(text: &str) -> Vec<(usize, String)> {
    text.lines()
        .enumerate()
        .filter_map(|(i, l)| {
            let (k, _) = l.split_once('=')?;
            (!l.trim_start().starts_with('#')).then(|| (i, k.trim().to_string()))
        })
        .collect()
}

#[derive(Debug, Clone)]
enum Mutation {
    /// Drop the n-th field line.
    Drop(usize),
    /// Give the n-th field another value.
    Retype(usize, String),
    /// Cut the text at a byte offset.
    Truncate(usize),
    /// Replace one number of the text (the n-th) with another.
    Number(usize, String),
}

fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("\"text\"".to_string()),
        Just("true".to_string()),
        Just("[]".to_string()),
        Just("{}".to_string()),
        Just("[1, 1, 1, 1]".to_string()),
        Just("{ name = \"x\" }".to_string()),
        Just("{ name = \"x\", shape = [1, 3, 2, 2], extra = 1 }".to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("1979-05-27".to_string()),
        number(),
        "[ -~]{0,12}",
    ]
}

fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<i64>().prop_map(|i| i.to_string()),
        (-3i64..300).prop_map(|i| i.to_string()),
        any::<f64>().prop_map(|f| format!("{f:e}")),
        Just("0".to_string()),
        Just("-1".to_string()),
        Just("4294967296".to_string()),
        Just("9223372036854775807".to_string()),
        Just("99999999999999999999".to_string()),
        Just("1e400".to_string()),
        Just("0.0".to_string()),
        Just("-nan".to_string()),
    ]
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        any::<usize>().prop_map(Mutation::Drop),
        (any::<usize>(), value()).prop_map(|(i, v)| Mutation::Retype(i, v)),
        any::<usize>().prop_map(Mutation::Truncate),
        (any::<usize>(), number()).prop_map(|(i, v)| Mutation::Number(i, v)),
    ]
}

fn apply(text: &str, m: &Mutation) -> String {
    let lines: Vec<&str> = text.lines().collect();
    let fields = fields(text);
    let rewrite = |i: usize, new: Option<String>| -> String {
        let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
        match new {
            Some(l) => out[i] = l,
            None => {
                out.remove(i);
            }
        }
        out.join("\n") + "\n"
    };
    match m {
        Mutation::Drop(n) if !fields.is_empty() => rewrite(fields[n % fields.len()].0, None),
        Mutation::Retype(n, v) if !fields.is_empty() => {
            let (i, k) = &fields[n % fields.len()];
            rewrite(*i, Some(format!("{k} = {v}")))
        }
        Mutation::Number(n, v) => {
            // Numbers outside comments and strings: digits runs after `=`, `[` or `,`.
            let starts: Vec<usize> = text
                .char_indices()
                .filter(|&(i, c)| {
                    c.is_ascii_digit() && text[..i].trim_end().ends_with(['=', '[', ','])
                })
                .map(|(i, _)| i)
                .collect();
            if starts.is_empty() {
                return text.to_string();
            }
            let a = starts[n % starts.len()];
            let b = a + text[a..]
                .find(|c: char| !(c.is_ascii_alphanumeric() || "+-.".contains(c)))
                .unwrap_or(text.len() - a);
            format!("{}{v}{}", &text[..a], &text[b..])
        }
        Mutation::Truncate(n) => {
            let bytes = text.as_bytes();
            String::from_utf8_lossy(&bytes[..n % (bytes.len() + 1)]).into_owned()
        }
        _ => text.to_string(),
    }
}

/// Loads `text` as a card file: no panic, and an error names the file and a field.
fn check(dir: &Path, case: usize, text: &str) -> Result<(), TestCaseError> {
    let path = dir.join(format!("card_{case}.toml"));
    std::fs::write(&path, text).unwrap();
    let out = ModelCard::load(&path);
    std::fs::remove_file(&path).ok();
    match out {
        Ok(card) => {
            // What parses is self-consistent.
            prop_assert!(card.dims().is_ok());
        }
        Err(e) => {
            let prefix = format!("{}: ", path.display());
            prop_assert!(e.starts_with(&prefix), "no file name in: {e}");
            let message = &e[prefix.len()..];
            let names_key = keys(&shipped())
                .iter()
                .any(|k| message.contains(&format!("`{k}")) || message.contains(&format!("{k} =")));
            let names_line = message.contains("(line ");
            prop_assert!(
                names_key || names_line,
                "neither a field nor a line in: {e}"
            );
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn mutated_cards_never_panic(
        ms in prop::collection::vec(mutation(), 1..4),
        case in any::<u32>(),
    ) {
        let text = ms.iter().fold(shipped(), |t, m| apply(&t, m));
        check(&folder(), case as usize, &text)?;
    }

    #[test]
    fn arbitrary_text_never_panics(text in any::<String>(), case in any::<u32>()) {
        check(&folder(), case as usize, &text)?;
    }
}

/// The shipped card loads, so the mutations start from a valid card.
#[test]
fn the_shipped_card_parses() {
    ModelCard::parse(&shipped()).unwrap();
}

/// Typical single mistakes: the error names the field and what was expected.
#[test]
fn single_mistakes_name_the_field() {
    let card = shipped();
    let cases = [
        ("format = 1", "format = \"1\"", "format"),
        ("format = 1", "format = -1", "format"),
        ("format = 1", "", "missing field `format`"),
        ("map_res = 0.05", "map_res = -0.05", "`map.map_res` is -0.05"),
        ("map_res = 0.05", "map_res = nan", "`map.map_res` is NaN"),
        (
            "shape = [1, 3, 120, 160]",
            "shape = [1, 3, 120, -160]",
            "`inputs.rgb.shape`",
        ),
        (
            "context = { name = \"context\", shape = [1, 26, 128, 128] }",
            "context = { name = \"context\", shape = [1, 26, 4611686018427387904, 4611686018427387904] }",
            "`inputs.context.shape` is [1, 26, 4611686018427387904, 4611686018427387904]: more than",
        ),
        ("context_input = \"map\"", "context_input = \"maps\"", "context_input"),
        ("pretrained = false", "pretrained = false\ncolour = 1", "colour"),
        (
            "logits = { name = \"logits\", shape = [1, 12, 64, 64] }",
            "logits = { name = \"logits\", shape = [1, 12, 64, 32] }",
            "`outputs.logits.shape` is [1, 12, 64, 32]; the map must be square",
        ),
        (
            "depth = { name = \"depth\"",
            "depth = { name = \"rgb\"",
            "`inputs.depth.name` and `inputs.context.name` must differ",
        ),
    ];
    for (from, to, says) in cases {
        assert!(card.contains(from), "{from}");
        let e = ModelCard::parse(&card.replacen(from, to, 1)).unwrap_err();
        assert!(e.contains(says), "{to}\n→ {e}");
    }
}
