//! The kinematics of a Delta as built: a mechanism re-assembled with its geometric
//! errors, and the encoder zero offsets, behind the same IK, FK and Jacobian as the
//! closed form. `DeltaKinematics` carries one when its machine is not the drawn Delta:
//! the true plant's (the `[plant]` errors, for the analytic engine and the initial
//! rest state) or a calibrated model's (the identified errors, for the controller).
//!
//! FK is the six-rod Newton solve (`RodClosure`), started at the closed-form answer;
//! the Jacobian comes from the same solve, by implicit differentiation of the six rods.
//! IK is Newton's method on that FK and Jacobian from the closed-form IK: the two
//! machines differ by tenths of a millimetre, so two or three steps meet 1e-12 m.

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

/// How close IK puts the platform to its target (m).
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
        let (theta, start) = self.solve_from(drawn, reading)?;
        self.closure.platform_pose(&self.mechanism, &theta, &start)
    }

    /// The true angles of a reading and the closed-form pose the six-rod solve starts at.
    fn solve_from(&self, drawn: &DeltaKinematics, reading: &[f64; 3]) -> Option<([f64; 3], Isometry3<f64>)> {
        let theta = [0, 1, 2].map(|i| reading[i] - self.encoder_offset_rad[i]);
        let near = drawn.fk_drawn(&theta).ok()?;
        let start = Isometry3::from_parts(
            Translation3::from(self.platform_zero.translation.vector + near - drawn.home),
            self.platform_zero.rotation,
        );
        Some((theta, start))
    }

    pub(crate) fn fk(&self, drawn: &DeltaKinematics, reading: &[f64; 3]) -> Option<Vector3<f64>> {
        self.platform_pose(drawn, reading).map(|p| p.translation.vector)
    }

    /// FK and ∂p/∂reading from the same solve.
    pub(crate) fn fk_and_jacobian(&self, drawn: &DeltaKinematics, reading: &[f64; 3]) -> Option<(Vector3<f64>, Matrix3<f64>)> {
        let (theta, start) = self.solve_from(drawn, reading)?;
        let (pose, jacobian) = self.closure.platform_pose_and_jacobian(&self.mechanism, &theta, &start)?;
        Some((pose.translation.vector, jacobian))
    }

    /// The reading that puts the platform at `p`, by Newton's method from `start` (the
    /// closed-form IK); None when it does not meet `p` (a point at the edge of reach).
    pub(crate) fn ik(&self, drawn: &DeltaKinematics, p: &Vector3<f64>, start: [f64; 3]) -> Option<[f64; 3]> {
        let mut theta = [0, 1, 2].map(|i| start[i] + self.encoder_offset_rad[i]);
        for _ in 0..30 {
            let (at, jacobian) = self.fk_and_jacobian(drawn, &theta)?;
            let miss = at - p;
            if miss.amax() < IK_TOLERANCE_M {
                return Some(theta);
            }
            let step = jacobian.try_inverse()? * miss;
            theta = [0, 1, 2].map(|i| theta[i] - step[i]);
        }
        None
    }

    /// ∂p/∂reading.
    pub(crate) fn jacobian(&self, drawn: &DeltaKinematics, reading: &[f64; 3]) -> Option<Matrix3<f64>> {
        self.fk_and_jacobian(drawn, reading).map(|(_, j)| j)
    }
}
