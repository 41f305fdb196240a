//! Plays a motion program (`signals::ProgramSpec`) into an axes group, sample by sample:
//! `run`'s side of what `serve` does with commands from the wire.

use nalgebra::Vector3;

use super::axes_group::{AxesGroup, GroupSettings};
use super::command::{GroupCommand, Refusal};
use super::move_limits::MoveLimits;
use crate::model::DeltaModel;
use crate::signals::{ProgramBlock, ProgramSpec, ProgramStep};

/// The group command of a step that passed `ProgramStep::validate`.
pub fn command_of(step: &ProgramStep) -> GroupCommand {
    let limits = || MoveLimits {
        velocity_m_s: step.velocity_mm_per_s.unwrap_or(f64::NAN) * 1e-3,
        acceleration_m_s2: step.acceleration_mm_per_s2.unwrap_or(f64::NAN) * 1e-3,
        jerk_m_s3: step.jerk_mm_per_s3.unwrap_or(f64::NAN) * 1e-3,
    };
    let position = || Vector3::from(step.position_mm.unwrap_or([f64::NAN; 3])) * 1e-3;
    match step.block {
        ProgramBlock::Enable => GroupCommand::Enable,
        ProgramBlock::Disable => GroupCommand::Disable,
        ProgramBlock::Home => GroupCommand::Home,
        ProgramBlock::Reset => GroupCommand::Reset,
        ProgramBlock::EmergencyStop => GroupCommand::EmergencyStop,
        ProgramBlock::JetOn => GroupCommand::SetJet { open: true, buffer: step.buffer },
        ProgramBlock::JetOff => GroupCommand::SetJet { open: false, buffer: step.buffer },
        ProgramBlock::MoveAbsolute => GroupCommand::MoveAbsolute { position_m: position(), limits: limits(), buffer: step.buffer },
        ProgramBlock::MoveRelative => GroupCommand::MoveRelative { distance_m: position(), limits: limits(), buffer: step.buffer },
        ProgramBlock::Stop => GroupCommand::Stop { deceleration_m_s2: limits().acceleration_m_s2, jerk_m_s3: limits().jerk_m_s3 },
    }
}

pub struct ProgramPlayer<'m> {
    group: AxesGroup<'m>,
    steps: Vec<(f64, GroupCommand)>,
    next: usize,
}

impl<'m> ProgramPlayer<'m> {
    pub fn new(model: &'m DeltaModel, program: &ProgramSpec, settings: GroupSettings) -> Self {
        let steps = program.steps.iter().map(|s| (s.at_s, command_of(s))).collect();
        ProgramPlayer { group: AxesGroup::new(model, settings), steps, next: 0 }
    }

    /// Ticks the group to the control sample at `t`, then sends the steps due by it (a
    /// step is due at the first sample at or after its time, with half a sample's grace
    /// for rounding). A refused step is the program's error: Err names it and why.
    pub fn advance(&mut self, t: f64, dt: f64) -> Result<(), (usize, Refusal)> {
        self.group.tick(t);
        while let Some(&(_, command)) = self.steps.get(self.next).filter(|(at, _)| *at <= t + 0.5 * dt) {
            self.group.command(&command, t).map_err(|r| (self.next, r))?;
            self.next += 1;
        }
        Ok(())
    }

    pub fn group(&self) -> &AxesGroup<'m> {
        &self.group
    }
}
