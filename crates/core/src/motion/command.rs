//! What a PLC asks of the group (the PLCopen Part 4 function blocks) and why a request
//! is refused.

use nalgebra::Vector3;
use serde::Serialize;

use super::move_limits::MoveLimits;
pub use crate::signals::BufferMode;

/// The group blocks: MC_GroupEnable, MC_GroupDisable, MC_GroupHome,
/// MC_MoveLinearAbsolute, MC_MoveLinearRelative, MC_GroupStop, MC_GroupReset, and the
/// emergency stop and the nozzle's jet valve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GroupCommand {
    Enable,
    Disable,
    Home,
    Reset,
    /// To a work-frame position (m).
    MoveAbsolute {
        position_m: Vector3<f64>,
        limits: MoveLimits,
        buffer: BufferMode,
    },
    /// By a work-frame distance (m) from the end of the moves before it.
    MoveRelative {
        distance_m: Vector3<f64>,
        limits: MoveLimits,
        buffer: BufferMode,
    },
    /// To standstill on the path, at the deceleration and jerk given (SI).
    Stop {
        deceleration_m_s2: f64,
        jerk_m_s3: f64,
    },
    EmergencyStop,
    /// The nozzle's jet valve: at once, or (Buffered) when the moves before it are done.
    SetJet {
        open: bool,
        buffer: BufferMode,
    },
}

impl GroupCommand {
    pub fn name(&self) -> &'static str {
        match self {
            GroupCommand::Enable => "MC_GroupEnable",
            GroupCommand::Disable => "MC_GroupDisable",
            GroupCommand::Home => "MC_GroupHome",
            GroupCommand::Reset => "MC_GroupReset",
            GroupCommand::MoveAbsolute { .. } => "MC_MoveLinearAbsolute",
            GroupCommand::MoveRelative { .. } => "MC_MoveLinearRelative",
            GroupCommand::Stop { .. } => "MC_GroupStop",
            GroupCommand::EmergencyStop => "EmergencyStop",
            GroupCommand::SetJet { .. } => "SetJet",
        }
    }
}

/// The kind of a refusal, as OPC UA's status codes name them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum RefusalKind {
    /// The group's state does not allow the command (BadInvalidState).
    InvalidState,
    /// A value outside what the machine can do: an unreachable target, a joint speed
    /// over the motors' (BadOutOfRange).
    OutOfRange,
    /// A value that is not a value: NaN, a limit ≤ 0 (BadInvalidArgument).
    InvalidArgument,
    /// The queue of buffered moves is full (BadTooManyOperations).
    QueueFull,
}

/// A refused command: its kind and the reason, said to the client.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Refusal {
    pub kind: RefusalKind,
    pub reason: String,
}

impl Refusal {
    pub fn new(kind: RefusalKind, reason: impl Into<String>) -> Refusal {
        Refusal { kind, reason: reason.into() }
    }
}

impl std::fmt::Display for Refusal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:?}: {}", self.kind, self.reason)
    }
}
