//! Whether a log is of the experiment a scenario describes. The log carries the
//! references its machine followed; the scenario's trajectory says what they were meant
//! to be. A log of another experiment identified against this scenario would put that
//! experiment's differences (a payload, a speed) into the machine's keys with no sign of
//! it, so a log whose references part from the trajectory is refused, naming both files
//! and the first sample where they part.

use std::path::Path;

use super::columns::{self, axes};
use super::reader::MachineLog;
use crate::error::{Error, Result};
use crate::kinematics::DeltaKinematics;
use crate::signals::TrajectorySpec;

/// How far a logged reference may lie from the trajectory: a micrometre in the work
/// frame, a microradian at the joints. The twin's own logs agree to the bit; a machine's
/// controller that computes the same trajectory in its own arithmetic agrees to far less
/// than either, and another experiment parts by millimetres.
pub const WORK_TOLERANCE_M: f64 = 1e-6;
pub const JOINT_TOLERANCE_RAD: f64 = 1e-6;

impl MachineLog {
    /// Refuses (exit 2) a log whose logged references part from `trajectory`, the one
    /// of `scenario_file` (already prepared: its tool offset set, as the loop runs it).
    /// A motion program's reference comes from the axes group playing it, not from the
    /// trajectory alone, and a log without references has nothing to compare: both pass.
    pub fn check_experiment(&self, trajectory: &TrajectorySpec, kin: &DeltaKinematics, scenario_file: &Path) -> Result<()> {
        if trajectory.program().is_some() {
            return Ok(());
        }
        let parted = |k: usize, column: &str, logged: String, wanted: String| Error::Log {
            file: self.source.clone(),
            at: format!("row {} (t = {} s): ", k + 1, self.t_s[k]),
            column: column.into(),
            reason: format!(
                "is {logged}, where the trajectory of {} has {wanted}: the log is not of the experiment that scenario describes \
                 (give the scenario the log was recorded under)",
                scenario_file.display()
            ),
        };
        if let Some(work) = &self.work_reference {
            for (k, (logged, t)) in work.iter().zip(&self.t_s).enumerate() {
                let wanted = trajectory.sample(*t).position;
                if let Some(axis) = (0..3).find(|&a| (logged.position[a] - wanted[a]).abs() > WORK_TOLERANCE_M) {
                    let mm = |v: f64| format!("{:.6} mm", v * 1e3);
                    return Err(parted(k, columns::WORK_REFERENCE[0][axis], mm(logged.position[axis]), mm(wanted[axis])));
                }
            }
            return Ok(());
        }
        if let Some(joint) = &self.reference {
            for (k, (logged, t)) in joint.theta.iter().zip(&self.t_s).enumerate() {
                let Ok(wanted) = kin.ik(&kin.work_to_base(trajectory.sample(*t).position)) else {
                    return Err(parted(k, &axes(columns::REFERENCE)[0], "a reachable reference".into(), "an unreachable point".into()));
                };
                if let Some(i) = (0..3).find(|&i| (logged[i] - wanted[i]).abs() > JOINT_TOLERANCE_RAD) {
                    let deg = |v: f64| format!("{:.6}°", v.to_degrees());
                    return Err(parted(k, &axes(columns::REFERENCE)[i], deg(logged[i]), deg(wanted[i])));
                }
            }
        }
        Ok(())
    }
}
