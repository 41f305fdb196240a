//! The tuning cost of one run, from the metrics `run` reports on the physics (the
//! truth): ITAE of the work-frame tracking error plus weighted penalties. A run that
//! did not finish costs a large finite penalty, so the search goes on.

use crate::config::CostSpec;
use crate::config::Scenario;
use crate::model::DeltaModel;
use crate::sim::metrics::RunMetrics;

/// `metrics` is None for a run that failed or stopped early.
pub fn run_cost(spec: &CostSpec, model: &DeltaModel, s: &Scenario, metrics: Option<&RunMetrics>) -> f64 {
    let Some(m) = metrics else { return spec.failure_penalty };
    let onset = crate::signals::disturbance::first_onset(&s.disturbances);
    let mut cost = 0.0;
    for a in m.physics_axes.values() {
        cost += spec.itae_weight * a.itae;
        cost += spec.overshoot_weight * (a.overshoot_pct.unwrap_or(0.0) - spec.overshoot_limit_pct).max(0.0);
        if let Some(d) = onset {
            // never recovering costs as if it recovered at the very end
            let late = a.recovery_time_s.unwrap_or(s.duration_s - d) - spec.recovery_limit_s;
            cost += spec.recovery_weight * late.max(0.0);
        }
    }
    for (j, a) in m.joints.iter().zip(&model.mechanism.actuators) {
        cost += spec.saturation_weight * j.saturation_time_s;
        let rating = a.motor.nominal_current_a.min(a.drive.continuous_current_a);
        cost += spec.current_weight * (j.peak_current_a - rating).max(0.0);
        cost += spec.chatter_weight * j.voltage_step_rms_v;
        cost += spec.gear_overload_weight * (j.peak_gear_torque_nm - a.gearhead.intermittent_torque_nm).max(0.0);
    }
    if cost.is_finite() {
        cost
    } else {
        spec.failure_penalty
    }
}

/// The cost of a set of plants: their mean, or the mean of the worst 10 % (at least one).
pub fn robust(costs: &[f64], measure: crate::config::RobustMeasure) -> f64 {
    use crate::config::RobustMeasure;
    match measure {
        RobustMeasure::Mean => costs.iter().sum::<f64>() / costs.len().max(1) as f64,
        RobustMeasure::Cvar10 => {
            let mut c = costs.to_vec();
            c.sort_by(|a, b| b.total_cmp(a));
            let k = (c.len() as f64 * 0.1).ceil().max(1.0) as usize;
            c[..k.min(c.len())].iter().sum::<f64>() / k.min(c.len()).max(1) as f64
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::RobustMeasure;

    #[test]
    fn the_gear_overload_is_priced_beyond_the_intermittent_rating_only() {
        let model =
            DeltaModel::load(&crate::model::DeltaModel::default_path_near(std::path::Path::new(env!("CARGO_MANIFEST_DIR")))).unwrap();
        let s = Scenario::parse(
            "duration_s = 1.0\n[controller.pid]\nkp = 1.0\nki = 0.0\nkd = 0.0\n[controller.fuzzy]\nke = 1.0\nkec = 0.0\n[trajectory]\nkind = \"step\"\ntarget_mm = [0, 0, -10]\n",
            std::path::Path::new("synthetic.toml"),
        )
        .unwrap();
        let mut m = crate::sim::metrics::MetricsRecorder::new(&s).rated(&model).finish();
        let spec =
            CostSpec { itae_weight: 0.0, overshoot_weight: 0.0, recovery_weight: 0.0, gear_overload_weight: 2.0, ..CostSpec::default() };
        for (j, peak) in m.joints.iter_mut().zip([10.0, 22.5, 30.0]) {
            j.peak_gear_torque_nm = peak;
        }
        // only joint 3 is past the 22.5 N m rating, by 7.5 N m
        assert!((run_cost(&spec, &model, &s, Some(&m)) - 15.0).abs() < 1e-9);
    }

    #[test]
    fn cvar_is_the_mean_of_the_worst_tenth() {
        let costs: Vec<f64> = (1..=20).map(f64::from).collect();
        assert_eq!(robust(&costs, RobustMeasure::Mean), 10.5);
        assert_eq!(robust(&costs, RobustMeasure::Cvar10), 19.5);
        assert_eq!(robust(&[3.0], RobustMeasure::Cvar10), 3.0);
    }
}
