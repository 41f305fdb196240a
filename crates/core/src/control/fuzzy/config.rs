//! Fuzzy rule-base configuration as read from a scenario file, the two built-in
//! presets, and the validation that turns a configuration into a `FuzzySystem`.
//!
//! A user section overrides the preset piece by piece: `e`, `ec`, or any output's
//! sets, table or rule list.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

use super::engine::{AndOperator, Defuzzification, FuzzySet, FuzzySystem, OutputVariable, Rule, Variable};
use super::membership::Membership;

/// Output names, in the order `FuzzySystem::evaluate` returns them.
pub const OUTPUTS: [&str; 3] = ["dkp", "dki", "dkd"];

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Preset {
    /// The paper's 3×3 rule base (Tables 1–2) with the reconstructed ΔKd table.
    #[default]
    Paper,
    /// The widely used 7×7 NB..PB rule base (Liu Jinkun, "Advanced PID control").
    Liu7,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SetConfig {
    pub name: String,
    #[serde(default, deserialize_with = "crate::fixed_array::exact_option")]
    pub triangle: Option<[f64; 3]>,
    #[serde(default, deserialize_with = "crate::fixed_array::exact_option")]
    pub trapezoid: Option<[f64; 4]>,
    #[serde(default, deserialize_with = "crate::fixed_array::exact_option")]
    pub gaussian: Option<[f64; 2]>,
    /// Singleton position, for weighted-average defuzzification (outputs only).
    pub value: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariableConfig {
    #[serde(deserialize_with = "crate::fixed_array::exact")]
    pub universe: [f64; 2],
    pub sets: Vec<SetConfig>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RuleConfig {
    pub e: String,
    pub ec: String,
    pub then: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct OutputConfig {
    #[serde(default, deserialize_with = "crate::fixed_array::exact_option")]
    pub universe: Option<[f64; 2]>,
    pub sets: Option<Vec<SetConfig>>,
    /// Rows by e's sets, columns by ec's sets, cells name the output set.
    pub table: Option<Vec<Vec<String>>>,
    /// Alternative to `table`: explicit rules.
    pub rules: Option<Vec<RuleConfig>>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct FuzzyConfig {
    #[serde(default)]
    pub preset: Preset,
    pub and: Option<AndOperator>,
    pub defuzzification: Option<Defuzzification>,
    pub centroid_points: Option<usize>,
    pub e: Option<VariableConfig>,
    pub ec: Option<VariableConfig>,
    #[serde(default)]
    pub outputs: BTreeMap<String, OutputConfig>,
}

/// A configuration error: the dotted key below the fuzzy section, and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{key}: {reason}")]
pub struct FuzzyConfigError {
    pub key: String,
    pub reason: String,
}

fn err<T>(key: impl Into<String>, reason: impl Into<String>) -> Result<T, FuzzyConfigError> {
    Err(FuzzyConfigError { key: key.into(), reason: reason.into() })
}

fn tri(name: &str, p: [f64; 3], value: Option<f64>) -> SetConfig {
    SetConfig { name: name.into(), triangle: Some(p), trapezoid: None, gaussian: None, value }
}

fn table(rows: &[&str]) -> Vec<Vec<String>> {
    rows.iter().map(|r| r.split_whitespace().map(String::from).collect()).collect()
}

/// The paper's configuration, exactly: N, Z, P triangles on [−1, 1], AND = min,
/// singletons −0.01, 0, +0.01, weighted average, Tables 1 and 2 as printed, and
/// ΔKd reconstructed from the tuning principles of section 3.2 (see README).
fn paper() -> FuzzyConfig {
    let input = VariableConfig {
        universe: [-1.0, 1.0],
        sets: vec![tri("N", [-1.0, -1.0, 0.0], None), tri("Z", [-1.0, 0.0, 1.0], None), tri("P", [0.0, 1.0, 1.0], None)],
    };
    let out_sets =
        vec![tri("N", [-0.01, -0.01, 0.0], Some(-0.01)), tri("Z", [-0.01, 0.0, 0.01], Some(0.0)), tri("P", [0.0, 0.01, 0.01], Some(0.01))];
    assemble(Preset::Paper, input, out_sets, [&["N N N", "N P P", "P P P"], &["Z Z Z", "P P P", "Z Z Z"], &["N N N", "Z P Z", "N N N"]])
}

/// The 7×7 rule base found in most fuzzy-PID texts (Liu Jinkun), on [−1, 1] with
/// evenly spaced triangles and singletons at k/3·0.01 (the paper's output range).
fn liu7() -> FuzzyConfig {
    const NAMES: [&str; 7] = ["NB", "NM", "NS", "ZO", "PS", "PM", "PB"];
    let sets = |scale: f64, singletons: bool| -> Vec<SetConfig> {
        (0..7)
            .map(|k| {
                let c = (k as f64 - 3.0) / 3.0;
                let (a, b) = ((c - 1.0 / 3.0).max(-1.0), (c + 1.0 / 3.0).min(1.0));
                tri(NAMES[k], [a * scale, c * scale, b * scale], singletons.then_some(c * scale))
            })
            .collect()
    };
    let input = VariableConfig { universe: [-1.0, 1.0], sets: sets(1.0, false) };
    let dkp: &[&str] = &[
        "PB PB PM PM PS ZO ZO",
        "PB PB PM PS PS ZO NS",
        "PM PM PM PS ZO NS NS",
        "PM PM PS ZO NS NM NM",
        "PS PS ZO NS NS NM NM",
        "PS ZO NS NM NM NM NB",
        "ZO ZO NM NM NM NB NB",
    ];
    let dki: &[&str] = &[
        "NB NB NM NM NS ZO ZO",
        "NB NB NM NS NS ZO ZO",
        "NB NM NS NS ZO PS PS",
        "NM NM NS ZO PS PM PM",
        "NM NS ZO PS PS PM PB",
        "ZO ZO PS PS PM PB PB",
        "ZO ZO PS PM PM PB PB",
    ];
    let dkd: &[&str] = &[
        "PS NS NB NB NB NM PS",
        "PS NS NB NM NM NS ZO",
        "ZO NS NM NM NS NS ZO",
        "ZO NS NS NS NS NS ZO",
        "ZO ZO ZO ZO ZO ZO ZO",
        "PB NS PS PS PS PS PB",
        "PB PM PM PM PS PS PB",
    ];
    assemble(Preset::Liu7, input, sets(0.01, true), [dkp, dki, dkd])
}

/// A preset from its input variable (used for e and ec), output sets on [−0.01, 0.01],
/// and the ΔKp, ΔKi, ΔKd tables; min AND and weighted average.
fn assemble(preset: Preset, input: VariableConfig, out_sets: Vec<SetConfig>, tables: [&[&str]; 3]) -> FuzzyConfig {
    let outputs = OUTPUTS
        .iter()
        .zip(tables)
        .map(|(name, rows)| {
            (
                name.to_string(),
                OutputConfig { universe: Some([-0.01, 0.01]), sets: Some(out_sets.clone()), table: Some(table(rows)), rules: None },
            )
        })
        .collect();
    FuzzyConfig {
        preset,
        and: Some(AndOperator::Min),
        defuzzification: Some(Defuzzification::WeightedAverage),
        centroid_points: Some(1001),
        e: Some(input.clone()),
        ec: Some(input),
        outputs,
    }
}

impl FuzzyConfig {
    pub fn preset(p: Preset) -> Self {
        match p {
            Preset::Paper => paper(),
            Preset::Liu7 => liu7(),
        }
    }

    /// The preset with this configuration's pieces laid over it.
    pub fn resolved(&self) -> FuzzyConfig {
        let mut base = Self::preset(self.preset);
        base.and = self.and.or(base.and);
        base.defuzzification = self.defuzzification.or(base.defuzzification);
        base.centroid_points = self.centroid_points.or(base.centroid_points);
        base.e = self.e.clone().or(base.e);
        base.ec = self.ec.clone().or(base.ec);
        for (name, o) in &self.outputs {
            let b = base.outputs.entry(name.clone()).or_default();
            b.universe = o.universe.or(b.universe);
            b.sets = o.sets.clone().or(b.sets.take());
            if o.table.is_some() || o.rules.is_some() {
                b.table = o.table.clone();
                b.rules = o.rules.clone();
            }
        }
        base
    }

    /// Validates and builds the inference system. Keys in errors are relative to the
    /// fuzzy section (e.g. `outputs.dkd.table[1][2]`).
    pub fn build(&self) -> Result<FuzzySystem, FuzzyConfigError> {
        let c = self.resolved();
        for name in c.outputs.keys() {
            if !OUTPUTS.contains(&name.as_str()) {
                return err(format!("outputs.{name}"), format!("unknown output; expected one of {OUTPUTS:?}"));
            }
        }
        let e = variable("e", c.e.as_ref().expect("preset"), false)?;
        let ec = variable("ec", c.ec.as_ref().expect("preset"), false)?;
        let centroid_points = c.centroid_points.unwrap_or(1001);
        if !(2..=1_000_000).contains(&centroid_points) {
            return err("centroid_points", format!("{centroid_points} must be in 2..=1000000"));
        }
        let defuzz = c.defuzzification.unwrap_or_default();
        let mut outputs = Vec::new();
        for name in OUTPUTS {
            let key = format!("outputs.{name}");
            let o = c.outputs.get(name).ok_or_else(|| FuzzyConfigError { key: key.clone(), reason: "missing".into() })?;
            let universe = o.universe.ok_or_else(|| FuzzyConfigError { key: format!("{key}.universe"), reason: "missing".into() })?;
            let sets = o.sets.clone().ok_or_else(|| FuzzyConfigError { key: format!("{key}.sets"), reason: "missing".into() })?;
            let var = variable(&key, &VariableConfig { universe, sets: sets.clone() }, true)?;
            let singletons: Vec<f64> = sets.iter().map(|s| s.value.unwrap_or_else(|| s_peak(s))).collect();
            if defuzz == Defuzzification::WeightedAverage {
                if let Some((k, s)) = sets.iter().enumerate().find(|(_, s)| s.value.is_none()) {
                    return err(
                        format!("{key}.sets[{k}]"),
                        format!("set `{}` needs a singleton `value` for weighted-average defuzzification", s.name),
                    );
                }
            }
            let rules = rules(&key, o, &e, &ec, &var)?;
            outputs.push(OutputVariable { variable: var, singletons, rules });
        }
        Ok(FuzzySystem { inputs: [e, ec], outputs, and: c.and.unwrap_or_default(), defuzzification: defuzz, centroid_points })
    }
}

fn s_peak(s: &SetConfig) -> f64 {
    membership(s).map(|m| m.peak()).unwrap_or(0.0)
}

fn membership(s: &SetConfig) -> Option<Membership> {
    match (s.triangle, s.trapezoid, s.gaussian) {
        (Some(t), None, None) => Some(Membership::Triangle(t)),
        (None, Some(t), None) => Some(Membership::Trapezoid(t)),
        (None, None, Some(g)) => Some(Membership::Gaussian(g)),
        _ => None,
    }
}

fn variable(key: &str, v: &VariableConfig, is_output: bool) -> Result<Variable, FuzzyConfigError> {
    let [lo, hi] = v.universe;
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return err(format!("{key}.universe"), format!("[{lo}, {hi}] must be a non-empty finite interval"));
    }
    if v.sets.is_empty() {
        return err(format!("{key}.sets"), "needs at least one set");
    }
    let mut sets = Vec::new();
    for (k, s) in v.sets.iter().enumerate() {
        let skey = format!("{key}.sets[{k}]");
        if s.name.trim().is_empty() {
            return err(skey, "set name is empty");
        }
        if sets.iter().any(|x: &FuzzySet| x.name == s.name) {
            return err(skey, format!("duplicate set name `{}`", s.name));
        }
        if !is_output && s.value.is_some() {
            return err(skey, "`value` (a singleton) is only for output sets");
        }
        let m = match membership(s) {
            Some(m) => m,
            None if is_output && s.value.is_some() && s.triangle.is_none() && s.trapezoid.is_none() && s.gaussian.is_none() => {
                // a bare singleton: a narrow triangle keeps the centroid mode usable
                let w = (hi - lo) * 1e-3;
                let x = s.value.unwrap();
                Membership::Triangle([x - w, x, x + w])
            }
            None => return err(skey, format!("set `{}` needs exactly one of triangle, trapezoid, gaussian", s.name)),
        };
        m.validate().map_err(|r| FuzzyConfigError { key: skey.clone(), reason: r })?;
        if let Some(x) = s.value {
            if !x.is_finite() {
                return err(skey, "singleton value must be finite");
            }
        }
        sets.push(FuzzySet { name: s.name.clone(), membership: m });
    }
    Ok(Variable { name: key.to_string(), universe: v.universe, sets })
}

fn rules(key: &str, o: &OutputConfig, e: &Variable, ec: &Variable, out: &Variable) -> Result<Vec<Rule>, FuzzyConfigError> {
    let lookup = |var: &Variable, name: &str, k: &str| -> Result<usize, FuzzyConfigError> {
        var.set_index(name).ok_or_else(|| FuzzyConfigError {
            key: k.to_string(),
            reason: format!(
                "`{name}` is not a set of {} (sets: {})",
                var.name,
                var.sets.iter().map(|s| s.name.as_str()).collect::<Vec<_>>().join(", ")
            ),
        })
    };
    match (&o.table, &o.rules) {
        (Some(_), Some(_)) => err(key, "give either `table` or `rules`, not both"),
        (None, None) => err(format!("{key}.table"), "missing (or give `rules`)"),
        (Some(t), None) => {
            if t.len() != e.sets.len() {
                return err(format!("{key}.table"), format!("has {} rows; e has {} sets", t.len(), e.sets.len()));
            }
            let mut out_rules = Vec::new();
            for (i, row) in t.iter().enumerate() {
                if row.len() != ec.sets.len() {
                    return err(
                        format!("{key}.table[{i}]"),
                        format!("has {} cells; ec has {} sets (every cell must be filled)", row.len(), ec.sets.len()),
                    );
                }
                for (j, cell) in row.iter().enumerate() {
                    let k = format!("{key}.table[{i}][{j}]");
                    if cell.trim().is_empty() {
                        return err(k, "empty cell: every table cell must name an output set");
                    }
                    out_rules.push(Rule { a: i, b: j, then: lookup(out, cell, &k)? });
                }
            }
            Ok(out_rules)
        }
        (None, Some(list)) => {
            if list.is_empty() {
                return err(format!("{key}.rules"), "is empty");
            }
            list.iter()
                .enumerate()
                .map(|(n, r)| {
                    let k = format!("{key}.rules[{n}]");
                    Ok(Rule {
                        a: lookup(e, &r.e, &format!("{k}.e"))?,
                        b: lookup(ec, &r.ec, &format!("{k}.ec"))?,
                        then: lookup(out, &r.then, &format!("{k}.then"))?,
                    })
                })
                .collect()
        }
    }
}
