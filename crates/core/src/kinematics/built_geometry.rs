//! The kinematics of a Delta as built: a mechanism re-assembled with its geometric
//! errors, and the encoder zero offsets, behind the same IK, FK and Jacobian as the
//! closed form. `DeltaKinematics` carries one when its machine is not the drawn Delta:
//! the true plant's (the `[plant]` errors, for the analytic engine and the initial
//! rest state) or a calibrated model's (the identified errors, for the controller).
//!
//! FK is the six-rod Newton solve (`RodClosure`), started at the closed-form answer.
//! IK is Newton's method on that FK from the closed-form IK, each step corrected with
//! the closed-form inverse Jacobian: the two machines differ by tenths of a millimetre,
//! so the iteration contracts by about 1e-3 per step and meets 1e-12 m in a few. The
//! Jacobian is FK's central difference.

use nalgebra::{Isometry3, Matrix3, Translation3, Vector3};

use super::delta::DeltaKinematics;
use super::geometric_errors::{assemble, GeometricErrors};
use super::rod_closure::RodClosure;
use crate::robot::{DeltaGeometry, Mechanism};

/// A built machine's geometry, as `DeltaKinematics` uses it.
#[derive(Debug, Clone)]
pub struct BuiltGeometry {
    mechanism: Mechanism,
    closure: RodClosure,
    /// The platform's pose with the shoulders at their zero, on the built machine.
    platform_zero: Isometry3<f64>,
    /// What each encoder reads at the true zero (rad): reading = angle + offset.
    encoder_offset_rad: [f64; 3],
    pub errors: GeometricErrors,
}

/// FK's tolerance on the six rods, and the central difference step of the Jacobian.
const JACOBIAN_STEP_RAD: f64 = 1e-6;
const IK_TOLERANCE_M: f64 = 1e-12;

impl BuiltGeometry {
    /// The drawn mechanism `m` (measured as `g`) re-assembled with `errors`, read by
    /// encoders with these zero offsets. Err (key, reason) when it does not assemble.
    pub fn new(m: &Mechanism, g: &DeltaGeometry, errors: &GeometricErrors, encoder_offset_rad: [f64; 3]) -> Result<Self, (String, String)> {
        let mut mechanism = m.clone();
        assemble(&mut mechanism, g, errors)?;
        Self::assembled(mechanism, g, errors, encoder_offset_rad)
    }

    /// The same from a mechanism `assemble` has already re-assembled with `errors`.
    pub fn assembled(
        mechanism: Mechanism,
        g: &DeltaGeometry,
        errors: &GeometricErrors,
        encoder_offset_rad: [f64; 3],
    ) -> Result<Self, (String, String)> {
        let closure = RodClosure::of(&mechanism, g).ok_or_else(|| {
            ("upper_arm_length_error_mm".to_string(), "the model's rods are not six closures to the platform".to_string())
        })?;
        let platform_zero = mechanism.links[g.platform_link].zero_pose;
        Ok(BuiltGeometry { mechanism, closure, platform_zero, encoder_offset_rad, errors: *errors })
    }

    /// The re-assembled mechanism (the one the true plant's physics builds).
    pub fn mechanism(&self) -> &Mechanism {
        &self.mechanism
    }

    /// The encoders' zero offsets (rad).
    pub fn encoder_offset_rad(&self) -> [f64; 3] {
        self.encoder_offset_rad
    }

    /// The platform's pose at the encoders' reading, from the closed-form answer.
    pub fn platform_pose(&self, drawn: &DeltaKinematics, reading: &[f64; 3]) -> Option<Isometry3<f64>> {
        let theta = [0, 1, 2].map(|i| reading[i] - self.encoder_offset_rad[i]);
        let near = drawn.fk_drawn(&theta).ok()?;
        let start = Isometry3::from_parts(
            Translation3::from(self.platform_zero.translation.vector + near - drawn.home),
            self.platform_zero.rotation,
        );
        self.closure.platform_pose(&self.mechanism, &theta, &start)
    }

    pub(crate) fn fk(&self, drawn: &DeltaKinematics, reading: &[f64; 3]) -> Option<Vector3<f64>> {
        self.platform_pose(drawn, reading).map(|p| p.translation.vector)
    }

    /// The reading that puts the platform at `p`; None when Newton's method does not
    /// meet it (a point at the edge of reach).
    pub(crate) fn ik(&self, drawn: &DeltaKinematics, p: &Vector3<f64>, start: [f64; 3]) -> Option<[f64; 3]> {
        let mut theta = [0, 1, 2].map(|i| start[i] + self.encoder_offset_rad[i]);
        for _ in 0..30 {
            let miss = self.fk(drawn, &theta)? - p;
            if miss.amax() < IK_TOLERANCE_M {
                return Some(theta);
            }
            let drawn_theta = [0, 1, 2].map(|i| theta[i] - self.encoder_offset_rad[i]);
            let step = drawn.inverse_jacobian_drawn(&drawn_theta, &drawn.fk_drawn(&drawn_theta).ok()?)? * miss;
            theta = [0, 1, 2].map(|i| theta[i] - step[i]);
        }
        None
    }

    /// ∂p/∂reading by central differences of FK.
    pub(crate) fn jacobian(&self, drawn: &DeltaKinematics, reading: &[f64; 3]) -> Option<Matrix3<f64>> {
        let mut j = Matrix3::zeros();
        for k in 0..3 {
            let (mut hi, mut lo) = (*reading, *reading);
            hi[k] += JACOBIAN_STEP_RAD;
            lo[k] -= JACOBIAN_STEP_RAD;
            j.set_column(k, &((self.fk(drawn, &hi)? - self.fk(drawn, &lo)?) / (2.0 * JACOBIAN_STEP_RAD)));
        }
        Some(j)
    }
}
