//! IK block: a work-frame reference becomes joint angles, rates (J⁻¹·v) and
//! accelerations (central difference of the rates).

use nalgebra::Vector3;

use crate::kinematics::{DeltaKinematics, Unreachable};
use crate::signals::ReferenceSource;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointTargets {
    pub theta: [f64; 3],
    pub rate: [f64; 3],
    pub acceleration: [f64; 3],
}

pub struct JointReference<'a> {
    kin: &'a DeltaKinematics,
    /// The last few (reference position, velocity) → (angles, rates): a reference that
    /// holds still (a step, a dwell) needs its IK once, not three times per sample.
    memo: [Option<Memo>; 3],
    next: usize,
}

#[derive(Debug, Clone, Copy)]
struct Memo {
    position: Vector3<f64>,
    velocity: Vector3<f64>,
    theta: [f64; 3],
    rate: [f64; 3],
}

/// Step for the acceleration's central difference (s).
const H: f64 = 1e-4;

impl<'a> JointReference<'a> {
    pub fn new(kin: &'a DeltaKinematics) -> Self {
        JointReference { kin, memo: [None; 3], next: 0 }
    }

    fn angles_and_rates(&mut self, traj: &dyn ReferenceSource, t: f64) -> Result<([f64; 3], [f64; 3]), Unreachable> {
        let r = traj.sample(t);
        if let Some(m) = self.memo.iter().flatten().find(|m| same_bits(&m.position, &r.position) && same_bits(&m.velocity, &r.velocity)) {
            return Ok((m.theta, m.rate));
        }
        let p = self.kin.work_to_base(r.position);
        let theta = self.kin.ik(&p)?;
        let rate = match self.kin.inverse_jacobian(&theta, &p) {
            Some(inv) => (inv * r.velocity).into(),
            None => [0.0; 3],
        };
        self.memo[self.next] = Some(Memo { position: r.position, velocity: r.velocity, theta, rate });
        self.next = (self.next + 1) % self.memo.len();
        Ok((theta, rate))
    }

    pub fn at(&mut self, traj: &dyn ReferenceSource, t: f64) -> Result<JointTargets, Unreachable> {
        let (theta, rate) = self.angles_and_rates(traj, t)?;
        let (_, before) = self.angles_and_rates(traj, (t - H).max(0.0))?;
        let (_, after) = self.angles_and_rates(traj, t + H)?;
        let span = t + H - (t - H).max(0.0);
        Ok(JointTargets { theta, rate, acceleration: [0, 1, 2].map(|i| (after[i] - before[i]) / span) })
    }
}

/// Equal to the bit (so 0 and −0, which IK could tell apart downstream, are not merged).
fn same_bits(a: &Vector3<f64>, b: &Vector3<f64>) -> bool {
    a.iter().zip(b.iter()).all(|(x, y)| x.to_bits() == y.to_bits())
}
