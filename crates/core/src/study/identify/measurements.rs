//! A log made ready for the regressions: per arm, the arm's and the motor side's
//! angle, rate and acceleration, the current and (where logged) the electrical
//! equation's terms, all filtered alike by the zero-phase low-pass and then decimated to
//! a few samples per cutoff period, so that the residuals are close to white and the
//! standard errors mean what they say (Gautier 1997's "parallel decimation").

use super::filter::{derivative, second_derivative, widen, ZeroPhaseLowPass};
use super::winding::Winding;
use crate::error::Result;
use crate::machine_log::{columns, MachineLog};
use crate::plant::EncoderLocation;

/// Every signal of one equation is averaged over the same span, to second order. The
/// torque is the current's mean over the intervals either side of a sample, a box two
/// samples wide (variance h²/3), and a central difference is the same box over the rate.
/// The angles are point values and a second difference weighs the acceleration with a
/// triangle (h²/6), so they are widened by (1, 4, 1)/6 and (1, 10, 1)/12 to h²/3 too.
/// Left apart, they disagree by (ωh)²/6 at ω: 0.5 % at the gear's 28 Hz ring, between
/// the rotor's inertial torque and the twist.
const ANGLE_WEIGHT: f64 = 1.0 / 6.0;
const ACCELERATION_WEIGHT: f64 = 1.0 / 12.0;

/// One arm's filtered signals at the kept samples.
#[derive(Debug, Clone, Default)]
pub struct ArmSignals {
    pub theta: Vec<f64>,
    pub rate: Vec<f64>,
    pub acceleration: Vec<f64>,
    /// The motor side at the output (θ convention), from the motor encoder.
    pub motor_theta: Vec<f64>,
    pub motor_rate: Vec<f64>,
    pub motor_acceleration: Vec<f64>,
    pub current: Vec<f64>,
    /// Samples near one where the torque may have reached the gearhead's cap (its
    /// intermittent rating, which the drive model enforces): there the current no longer
    /// says the torque, so the gear and mechanism stages leave them out.
    pub capped: Vec<bool>,
    /// The electrical equation's terms where the log has voltages: the voltage held
    /// over the sample, the current it drives, and the motor speed (at the output).
    pub electrical: Option<Electrical>,
}

#[derive(Debug, Clone, Default)]
pub struct Electrical {
    pub voltage: Vec<f64>,
    /// The sample's current in the interval's exact solution: (i₊ − a i) / (1 − a).
    pub driven_current: Vec<f64>,
    /// The output speed the interval's back-EMF term takes (`winding.rs`).
    pub speed: Vec<f64>,
    /// The raw samples, to leave out saturated ones.
    pub raw_voltage: Vec<f64>,
    pub raw_current: Vec<f64>,
}

#[derive(Debug, Clone)]
pub struct Measurements {
    pub arms: [ArmSignals; 3],
    /// Whether the arm encoder was logged (the gear's twist is then measured).
    pub arm_encoder: bool,
    pub samples: usize,
    /// The kept samples' spacing (s).
    pub dt_s: f64,
}

/// How the signals are filtered.
#[derive(Debug, Clone, Copy)]
pub struct Filtering {
    pub cutoff_hz: f64,
    /// Keep every `decimate`-th sample.
    pub decimate: usize,
}

impl Filtering {
    /// 40 Hz: above the excitation's highest harmonic and the gear's 28 Hz ring (which
    /// the gear's stage must see whole: at 20 Hz its stiffness came out 5 % low, at 40 and
    /// 80 Hz within 1.6 %); decimated to 2.5 samples per cutoff period.
    pub fn default_for(sample_hz: f64) -> Self {
        let cutoff_hz = 40.0f64.min(sample_hz / 5.0);
        Filtering { cutoff_hz, decimate: (sample_hz / (2.5 * cutoff_hz)).floor().max(1.0) as usize }
    }
}

impl Measurements {
    /// `windings[i]`: arm i's winding, which says what the current did between samples;
    /// `cap_current_a[i]`: the current at which arm i's drive holds its torque at the
    /// gearhead's intermittent rating (`plant/motor.rs`). Past it the current no longer
    /// says the torque, so the samples near one whose low-passed current reaches it (the
    /// low-pass's noise is 0.09 A at 1 % of 30 A) are marked capped. The cap itself, not
    /// a share of it: a guard at 97 % dropped the strongest stretches of gear 1 on the
    /// hidden machine, whose current peaked at 99 % of its cap and was never capped, and
    /// without the rows that pin its stiffness the motor encoder's quantization in the
    /// rest took it 0.19 % low with no current noise at all. Holding the torque at the
    /// cap instead of leaving such samples out reads a brief capped peak, which the
    /// low-pass rounds below the cap, as passed whole: over the shipped spread that took
    /// gear 1's stiffness 0.3–0.5 % high on the plants that reach their caps
    /// (docs/twin-your-machine.md).
    /// The first and last `edge` samples are dropped (the filters' ends).
    pub fn of(log: &MachineLog, filtering: Filtering, windings: [Winding; 3], cap_current_a: [f64; 3]) -> Result<Self> {
        let motor = log.encoder(EncoderLocation::Motor).ok_or_else(|| {
            log.lacks(&columns::axes(columns::MOTOR_COUNTS)[0], "identification needs the motor encoder (the gear's input side)")
        })?;
        let current = log
            .current_a
            .as_ref()
            .ok_or_else(|| log.lacks(&columns::axes(columns::CURRENT)[0], "identification needs the drives' currents (the torques)"))?;
        let arm = log.encoder(EncoderLocation::Arm);
        let dt = 1.0 / log.header.sample_rate_hz;
        let filter = ZeroPhaseLowPass::new(filtering.cutoff_hz, log.header.sample_rate_hz);
        let n = log.len();
        let edge = ((log.header.sample_rate_hz / filtering.cutoff_hz) * 2.0).ceil() as usize;
        let kept: Vec<usize> = (edge..n.saturating_sub(edge)).step_by(filtering.decimate).collect();
        let pick = |v: &[f64]| kept.iter().map(|k| v[*k]).collect::<Vec<f64>>();
        let arms = [0, 1, 2].map(|i| {
            let m: Vec<f64> = filter.apply(&motor.iter().map(|s| s[i]).collect::<Vec<_>>());
            let a: Vec<f64> = match arm {
                Some(arm) => filter.apply(&arm.iter().map(|s| s[i]).collect::<Vec<_>>()),
                None => m.clone(),
            };
            let (m_rate, a_rate) = (derivative(&m, dt), derivative(&a, dt));
            let raw_current: Vec<f64> = current.iter().map(|s| s[i]).collect();
            let w = windings[i];
            let next = |k: usize| (k + 1).min(n - 1);
            // the mean current over the interval after each sample; a sample's central
            // differences span the intervals either side of it, so its torque is their mean
            let interval: Vec<f64> =
                (0..n).map(|k| w.mean_current(raw_current[k], raw_current[next(k)], m_rate[k], m_rate[next(k)])).collect();
            let torque_current: Vec<f64> = (0..n).map(|k| 0.5 * (interval[k.saturating_sub(1)] + interval[k])).collect();
            let electrical = log.voltage_v.as_ref().map(|v| {
                let raw_voltage: Vec<f64> = v.iter().map(|s| s[i]).collect();
                let driven: Vec<f64> = (0..n).map(|k| w.driven_current(raw_current[k], raw_current[next(k)])).collect();
                let speed: Vec<f64> = (0..n).map(|k| w.effective_speed(m_rate[k], m_rate[next(k)])).collect();
                Electrical {
                    voltage: pick(&filter.apply(&raw_voltage)),
                    driven_current: pick(&filter.apply(&driven)),
                    speed: pick(&speed),
                    raw_voltage: pick(&raw_voltage),
                    raw_current: pick(&raw_current),
                }
            });
            // a capped sample taints what the filter spreads it over
            let torque = filter.apply(&torque_current);
            let mut near_cap = vec![false; n];
            for k in (0..n).filter(|k| torque[*k].abs() >= cap_current_a[i]) {
                near_cap[k.saturating_sub(edge)..(k + edge).min(n)].iter_mut().for_each(|c| *c = true);
            }
            ArmSignals {
                capped: kept.iter().map(|k| near_cap[*k]).collect(),
                theta: pick(&widen(&a, ANGLE_WEIGHT)),
                acceleration: pick(&widen(&second_derivative(&a, dt), ACCELERATION_WEIGHT)),
                rate: pick(&a_rate),
                motor_theta: pick(&widen(&m, ANGLE_WEIGHT)),
                motor_acceleration: pick(&widen(&second_derivative(&m, dt), ACCELERATION_WEIGHT)),
                motor_rate: pick(&m_rate),
                current: pick(&torque),
                electrical,
            }
        });
        Ok(Measurements { arms, arm_encoder: arm.is_some(), samples: kept.len(), dt_s: dt * filtering.decimate as f64 })
    }
}
