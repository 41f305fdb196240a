//! The mechanism's masses and the shoulders' friction, by linear least squares on the
//! closed-form dynamics (`kinematics/dynamics.rs`, Codourey's model), whose torques are
//! affine in each upper arm's mass scale and in the payload: each column is the
//! difference of two inverse dynamics at the measured state, which is exact for an
//! affine term. Friction is the steady-sliding LuGre curve,
//! F_v θ̇ + F_c sgn θ̇ + (F_s − F_c) e^(−(θ̇/ω_s)²) sgn θ̇,
//! linear in F_v, F_c and F_s − F_c for a given Stribeck velocity ω_s; ω_s is then
//! chosen per arm by variable projection (G. H. Golub and V. Pereyra, "The
//! differentiation of pseudo-inverses and nonlinear least squares problems whose
//! variables separate", SIAM J. Numer. Anal. 10(2), 1973): the linear parameters are
//! solved for at each ω_s, and ω_s minimizes what they leave.
//!
//! Columns: Δs₁..₃ (upper-arm mass scale − 1), m_L (payload, kg), F_v₁..₃, F_c₁..₃,
//! (F_s − F_c)₁..₃, and ΔI, the rods' rotational inertia the closed form leaves out
//! (`kinematics/rod_rotation.rs`; kg m² per parallelogram, the same on every arm). A
//! machine whose rods are as the closed form has them (the analytic engine) gives
//! ΔI ≈ 0; real rods (rapier's) give their own, and without the column the masses would
//! absorb it (6–9 % high on rapier, docs/twin-your-machine.md).
//!
//! Samples of an arm slower than [`SLIDING_RAD_S`], or that have turned less than
//! [`PRESLIDING_ANGLES`] presliding angles since the arm last reversed, are left out of
//! its row: there the bristles stick or still deflect, and the sliding curve does not
//! hold.

use super::least_squares::{block_of, solve, Fit, Rows};
use super::measurements::Measurements;
use crate::kinematics::{rod_rotation_torque, DeltaDynamics};
use crate::model::DeltaModel;
use crate::plant::{PlantSection, TruePlant};

/// An arm must turn at least this fast for its friction to be the sliding curve (rad/s),
/// and be at least this far in time from reversing at its present deceleration (s): a
/// fast reversal crosses the bristles' presliding in a millisecond, where the friction
/// lags the sliding curve (LuGre's ż ≠ 0) while the acceleration peaks, which would
/// leak into the inertias.
pub const SLIDING_RAD_S: f64 = 2e-3;
pub const REVERSAL_S: f64 = 0.02;

/// After a reversal (or a rest) an arm must have turned this many presliding angles
/// (static level / bristle stiffness, the catalogue's) for its bristles to be in steady
/// sliding: LuGre's deflection settles with the angle turned, as e^(−σ0 Δθ / g), so a
/// slow start (the reversals', the sweeps') crosses it at any speed. 6 leaves 0.5 % of
/// the static level.
pub const PRESLIDING_ANGLES: f64 = 6.0;

pub const COLUMNS: usize = 14;

/// The rods' rotational-inertia column.
pub const ROD_INERTIA: usize = 13;

/// One arm's equation at one sample, without its Stribeck column.
#[derive(Debug, Clone)]
pub struct Row {
    arm: usize,
    /// The time block (`least_squares::block_of`).
    block: usize,
    rate: f64,
    columns: [f64; COLUMNS],
    target: f64,
}

/// The dynamics the columns are differences of: the drawn machine at unit scales with
/// the known payload, with arm j's mass doubled, and with 1 kg more on the platform. The
/// arms carry the rotors a rigid gear puts on them (a compliant gear's are its own).
pub struct ColumnDynamics {
    nominal: DeltaDynamics,
    scaled: [DeltaDynamics; 3],
    heavier: DeltaDynamics,
    /// Per arm, the angle to turn from a reversal before sliding steadily (rad).
    settling_rad: [f64; 3],
    /// Per arm, the reflected rotor inertia the dynamics leave to the motor side (a
    /// compliant gear's; kg m²).
    rotor_off_arm_kg_m2: [f64; 3],
}

impl ColumnDynamics {
    pub fn of(model: &DeltaModel, known_payload_kg: f64) -> Self {
        let rotors = [0, 1, 2].map(|i| TruePlant::nominal(model, known_payload_kg).rotor_on_arm_kg_m2(i));
        let rotor_off_arm_kg_m2 = [0, 1, 2].map(|i| model.mechanism.actuators[i].reflected_inertia_kg_m2() - rotors[i]);
        let dynamics = |dev: &PlantSection, extra_kg: f64| {
            let t = TruePlant::new(model, known_payload_kg + extra_kg, dev);
            DeltaDynamics::new(&t.kinematics, &t.masses, rotors, t.payload_kg)
        };
        let scaled = [0, 1, 2].map(|j| {
            let mut dev = PlantSection::default();
            dev.upper_arm_mass_scale.set_arm(j, 2.0);
            dynamics(&dev, 0.0)
        });
        let settling_rad = [0, 1, 2].map(|i| {
            let friction = model.mechanism.joint_friction(model.geometry.arms[i].shoulder_joint);
            friction.stribeck.map_or(0.0, |s| PRESLIDING_ANGLES * s.static_nm / s.bristle_stiffness_nm_per_rad)
        });
        ColumnDynamics {
            nominal: dynamics(&PlantSection::default(), 0.0),
            scaled,
            heavier: dynamics(&PlantSection::default(), 1.0),
            settling_rad,
            rotor_off_arm_kg_m2,
        }
    }

    /// The nominal machine's inverse dynamics: the torque each gear passes to its arm (N m).
    pub fn nominal_torques(&self, theta: &[f64; 3], rate: &[f64; 3], acc: &[f64; 3]) -> Option<[f64; 3]> {
        self.nominal.inverse(theta, rate, acc)
    }

    /// The gears' torques with `extra_kg` more on the platform, from the nominal ones
    /// `gear` at the same state (N m): the dynamics are affine in the payload, so the
    /// 1 kg column scales.
    pub fn with_payload(&self, gear: &[f64; 3], theta: &[f64; 3], rate: &[f64; 3], acc: &[f64; 3], extra_kg: f64) -> Option<[f64; 3]> {
        if extra_kg == 0.0 {
            return Some(*gear);
        }
        let heavier = self.heavier.inverse(theta, rate, acc)?;
        Some([0, 1, 2].map(|i| gear[i] + extra_kg * (heavier[i] - gear[i])))
    }

    /// The torque each drive delivers at its gear's output when the gears pass `gear`
    /// at arm accelerations `acc` (N m): where a compliant gear keeps the rotor on the
    /// motor side, the rotor's own inertial torque comes on top, and the current pays for
    /// it too (on the shipped drivetrain 0.13 kg m² reflected, four times an upper arm).
    pub fn drive_torques(&self, gear: &[f64; 3], acc: &[f64; 3]) -> [f64; 3] {
        [0, 1, 2].map(|i| gear[i] + self.rotor_off_arm_kg_m2[i] * acc[i])
    }
}

/// The rows from one log's measurements `m`; `tau` the torque each arm's gear passed,
/// per sample.
pub fn rows(m: &Measurements, columns: &ColumnDynamics, tau: &[[f64; 3]]) -> Vec<Row> {
    let (nominal, scaled, heavier) = (&columns.nominal, &columns.scaled, &columns.heavier);
    let mut out = Vec::new();
    // per arm, the angle turned since the rate last changed sign
    let mut turned = [0.0f64; 3];
    for (k, tau) in tau.iter().enumerate().take(m.samples) {
        for (i, arm) in m.arms.iter().enumerate() {
            let reversed = k == 0 || arm.rate[k].signum() != arm.rate[k - 1].signum();
            turned[i] = if reversed { 0.0 } else { turned[i] + (arm.theta[k] - arm.theta[k - 1]).abs() };
        }
        let theta = [0, 1, 2].map(|i| m.arms[i].theta[k]);
        let rate = [0, 1, 2].map(|i| m.arms[i].rate[k]);
        let acc = [0, 1, 2].map(|i| m.arms[i].acceleration[k]);
        let Some(base) = nominal.inverse(&theta, &rate, &acc) else { continue };
        let Some(per_arm) = scaled.iter().map(|d| d.inverse(&theta, &rate, &acc)).collect::<Option<Vec<_>>>() else { continue };
        let Some(payload) = heavier.inverse(&theta, &rate, &acc) else { continue };
        let Some(rods) = rod_rotation_torque(nominal, &theta, &rate, &acc) else { continue };
        for i in 0..3 {
            let sliding = rate[i].abs() >= SLIDING_RAD_S.max(REVERSAL_S * acc[i].abs()) && turned[i] >= columns.settling_rad[i];
            if !sliding || m.arms[i].capped.get(k).copied().unwrap_or(false) {
                continue;
            }
            let mut c = [0.0; COLUMNS];
            for (j, arm) in per_arm.iter().enumerate() {
                c[j] = arm[i] - base[i];
            }
            c[3] = payload[i] - base[i];
            c[4 + i] = rate[i];
            c[7 + i] = rate[i].signum();
            c[ROD_INERTIA] = rods[i];
            out.push(Row { arm: i, block: block_of(k, m.dt_s), rate: rate[i], columns: c, target: tau[i] - base[i] });
        }
    }
    out
}

/// The regression at Stribeck velocities `stribeck` (rad/s, per arm).
pub fn regression(rows: &[Row], stribeck: [f64; 3]) -> Rows {
    regression_of(rows, stribeck, None)
}

/// The regression at `stribeck`, with a column per arm of ∂τ/∂ω_s at `linearized`'s
/// ΔF_s after the COLUMNS when given (`joint_fit`).
fn regression_of(rows: &[Row], stribeck: [f64; 3], linearized: Option<&Fit>) -> Rows {
    let width = COLUMNS + if linearized.is_some() { 3 } else { 0 };
    let mut r = Rows::new(width);
    let mut c = vec![0.0; width];
    for row in rows {
        c[..COLUMNS].copy_from_slice(&row.columns);
        let (w, shape) = (stribeck[row.arm], (-(row.rate / stribeck[row.arm]).powi(2)).exp() * row.rate.signum());
        c[10 + row.arm] = shape;
        if let Some(fit) = linearized {
            c[COLUMNS..].fill(0.0);
            c[COLUMNS + row.arm] = fit.params[10 + row.arm] * shape * 2.0 * row.rate.powi(2) / w.powi(3);
        }
        r.push_at(row.block, &c, row.target);
    }
    r
}

/// The fit at its Stribeck velocities `stribeck` linearized in them too: the regression
/// with a column per arm of ∂τ/∂ω_s = ΔF_s e^(−(θ̇/ω_s)²) sgn θ̇ · 2 θ̇²/ω_s³ at `fit`'s
/// ΔF_s. Its coefficients there are zero (the variable projection's optimum) and its
/// covariance is every parameter's jointly with the Stribeck velocities (Golub and
/// Pereyra 1973: the projected problem's covariance is the full one's), where the
/// linear fit's own holds them fixed and reads its friction levels too precisely.
/// Parameters 0..COLUMNS are `fit`'s, COLUMNS + i arm i's Stribeck velocity.
pub fn joint_fit(rows: &[Row], stribeck: [f64; 3], fit: &Fit) -> Option<Fit> {
    solve(&regression_of(rows, stribeck, Some(fit)))
}

/// The fit at Stribeck velocities `stribeck` (rad/s, per arm).
pub fn fit_at(rows: &[Row], stribeck: [f64; 3]) -> Option<Fit> {
    solve(&regression(rows, stribeck))
}

/// The Stribeck velocities that leave the least residual, each searched on a log scale
/// within a decade either side of `start` (golden section, arm by arm, twice round).
pub fn fit(rows: &[Row], start: [f64; 3]) -> Option<(Fit, [f64; 3])> {
    let mut best = start;
    let cost = |s: [f64; 3]| fit_at(rows, s).map_or(f64::INFINITY, |f| f.rms);
    let golden = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..2 {
        for i in 0..3 {
            let at = |x: f64, b: [f64; 3]| {
                let mut s = b;
                s[i] = x.exp();
                cost(s)
            };
            let (mut lo, mut hi) = ((start[i] / 10.0).ln(), (start[i] * 10.0).ln());
            let (mut x1, mut x2) = (hi - golden * (hi - lo), lo + golden * (hi - lo));
            let (mut f1, mut f2) = (at(x1, best), at(x2, best));
            for _ in 0..40 {
                if f1 < f2 {
                    (hi, x2, f2) = (x2, x1, f1);
                    x1 = hi - golden * (hi - lo);
                    f1 = at(x1, best);
                } else {
                    (lo, x1, f1) = (x1, x2, f2);
                    x2 = lo + golden * (hi - lo);
                    f2 = at(x2, best);
                }
            }
            best[i] = ((lo + hi) / 2.0).exp();
        }
    }
    fit_at(rows, best).map(|f| (f, best))
}
