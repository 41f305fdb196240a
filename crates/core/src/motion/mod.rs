//! Motion: the axes group a PLC commands (PLCopen Motion Control Part 4's states and
//! blocks), the online jerk-limited generator behind its moves, and motion programs.
//! Pure: no plant, no clock, no network; `sim` runs it in the closed loop.

mod axes_group;
mod command;
mod group_state;
mod linear_move;
mod move_limits;
mod program;

pub use axes_group::{AxesGroup, ErrorId, GroupSettings, GroupStatus};
pub use command::{BufferMode, GroupCommand, Refusal, RefusalKind};
pub use group_state::GroupState;
pub use linear_move::{LinearMove, PlanError, Planner};
pub use move_limits::MoveLimits;
pub use program::{command_of, ProgramPlayer};
