//! `pid`: a discrete PID per joint (or per work axis in task-space mode), the paper's
//! classic baseline. The law is `Pid` (pid.rs); this is its entry in the registry.

use serde::Deserialize;

use super::controller::{BuildContext, Controller};
use super::controller_config::{check_positive, ControllerConfig, Tunable};
use super::decentralized::{ChannelLaw, Decentralized, GAIN_SIGNALS};
use super::{AntiWindup, Pid, PidConfig, PidGains, PidTerms};

/// `[controller.pid]`: K0 and the law's filter and anti-windup.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidControllerConfig {
    /// V/rad (joint mode) or V/m (task-space mode), and Ki, Kd alike.
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
    #[serde(default = "default_filter")]
    pub derivative_filter_s: f64,
    /// "conditional" (default), "none", or { back_calculation = { tracking_s = .. } }.
    #[serde(default = "default_anti_windup")]
    pub anti_windup: AntiWindup,
}

pub fn default_filter() -> f64 {
    0.002
}

pub fn default_anti_windup() -> AntiWindup {
    AntiWindup::Conditional
}

impl PidControllerConfig {
    /// The gains' and filter's range checks, shared with the fuzzy PID's K0.
    pub fn check_k0(kp: f64, ki: f64, kd: f64, filter_s: f64, anti_windup: AntiWindup) -> Result<(), (String, String)> {
        check_positive(&[("kp", kp), ("ki", ki), ("kd", kd)], true)?;
        if !(filter_s >= 0.0 && filter_s.is_finite()) {
            return Err(("derivative_filter_s".into(), "must be >= 0".into()));
        }
        if let AntiWindup::BackCalculation { tracking_s } = anti_windup {
            if !(tracking_s > 0.0 && tracking_s.is_finite()) {
                return Err(("anti_windup.back_calculation.tracking_s".into(), "must be > 0".into()));
            }
        }
        Ok(())
    }

    pub fn pid_config(&self, output_limit: f64) -> PidConfig {
        PidConfig {
            gains: PidGains { kp: self.kp, ki: self.ki, kd: self.kd },
            derivative_filter_s: self.derivative_filter_s,
            output_limit,
            anti_windup: self.anti_windup,
        }
    }
}

impl ChannelLaw for Pid {
    fn update(&mut self, reference: f64, reference_rate: f64, measurement: f64, dt: f64) -> PidTerms {
        Pid::update(self, reference, reference_rate, measurement, dt)
    }

    fn gains(&self) -> [f64; 3] {
        let g = Pid::gains(self);
        [g.kp, g.ki, g.kd]
    }

    fn preload(&mut self, value: f64) {
        self.set_integral(value);
    }
}

/// The parameters `tune` may search, shared by the PID and the fuzzy PID's K0.
pub const K0_TUNABLES: [Tunable; 4] = [
    Tunable { name: "kp", key: "kp", unit: "V/rad", default: 80.0, bounds: [20.0, 1000.0], log: true },
    Tunable { name: "ki", key: "ki", unit: "V/(rad s)", default: 0.0, bounds: [1.0, 20000.0], log: true },
    Tunable { name: "kd", key: "kd", unit: "V s/rad", default: 1.5, bounds: [0.2, 40.0], log: true },
    Tunable { name: "derivative_filter_s", key: "derivative_filter_s", unit: "s", default: 0.002, bounds: [0.0005, 0.01], log: true },
];

impl ControllerConfig for PidControllerConfig {
    const KIND: &'static str = "pid";
    const SUMMARY: &'static str = "discrete PID per joint, derivative on measurement, anti-windup (the paper's classic PID)";
    const TUNABLES: &'static [Tunable] = &K0_TUNABLES;

    fn check(&self) -> Result<(), (String, String)> {
        Self::check_k0(self.kp, self.ki, self.kd, self.derivative_filter_s, self.anti_windup)
    }

    fn build(self, ctx: &BuildContext<'_>) -> Result<Box<dyn Controller>, (String, String)> {
        let config = self.pid_config(Decentralized::<Pid>::output_limit(ctx));
        Ok(Box::new(Decentralized::new([0, 1, 2].map(|_| Pid::new(config)), ctx, &GAIN_SIGNALS)))
    }
}
