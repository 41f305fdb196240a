//! `[uncertainty]`: a distribution for any `[plant]` key, drawn per arm or shared.
//!
//! ```toml
//! [uncertainty]
//! unknown_payload_kg = { uniform = [0.0, 1.0] }
//! coulomb_friction_scale = { uniform = [0.5, 2.0], per_arm = true }
//! torque_constant_scale = { normal = { mean = 1.0, sd = 0.03, clip = [0.9, 1.05] } }
//! ```
//!
//! Which keys exist, and which take one value per arm or a whole number, is asked of
//! `PlantSection` itself (by deserializing a probe), so this file keeps no second list.

use serde::{Deserialize, Serialize};

use super::distribution::Distribution;
use crate::config::UncertaintySection;
use crate::plant::PlantSection;

/// What a `[plant]` key holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ValueKind {
    Number,
    WholeNumber,
    PerArm,
    /// Three components (x, y, z), each drawn on its own.
    Vector,
}

/// One dimension of the study: a key, or one arm of a per-arm key.
#[derive(Debug, Clone, Serialize)]
pub struct Dimension {
    /// The column name: the key, or `key[i]` for arm i + 1.
    pub name: String,
    pub key: String,
    pub arm: Option<usize>,
    pub kind: ValueKind,
    pub distribution: Distribution,
}

fn accepts(key: &str, value: toml::Value) -> Result<(), String> {
    let mut t = toml::Table::new();
    t.insert(key.to_string(), value);
    PlantSection::deserialize(toml::Value::Table(t)).map(drop).map_err(|e| e.to_string())
}

/// What `key` holds in `[plant]`, or why it is not a key there.
fn kind_of(key: &str) -> Result<ValueKind, String> {
    if accepts(key, toml::Value::Float(1.0)).is_ok() {
        let arms = toml::Value::Array(vec![toml::Value::Float(1.0); 3]);
        return Ok(if accepts(key, arms).is_ok() { ValueKind::PerArm } else { ValueKind::Number });
    }
    if accepts(key, toml::Value::Integer(1)).is_ok() {
        return Ok(ValueKind::WholeNumber);
    }
    if accepts(key, toml::Value::Array(vec![toml::Value::Float(1.0); 3])).is_ok() {
        return Ok(ValueKind::Vector);
    }
    Err(accepts(key, toml::Value::Float(1.0)).err().unwrap_or_default())
}

/// The study's dimensions in key order (arms in order), or (key, reason) for the first bad entry.
pub fn dimensions(section: &UncertaintySection) -> Result<Vec<Dimension>, (String, String)> {
    let mut out = Vec::new();
    for (key, spec) in section {
        let bad = |r: String| (key.clone(), r);
        let kind = kind_of(key).map_err(|e| bad(format!("is not a [plant] key: {}", e.trim())))?;
        let distribution = match (&spec.uniform, &spec.normal) {
            (Some(b), None) => Distribution::Uniform(*b),
            (None, Some(n)) => Distribution::Normal { mean: n.mean, sd: n.sd, clip: n.clip },
            _ => return Err(bad("needs exactly one of `uniform = [lo, hi]` or `normal = { mean, sd }`".into())),
        };
        distribution.validate().map_err(bad)?;
        if spec.per_arm && kind != ValueKind::PerArm {
            return Err(bad("does not take one value per arm; `per_arm = true` does not apply".into()));
        }
        // the whole support must be values the plant accepts (a scale ≤ 0, a negative
        // mass): an unclipped normal reaches every value, so its tails are probed far out
        let (lo, hi) = distribution.range();
        for v in [lo, hi] {
            let mut probe = PlantSection::default();
            let component = (kind == ValueKind::Vector).then_some(0);
            set(&mut probe, key, kind, component, support_probe(v)).map_err(bad)?;
            probe.validate().map_err(|(_, r)| match v.is_finite() {
                true => bad(format!("the range reaches {v}: {r}")),
                false => bad(format!(
                    "an unclipped normal reaches every value, and this key refuses some ({r}); \
                     bound it with `clip = [lo, hi]` inside the key's range"
                )),
            })?;
        }
        let arms: Vec<Option<usize>> = if spec.per_arm || kind == ValueKind::Vector { (0..3).map(Some).collect() } else { vec![None] };
        for arm in arms {
            let name = match (kind, arm) {
                (ValueKind::Vector, Some(i)) => format!("{key}[{}]", ["x", "y", "z"][i]),
                (_, Some(i)) => format!("{key}[{}]", i + 1),
                (_, None) => key.clone(),
            };
            out.push(Dimension { name, key: key.clone(), arm, kind, distribution: distribution.clone() });
        }
    }
    Ok(out)
}

/// A value to probe the support's end `v` with: itself, or for an infinite tail a
/// value far out on it (±1e9: finite, so that it passes through the same checks, and
/// beyond every bounded key's range).
pub(crate) fn support_probe(v: f64) -> f64 {
    if v.is_finite() {
        v
    } else {
        v.signum() * 1e9
    }
}

/// Writes one drawn value into a plant table (through its TOML form, so the same
/// deserializer checks it as in a file).
fn set(plant: &mut PlantSection, key: &str, kind: ValueKind, arm: Option<usize>, v: f64) -> Result<(), String> {
    let mut table = toml::Table::try_from(&*plant).map_err(|e| e.to_string())?;
    let value = match (kind, arm) {
        (ValueKind::WholeNumber, _) => toml::Value::Integer(v.round().max(0.0) as i64),
        (ValueKind::PerArm | ValueKind::Vector, Some(i)) => {
            let mut arms: Vec<toml::Value> = match table.get(key) {
                Some(toml::Value::Array(a)) => a.clone(),
                Some(x) => vec![x.clone(); 3],
                None => vec![toml::Value::Float(0.0); 3],
            };
            arms[i] = toml::Value::Float(v);
            toml::Value::Array(arms)
        }
        _ => toml::Value::Float(v),
    };
    table.insert(key.to_string(), value);
    *plant = PlantSection::deserialize(toml::Value::Table(table)).map_err(|e| e.to_string())?;
    Ok(())
}

/// The dimensions' values at a point `u` of the unit cube (a whole-number key as the
/// whole number it runs as).
pub fn draw(dims: &[Dimension], u: &[f64]) -> Vec<f64> {
    dims.iter()
        .zip(u)
        .map(|(d, u)| {
            let v = d.distribution.quantile(*u);
            if d.kind == ValueKind::WholeNumber {
                v.round().max(0.0)
            } else {
                v
            }
        })
        .collect()
}

/// A plant with every dimension set to its drawn value, on top of `base`.
pub fn apply(base: &PlantSection, dims: &[Dimension], values: &[f64]) -> PlantSection {
    let mut plant = base.clone();
    for (d, v) in dims.iter().zip(values) {
        set(&mut plant, &d.key, d.kind, d.arm, *v).expect("validated with the study");
    }
    plant
}

#[cfg(test)]
mod tests {
    use super::*;

    fn section(text: &str) -> UncertaintySection {
        toml::from_str(text).unwrap()
    }

    #[test]
    fn keys_are_found_on_the_plant_table_with_their_kinds() {
        let dims = dimensions(&section("unknown_payload_kg = { uniform = [0.0, 1.0] }\ncoulomb_friction_scale = { uniform = [0.5, 2.0], per_arm = true }\nmeasurement_delay_samples = { uniform = [0, 2] }")).unwrap();
        let names: Vec<&str> = dims.iter().map(|d| d.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "coulomb_friction_scale[1]",
                "coulomb_friction_scale[2]",
                "coulomb_friction_scale[3]",
                "measurement_delay_samples",
                "unknown_payload_kg"
            ]
        );
        assert_eq!(dims[3].kind, ValueKind::WholeNumber);
        let p = apply(&PlantSection::default(), &dims, &[0.5, 1.0, 2.0, 1.6, 0.25]);
        assert_eq!(p.coulomb_friction_scale.arm(2), 2.0);
        assert_eq!(p.measurement_delay_samples, 2);
        assert_eq!(p.unknown_payload_kg, 0.25);
    }

    #[test]
    fn bad_entries_name_the_key_and_the_reason() {
        let err = |text: &str| dimensions(&section(text)).unwrap_err();
        assert!(err("payload = { uniform = [0.0, 1.0] }").1.contains("not a [plant] key"));
        assert!(err("unknown_payload_kg = { uniform = [1.0, 0.0] }").1.contains("lo 1 > hi 0"));
        assert!(err("rod_mass_scale = { normal = { mean = 1.0, sd = -0.1 } }").1.contains("sd -0.1 < 0"));
        assert!(err("rod_mass_scale = { uniform = [0.0, 1.2] }").1.contains("scale > 0"));
        assert!(err("rod_mass_scale = { uniform = [0.9, 1.1], per_arm = true }").1.contains("per_arm"));
        assert!(err("rod_mass_scale = { }").1.contains("exactly one"));
        // an unclipped normal draws scales ≤ 0 somewhere on its support
        for key in ["gear_stiffness_scale", "backlash_scale", "torque_constant_scale"] {
            let (k, r) = err(&format!("{key} = {{ normal = {{ mean = 1.0, sd = 1.0 }} }}"));
            assert_eq!(k, key);
            assert!(r.contains("unclipped normal") && r.contains("clip = [lo, hi]"), "{r}");
        }
        let (_, r) = err("upper_arm_length_error_mm = { normal = { mean = 0.0, sd = 0.1 } }");
        assert!(r.contains("within ±20"), "{r}");
        // clipped inside the range, or on a key that takes any value, it is accepted
        dimensions(&section("gear_stiffness_scale = { normal = { mean = 1.0, sd = 1.0, clip = [0.1, 3.0] } }")).unwrap();
        dimensions(&section("encoder_offset_counts = { normal = { mean = 0.0, sd = 50.0 } }")).unwrap();
    }
}
