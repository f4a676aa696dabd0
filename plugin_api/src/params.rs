//! Parameters reach a component as TOML text and are parsed into its own typed
//! struct. A key that [`Params::DOCS`] does not list is rejected before the struct
//! is deserialised, so that a typo is an error rather than ignored — also for a
//! struct that flattens a shared block (`#[serde(flatten)]`, which serde's
//! `deny_unknown_fields` cannot be combined with). Derive `Deserialize` with
//! `#[serde(default)]` (and `deny_unknown_fields` where nothing is flattened);
//! errors name the field and the type.

use serde::de::DeserializeOwned;

use crate::types::{ErrorKind, PluginError};

/// Name, TOML type and one-line doc of one parameter.
pub type ParamDoc = (&'static str, &'static str, &'static str);

/// A component's parameter struct.
pub trait Params: DeserializeOwned + Default + serde::Serialize {
    /// Name, TOML type, and one-line doc of each parameter (the default comes from
    /// `Default`). Every key the struct accepts must be listed: others are refused.
    const DOCS: &'static [ParamDoc];

    /// Checks values that the type alone cannot (ranges, relations).
    fn check(&self) -> Result<(), String> {
        Ok(())
    }
}

/// Parses `text` (a TOML table; empty means all defaults) into `T`, then checks it.
pub fn parse_params<T: Params>(component: &str, text: &str) -> Result<T, PluginError> {
    if let Ok(table) = text.parse::<toml::Table>() {
        if let Some(key) = table.keys().find(|k| !T::DOCS.iter().any(|d| d.0 == *k)) {
            let known: Vec<String> = T::DOCS.iter().map(|d| format!("`{}`", d.0)).collect();
            let line = text
                .lines()
                .position(|l| {
                    l.split_once('=')
                        .is_some_and(|(k, _)| k.trim().trim_matches('"') == key.as_str())
                })
                .map(|i| format!(" (line {})", i + 1))
                .unwrap_or_default();
            return Err(PluginError::new(
                ErrorKind::BadParams,
                format!(
                    "{component}: unknown field `{key}`, expected one of {}{line}",
                    known.join(", ")
                ),
            ));
        }
    }
    let value: T = toml::from_str(text).map_err(|e| {
        PluginError::new(
            ErrorKind::BadParams,
            format!("{component}: {}", describe::<T>(text, &e)),
        )
    })?;
    value
        .check()
        .map_err(|m| PluginError::new(ErrorKind::BadParams, format!("{component}: {m}")))?;
    Ok(value)
}

/// A one-line account of a TOML error that names the parameter. toml's own
/// `message()` says only what was wrong with a value ("invalid type: string
/// \"high\", expected f64") — the key is known to it but printed only in its
/// multi-line display — so the key is read back from the line the error points
/// at, and its documented kind is added.
fn describe<T: Params>(text: &str, e: &toml::de::Error) -> String {
    let mut msg = e.message().trim().to_string();
    if msg.is_empty() {
        // Some syntax errors come without a message; the line and key below still
        // say where.
        msg = "invalid TOML syntax".into();
    }
    let Some(span) = e.span() else {
        return msg;
    };
    let start = span.start.min(text.len());
    if !text.is_char_boundary(start) {
        return msg;
    }
    let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
    let line_no = text[..line_start].matches('\n').count() + 1;
    let line = text[line_start..]
        .split('\n')
        .next()
        .unwrap_or("")
        .trim_end_matches('\r');
    let col = start - line_start;
    // `key = value` with the error inside the value: the key is the parameter.
    let key = line
        .find('=')
        .filter(|&eq| col > eq)
        .map(|eq| line[..eq].trim().trim_matches('"'))
        .filter(|k| !k.is_empty() && !msg.contains(&format!("`{k}`")));
    match key {
        Some(k) => {
            let kind = T::DOCS
                .iter()
                .find(|(name, _, _)| *name == k)
                .map(|(_, kind, _)| format!("; `{k}` is a {kind}"))
                .unwrap_or_default();
            format!("`{k}`: {msg}{kind} (line {line_no})")
        }
        None => format!("{msg} (line {line_no}: `{}`)", line.trim()),
    }
}

/// `a` then `b` as one array of `N = a.len() + b.len()` entries, for a `DOCS` made of
/// a component's own parameters and a shared block's (checked at compile time when
/// used in a `const`).
pub const fn concat_docs<const N: usize>(a: &[ParamDoc], b: &[ParamDoc]) -> [ParamDoc; N] {
    assert!(
        a.len() + b.len() == N,
        "concat_docs: N must be a.len() + b.len()"
    );
    let mut out: [ParamDoc; N] = [("", "", ""); N];
    let mut i = 0;
    while i < a.len() {
        out[i] = a[i];
        i += 1;
    }
    let mut j = 0;
    while j < b.len() {
        out[i + j] = b[j];
        j += 1;
    }
    out
}

/// The defaults of `T` rendered as TOML, one entry per documented parameter.
pub fn default_values<T: Params>() -> Vec<(String, String)> {
    let table = toml::Value::try_from(T::default())
        .ok()
        .and_then(|v| v.as_table().cloned())
        .unwrap_or_default();
    T::DOCS
        .iter()
        .map(|(name, _, _)| {
            let v = table.get(*name).map(|v| v.to_string()).unwrap_or_default();
            (name.to_string(), v)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::{Deserialize, Serialize};

    #[derive(Debug, Default, Serialize, Deserialize)]
    #[serde(deny_unknown_fields, default)]
    struct P {
        rate: f64,
        count: u32,
    }

    impl Params for P {
        const DOCS: &'static [(&'static str, &'static str, &'static str)] =
            &[("rate", "float", "a rate"), ("count", "integer", "a count")];
    }

    fn err(text: &str) -> String {
        parse_params::<P>("comp", text)
            .unwrap_err()
            .message
            .to_string()
    }

    #[test]
    fn wrong_type_names_the_key_and_its_kind() {
        let m = err("count = 2\nrate = \"high\"");
        assert!(m.starts_with("comp: `rate`: "), "{m}");
        assert!(
            m.contains("expected f64") && m.contains("`rate` is a float"),
            "{m}"
        );
        assert!(m.contains("line 2"), "{m}");
    }

    #[test]
    fn unknown_field_names_it_and_the_known_ones() {
        let m = err("rat = 1.0");
        assert!(
            m.contains("unknown field `rat`") && m.contains("`rate`"),
            "{m}"
        );
    }

    /// A struct that flattens a shared block cannot use `deny_unknown_fields`;
    /// the `DOCS` check refuses its typos all the same.
    #[derive(Debug, Default, Serialize, Deserialize)]
    #[serde(default)]
    struct Shared {
        votes: u32,
    }
    #[derive(Debug, Default, Serialize, Deserialize)]
    #[serde(default)]
    struct Flat {
        rate: f64,
        #[serde(flatten)]
        shared: Shared,
    }
    const OWN: &[ParamDoc] = &[("rate", "float", "a rate")];
    const SHARED: &[ParamDoc] = &[("votes", "integer", "votes")];
    impl Params for Flat {
        const DOCS: &'static [ParamDoc] = &concat_docs::<2>(OWN, SHARED);
    }

    #[test]
    fn a_flattened_block_is_parsed_and_its_typos_are_refused() {
        let p: Flat = parse_params("comp", "rate = 0.5\nvotes = 3").unwrap();
        assert_eq!((p.rate, p.shared.votes), (0.5, 3));
        let m = parse_params::<Flat>("comp", "rate = 0.5\nvotse = 3")
            .unwrap_err()
            .message
            .to_string();
        assert!(
            m.contains("unknown field `votse`") && m.contains("`votes`") && m.contains("line 2"),
            "{m}"
        );
        assert_eq!(Flat::DOCS.len(), 2);
        assert_eq!(
            default_values::<Flat>()[1],
            ("votes".to_string(), "0".to_string())
        );
    }

    #[test]
    fn syntax_errors_are_not_empty() {
        let m = err("rate =");
        assert!(m.contains("invalid TOML") && m.contains("line 1"), "{m}");
    }

    #[test]
    fn empty_text_is_all_defaults() {
        let p: P = parse_params("comp", "").unwrap();
        assert_eq!((p.rate, p.count), (0.0, 0));
    }
}
