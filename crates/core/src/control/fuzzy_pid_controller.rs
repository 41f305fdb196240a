//! `fuzzy_pid`: the paper's fuzzy adaptive PID per joint. The law is `FuzzyPid`
//! (fuzzy_pid.rs); this is its entry in the registry.
//!
//! Its table is `[controller.fuzzy_pid]`. Older files split it: the rule base's inputs
//! and outputs in `[controller.fuzzy]` and K0 in `[controller.pid]`, shared with the
//! PID. Both still read as they did: K0 comes from `[controller.pid]` unless
//! `[controller.fuzzy_pid]` gives its own, and `[controller.fuzzy]`'s keys come next.

use serde::Deserialize;

use super::controller::{BuildContext, Controller};
use super::controller_config::{check_positive, ControllerConfig, ControllerTables, Tunable};
use super::decentralized::{ChannelLaw, Decentralized, SCHEDULED_SIGNALS};
use super::fuzzy::FuzzyConfig;
use super::pid_controller::{default_anti_windup, default_filter, PidControllerConfig, K0_TUNABLES};
use super::{AntiWindup, FuzzyPid, FuzzyPidConfig, PidGains, PidTerms};

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FuzzyPidControllerConfig {
    /// K0 (as the PID's).
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
    #[serde(default = "default_filter")]
    pub derivative_filter_s: f64,
    #[serde(default = "default_anti_windup")]
    pub anti_windup: AntiWindup,
    /// e·ke and ec·kec are the rule base's inputs (1/rad and s/rad in joint mode).
    pub ke: f64,
    pub kec: f64,
    /// Factors on (ΔKp, ΔKi, ΔKd); [1, 1, 1] is the paper's literal ±0.01.
    #[serde(default = "unit_scale", deserialize_with = "crate::fixed_array::exact")]
    pub output_scale: [f64; 3],
    #[serde(default)]
    pub rule_base: FuzzyConfig,
}

fn unit_scale() -> [f64; 3] {
    [1.0; 3]
}

impl ChannelLaw for FuzzyPid {
    fn update(&mut self, reference: f64, reference_rate: f64, measurement: f64, dt: f64) -> PidTerms {
        FuzzyPid::update(self, reference, reference_rate, measurement, dt)
    }

    fn gains(&self) -> [f64; 3] {
        let g = self.pid().gains();
        [g.kp, g.ki, g.kd]
    }

    fn delta(&self) -> Option<[f64; 3]> {
        Some(self.last_delta())
    }

    fn preload(&mut self, value: f64) {
        self.pid_mut().set_integral(value);
    }
}

const TUNABLES: [Tunable; 9] = [
    K0_TUNABLES[0],
    K0_TUNABLES[1],
    K0_TUNABLES[2],
    K0_TUNABLES[3],
    Tunable { name: "ke", key: "ke", unit: "1/rad", default: 50.0, bounds: [5.0, 500.0], log: true },
    Tunable { name: "kec", key: "kec", unit: "s/rad", default: 0.2, bounds: [0.01, 5.0], log: true },
    Tunable { name: "dkp_scale", key: "output_scale[0]", unit: "V/rad", default: 1.0, bounds: [0.0, 4000.0], log: false },
    Tunable { name: "dki_scale", key: "output_scale[1]", unit: "V/(rad s)", default: 1.0, bounds: [1000.0, 1.0e6], log: true },
    Tunable { name: "dkd_scale", key: "output_scale[2]", unit: "V s/rad", default: 1.0, bounds: [0.0, 100.0], log: false },
];

impl ControllerConfig for FuzzyPidControllerConfig {
    const KIND: &'static str = "fuzzy_pid";
    const SUMMARY: &'static str = "the paper's fuzzy adaptive PID: a Mamdani rule base schedules ΔKp, ΔKi, ΔKd on e and ec";
    const TUNABLES: &'static [Tunable] = &TUNABLES;

    fn check(&self) -> Result<(), (String, String)> {
        PidControllerConfig::check_k0(self.kp, self.ki, self.kd, self.derivative_filter_s, self.anti_windup)?;
        check_positive(&[("ke", self.ke), ("kec", self.kec)], true)?;
        if !self.output_scale.iter().all(|v| v.is_finite()) {
            return Err(("output_scale".into(), "must be finite".into()));
        }
        self.rule_base.build().map(drop).map_err(|e| (format!("rule_base.{}", e.key), e.reason))
    }

    fn build(self, ctx: &BuildContext<'_>) -> Result<Box<dyn Controller>, (String, String)> {
        let system = self.rule_base.build().map_err(|e| (format!("rule_base.{}", e.key), e.reason))?;
        let k0 = PidControllerConfig {
            kp: self.kp,
            ki: self.ki,
            kd: self.kd,
            derivative_filter_s: self.derivative_filter_s,
            anti_windup: self.anti_windup,
        };
        let pid = k0.pid_config(Decentralized::<FuzzyPid>::output_limit(ctx));
        debug_assert_eq!(pid.gains, PidGains { kp: self.kp, ki: self.ki, kd: self.kd });
        let law =
            || FuzzyPid::new(FuzzyPidConfig { pid, ke: self.ke, kec: self.kec, output_scale: self.output_scale, system: system.clone() });
        Ok(Box::new(Decentralized::new([law(), law(), law()], ctx, &SCHEDULED_SIGNALS)))
    }

    /// The table a key came from: its own, `[controller.fuzzy]`, or K0's `[controller.pid]`.
    fn origin(name: &str, key: &str, tables: &ControllerTables) -> String {
        let top = key.split(['.', '[']).next().unwrap_or_default();
        let has = |t: &str| tables.get(t).is_some_and(|t| t.contains_key(top));
        let k0 = ["kp", "ki", "kd", "derivative_filter_s", "anti_windup"].contains(&top);
        match () {
            _ if has(name) => name.into(),
            _ if has("fuzzy") => "fuzzy".into(),
            _ if k0 && has("pid") => "pid".into(),
            _ if !tables.contains_key(name) && tables.contains_key("fuzzy") && !k0 => "fuzzy".into(),
            _ => name.into(),
        }
    }

    /// K0 from `[controller.pid]`, then `[controller.fuzzy]`, then its own table.
    fn table(name: &str, tables: &ControllerTables) -> toml::Table {
        let mut t = toml::Table::new();
        if let Some(pid) = tables.get("pid") {
            for k in ["kp", "ki", "kd", "derivative_filter_s", "anti_windup"] {
                if let Some(v) = pid.get(k) {
                    t.insert(k.into(), v.clone());
                }
            }
        }
        for source in ["fuzzy", name] {
            if let Some(own) = tables.get(source) {
                t.extend(own.iter().map(|(k, v)| (k.clone(), v.clone())));
            }
        }
        t
    }
}
