//! A controller's free parameters as a search space: the unit cube [0, 1]^d that the
//! optimizer sees, mapped to values by bounds on a linear or log scale, and written
//! into a scenario's controller section by name.

use serde::Serialize;
use std::collections::BTreeMap;

use crate::config::Scenario;
use crate::config::{ParamScale, ParamSpec};
use crate::control::{get_number, set_number, Tunable};

#[derive(Debug, Clone, Serialize)]
pub struct Param {
    pub name: String,
    pub spec: ParamSpec,
    /// Where it lives in the controller's table, and its value when the table lacks it.
    #[serde(skip)]
    key: &'static str,
    #[serde(skip)]
    default: f64,
}

#[derive(Debug, Clone)]
pub struct Space {
    /// The controller (its name in `compare`) whose parameters these are.
    pub controller: String,
    /// The search's dimensions, in the order of their names (the search's own order,
    /// kept so that a tune's history stays what it was).
    pub params: Vec<Param>,
    /// `params`' indices in the kind's declared order (`ControllerConfig::TUNABLES`):
    /// the order the outputs list them in.
    declared: Vec<usize>,
}

impl Space {
    /// The space of controller `name` of `s` from its `[tuning.<name>]` table; (key,
    /// reason) for a bad entry. The names it may use are its kind's declared tunables;
    /// without a table, all of them within their suggested bounds.
    pub fn new(name: &str, s: &Scenario, table: Option<&BTreeMap<String, ParamSpec>>) -> Result<Self, (String, String)> {
        let (spec, _) = s.registry.resolve(name, &s.controller)?;
        let declared: BTreeMap<String, ParamSpec>;
        let table = match table {
            Some(t) => t,
            None => {
                declared = spec
                    .tunables
                    .iter()
                    .map(|t| {
                        let scale = if t.log { ParamScale::Log } else { ParamScale::Linear };
                        (t.name.to_string(), ParamSpec { bounds: t.bounds, scale })
                    })
                    .collect();
                &declared
            }
        };
        if table.is_empty() {
            return Err((name.into(), "declares no free parameter".into()));
        }
        let mut params = Vec::new();
        for (param, bounds) in table {
            let bad = |r: String| Err((format!("{name}.{param}"), r));
            let Some(t): Option<&Tunable> = spec.tunable(param) else {
                let known: Vec<&str> = spec.tunables.iter().map(|t| t.name).collect();
                return bad(format!("is not a parameter of {} (it has {})", spec.kind, known.join(", ")));
            };
            let [lo, hi] = bounds.bounds;
            if !(lo.is_finite() && hi.is_finite()) || lo >= hi {
                return bad(format!("bounds [{lo}, {hi}] must be finite with lo < hi"));
            }
            if lo < 0.0 {
                return bad(format!("bound {lo} < 0: gains, scales and filters are not negative"));
            }
            if bounds.scale == ParamScale::Log && lo <= 0.0 {
                return bad(format!("a log scale needs bounds > 0, not {lo}"));
            }
            params.push(Param { name: param.clone(), spec: bounds.clone(), key: t.key, default: t.default });
        }
        let rank = |p: &Param| spec.tunables.iter().position(|t| t.name == p.name).unwrap_or(usize::MAX);
        let mut declared: Vec<usize> = (0..params.len()).collect();
        declared.sort_by_key(|&i| rank(&params[i]));
        Ok(Space { controller: name.to_string(), params, declared })
    }

    /// `values` (one per dimension, in the search's order) in the kind's declared order.
    pub fn declared<T: Copy>(&self, values: &[T]) -> Vec<T> {
        self.declared.iter().map(|&i| values[i]).collect()
    }

    /// The parameters' names in the kind's declared order.
    pub fn declared_names(&self) -> Vec<&str> {
        self.declared.iter().map(|&i| self.params[i].name.as_str()).collect()
    }

    /// The controller's table as it runs in `s` (older tables folded in).
    fn effective(&self, s: &Scenario) -> toml::Table {
        s.registry.resolve(&self.controller, &s.controller).map(|(_, t)| t).unwrap_or_default()
    }

    pub fn dim(&self) -> usize {
        self.params.len()
    }

    /// Values of a point of the unit cube (clamped into it).
    pub fn values(&self, unit: &[f64]) -> Vec<f64> {
        self.params
            .iter()
            .zip(unit)
            .map(|(p, u)| {
                let (u, [lo, hi]) = (u.clamp(0.0, 1.0), p.spec.bounds);
                match p.spec.scale {
                    ParamScale::Linear => lo + u * (hi - lo),
                    ParamScale::Log => (lo.ln() + u * (hi.ln() - lo.ln())).exp(),
                }
            })
            .collect()
    }

    /// A scenario's own values, one per dimension, as its controller runs them (the
    /// kind's default where its table leaves one out; not clamped to the bounds).
    pub fn own_values(&self, s: &Scenario) -> Vec<f64> {
        let table = self.effective(s);
        self.params.iter().map(|p| get_number(&table, p.key).unwrap_or(p.default)).collect()
    }

    /// The unit point of a scenario's own values (clamped to the bounds).
    pub fn unit_of(&self, s: &Scenario) -> Vec<f64> {
        self.params
            .iter()
            .zip(self.own_values(s))
            .map(|(p, v)| {
                let [lo, hi] = p.spec.bounds;
                let v = v.clamp(lo, hi);
                match p.spec.scale {
                    ParamScale::Linear => (v - lo) / (hi - lo),
                    ParamScale::Log => (v.ln() - lo.ln()) / (hi.ln() - lo.ln()),
                }
            })
            .collect()
    }

    /// Writes the values into the controller's own `[controller.<name>]` table (which
    /// an older table it folds in yields to).
    pub fn apply(&self, s: &mut Scenario, values: &[f64]) {
        let effective = self.effective(s);
        let own = s.controller.entry(self.controller.clone()).or_default();
        for (p, v) in self.params.iter().zip(values) {
            // an array (output_scale) starts from its values as they run
            let name = p.key.split('[').next().unwrap_or(p.key);
            let fill: Vec<f64> = match effective.get(name) {
                Some(toml::Value::Array(a)) => {
                    a.iter().map(|x| x.as_float().or_else(|| x.as_integer().map(|i| i as f64)).unwrap_or(0.0)).collect()
                }
                _ => vec![p.default; 3],
            };
            set_number(own, p.key, *v, &fill);
        }
    }
}
