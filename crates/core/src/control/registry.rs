//! The controllers a scenario can name, by kind. A scenario's `compare` lists names;
//! each name's `[controller.<name>]` table holds its parameters and, where the name is
//! not a kind itself, `kind = "…"`. A kind is a `ControllerConfig`: a table that
//! deserializes into it, checks itself and builds the controller. `Registry::builtin()`
//! has the twin's own; `with` adds yours (see `examples/custom_controller.rs`).

use std::collections::BTreeMap;
use std::sync::Arc;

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

/// Builds a kind's controller from its table.
type BuildFn = fn(&toml::Table, &BuildContext<'_>) -> Result<Box<dyn Controller>, KeyError>;

/// A kind in the registry: its config's functions.
#[derive(Clone, Copy)]
pub struct ControllerSpec {
    pub kind: &'static str,
    pub summary: &'static str,
    pub tunables: &'static [Tunable],
    pub encoders: &'static [EncoderLocation],
    table: fn(&str, &ControllerTables) -> toml::Table,
    origin: fn(&str, &str, &ControllerTables) -> String,
    check: fn(&toml::Table) -> Result<(), KeyError>,
    build: BuildFn,
}

/// Deserializes a table into `C`, naming the key that failed (serde_path_to_error
/// tracks the path through the table; a missing field is named from the message).
fn parse<C: ControllerConfig>(table: &toml::Table) -> Result<C, (String, String)> {
    let mut t = table.clone();
    t.remove("kind");
    let c: C = serde_path_to_error::deserialize(toml::Value::Table(t)).map_err(|e| {
        let path = e.path().to_string();
        let message = e.inner().message().to_string();
        let missing = message.strip_prefix("missing field `").and_then(|m| m.split('`').next());
        let key = match (path.as_str(), missing) {
            (".", Some(field)) => field.to_string(),
            (".", None) => String::new(),
            (p, Some(field)) => format!("{p}.{field}"),
            (p, None) => p.to_string(),
        };
        (key, message)
    })?;
    c.check()?;
    Ok(c)
}

impl ControllerSpec {
    pub fn of<C: ControllerConfig>() -> Self {
        ControllerSpec {
            kind: C::KIND,
            summary: C::SUMMARY,
            tunables: C::TUNABLES,
            encoders: C::ENCODERS,
            table: C::table,
            origin: C::origin,
            check: |t| parse::<C>(t).map(drop),
            build: |t, ctx| parse::<C>(t)?.build(ctx),
        }
    }

    pub fn tunable(&self, name: &str) -> Option<&Tunable> {
        self.tunables.iter().find(|t| t.name == name)
    }
}

/// The tail of an unknown-kind message: where kinds come from.
const HOW_TO_ADD: &str = "; these are the kinds of this registry: a kind of your own joins it by \
`Registry::builtin().with(ControllerSpec::of::<YourConfig>())`, and `delta_twin_cli::main_with(registry)` \
gives it to every command (docs/controllers.md, \"Your own controller\")";

/// The kinds a scenario may use.
#[derive(Clone)]
pub struct Registry(Arc<Vec<ControllerSpec>>);

impl Default for Registry {
    fn default() -> Self {
        Registry::builtin()
    }
}

impl std::fmt::Debug for Registry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.kinds()).finish()
    }
}

impl PartialEq for Registry {
    fn eq(&self, other: &Self) -> bool {
        self.kinds() == other.kinds()
    }
}

impl Registry {
    /// The twin's own controllers: one line each.
    pub fn builtin() -> Self {
        Registry(Arc::new(vec![
            ControllerSpec::of::<super::pid_controller::PidControllerConfig>(),
            ControllerSpec::of::<super::fuzzy_pid_controller::FuzzyPidControllerConfig>(),
            ControllerSpec::of::<super::computed_torque::ComputedTorqueConfig>(),
            ControllerSpec::of::<super::adrc::AdrcConfig>(),
            ControllerSpec::of::<super::dual_loop::DualLoopConfig>(),
        ]))
    }

    /// This registry and `spec` (which replaces a kind of the same name).
    pub fn with(self, spec: ControllerSpec) -> Self {
        let mut specs: Vec<ControllerSpec> = self.0.iter().filter(|s| s.kind != spec.kind).copied().collect();
        specs.push(spec);
        Registry(Arc::new(specs))
    }

    pub fn kinds(&self) -> Vec<&'static str> {
        self.0.iter().map(|s| s.kind).collect()
    }

    pub fn get(&self, kind: &str) -> Option<&ControllerSpec> {
        self.0.iter().find(|s| s.kind == kind)
    }

    /// The kind and the table of controller `name`; (key, reason) when it has none.
    pub fn resolve(&self, name: &str, tables: &ControllerTables) -> Result<(&ControllerSpec, toml::Table), (String, String)> {
        let known = self.kinds().join(", ");
        let kind = match tables.get(name).and_then(|t| t.get("kind")) {
            Some(toml::Value::String(k)) => k.as_str(),
            Some(_) => return Err((format!("controller.{name}.kind"), "must be a string naming a controller kind".into())),
            None => name,
        };
        let Some(spec) = self.get(kind) else {
            return Err(match tables.get(name).is_some_and(|t| t.contains_key("kind")) {
                true => (format!("controller.{name}.kind"), format!("unknown controller kind `{kind}` (known: {known}){HOW_TO_ADD}")),
                false => (
                    "compare".into(),
                    format!("`{name}` is neither a controller kind ({known}) nor a [controller.{name}] table with a `kind`{HOW_TO_ADD}"),
                ),
            });
        };
        Ok((spec, (spec.table)(name, tables)))
    }

    /// Checks controller `name`'s table; the key is the full `controller.<table>.<key>`.
    pub fn check(&self, name: &str, tables: &ControllerTables) -> Result<(), (String, String)> {
        let (spec, table) = self.resolve(name, tables)?;
        (spec.check)(&table).map_err(|(k, r)| (spec.key_of(name, &k, tables), r))
    }

    /// The kinds that can run on a machine fitting the encoders `fitted` (a dual-loop
    /// servo needs both).
    pub fn kinds_for(&self, fitted: &[EncoderLocation]) -> Vec<&'static str> {
        self.0.iter().filter(|s| s.encoders.iter().all(|e| fitted.contains(e))).map(|s| s.kind).collect()
    }

    /// Builds controller `name` for a run.
    pub fn build(&self, name: &str, tables: &ControllerTables, ctx: &BuildContext<'_>) -> Result<Box<dyn Controller>, (String, String)> {
        let (spec, table) = self.resolve(name, tables)?;
        if let Some(missing) = spec.encoders.iter().find(|e| !ctx.encoders.has(**e)) {
            return Err((
                "sensors.encoders".into(),
                format!(
                    "controller `{name}` ({}) reads the {missing:?} encoder, which the machine does not fit ({:?}): \
                     fit it with [sensors] encoders = {:?}",
                    spec.kind,
                    ctx.encoders.fitted,
                    crate::plant::encoder_union(&ctx.encoders.fitted, spec.encoders)
                ),
            ));
        }
        (spec.build)(&table, ctx).map_err(|(k, r)| (spec.key_of(name, &k, tables), r))
    }
}

impl ControllerSpec {
    fn key_of(&self, name: &str, key: &str, tables: &ControllerTables) -> String {
        let table = (self.origin)(name, key, tables);
        if key.is_empty() {
            format!("controller.{table}")
        } else {
            format!("controller.{table}.{key}")
        }
    }
}

/// A value at `key` or `key[i]` of a table, as a number.
pub fn get_number(table: &toml::Table, key: &str) -> Option<f64> {
    let (name, index) = split_index(key);
    let v = table.get(name)?;
    let v = match index {
        Some(i) => v.as_array()?.get(i)?,
        None => v,
    };
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

/// Writes a number at `key` or `key[i]` of a table (an array is made from `fill` where
/// it does not exist yet).
pub fn set_number(table: &mut toml::Table, key: &str, value: f64, fill: &[f64]) {
    let (name, index) = split_index(key);
    match index {
        None => {
            table.insert(name.into(), toml::Value::Float(value));
        }
        Some(i) => {
            let mut items: Vec<toml::Value> = match table.get(name) {
                Some(toml::Value::Array(a)) => a.clone(),
                _ => fill.iter().map(|v| toml::Value::Float(*v)).collect(),
            };
            if items.len() <= i {
                items.resize(i + 1, toml::Value::Float(0.0));
            }
            items[i] = toml::Value::Float(value);
            table.insert(name.into(), toml::Value::Array(items));
        }
    }
}

fn split_index(key: &str) -> (&str, Option<usize>) {
    match key.split_once('[') {
        Some((name, rest)) => (name, rest.trim_end_matches(']').parse().ok()),
        None => (key, None),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tables(text: &str) -> ControllerTables {
        toml::from_str(text).unwrap()
    }

    #[test]
    fn a_name_resolves_to_its_kind_and_a_key_to_its_table() {
        let r = Registry::builtin();
        let t = tables("[slow]\nkind = \"adrc\"\ncontroller_bandwidth_hz = 2.0\n");
        let (spec, table) = r.resolve("slow", &t).unwrap();
        assert_eq!(spec.kind, "adrc");
        assert_eq!(get_number(&table, "controller_bandwidth_hz"), Some(2.0));
        // `kind` is not a parameter of the kind
        assert!(r.check("slow", &t).is_ok());
        let bad = tables("[slow]\nkind = \"adrc\"\nobserver_bandwidth_hz = 1.0\n");
        assert_eq!(r.check("slow", &bad).unwrap_err().0, "controller.slow.controller_bandwidth_hz");
    }

    #[test]
    fn indexed_keys_read_and_write_one_element() {
        let mut t: toml::Table = toml::from_str("output_scale = [1.0, 2.0, 3.0]").unwrap();
        assert_eq!(get_number(&t, "output_scale[1]"), Some(2.0));
        set_number(&mut t, "output_scale[1]", 5.0, &[1.0; 3]);
        assert_eq!(get_number(&t, "output_scale[1]"), Some(5.0));
        assert_eq!(get_number(&t, "output_scale[0]"), Some(1.0));
    }
}
