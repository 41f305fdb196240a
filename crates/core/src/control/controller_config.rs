//! What a controller kind implements: its configuration (`ControllerConfig`, the table
//! it deserializes from, checks and builds from), the parameters `tune` may search
//! (`Tunable`) and the range check most kinds share. A kind imports this room and the
//! trait's (`controller.rs`) only; the registry imports the kinds.

use std::collections::BTreeMap;

use serde::de::DeserializeOwned;

use super::controller::{BuildContext, Controller};
use crate::plant::EncoderLocation;

/// The `[controller]` table: one table per name.
pub type ControllerTables = BTreeMap<String, toml::Table>;

/// A parameter `tune` may search: its name in `[tuning.<name>]`, where it lives in the
/// controller's table (`key` or `key[i]`), its unit, the value a table without it
/// means, and suggested bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tunable {
    pub name: &'static str,
    pub key: &'static str,
    pub unit: &'static str,
    pub default: f64,
    pub bounds: [f64; 2],
    pub log: bool,
}

/// A controller kind's configuration: what its table deserializes into.
pub trait ControllerConfig: DeserializeOwned + 'static {
    /// The kind's name, as `compare` or `kind = "…"` give it.
    const KIND: &'static str;
    /// One line on what it is.
    const SUMMARY: &'static str;
    /// What `tune` may search.
    const TUNABLES: &'static [Tunable] = &[];
    /// The encoders it reads besides the position loop's (`[sensors] encoders` must fit
    /// them): a dual-loop servo's motor and arm encoders.
    const ENCODERS: &'static [EncoderLocation] = &[];

    /// Range checks serde cannot express: (key within the table, reason).
    fn check(&self) -> Result<(), (String, String)> {
        Ok(())
    }

    fn build(self, ctx: &BuildContext<'_>) -> Result<Box<dyn Controller>, (String, String)>;

    /// The table controller `name` reads (a kind may fold in older tables).
    fn table(name: &str, tables: &ControllerTables) -> toml::Table {
        tables.get(name).cloned().unwrap_or_default()
    }

    /// The table a key of controller `name` was written in (for error messages).
    fn origin(name: &str, _key: &str, _tables: &ControllerTables) -> String {
        name.to_string()
    }
}

/// A bad key of a controller's table: (key within the table, reason).
pub type KeyError = (String, String);

/// Every (key, value) a finite number above 0, or at least 0 when `zero_allowed`.
pub fn check_positive(pairs: &[(&str, f64)], zero_allowed: bool) -> Result<(), KeyError> {
    for (k, v) in pairs {
        let ok = v.is_finite() && if zero_allowed { *v >= 0.0 } else { *v > 0.0 };
        if !ok {
            return Err((k.to_string(), format!("{v} must be a finite number {} 0", if zero_allowed { ">=" } else { ">" })));
        }
    }
    Ok(())
}
