//! The controllers a scenario can name, by kind. A scenario's `compare` lists names;
//! each name's `[controller.<name>]` table holds its parameters and, where the name is
//! not a kind itself, `kind = "…"`. A kind is a `ControllerConfig`: a table that
//! deserializes into it, checks itself and builds the controller. `Registry::builtin()`
//! has the twin's own; `with` adds yours (see `examples/custom_controller.rs`).

use std::sync::Arc;

use super::controller::{BuildContext, Controller};
use super::controller_config::{ControllerConfig, ControllerTables, KeyError, Tunable};
use crate::plant::EncoderLocation;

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
gives it to every command (docs/controllers.md, \"Writing one\")";

/// The kinds a scenario may use. A kind added under a name the registry already has is
/// a collision, refused wherever the name is resolved (and by `delta_twin_cli::main_with`
/// at start): replacing a kind is said with `replacing`, never done by accident.
#[derive(Clone)]
pub struct Registry {
    specs: Arc<Vec<ControllerSpec>>,
    /// Kinds added twice with `with`: (kind, the added kind's summary).
    collisions: Arc<Vec<(&'static str, &'static str)>>,
    /// Kinds `replacing` put in place of a kind of the same name.
    replaced: Arc<Vec<&'static str>>,
}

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
        self.kinds() == other.kinds() && self.collisions == other.collisions && self.replaced == other.replaced
    }
}

impl Registry {
    /// The twin's own controllers: one line each.
    pub fn builtin() -> Self {
        Registry {
            specs: Arc::new(vec![
                ControllerSpec::of::<super::pid_controller::PidControllerConfig>(),
                ControllerSpec::of::<super::fuzzy_pid_controller::FuzzyPidControllerConfig>(),
                ControllerSpec::of::<super::computed_torque::ComputedTorqueConfig>(),
                ControllerSpec::of::<super::adrc::AdrcConfig>(),
                ControllerSpec::of::<super::dual_loop::DualLoopConfig>(),
            ]),
            collisions: Arc::default(),
            replaced: Arc::default(),
        }
    }

    /// This registry and `spec`. A kind of the same name is not replaced: the name is
    /// then a collision (`collisions`), which every use of the name refuses.
    pub fn with(self, spec: ControllerSpec) -> Self {
        if self.get(spec.kind).is_none() {
            let mut specs = self.specs.to_vec();
            specs.push(spec);
            return Registry { specs: Arc::new(specs), ..self };
        }
        let mut collisions = self.collisions.to_vec();
        collisions.push((spec.kind, spec.summary));
        Registry { collisions: Arc::new(collisions), ..self }
    }

    /// This registry with `spec` in place of the kind of the same name (or added, where
    /// there is none): the explicit way to replace a built-in kind. `replaced` lists it.
    pub fn replacing(self, spec: ControllerSpec) -> Self {
        let mut replaced = self.replaced.to_vec();
        if self.get(spec.kind).is_some() {
            replaced.push(spec.kind);
        }
        let mut specs: Vec<ControllerSpec> = self.specs.iter().filter(|s| s.kind != spec.kind).copied().collect();
        specs.push(spec);
        Registry { specs: Arc::new(specs), replaced: Arc::new(replaced), ..self }
    }

    /// The kinds replaced on purpose (`replacing`).
    pub fn replaced(&self) -> &[&'static str] {
        &self.replaced
    }

    /// Refuses a registry in which a kind was added under a name it already had.
    pub fn check_collisions(&self) -> Result<(), String> {
        match self.collisions.first() {
            None => Ok(()),
            Some((kind, _)) => Err(self.collision_message(kind)),
        }
    }

    fn collision_message(&self, kind: &str) -> String {
        let added = self.collisions.iter().find(|(k, _)| *k == kind).map_or("", |(_, s)| s);
        let had = self.get(kind).map_or("", |s| s.summary);
        format!(
            "two controller kinds are named `{kind}`: the registry's own ({had}) and one added by `Registry::with` ({added}); \
             give yours a name of its own (`ControllerConfig::KIND`), or replace the kind on purpose with \
             `Registry::replacing(ControllerSpec::of::<YourConfig>())`"
        )
    }

    pub fn kinds(&self) -> Vec<&'static str> {
        self.specs.iter().map(|s| s.kind).collect()
    }

    pub fn get(&self, kind: &str) -> Option<&ControllerSpec> {
        self.specs.iter().find(|s| s.kind == kind)
    }

    /// The kind and the table of controller `name`; (key, reason) when it has none.
    pub fn resolve(&self, name: &str, tables: &ControllerTables) -> Result<(&ControllerSpec, toml::Table), (String, String)> {
        let known = self.kinds().join(", ");
        let kind = match tables.get(name).and_then(|t| t.get("kind")) {
            Some(toml::Value::String(k)) => k.as_str(),
            Some(_) => return Err((format!("controller.{name}.kind"), "must be a string naming a controller kind".into())),
            None => name,
        };
        if self.collisions.iter().any(|(k, _)| *k == kind) {
            let key =
                if tables.get(name).is_some_and(|t| t.contains_key("kind")) { format!("controller.{name}.kind") } else { "compare".into() };
            return Err((key, self.collision_message(kind)));
        }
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
        self.specs.iter().filter(|s| s.encoders.iter().all(|e| fitted.contains(e))).map(|s| s.kind).collect()
    }

    /// Builds controller `name` for a run.
    pub fn build(&self, name: &str, tables: &ControllerTables, ctx: &BuildContext<'_>) -> Result<Box<dyn Controller>, (String, String)> {
        let (spec, table) = self.resolve(name, tables)?;
        if let Some(missing) = spec.encoders.iter().find(|e| !ctx.encoders.has(**e)) {
            return Err((
                "sensors.encoders".into(),
                format!(
                    "controller `{name}` ({}) reads the {} encoder, which the machine does not fit ({}): \
                     fit it with [sensors] encoders = {}",
                    spec.kind,
                    toml_name(missing),
                    toml_list(&ctx.encoders.fitted),
                    toml_list(&crate::plant::encoder_union(&ctx.encoders.fitted, spec.encoders))
                ),
            ));
        }
        (spec.build)(&table, ctx).map_err(|(k, r)| (spec.key_of(name, &k, tables), r))
    }
}

/// An encoder's name as a scenario writes it (`"motor"`).
fn toml_name(e: &EncoderLocation) -> String {
    toml::Value::try_from(e).map_or_else(|_| format!("{e:?}"), |v| v.as_str().unwrap_or_default().to_string())
}

/// Encoders as a TOML array (`["motor", "arm"]`), ready to paste into `[sensors]`.
fn toml_list(e: &[EncoderLocation]) -> String {
    format!("[{}]", e.iter().map(|e| format!("\"{}\"", toml_name(e))).collect::<Vec<_>>().join(", "))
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

    /// A kind of someone's own that borrows a built-in kind's name.
    #[derive(serde::Deserialize)]
    struct Impostor {}

    impl ControllerConfig for Impostor {
        const KIND: &'static str = "dual_loop";
        const SUMMARY: &'static str = "someone's own law under a built-in name";
        fn build(self, _: &BuildContext<'_>) -> Result<Box<dyn Controller>, KeyError> {
            Err((String::new(), "never built".into()))
        }
    }

    #[test]
    fn a_kind_named_like_a_built_in_is_refused_unless_it_replaces_it_on_purpose() {
        let clash = Registry::builtin().with(ControllerSpec::of::<Impostor>());
        let message = clash.check_collisions().unwrap_err();
        assert!(message.contains("`dual_loop`") && message.contains("Registry::replacing"), "{message}");
        // the built-in kind is not silently replaced: naming it is refused with the reason
        let (key, reason) = clash.check("dual_loop", &ControllerTables::new()).unwrap_err();
        assert_eq!((key.as_str(), reason), ("compare", message.clone()));
        let named = tables("[mine]\nkind = \"dual_loop\"\n");
        assert_eq!(clash.check("mine", &named).unwrap_err().0, "controller.mine.kind");
        // other kinds still resolve, and `--help` lists one `dual_loop`
        let pid = tables("[pid]\nkp = 80.0\nki = 0.0\nkd = 1.5\n");
        clash.check("pid", &pid).unwrap();
        assert_eq!(clash.kinds().iter().filter(|k| **k == "dual_loop").count(), 1);

        let replaced = Registry::builtin().replacing(ControllerSpec::of::<Impostor>());
        assert!(replaced.check_collisions().is_ok());
        assert_eq!(replaced.replaced(), ["dual_loop"]);
        assert_eq!(replaced.get("dual_loop").unwrap().summary, Impostor::SUMMARY);
        assert!(Registry::builtin().check_collisions().is_ok() && Registry::builtin().replaced().is_empty());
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
