//! Reference trajectories in the work frame. Positions are given in mm in scenario
//! files and sampled here in metres, with exact velocity and acceleration.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::excitation::ExcitationSpec;
use super::profile::min_jerk;
use super::program::ProgramSpec;

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Pattern {
    #[default]
    Circle,
    Spiral,
}

/// A trajectory, tagged by `kind`. Each kind is a struct of its own so that a bad
/// value is reported at its own key, line and column (see `check_spanned`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum TrajectorySpec {
    Step(StepSpec),
    Sine(SineSpec),
    MinJerk(MinJerkSpec),
    Waypoints(WaypointsSpec),
    CleaningPass(CleaningPassSpec),
    /// The group blocks a PLC sends, each at its time (`motion::ProgramPlayer` plays it).
    Program(ProgramSpec),
    /// An identification experiment (`signals/excitation.rs`).
    Excitation(ExcitationSpec),
}

/// The names of the kinds, to read `kind` on its own.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "snake_case")]
enum TrajectoryKind {
    Step,
    Sine,
    MinJerk,
    Waypoints,
    CleaningPass,
    Program,
    Excitation,
}

/// The paper's step: the reference jumps to `target_mm` at `at_s`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StepSpec {
    #[serde(deserialize_with = "crate::fixed_array::exact")]
    pub target_mm: [f64; 3],
    #[serde(default)]
    pub at_s: f64,
}

/// p(t) = amplitude·sin(2π f t + phase) + ramp·t, per axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SineSpec {
    #[serde(deserialize_with = "crate::fixed_array::exact")]
    pub amplitude_mm: [f64; 3],
    pub frequency_hz: f64,
    #[serde(default, deserialize_with = "crate::fixed_array::exact")]
    pub ramp_mm_per_s: [f64; 3],
    #[serde(default)]
    pub phase_deg: f64,
}

/// Minimum-jerk move from home to `target_mm`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MinJerkSpec {
    #[serde(deserialize_with = "crate::fixed_array::exact")]
    pub target_mm: [f64; 3],
    #[serde(default)]
    pub start_s: f64,
    pub duration_s: f64,
}

/// Minimum-jerk segments through `points_mm`, starting at home, one duration per segment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointsSpec {
    #[serde(deserialize_with = "crate::fixed_array::exact_list")]
    pub points_mm: Vec<[f64; 3]>,
    pub segment_s: Vec<f64>,
}

/// The application: approach above the lamp, lower to the stand-off, circle or
/// spiral over the light, retract. Heights are of the nozzle tip; the platform
/// reference is offset by the tool frame measured on the model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CleaningPassSpec {
    /// Nozzle tip relative to the platform centre (m); set from the model, not a key.
    #[serde(skip)]
    pub tool_offset_m: [f64; 3],
    /// Lamp centre (top face), work frame.
    #[serde(deserialize_with = "crate::fixed_array::exact")]
    pub lamp_mm: [f64; 3],
    pub standoff_mm: f64,
    pub clearance_above_mm: f64,
    pub radius_mm: f64,
    #[serde(default)]
    pub pattern: Pattern,
    #[serde(default = "one")]
    pub turns: f64,
    pub approach_s: f64,
    pub lower_s: f64,
    pub pass_s: f64,
    pub retract_s: f64,
}

/// A parse error at a byte span of the scenario text.
pub type SpannedError = (Option<std::ops::Range<usize>>, String);

/// Reads a `[trajectory]` table kind by kind, straight from the spanned document, so
/// that an error carries the span of the bad value or key. (serde's internally tagged
/// enums buffer the table first and lose every span but the table's own.)
pub fn check_spanned(table: toml::Spanned<toml::de::DeValue<'_>>) -> Result<(), SpannedError> {
    use toml::de::{DeValue, ValueDeserializer};
    let span = table.span();
    let DeValue::Table(mut fields) = table.into_inner() else {
        return Err((Some(span), "must be a table with a `kind`".into()));
    };
    let Some(kind) = fields.remove("kind") else {
        return Err((Some(span), "missing field `kind`".into()));
    };
    let rest = ValueDeserializer::from(toml::Spanned::new(span, DeValue::Table(fields)));
    let kind = TrajectoryKind::deserialize(ValueDeserializer::from(kind));
    let checked = match kind.map_err(|e| (e.span(), e.message().to_string()))? {
        TrajectoryKind::Step => StepSpec::deserialize(rest).map(drop),
        TrajectoryKind::Sine => SineSpec::deserialize(rest).map(drop),
        TrajectoryKind::MinJerk => MinJerkSpec::deserialize(rest).map(drop),
        TrajectoryKind::Waypoints => WaypointsSpec::deserialize(rest).map(drop),
        TrajectoryKind::CleaningPass => CleaningPassSpec::deserialize(rest).map(drop),
        TrajectoryKind::Program => ProgramSpec::deserialize(rest).map(drop),
        TrajectoryKind::Excitation => ExcitationSpec::deserialize(rest).map(drop),
    };
    checked.map_err(|e| (e.span(), e.message().to_string()))
}

fn one() -> f64 {
    1.0
}

/// Anything that gives a work-frame reference at any time: a trajectory, an axes group.
pub trait ReferenceSource {
    fn sample(&self, t: f64) -> ReferenceSample;
}

impl ReferenceSource for TrajectorySpec {
    fn sample(&self, t: f64) -> ReferenceSample {
        TrajectorySpec::sample(self, t)
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceSample {
    pub position: Vector3<f64>,
    pub velocity: Vector3<f64>,
    pub acceleration: Vector3<f64>,
}

impl ReferenceSample {
    fn at_rest(p: Vector3<f64>) -> Self {
        ReferenceSample { position: p, velocity: Vector3::zeros(), acceleration: Vector3::zeros() }
    }
}

fn mm(v: &[f64; 3]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2]) * 1e-3
}

/// A min-jerk segment from a to b over [t0, t0 + d].
fn segment(a: Vector3<f64>, b: Vector3<f64>, t0: f64, d: f64, t: f64) -> ReferenceSample {
    let (s, v, acc) = min_jerk((t - t0) / d);
    let delta = b - a;
    ReferenceSample { position: a + s * delta, velocity: delta * (v / d), acceleration: delta * (acc / (d * d)) }
}

/// Circle or spiral of `radius` about `centre` over [t0, t0 + d], with a min-jerk
/// phase so it starts and ends at rest on the circle's start point (or the centre).
fn pass(centre: Vector3<f64>, radius: f64, pattern: Pattern, turns: f64, t0: f64, d: f64, t: f64) -> ReferenceSample {
    let (s, sv, sa) = min_jerk((t - t0) / d);
    let (s_dot, s_ddot) = (sv / d, sa / (d * d));
    let phi = std::f64::consts::TAU * turns * s;
    let (phi_dot, phi_ddot) = (std::f64::consts::TAU * turns * s_dot, std::f64::consts::TAU * turns * s_ddot);
    // radius ρ(s): constant for a circle, growing from 0 for a spiral
    let (rho, rho_dot, rho_ddot) = match pattern {
        Pattern::Circle => (radius, 0.0, 0.0),
        Pattern::Spiral => (radius * s, radius * s_dot, radius * s_ddot),
    };
    let (c, sn) = (phi.cos(), phi.sin());
    let pos = centre + Vector3::new(rho * c, rho * sn, 0.0);
    let vel = Vector3::new(rho_dot * c - rho * sn * phi_dot, rho_dot * sn + rho * c * phi_dot, 0.0);
    let acc = Vector3::new(
        rho_ddot * c - 2.0 * rho_dot * sn * phi_dot - rho * c * phi_dot * phi_dot - rho * sn * phi_ddot,
        rho_ddot * sn + 2.0 * rho_dot * c * phi_dot - rho * sn * phi_dot * phi_dot + rho * c * phi_ddot,
        0.0,
    );
    ReferenceSample { position: pos, velocity: vel, acceleration: acc }
}

impl TrajectorySpec {
    /// Checks the parameters; returns (key, reason) for the first bad one.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let bad = |k: &str, r: &str| Err((format!("trajectory.{k}"), r.to_string()));
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        match self {
            TrajectorySpec::Step(StepSpec { target_mm, at_s }) => {
                if !finite(target_mm) {
                    return bad("target_mm", "must be finite");
                }
                if !(*at_s >= 0.0) {
                    return bad("at_s", "must be >= 0");
                }
            }
            TrajectorySpec::Sine(SineSpec { amplitude_mm, frequency_hz, ramp_mm_per_s, phase_deg }) => {
                if !finite(amplitude_mm) || !finite(ramp_mm_per_s) || !phase_deg.is_finite() {
                    return bad("amplitude_mm", "amplitude, ramp and phase must be finite");
                }
                if !(*frequency_hz > 0.0 && frequency_hz.is_finite()) {
                    return bad("frequency_hz", "must be > 0");
                }
            }
            TrajectorySpec::MinJerk(MinJerkSpec { target_mm, start_s, duration_s }) => {
                if !finite(target_mm) {
                    return bad("target_mm", "must be finite");
                }
                if !(*start_s >= 0.0) {
                    return bad("start_s", "must be >= 0");
                }
                if !(*duration_s > 0.0) {
                    return bad("duration_s", "must be > 0");
                }
            }
            TrajectorySpec::Waypoints(WaypointsSpec { points_mm, segment_s }) => {
                if points_mm.is_empty() {
                    return bad("points_mm", "needs at least one point");
                }
                if points_mm.len() != segment_s.len() {
                    return bad("segment_s", "needs one duration per point");
                }
                if !points_mm.iter().all(|p| finite(p)) {
                    return bad("points_mm", "must be finite");
                }
                if !segment_s.iter().all(|d| *d > 0.0 && d.is_finite()) {
                    return bad("segment_s", "every duration must be > 0");
                }
            }
            TrajectorySpec::CleaningPass(CleaningPassSpec {
                lamp_mm,
                standoff_mm,
                clearance_above_mm,
                radius_mm,
                turns,
                approach_s,
                lower_s,
                pass_s,
                retract_s,
                ..
            }) => {
                if !finite(lamp_mm) {
                    return bad("lamp_mm", "must be finite");
                }
                if !(*standoff_mm > 0.0) {
                    return bad("standoff_mm", "must be > 0");
                }
                if !(*clearance_above_mm > *standoff_mm) {
                    return bad("clearance_above_mm", "must be above the stand-off");
                }
                if !(*radius_mm >= 0.0) || !(*turns > 0.0) {
                    return bad("radius_mm", "radius must be >= 0 and turns > 0");
                }
                for (k, v) in [("approach_s", approach_s), ("lower_s", lower_s), ("pass_s", pass_s), ("retract_s", retract_s)] {
                    if !(*v > 0.0) {
                        return bad(k, "must be > 0");
                    }
                }
            }
            TrajectorySpec::Program(program) => return program.validate().map_err(|(k, r)| (format!("trajectory.{k}"), r)),
            TrajectorySpec::Excitation(e) => return e.validate().map_err(|(k, r)| (format!("trajectory.{k}"), r)),
        }
        Ok(())
    }

    /// Work-frame reference at time t (s). A program's reference comes from the axes
    /// group that plays it (`sim` does); here it is where the group starts, home at rest.
    pub fn sample(&self, t: f64) -> ReferenceSample {
        match self {
            TrajectorySpec::Step(StepSpec { target_mm, at_s }) => {
                ReferenceSample::at_rest(if t >= *at_s { mm(target_mm) } else { Vector3::zeros() })
            }
            TrajectorySpec::Sine(SineSpec { amplitude_mm, frequency_hz, ramp_mm_per_s, phase_deg }) => {
                let w = std::f64::consts::TAU * frequency_hz;
                let arg = w * t + phase_deg.to_radians();
                let (a, r) = (mm(amplitude_mm), mm(ramp_mm_per_s));
                ReferenceSample {
                    position: a * arg.sin() + r * t,
                    velocity: a * (w * arg.cos()) + r,
                    acceleration: -a * (w * w * arg.sin()),
                }
            }
            TrajectorySpec::MinJerk(MinJerkSpec { target_mm, start_s, duration_s }) => {
                segment(Vector3::zeros(), mm(target_mm), *start_s, *duration_s, t)
            }
            TrajectorySpec::Waypoints(WaypointsSpec { points_mm, segment_s }) => {
                let mut from = Vector3::zeros();
                let mut t0 = 0.0;
                for (p, d) in points_mm.iter().zip(segment_s) {
                    let to = mm(p);
                    if t < t0 + d {
                        return segment(from, to, t0, *d, t);
                    }
                    from = to;
                    t0 += d;
                }
                ReferenceSample::at_rest(from)
            }
            TrajectorySpec::CleaningPass(CleaningPassSpec {
                tool_offset_m,
                lamp_mm,
                standoff_mm,
                clearance_above_mm,
                radius_mm,
                pattern,
                turns,
                approach_s,
                lower_s,
                pass_s,
                retract_s,
            }) => {
                // plan the nozzle tip; the platform centre sits above it by the tool offset
                let lamp = mm(lamp_mm) - Vector3::from(*tool_offset_m);
                let r = radius_mm * 1e-3;
                let start_xy = if *pattern == Pattern::Circle { Vector3::new(r, 0.0, 0.0) } else { Vector3::zeros() };
                let above = lamp + start_xy + Vector3::new(0.0, 0.0, clearance_above_mm * 1e-3);
                let low = lamp + start_xy + Vector3::new(0.0, 0.0, standoff_mm * 1e-3);
                let centre = lamp + Vector3::new(0.0, 0.0, standoff_mm * 1e-3);
                let t1 = *approach_s;
                let t2 = t1 + lower_s;
                let t3 = t2 + pass_s;
                let end = pass(centre, r, *pattern, *turns, t2, *pass_s, t3).position;
                let end_above = end + Vector3::new(0.0, 0.0, (clearance_above_mm - standoff_mm) * 1e-3);
                if t < t1 {
                    segment(Vector3::zeros(), above, 0.0, t1, t)
                } else if t < t2 {
                    segment(above, low, t1, *lower_s, t)
                } else if t < t3 {
                    pass(centre, r, *pattern, *turns, t2, *pass_s, t)
                } else {
                    segment(end, end_above, t3, *retract_s, t)
                }
            }
            TrajectorySpec::Program(_) => ReferenceSample::at_rest(Vector3::zeros()),
            TrajectorySpec::Excitation(e) => e.sample(t),
        }
    }

    /// The program, when this trajectory is one.
    pub fn program(&self) -> Option<&ProgramSpec> {
        match self {
            TrajectorySpec::Program(p) => Some(p),
            _ => None,
        }
    }

    /// Binds the nozzle tip offset (platform centre → tool frame) measured on the model.
    pub fn set_tool_offset(&mut self, offset_m: Vector3<f64>) {
        if let TrajectorySpec::CleaningPass(CleaningPassSpec { tool_offset_m, .. }) = self {
            *tool_offset_m = offset_m.into();
        }
    }

    /// When the reference stops changing (for metrics windows); None if never.
    pub fn settles_at(&self) -> Option<f64> {
        match self {
            TrajectorySpec::Step(StepSpec { at_s, .. }) => Some(*at_s),
            TrajectorySpec::Sine(SineSpec { .. }) => None,
            TrajectorySpec::MinJerk(MinJerkSpec { start_s, duration_s, .. }) => Some(start_s + duration_s),
            TrajectorySpec::Waypoints(WaypointsSpec { segment_s, .. }) => Some(segment_s.iter().sum()),
            TrajectorySpec::CleaningPass(CleaningPassSpec { approach_s, lower_s, pass_s, retract_s, .. }) => {
                Some(approach_s + lower_s + pass_s + retract_s)
            }
            TrajectorySpec::Program(_) => None,
            TrajectorySpec::Excitation(e) => Some(e.duration_s()),
        }
    }

    /// The step's start and final value, when this is a step-like move from home.
    pub fn step_target(&self) -> Option<(f64, Vector3<f64>)> {
        match self {
            TrajectorySpec::Step(StepSpec { target_mm, at_s }) => Some((*at_s, mm(target_mm))),
            TrajectorySpec::MinJerk(MinJerkSpec { target_mm, start_s, .. }) => Some((*start_s, mm(target_mm))),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_derivatives(t: &TrajectorySpec, times: &[f64]) {
        let h = 1e-6;
        for &s in times {
            let (a, b, c) = (t.sample(s - h), t.sample(s), t.sample(s + h));
            let v = (c.position - a.position) / (2.0 * h);
            let acc = (c.velocity - a.velocity) / (2.0 * h);
            assert!((v - b.velocity).norm() < 1e-6, "velocity at {s}: {v} vs {}", b.velocity);
            assert!((acc - b.acceleration).norm() < 1e-4, "acceleration at {s}");
        }
    }

    #[test]
    fn paper_sine_and_its_derivatives() {
        let t = TrajectorySpec::Sine(SineSpec {
            amplitude_mm: [2.0, 2.0, 0.0],
            frequency_hz: 0.3,
            ramp_mm_per_s: [0.0, 0.0, 1.0],
            phase_deg: 0.0,
        });
        let s = t.sample(1.0 / 1.2); // a quarter period
        assert!((s.position.x - 0.002).abs() < 1e-15 && (s.position.z - 1e-3 / 1.2).abs() < 1e-15);
        check_derivatives(&t, &[0.3, 1.7, 5.2]);
    }

    #[test]
    fn cleaning_pass_is_continuous_and_circles_at_the_standoff() {
        let t = TrajectorySpec::CleaningPass(CleaningPassSpec {
            tool_offset_m: [0.0; 3],
            lamp_mm: [100.0, 50.0, -150.0],
            standoff_mm: 20.0,
            clearance_above_mm: 60.0,
            radius_mm: 30.0,
            pattern: Pattern::Circle,
            turns: 2.0,
            approach_s: 1.0,
            lower_s: 0.5,
            pass_s: 3.0,
            retract_s: 0.5,
        });
        check_derivatives(&t, &[0.4, 1.2, 2.0, 3.3, 4.7]);
        let mid = t.sample(1.5 + 1.5).position * 1e3;
        assert!((mid.z - (-130.0)).abs() < 1e-9);
        assert!(((mid.x - 100.0).hypot(mid.y - 50.0) - 30.0).abs() < 1e-9);
        // continuous across phase boundaries
        for b in [1.0, 1.5, 4.5] {
            assert!((t.sample(b - 1e-9).position - t.sample(b + 1e-9).position).norm() < 1e-9);
        }
    }

    #[test]
    fn waypoints_pass_through_their_points() {
        let t =
            TrajectorySpec::Waypoints(WaypointsSpec { points_mm: vec![[10.0, 0.0, 0.0], [10.0, 20.0, -5.0]], segment_s: vec![0.5, 1.0] });
        assert!((t.sample(0.5).position * 1e3 - Vector3::new(10.0, 0.0, 0.0)).norm() < 1e-9);
        assert!((t.sample(9.0).position * 1e3 - Vector3::new(10.0, 20.0, -5.0)).norm() < 1e-9);
        check_derivatives(&t, &[0.2, 0.9]);
    }
}
