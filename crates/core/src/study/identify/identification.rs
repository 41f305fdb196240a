//! `identify`: what `[plant]` describes, estimated from machine logs, stage by stage:
//!
//! 1. the windings (`electrical.rs`): resistance and torque constant from the voltages;
//! 2. the gears (`gear.rs`): stiffness and backlash from the two encoders;
//! 3. the mechanism (`rigid_body.rs`): the upper arms' mass scales, the payload and the
//!    shoulders' friction, with the Stribeck velocity by variable projection.
//!
//! Each stage hands the next what it found (the torque constant makes currents
//! torques; the rotor's inertia makes the motor's torque the gear's). Every value comes
//! with its standard error; pairs the data cannot tell apart are reported, and so are
//! the keys no log of this kind can identify (docs/twin-your-machine.md).

use serde::{Deserialize, Serialize};

use super::least_squares::Fit;
use super::measurements::{Filtering, Measurements};
use super::refinement::{refine, set_value, value_of, Parameter, Refinement, REFINED_KEYS};
use super::winding::Winding;
use super::{electrical, gear, rigid_body};
use crate::config::Scenario;
use crate::error::{Error, Result};
use crate::machine_log::MachineLog;
use crate::model::DeltaModel;
use crate::plant::PlantSection;

/// One identified value, under its `[plant]` key.
#[derive(Debug, Clone, Serialize)]
pub struct Estimate {
    pub key: String,
    /// 1-based; None for a machine-wide value.
    pub arm: Option<usize>,
    pub value: f64,
    pub std_error: f64,
    /// Whether it went into the identified machine: an estimate these data leave too
    /// uncertain, or outside what the key allows, is reported but kept nominal.
    pub kept: bool,
    /// Why the logs cannot pin it, where they cannot whatever its standard error (it is
    /// then held nominal).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub held: Option<String>,
}

/// A bias an estimate is known to carry on a log the twin wrote on rapier, with its size
/// as measured (docs/twin-your-machine.md): a real machine's log does not carry it.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct KnownBias {
    pub key: &'static str,
    /// The measured range of the bias (% of the true value).
    pub low_pct: f64,
    pub high_pct: f64,
    pub why: &'static str,
}

/// The biases of a log written on rapier: its projected Gauss–Seidel joints dissipate
/// energy of their own, which the identification reads as viscous damping (the hidden
/// machine's +4 / +33 / +13 %; the nominal one's, noiseless, +15 / +19 / +21 % at 4 × 10
/// and +10 / +12 / +16 % at 8 × 20), against the analytic engine's floor of 2 %.
pub const RAPIER_BIASES: &[KnownBias] = &[KnownBias {
    key: "viscous_damping_scale",
    low_pct: 4.0,
    high_pct: 33.0,
    why: "rapier's joints dissipate energy of their own, which reads as viscous damping",
}];

impl KnownBias {
    /// What the output says of it.
    pub fn note(&self) -> String {
        format!(
            "on a log the twin wrote on rapier, {} reads {:+.0} to {:+.0} % high ({}); a real machine's log does not carry it",
            self.key, self.low_pct, self.high_pct, self.why
        )
    }
}

/// A key held at its nominal value, and why.
#[derive(Debug, Clone, Serialize)]
pub struct Held {
    pub key: String,
    /// 1-based; None for a machine-wide value.
    pub arm: Option<usize>,
    pub reason: String,
}

impl Held {
    /// The key as the machine file's `[held_nominal]` names it: `key` or `key[arm]`.
    pub fn name(&self) -> String {
        self.arm.map_or(self.key.clone(), |a| format!("{}[{a}]", self.key))
    }
}

/// A pair the data hardly tell apart.
#[derive(Debug, Clone, Serialize)]
pub struct Correlated {
    pub a: String,
    pub b: String,
    pub correlation: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct Identification {
    /// The identified keys; the others at their nominal values.
    #[serde(skip)]
    pub plant: PlantSection,
    pub estimates: Vec<Estimate>,
    /// Pairs whose estimates correlate beyond ±0.9.
    pub correlated: Vec<Correlated>,
    /// Keys these logs cannot identify, and why.
    pub not_identified: Vec<String>,
    /// The `[plant]` keys (one arm's, or the machine's) that the logs estimate but cannot
    /// pin, held at their nominal value in the machine: the machine file marks each.
    pub held: Vec<Held>,
    /// Each stage's residual RMS (its unit in the name) and its regressor's condition number.
    pub residuals: Vec<(String, f64, f64)>,
    pub samples: usize,
    /// The output-error refinement of the nonlinear keys, when it ran.
    pub refinement: Option<Refinement>,
}

/// The rods' rotational inertia that the closed form leaves out (reported, never kept:
/// no `[plant]` key carries it).
pub const ROD_INERTIA_KEY: &str = "rod_rotational_inertia_kg_m2";

/// The most times the windings' fit is repeated at its own estimate.
const WINDING_ROUNDS: usize = 5;

/// Above this, two estimates are reported as hard to tell apart.
const CORRELATED: f64 = 0.9;

/// An estimate whose standard error passes this share of its value is not identified
/// by the data (it is reported, and the machine keeps the nominal value).
const MAX_RELATIVE_ERROR: f64 = 0.25;

/// Identifies the machine in `logs` on the model `model` with a known payload
/// `known_payload_kg`.
pub fn identify(model: &DeltaModel, known_payload_kg: f64, logs: &[MachineLog]) -> Result<Identification> {
    // the scales are of the URDF's values, whatever the scenario's controllers know
    let drawn = model.drawn_mechanism();
    let actuators = &drawn.actuators;
    // every log's samples end to end, read with each winding's (R, K_e) as given
    let measure = |windings: [(f64, f64); 3]| -> Result<Measurements> {
        let each = logs
            .iter()
            .map(|log| {
                let h = 1.0 / log.header.sample_rate_hz;
                let w = [0, 1, 2].map(|i| Winding {
                    h,
                    resistance_ohm: windings[i].0,
                    inductance_h: actuators[i].motor.inductance_h,
                    back_emf_v_s_per_rad: windings[i].1 * actuators[i].gearhead.ratio,
                });
                Measurements::of(log, Filtering::default_for(log.header.sample_rate_hz), w, cap_currents(actuators, windings))
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(merge(&each))
    };
    // a compliant gear parts the arm from the motor by its play and twist, which a motor
    // encoder alone cannot see: the mechanism read through it fits masses that are not
    // the machine's (a residual 70 times the one with both encoders), so such logs are
    // refused rather than identified wrongly
    if let Some(log) = logs.iter().find(|l| l.encoder(crate::plant::EncoderLocation::Arm).is_none()) {
        if let Some(a) = actuators.iter().find(|a| a.gearhead.compliance.is_some()) {
            return Err(log.lacks(
                &crate::machine_log::columns::axes(crate::machine_log::columns::ARM_COUNTS)[0],
                &format!(
                    "the model's gears ({}) have play and compliance, so the arm's angle parts from the motor encoder's by \
                     the gear's play and twist, which a motor encoder alone cannot see; the masses, the payload and the \
                     friction need the arm's angle, and the gears their twist: log the arm encoders too \
                     ([sensors] encoders = [\"motor\", \"arm\"])",
                    a.gearhead.part
                ),
            ));
        }
    }
    let mut plant = PlantSection::default();
    let mut estimates = Vec::new();
    let mut residuals = Vec::new();
    let mut held: Vec<Held> = Vec::new();
    let mut not_identified = vec![
        "platform_mass_scale: the platform and a payload on it are one point mass to the arms; the payload carries both".to_string(),
        "unknown_payload_offset_mm: the parallelograms keep the platform level, so the joints never feel where on it a load sits"
            .to_string(),
        "rod_mass_scale: the rods' masses split between the elbows and the platform, where the arm scales and the payload take them"
            .to_string(),
        "gearhead_efficiency_scale: it scales the torque as the torque constant does; the voltages pin the constant, the rest goes to the masses"
            .to_string(),
    ];

    // 1. the windings, over every log's samples. What the current did between samples
    // depends on the winding's time constant L/R, so the fit is repeated at its own
    // estimate until R and K_e settle (a fixed point reached in two or three rounds).
    let mut windings = [0, 1, 2].map(|i| (actuators[i].motor.resistance_ohm, actuators[i].motor.back_emf_v_s_per_rad));
    let mut merged = measure(windings)?;
    let mut fits = [0, 1, 2].map(|i| electrical::fit(&merged, actuators, i));
    for _ in 0..WINDING_ROUNDS {
        let next = [0, 1, 2].map(|i| fits[i].as_ref().map_or(windings[i], |f| (f.params[0], f.params[1])));
        if (0..3).all(|i| (next[i].0 / windings[i].0 - 1.0).abs() < 1e-7 && (next[i].1 / windings[i].1 - 1.0).abs() < 1e-7) {
            break;
        }
        windings = next;
        merged = measure(windings)?;
        fits = [0, 1, 2].map(|i| electrical::fit(&merged, actuators, i));
    }
    let mut torque_constant = [0, 1, 2].map(|i| actuators[i].motor.torque_constant_nm_per_a);
    for (i, fit) in fits.into_iter().enumerate() {
        match fit {
            Some(fit) => {
                let m = &actuators[i].motor;
                let (r, ke) = (fit.params[0], fit.params[1]);
                torque_constant[i] = ke;
                plant.winding_resistance_scale.set_arm(i, r / m.resistance_ohm);
                plant.torque_constant_scale.set_arm(i, ke / m.torque_constant_nm_per_a);
                estimates.push(estimate("winding_resistance_scale", i, r / m.resistance_ohm, fit.std_errors[0] / m.resistance_ohm));
                estimates.push(estimate(
                    "torque_constant_scale",
                    i,
                    ke / m.torque_constant_nm_per_a,
                    fit.std_errors[1] / m.torque_constant_nm_per_a,
                ));
                residuals.push((format!("winding {} (V)", i + 1), fit.rms, fit.condition));
            }
            None if i == 0 => not_identified
                .push("torque_constant_scale, winding_resistance_scale: the logs carry no voltages (voltage_v_1..3)".to_string()),
            None => {}
        }
    }

    // the torque each gear passes: the motor's less its rotor's
    let tau_c: Vec<[f64; 3]> = (0..merged.samples)
        .map(|k| {
            [0, 1, 2].map(|i| {
                let a = &actuators[i];
                let motor = torque_constant[i] * a.gearhead.ratio * a.gearhead.efficiency * merged.arms[i].current[k];
                let rotor =
                    if a.gearhead.compliance.is_some() { a.reflected_inertia_kg_m2() * merged.arms[i].motor_acceleration[k] } else { 0.0 };
                motor - rotor
            })
        })
        .collect();
    let per_arm_tau: [Vec<f64>; 3] = [0, 1, 2].map(|i| tau_c.iter().map(|t| t[i]).collect());

    // 2. the gears
    for i in 0..3 {
        let Some(c) = actuators[i].gearhead.compliance else { continue };
        match gear::fit(&merged, i, &per_arm_tau[i]) {
            Ok(fit) => {
                let (k, ka) = (fit.params[0], fit.params[1]);
                let (sk, ska, rho) = (fit.std_errors[0], fit.std_errors[1], fit.correlation[(0, 1)]);
                let backlash = 2.0 * ka / k;
                // the delta method: b = 2 kα / k
                let (db_dka, db_dk) = (2.0 / k, -2.0 * ka / (k * k));
                let sb = (db_dka * db_dka * ska * ska + db_dk * db_dk * sk * sk + 2.0 * db_dka * db_dk * rho * sk * ska).max(0.0).sqrt();
                plant.gear_stiffness_scale.set_arm(i, k / c.stiffness_nm_per_rad);
                plant.backlash_scale.set_arm(i, backlash / c.backlash_rad);
                estimates.push(estimate("gear_stiffness_scale", i, k / c.stiffness_nm_per_rad, sk / c.stiffness_nm_per_rad));
                estimates.push(estimate("backlash_scale", i, backlash / c.backlash_rad, sb / c.backlash_rad));
                residuals.push((format!("gear {} (N m)", i + 1), fit.rms, fit.condition));
            }
            Err(why) => {
                not_identified.push(format!("backlash_scale, gear_stiffness_scale of arm {}: {why}", i + 1));
                for key in ["gear_stiffness_scale", "backlash_scale"] {
                    held.push(Held { key: key.into(), arm: Some(i + 1), reason: why.clone() });
                }
            }
        }
    }

    // 3. the mechanism, on the arms' side of the gears
    let rows = rigid_body::rows(&merged, &rigid_body::ColumnDynamics::of(model, known_payload_kg), &tau_c);
    let friction = [0, 1, 2].map(|i| drawn.joint_friction(model.geometry.arms[i].shoulder_joint));
    let start = [0, 1, 2].map(|i| friction[i].stribeck.map_or(0.02, |s| s.velocity_rad_s));
    let (fit, stribeck) =
        rigid_body::fit(&rows, start).ok_or_else(|| Error::Runtime("the logs hold too few moving samples to fit the mechanism".into()))?;
    // the values the variable projection found; their errors and correlations jointly
    // with the Stribeck velocities
    let joint = rigid_body::joint_fit(&rows, stribeck, &fit).unwrap_or_else(|| fit.clone());
    let stribeck_se = [0, 1, 2].map(|i| match joint.std_errors.get(rigid_body::COLUMNS + i) {
        Some(&se) if se > 0.0 && se.is_finite() => se,
        _ => f64::INFINITY,
    });
    let p = &fit.params;
    let se = &joint.std_errors;
    for j in 0..3 {
        plant.upper_arm_mass_scale.set_arm(j, 1.0 + p[j]);
        estimates.push(estimate("upper_arm_mass_scale", j, 1.0 + p[j], se[j]));
    }
    plant.unknown_payload_kg = p[3].max(0.0);
    estimates.push(Estimate { key: "unknown_payload_kg".into(), arm: None, value: p[3], std_error: se[3], kept: true, held: None });
    for i in 0..3 {
        let f = &friction[i];
        let (fv, fc, dfs) = (p[4 + i], p[7 + i], p[10 + i]);
        let coulomb = fc / f.coulomb_nm;
        plant.viscous_damping_scale.set_arm(i, fv / f.viscous_nm_s_per_rad);
        plant.coulomb_friction_scale.set_arm(i, coulomb);
        estimates.push(estimate("viscous_damping_scale", i, fv / f.viscous_nm_s_per_rad, se[4 + i] / f.viscous_nm_s_per_rad));
        estimates.push(estimate("coulomb_friction_scale", i, coulomb, se[7 + i] / f.coulomb_nm));
        if let Some(s) = f.stribeck {
            // the true static level is static_nm × coulomb scale × static scale, so the
            // static scale is the ratio (F_c + ΔF_s)/F_c against the drawn one; its
            // standard error by the delta method, with F_c's own and their covariance
            let ratio = f.coulomb_nm / s.static_nm;
            let static_scale = ratio * (1.0 + dfs / fc);
            let (d_dfs, d_fc) = (ratio / fc, -ratio * dfs / (fc * fc));
            let static_se = (d_dfs * d_dfs * se[10 + i].powi(2)
                + d_fc * d_fc * se[7 + i].powi(2)
                + 2.0 * d_dfs * d_fc * joint.correlation[(7 + i, 10 + i)] * se[7 + i] * se[10 + i])
                .max(0.0)
                .sqrt();
            plant.static_friction_scale.set_arm(i, static_scale);
            plant.stribeck_velocity_scale.set_arm(i, stribeck[i] / s.velocity_rad_s);
            estimates.push(estimate("static_friction_scale", i, static_scale, static_se));
            estimates.push(estimate("stribeck_velocity_scale", i, stribeck[i] / s.velocity_rad_s, stribeck_se[i] / s.velocity_rad_s));
        }
    }
    let rods = rigid_body::ROD_INERTIA;
    estimates.push(Estimate { key: ROD_INERTIA_KEY.into(), arm: None, value: p[rods], std_error: se[rods], kept: false, held: None });
    not_identified.push(format!(
        "{ROD_INERTIA_KEY}: the rods' rotational inertia the closed-form model leaves out, {:.5} ± {:.5} kg m² per parallelogram, \
         fitted so that it does not bend the masses; the URDF's rods carry it, no [plant] key does",
        p[rods], se[rods]
    ));
    residuals.push(("mechanism (N m)".into(), fit.rms, fit.condition));
    let names: Vec<String> = (1..=3)
        .map(|j| format!("upper_arm_mass_scale[{j}]"))
        .chain(["unknown_payload_kg".to_string()])
        .chain(
            ["viscous_damping_scale", "coulomb_friction_scale", "static_friction_scale"]
                .iter()
                .flat_map(|k| (1..=3).map(move |i| format!("{k}[{i}]"))),
        )
        .chain([ROD_INERTIA_KEY.to_string()])
        .chain((1..=3).map(|i| format!("stribeck_velocity_scale[{i}]")))
        .collect();
    let correlated = correlated_pairs(&joint, &names);
    if merged.arms[0].electrical.is_none() {
        hold_torque_scaled(&mut estimates, &mut not_identified);
    }
    screen(&mut plant, &mut estimates, &mut not_identified, &mut held);
    Ok(Identification { plant, estimates, correlated, not_identified, held, residuals, samples: merged.samples, refinement: None })
}

/// The keys whose estimates scale with the torque constant: the current says a torque
/// only through it. Without voltages the constant is the catalogue's, and a machine's
/// own, off by a few per cent, would pass into every one of them (the masses most).
const TORQUE_SCALED: &[&str] = &[
    "gear_stiffness_scale",
    "upper_arm_mass_scale",
    "unknown_payload_kg",
    "viscous_damping_scale",
    "coulomb_friction_scale",
    "static_friction_scale",
];

/// Without voltages: the torque-scaled keys are reported in units of the catalogue's
/// torque constant and held nominal; the play and the Stribeck velocities, ratios the
/// constant cancels from, are kept.
fn hold_torque_scaled(estimates: &mut [Estimate], not_identified: &mut Vec<String>) {
    for e in estimates.iter_mut().filter(|e| e.kept && TORQUE_SCALED.contains(&e.key.as_str())) {
        e.kept = false;
        e.held = Some(
            "the logs carry no voltages (voltage_v_1..3), so the torque constant is not identified and this key, \
             which scales with it, is known only in units of the catalogue's constant"
                .into(),
        );
    }
    not_identified.push(format!(
        "{}: each scales with the torque constant, which only the voltages pin; reported in units of the catalogue's \
         constant and held nominal",
        TORQUE_SCALED.join(", ")
    ));
}

/// Keeps nominal what the data leave too uncertain or outside the key's range, and what
/// was held before (`Estimate::held`); each such key is listed in `held`.
fn screen(plant: &mut PlantSection, estimates: &mut [Estimate], not_identified: &mut Vec<String>, held: &mut Vec<Held>) {
    let mut table = match toml::Value::try_from(&*plant) {
        Ok(toml::Value::Table(t)) => t,
        _ => return,
    };
    for e in estimates.iter_mut().filter(|e| e.kept || e.held.is_some()) {
        let payload = e.key == "unknown_payload_kg";
        let uncertain = e.std_error > MAX_RELATIVE_ERROR * e.value.abs();
        let outside = if payload { e.value < 0.0 } else { e.value <= 0.0 };
        let reason = match (&e.held, outside, uncertain) {
            (Some(why), _, _) => why.clone(),
            (None, true, _) => format!("the estimate {:.4} ± {:.4} is outside what the key allows", e.value, e.std_error),
            (None, false, true) => {
                format!("the estimate {:.4} ± {:.4} is more uncertain than a quarter of its value", e.value, e.std_error)
            }
            (None, false, false) => continue,
        };
        e.kept = false;
        if e.held.is_none() {
            let arm = e.arm.map_or(String::new(), |a| format!(" of arm {a}"));
            not_identified.push(format!("{}{arm}: {reason}; kept nominal", e.key));
        }
        if !held.iter().any(|h| h.key == e.key && h.arm == e.arm) {
            held.push(Held { key: e.key.clone(), arm: e.arm, reason });
        }
        let nominal = if payload { 0.0 } else { 1.0 };
        match (e.arm, table.get_mut(&e.key)) {
            (Some(a), Some(toml::Value::Array(v))) => v[a - 1] = toml::Value::Float(nominal),
            (Some(a), Some(v)) => {
                let shared = v.as_float().unwrap_or(nominal);
                let mut all = vec![toml::Value::Float(shared); 3];
                all[a - 1] = toml::Value::Float(nominal);
                *v = toml::Value::Array(all);
            }
            (_, Some(v)) => *v = toml::Value::Float(nominal),
            (_, None) => {}
        }
    }
    if let Ok(p) = PlantSection::deserialize(toml::Value::Table(table)) {
        *plant = p;
    }
}

impl Identification {
    /// Refines the nonlinear keys the least squares kept by output error on `logs`,
    /// replayed through `scenario` (model `model`, the one identification ran on), and
    /// takes the refined values if they follow the logs more closely
    /// (`refinement.rs`).
    pub fn refine(&mut self, model: &DeltaModel, scenario: &Scenario, logs: &[MachineLog]) -> Result<()> {
        // every key the least squares estimated, from its value if kept, from nominal if not
        let parameters: Vec<Parameter> = self
            .estimates
            .iter()
            .filter_map(|e| {
                let key = REFINED_KEYS.iter().find(|k| **k == e.key)?;
                Some(Parameter { key, arm: e.arm.map_or(0, |a| a - 1) })
            })
            .collect();
        // the nominal machine under the identified keys, in the scenario's drivetrain model
        let mut start = self.plant.clone();
        start.drivetrain = scenario.plant.drivetrain;
        start.measurement_delay_samples = scenario.plant.measurement_delay_samples;
        let (plant, refinement) = refine(model, scenario, logs, &start, parameters)?;
        if refinement.kept {
            for r in &refinement.refined {
                let arm = r.arm.map_or(0, |a| a - 1);
                set_value(&mut self.plant, &r.key, arm, value_of(&plant, &r.key, arm));
                if let Some(e) = self.estimates.iter_mut().find(|e| e.key == r.key && e.arm == r.arm) {
                    (e.value, e.std_error, e.kept) = (r.value, r.std_error, true);
                    let arm = e.arm.map_or(String::new(), |a| format!(" of arm {a}"));
                    let earlier = format!("{}{arm}: the estimate", e.key);
                    self.not_identified.retain(|n| !n.starts_with(&earlier));
                    self.held.retain(|h| !(h.key == r.key && h.arm == r.arm));
                }
            }
            screen(&mut self.plant, &mut self.estimates, &mut self.not_identified, &mut self.held);
        }
        self.refinement = Some(refinement);
        Ok(())
    }

    /// The identified machine as a file a scenario loads (`machine = …`).
    pub fn machine_file(&self) -> crate::config::MachineFile {
        let all = match toml::Value::try_from(&self.plant) {
            Ok(toml::Value::Table(t)) => t,
            _ => toml::Table::new(),
        };
        let (mut plant, mut errors) = (toml::Table::new(), toml::Table::new());
        for e in self.estimates.iter().filter(|e| e.kept) {
            if let Some(v) = all.get(&e.key) {
                plant.insert(e.key.clone(), v.clone());
            }
            let se = errors.entry(e.key.clone()).or_insert_with(|| match e.arm {
                Some(_) => toml::Value::Array(vec![toml::Value::Float(f64::NAN); 3]),
                None => toml::Value::Float(f64::NAN),
            });
            match (e.arm, se) {
                (Some(a), toml::Value::Array(v)) => v[a - 1] = toml::Value::Float(e.std_error),
                (_, v) => *v = toml::Value::Float(e.std_error),
            }
        }
        let held_nominal = self.held.iter().map(|h| (h.name(), toml::Value::String(h.reason.clone()))).collect();
        crate::config::MachineFile { plant, standard_errors: errors, held_nominal }
    }
}

/// The current at which each arm's drive holds its torque at the gearhead's cap, with
/// each winding's (R, K_e) as the fit has them: the cap over K_e N η, η the catalogue's.
/// The catalogue gives the gearhead's greatest efficiency (maxon's "max. efficiency"),
/// so a real one's cap current is at least this; K_e is the voltages' (in SI the torque
/// constant), known to a few 0.01 %.
fn cap_currents(actuators: &[crate::robot::ActuatorSpec], windings: [(f64, f64); 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| {
        let a = &actuators[i];
        a.gearhead.intermittent_torque_nm / (windings[i].1 * a.gearhead.ratio * a.gearhead.efficiency)
    })
}

fn estimate(key: &str, arm: usize, value: f64, std_error: f64) -> Estimate {
    Estimate { key: key.into(), arm: Some(arm + 1), value, std_error, kept: true, held: None }
}

fn correlated_pairs(fit: &Fit, names: &[String]) -> Vec<Correlated> {
    let mut out = Vec::new();
    let n = names.len().min(fit.params.len());
    for a in 0..n {
        for b in a + 1..n {
            let r = fit.correlation[(a, b)];
            if r.abs() > CORRELATED {
                out.push(Correlated { a: names[a].clone(), b: names[b].clone(), correlation: r });
            }
        }
    }
    out
}

/// Every log's samples end to end (the regressions treat them as one data set).
fn merge(all: &[Measurements]) -> Measurements {
    let mut out = all[0].clone();
    for m in &all[1..] {
        for i in 0..3 {
            let (o, s) = (&mut out.arms[i], &m.arms[i]);
            for (to, from) in [
                (&mut o.theta, &s.theta),
                (&mut o.rate, &s.rate),
                (&mut o.acceleration, &s.acceleration),
                (&mut o.motor_theta, &s.motor_theta),
                (&mut o.motor_rate, &s.motor_rate),
                (&mut o.motor_acceleration, &s.motor_acceleration),
                (&mut o.current, &s.current),
            ] {
                to.extend_from_slice(from);
            }
            o.capped.extend_from_slice(&s.capped);
            match (&mut o.electrical, &s.electrical) {
                (Some(oe), Some(se)) => {
                    oe.voltage.extend_from_slice(&se.voltage);
                    oe.driven_current.extend_from_slice(&se.driven_current);
                    oe.speed.extend_from_slice(&se.speed);
                    oe.raw_voltage.extend_from_slice(&se.raw_voltage);
                    oe.raw_current.extend_from_slice(&se.raw_current);
                }
                (oe, _) => *oe = None,
            }
        }
        out.arm_encoder &= m.arm_encoder;
        out.samples += m.samples;
    }
    out
}
