//! The axes group's states, as PLCopen Motion Control Part 4 (coordinated motion) draws
//! them, and which command each state accepts. CODESYS's and Beckhoff's MC_AxisStates
//! follow the same diagram.
//!
//! ```text
//!              Enable                 Home / Move
//! Disabled ─────────────► Standby ◄────────────────► Homing / Moving
//!    ▲   ◄──── Disable ────  ▲  ▲                        │
//!    │                       │  └──── done ◄── Stopping ◄┘ Stop
//!    │ Reset (drives off)    │ Reset (drives on)
//!    └──────────── ErrorStop ┘ ◄── fault, emergency stop (from any state)
//! ```

use serde::Serialize;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum GroupState {
    GroupDisabled,
    GroupStandby,
    GroupHoming,
    GroupMoving,
    GroupStopping,
    GroupErrorStop,
}

impl GroupState {
    pub const ALL: [GroupState; 6] = [
        GroupState::GroupDisabled,
        GroupState::GroupStandby,
        GroupState::GroupHoming,
        GroupState::GroupMoving,
        GroupState::GroupStopping,
        GroupState::GroupErrorStop,
    ];

    pub fn name(self) -> &'static str {
        match self {
            GroupState::GroupDisabled => "GroupDisabled",
            GroupState::GroupStandby => "GroupStandby",
            GroupState::GroupHoming => "GroupHoming",
            GroupState::GroupMoving => "GroupMoving",
            GroupState::GroupStopping => "GroupStopping",
            GroupState::GroupErrorStop => "GroupErrorStop",
        }
    }

    /// The number a PLC reads (the order of PLCopen's diagram).
    pub fn code(self) -> u8 {
        GroupState::ALL.iter().position(|s| *s == self).unwrap_or(0) as u8
    }

    /// Whether the drives are powered (the servo loops closed).
    pub fn drives_on(self) -> bool {
        !matches!(self, GroupState::GroupDisabled)
    }
}
