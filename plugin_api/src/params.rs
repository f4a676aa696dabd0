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
            format!("{component}: {}", e.message().trim_end()),
        )
    })?;
    value
        .check()
        .map_err(|m| PluginError::new(ErrorKind::BadParams, format!("{component}: {m}")))?;
    Ok(value)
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
