//! Parameters reach a component as TOML text and are parsed into its own typed
//! struct. Derive `Deserialize` with `#[serde(deny_unknown_fields, default)]` so that
//! a typo is rejected rather than ignored; errors name the field and the type.

use serde::de::DeserializeOwned;

use crate::types::{ErrorKind, PluginError};

/// A component's parameter struct.
pub trait Params: DeserializeOwned + Default + serde::Serialize {
    /// Name, TOML type, and one-line doc of each parameter (the default comes from
    /// `Default`).
    const DOCS: &'static [(&'static str, &'static str, &'static str)];

    /// Checks values that the type alone cannot (ranges, relations).
    fn check(&self) -> Result<(), String> {
        Ok(())
    }
}

/// Parses `text` (a TOML table; empty means all defaults) into `T`, then checks it.
pub fn parse_params<T: Params>(component: &str, text: &str) -> Result<T, PluginError> {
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
