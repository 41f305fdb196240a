//! Metrics of one run, per axis (x, y, z, from FK of the encoder angles) and per
//! joint, streamed from the frames as they arrive. Lengths in mm.

use serde::Serialize;

use super::signal;
use crate::config::Scenario;
use crate::model::DeltaModel;
use crate::plant::DeltaPlant;
use crate::signals::disturbance;
use crate::sim::{Frame, Observer};

#[derive(Debug, Clone, Serialize, Default)]
pub struct AxisMetrics {
    pub rise_time_s: Option<f64>,
    pub settling_time_s: Option<f64>,
    pub overshoot_pct: Option<f64>,
    pub overshoot_mm: Option<f64>,
    pub steady_state_error_mm: Option<f64>,
    /// ∫|e| dt (mm·s), ∫e² dt (mm²·s), ∫t|e| dt (mm·s²), from t = 0.
    pub iae: f64,
    pub ise: f64,
    pub itae: f64,
    pub rms_error_mm: Option<f64>,
    pub max_error_mm: Option<f64>,
    /// From the first disturbance onset until the tracking error is back within the
    /// recovery band of its pre-disturbance value, for good; and the largest departure.
    pub recovery_time_s: Option<f64>,
    pub peak_deviation_mm: Option<f64>,
    /// The same tracking error measured on the physics platform body (the truth), beside
    /// FK's; left out on the physics axes, whose `rms_error_mm` it would repeat.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub physics_rms_error_mm: Option<f64>,
    /// The metrics above that apply to this run but were never reached (a step that
    /// never settled, a load never recovered from): their value is null for that
    /// reason, where every other null means the metric does not apply (no step, no
    /// disturbance). Left out when empty.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub never: Vec<&'static str>,
}

impl AxisMetrics {
    /// Whether metric `key` applies to the run but was never reached.
    pub fn is_never(&self, key: &str) -> bool {
        self.never.contains(&key)
    }
}

#[derive(Debug, Clone, Serialize, Default)]
pub struct JointMetrics {
    pub rms_error_deg: Option<f64>,
    pub max_error_deg: Option<f64>,
    pub peak_current_a: f64,
    pub peak_torque_nm: f64,
    pub saturation_time_s: f64,
    /// RMS and largest change of the voltage command from one control sample to the
    /// next (V): the chatter a noise-amplifying controller puts into the gear.
    pub voltage_step_rms_v: f64,
    pub voltage_step_max_v: f64,
    /// The torque the gearhead passes to the arm (N m): its largest magnitude and its
    /// RMS over the run. Through the play these are the impacts the teeth carry, which
    /// the motor's own torque (capped at the gearhead's rating) does not show.
    pub peak_gear_torque_nm: f64,
    pub rms_gear_torque_nm: f64,
    /// Those against the gearhead's catalogue ratings in the URDF: the peak over the
    /// intermittent torque, the RMS over the continuous one (above 1: overloaded). Null
    /// when the run's model is not known (metrics of recorded frames).
    pub gear_peak_over_intermittent: Option<f64>,
    pub gear_rms_over_continuous: Option<f64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct RunMetrics {
    /// On FK of the encoder angles: what the controller sees.
    pub axes: std::collections::BTreeMap<String, AxisMetrics>,
    /// The same figures on the physics platform body: the truth, which studies judge.
    pub physics_axes: std::collections::BTreeMap<String, AxisMetrics>,
    pub joints: Vec<JointMetrics>,
    /// None on the analytic surrogate (no loops to close).
    pub max_closure_error_mm: Option<f64>,
    pub min_clearance_mm: Option<f64>,
}

/// Band of the settling time, as a fraction of the step (MATLAB stepinfo's 2 %).
pub const SETTLING_BAND: f64 = 0.02;
/// Steady-state error window (s).
pub const SSE_WINDOW_S: f64 = 0.5;

/// One axis's accumulators. Step metrics stop at the first disturbance, so they
/// describe the step alone; the tracking metrics apply when there is no step.
#[derive(Debug, Clone)]
struct AxisAccumulator {
    integrals: signal::IntegralErrors,
    step: Option<(signal::RiseTime, signal::SettlingTime, signal::Overshoot)>,
    steady_state: Option<signal::SteadyStateError>,
    tracking: Option<(signal::TrackingErrors, signal::TrackingErrors)>,
    recovery: Option<signal::Recovery>,
}

impl AxisAccumulator {
    /// One sample: the reference, the measured position the metrics describe, and the
    /// physics position (for `physics_rms_error_mm`), all in m.
    fn push(&mut self, t: f64, reference: f64, measured: f64, physics: f64, before_onset: bool) {
        let y = measured * 1e3;
        let e = (reference - measured) * 1e3;
        self.integrals.push(t, e);
        if before_onset {
            if let Some((rise, settling, overshoot)) = &mut self.step {
                rise.push(t, y);
                settling.push(t, y);
                overshoot.push(t, y);
            }
            if let Some(sse) = &mut self.steady_state {
                sse.push(t, e);
            }
        }
        if let Some((fk, truth)) = &mut self.tracking {
            fk.push(t, e);
            truth.push(t, (reference - physics) * 1e3);
        }
        if let Some(r) = &mut self.recovery {
            r.push(t, e);
        }
    }

    fn finish(&self) -> AxisMetrics {
        let mut out = AxisMetrics::default();
        (out.iae, out.ise, out.itae) = self.integrals.finish();
        if let Some((rise, settling, overshoot)) = &self.step {
            out.rise_time_s = rise.finish();
            out.settling_time_s = settling.finish();
            out.never.extend(
                [("rise_time_s", out.rise_time_s), ("settling_time_s", out.settling_time_s)]
                    .into_iter()
                    .filter_map(|(k, v)| v.is_none().then_some(k)),
            );
            if let Some((pct, abs)) = overshoot.finish() {
                out.overshoot_pct = Some(pct);
                out.overshoot_mm = Some(abs);
            }
        }
        out.steady_state_error_mm = self.steady_state.as_ref().and_then(|s| s.finish());
        if let Some((fk, physics)) = &self.tracking {
            if let Some((rms, max)) = fk.finish() {
                out.rms_error_mm = Some(rms);
                out.max_error_mm = Some(max);
            }
            out.physics_rms_error_mm = physics.finish().map(|v| v.0);
        }
        if let Some((time, peak)) = self.recovery.as_ref().and_then(|r| r.finish()) {
            out.recovery_time_s = time;
            out.peak_deviation_mm = Some(peak);
            if time.is_none() {
                out.never.push("recovery_time_s");
            }
        }
        out
    }
}

#[derive(Debug, Clone)]
struct JointAccumulator {
    error: signal::TrackingErrors,
    peak_current_a: f64,
    peak_torque_nm: f64,
    saturated_samples: usize,
    last_command: Option<f64>,
    command_steps: usize,
    command_step_sq: f64,
    command_step_max: f64,
    peak_gear_nm: f64,
    gear_sq: f64,
    samples: usize,
}

/// The run's metrics, computed frame by frame as the run goes (an `Observer`), so
/// memory does not grow with the simulated time.
#[derive(Debug, Clone)]
pub struct MetricsRecorder {
    onset: Option<f64>,
    axes: Vec<AxisAccumulator>,
    physics_axes: Vec<AxisAccumulator>,
    joints: Vec<JointAccumulator>,
    first_times: Vec<f64>,
    max_closure_m: Option<f64>,
    min_clearance_m: Option<f64>,
    /// Each gearhead's (continuous, intermittent) torque rating, from the model.
    gear_ratings: Option<[(f64, f64); 3]>,
}

impl MetricsRecorder {
    /// The gear-load figures judged against `model`'s gearhead ratings.
    pub fn rated(mut self, model: &DeltaModel) -> Self {
        let a = &model.mechanism.actuators;
        self.gear_ratings =
            (a.len() == 3).then(|| [0, 1, 2].map(|i| (a[i].gearhead.continuous_torque_nm, a[i].gearhead.intermittent_torque_nm)));
        self
    }

    pub fn new(s: &Scenario) -> Self {
        let onset = disturbance::first_onset(&s.disturbances);
        let step = s.trajectory.step_target();
        let tracking_start = s.outputs.tracking_window_s;
        let axes: Vec<AxisAccumulator> = (0..3)
            .map(|a| AxisAccumulator {
                integrals: signal::IntegralErrors::new(0.0),
                step: step.filter(|(_, target)| (target[a] * 1e3).abs() > 1e-9).map(|(t0, target)| {
                    let yf = target[a] * 1e3;
                    (
                        signal::RiseTime::new(t0, 0.0, yf),
                        signal::SettlingTime::new(t0, 0.0, yf, SETTLING_BAND),
                        signal::Overshoot::new(t0, 0.0, yf),
                    )
                }),
                steady_state: step.map(|_| signal::SteadyStateError::new(SSE_WINDOW_S)),
                tracking: step
                    .is_none()
                    .then(|| (signal::TrackingErrors::new(tracking_start), signal::TrackingErrors::new(tracking_start))),
                // on the tracking error, so it also means something while the reference moves
                recovery: onset.map(|d| signal::Recovery::new(d, s.outputs.recovery_band_mm, 0.1)),
            })
            .collect();
        let joints = (0..3)
            .map(|_| JointAccumulator {
                error: signal::TrackingErrors::new(tracking_start),
                peak_current_a: 0.0,
                peak_torque_nm: 0.0,
                saturated_samples: 0,
                last_command: None,
                command_steps: 0,
                command_step_sq: 0.0,
                command_step_max: 0.0,
                peak_gear_nm: 0.0,
                gear_sq: 0.0,
                samples: 0,
            })
            .collect();
        MetricsRecorder {
            onset,
            physics_axes: axes.clone(),
            axes,
            joints,
            first_times: Vec::with_capacity(2),
            max_closure_m: None,
            min_clearance_m: None,
            gear_ratings: None,
        }
    }

    pub fn push(&mut self, f: &Frame) {
        let t = f.t;
        if self.first_times.len() < 2 {
            self.first_times.push(t);
        }
        let before_onset = self.onset.is_none_or(|d| t < d);
        for a in 0..3 {
            self.axes[a].push(t, f.reference[a], f.fk_position[a], f.physics_position[a], before_onset);
            self.physics_axes[a].push(t, f.reference[a], f.physics_position[a], f.physics_position[a], before_onset);
        }
        for (i, j) in self.joints.iter_mut().enumerate() {
            j.error.push(t, (f.theta_ref[i] - f.theta[i]).to_degrees());
            j.peak_current_a = j.peak_current_a.max(f.current[i].abs());
            j.peak_torque_nm = j.peak_torque_nm.max(f.joint_torque[i].abs());
            j.saturated_samples += usize::from(f.saturated[i]);
            j.peak_gear_nm = j.peak_gear_nm.max(f.gear_torque[i].abs());
            j.gear_sq += f.gear_torque[i] * f.gear_torque[i];
            j.samples += 1;
            let v = f.voltage_command[i];
            if let Some(last) = j.last_command.replace(v) {
                let dv = (v - last).abs();
                j.command_steps += 1;
                j.command_step_sq += dv * dv;
                j.command_step_max = j.command_step_max.max(dv);
            }
        }
        if let Some(c) = f.max_closure_m {
            self.max_closure_m = Some(self.max_closure_m.map_or(c.max(0.0), |m| m.max(c)));
        }
        if let Some(c) = f.clearance_m {
            self.min_clearance_m = Some(self.min_clearance_m.map_or(c, |m| m.min(c)));
        }
    }

    pub fn finish(&self) -> RunMetrics {
        let dt = if self.first_times.len() > 1 { self.first_times[1] - self.first_times[0] } else { 0.0 };
        let named = |set: &[AxisAccumulator]| set.iter().zip(["x", "y", "z"]).map(|(m, name)| (name.to_string(), m.finish())).collect();
        let joints = self
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| {
                let (rms, max) = j.error.finish().map_or((None, None), |(r, m)| (Some(r), Some(m)));
                let rms_gear = (j.gear_sq / j.samples.max(1) as f64).sqrt();
                let rating = self.gear_ratings.map(|r| r[i]);
                JointMetrics {
                    rms_error_deg: rms,
                    max_error_deg: max,
                    peak_current_a: j.peak_current_a,
                    peak_torque_nm: j.peak_torque_nm,
                    saturation_time_s: j.saturated_samples as f64 * dt,
                    voltage_step_rms_v: (j.command_step_sq / j.command_steps.max(1) as f64).sqrt(),
                    voltage_step_max_v: j.command_step_max,
                    peak_gear_torque_nm: j.peak_gear_nm,
                    rms_gear_torque_nm: rms_gear,
                    gear_peak_over_intermittent: rating.map(|(_, intermittent)| j.peak_gear_nm / intermittent),
                    gear_rms_over_continuous: rating.map(|(continuous, _)| rms_gear / continuous),
                }
            })
            .collect();
        RunMetrics {
            axes: named(&self.axes),
            // on the physics the tracking error is the truth already: rms_error_mm says it
            physics_axes: named(&self.physics_axes)
                .into_iter()
                .map(|(axis, a)| (axis, AxisMetrics { physics_rms_error_mm: None, ..a }))
                .collect(),
            joints,
            max_closure_error_mm: self.max_closure_m.map(|c| c * 1e3),
            min_clearance_mm: self.min_clearance_m.map(|c| c * 1e3),
        }
    }
}

impl Observer for MetricsRecorder {
    fn observe(&mut self, _: &DeltaModel, _: &dyn DeltaPlant, frame: &Frame) {
        self.push(frame);
    }
}

/// The metrics of recorded frames (the same accumulators a live run uses).
pub fn compute(s: &Scenario, frames: &[Frame]) -> RunMetrics {
    let mut m = MetricsRecorder::new(s);
    frames.iter().for_each(|f| m.push(f));
    m.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scenario(traj: &str) -> Scenario {
        let text = format!(
            "duration_s = 1.0\n[controller.pid]\nkp = 1.0\nki = 0.0\nkd = 0.0\n[controller.fuzzy]\nke = 1.0\nkec = 0.0\n[trajectory]\n{traj}\n"
        );
        Scenario::parse(&text, std::path::Path::new("synthetic.toml")).unwrap()
    }

    /// 1 kHz frames over 1 s; `f` fills each.
    fn frames(f: impl Fn(f64, &mut Frame)) -> Vec<Frame> {
        (0..=1000)
            .map(|k| {
                let mut fr = Frame { t: k as f64 * 1e-3, ..Default::default() };
                f(fr.t, &mut fr);
                fr
            })
            .collect()
    }

    #[test]
    fn joint_peaks_saturation_time_closure_and_clearance() {
        let s = scenario("kind = \"sine\"\namplitude_mm = [1.0, 0.0, 0.0]\nfrequency_hz = 1.0");
        let fr = frames(|t, f| {
            f.current = [3.0 * (std::f64::consts::TAU * t).sin(), -7.5 * t, 0.0];
            f.joint_torque = [2.0 * f.current[0], 0.0, -4.0];
            f.saturated = [(0.25..0.5).contains(&t), false, true];
            f.max_closure_m = Some(1e-6 * (1.0 + t));
            f.clearance_m = Some(0.03 - 0.01 * t);
        });
        let m = compute(&s, &fr);
        assert!((m.joints[0].peak_current_a - 3.0).abs() < 1e-9);
        assert!((m.joints[1].peak_current_a - 7.5).abs() < 1e-12);
        assert!((m.joints[0].peak_torque_nm - 6.0).abs() < 1e-9 && (m.joints[2].peak_torque_nm - 4.0).abs() < 1e-12);
        // 250 samples of 1 ms saturated on joint 1; all 1001 on joint 3
        assert!((m.joints[0].saturation_time_s - 0.25).abs() < 1e-9);
        assert_eq!(m.joints[1].saturation_time_s, 0.0);
        assert!((m.joints[2].saturation_time_s - 1.001).abs() < 1e-9);
        assert!((m.max_closure_error_mm.unwrap() - 0.002).abs() < 1e-12);
        assert!((m.min_clearance_mm.unwrap() - 20.0).abs() < 1e-9);
        // tracking run: step metrics are null, tracking metrics are set
        let x = &m.axes["x"];
        assert!(x.settling_time_s.is_none() && x.overshoot_pct.is_none() && x.rms_error_mm.is_some());
        assert!(x.recovery_time_s.is_none(), "no disturbance: no recovery metric");
    }

    #[test]
    fn step_metrics_on_a_synthetic_first_order_response() {
        let s = scenario("kind = \"step\"\ntarget_mm = [10.0, 0.0, -5.0]");
        let tau = 0.05;
        let fr = frames(|t, f| {
            f.reference = [0.010, 0.0, -0.005];
            let g = 1.0 - (-t / tau).exp();
            f.fk_position = [0.010 * g, 0.0, -0.005 * g];
        });
        let m = compute(&s, &fr);
        for (a, amp) in [("x", 10.0), ("z", -5.0)] {
            let ax = &m.axes[a];
            // mean of amp·e^{−t/τ} over the last 0.5 s
            let sse = amp * 2.0 * tau * ((-0.5f64 / tau).exp() - (-1.0f64 / tau).exp());
            assert!((ax.rise_time_s.unwrap() - tau * 9f64.ln()).abs() < 1.5e-3, "{a}");
            assert!((ax.settling_time_s.unwrap() - tau * 50f64.ln()).abs() < 1.5e-3, "{a}");
            assert_eq!(ax.overshoot_pct, Some(0.0));
            assert!((ax.steady_state_error_mm.unwrap() - sse).abs() < 1e-6, "{a}: {:?} vs {sse}", ax.steady_state_error_mm);
        }
        // a zero step on y: rise, settling and overshoot do not apply
        assert!(m.axes["y"].rise_time_s.is_none() && m.axes["y"].settling_time_s.is_none());
    }
}
