//! The axes group: PLCopen Part 4's state machine over the jerk-limited moves. It takes
//! the group blocks' commands at control samples, checks each against its state, the
//! workspace and the motors' limits, and gives the work-frame reference at any time. It
//! knows nothing of the plant or the wire: `run` feeds it a scenario's motion program,
//! `serve` the commands that arrive from a PLC, at the same control samples.

use std::collections::VecDeque;

use nalgebra::Vector3;
use serde::Serialize;

use super::command::{BufferMode, GroupCommand, Refusal, RefusalKind};
use super::group_state::GroupState;
use super::linear_move::{LinearMove, Planner};
use super::move_limits::MoveLimits;
use crate::kinematics::check_point;
use crate::model::DeltaModel;
use crate::signals::ReferenceSample;

/// Why the group went to GroupErrorStop (the ErrorID a PLC reads).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum ErrorId {
    EmergencyStop = 1,
    HeartbeatLost = 2,
    ProcessDataTimeout = 3,
    PlantFault = 4,
    LampContact = 5,
}

/// The group's fixed settings: where home is, how it homes and how it stops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroupSettings {
    /// MC_GroupHome's path limits.
    pub homing: MoveLimits,
    /// The emergency stop's (and a trip's) deceleration and jerk: the motors' limits, Category 1.
    pub stop: MoveLimits,
    /// How many buffered moves may wait (PLCopen leaves it to the maker).
    pub queue_capacity: usize,
}

impl Default for GroupSettings {
    fn default() -> Self {
        GroupSettings {
            homing: MoveLimits { velocity_m_s: 0.05, acceleration_m_s2: 0.5, jerk_m_s3: 10.0 },
            stop: MoveLimits { velocity_m_s: 1.0, acceleration_m_s2: 5.0, jerk_m_s3: 500.0 },
            queue_capacity: 64,
        }
    }
}

/// What the group is doing, as a PLC reads it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GroupStatus {
    pub state: GroupState,
    /// The block whose motion is in progress, and its id (0 when none).
    pub active_command: &'static str,
    pub active_id: u32,
    /// The fraction of the active motion done, 0 to 1.
    pub progress: f64,
    pub queued: usize,
    pub jet_open: bool,
    pub drives_on: bool,
    pub error_id: u16,
}

#[derive(Debug, Clone)]
struct Motion {
    plan: LinearMove,
    block: &'static str,
    id: u32,
}

/// A buffered block: a move, or the jet valve switched when the moves before it are done.
#[derive(Debug, Clone, Copy)]
struct Queued {
    /// Some: a SetJet, not a move.
    jet: Option<bool>,
    target: Vector3<f64>,
    limits: MoveLimits,
    block: &'static str,
    id: u32,
}

pub struct AxesGroup<'m> {
    model: &'m DeltaModel,
    settings: GroupSettings,
    state: GroupState,
    motion: Option<Motion>,
    /// The reference when no motion is in progress (at rest).
    rest: ReferenceSample,
    queue: VecDeque<Queued>,
    jet_open: bool,
    /// The drives go off once the stop in progress reaches standstill (a Category 1 stop).
    drives_off_at_standstill: bool,
    drives_on: bool,
    error: Option<(ErrorId, String)>,
    next_id: u32,
    planner: Planner,
}

impl<'m> AxesGroup<'m> {
    /// A group at rest at home, drives off.
    pub fn new(model: &'m DeltaModel, settings: GroupSettings) -> Self {
        AxesGroup {
            model,
            settings,
            state: GroupState::GroupDisabled,
            motion: None,
            rest: ReferenceSample { position: Vector3::zeros(), velocity: Vector3::zeros(), acceleration: Vector3::zeros() },
            queue: VecDeque::with_capacity(settings.queue_capacity),
            jet_open: false,
            drives_off_at_standstill: false,
            drives_on: false,
            error: None,
            next_id: 1,
            planner: Planner::default(),
        }
    }

    pub fn state(&self) -> GroupState {
        self.state
    }

    pub fn drives_on(&self) -> bool {
        self.drives_on
    }

    pub fn jet_open(&self) -> bool {
        self.jet_open
    }

    /// The work-frame reference at `t` (m, m/s, m/s²).
    pub fn sample(&self, t: f64) -> ReferenceSample {
        self.motion.as_ref().map_or(self.rest, |m| m.plan.sample(t))
    }

    pub fn status(&self, t: f64) -> GroupStatus {
        let (active_command, active_id, progress) = self.motion.as_ref().map_or(("", 0, 0.0), |m| (m.block, m.id, m.plan.progress(t)));
        GroupStatus {
            state: self.state,
            active_command,
            active_id,
            progress,
            queued: self.queue.len(),
            jet_open: self.jet_open,
            drives_on: self.drives_on,
            error_id: self.error.as_ref().map_or(0, |e| e.0 as u16),
        }
    }

    /// Why the group is in GroupErrorStop ("" when it is not).
    pub fn error_text(&self) -> &str {
        self.error.as_ref().map_or("", |e| e.1.as_str())
    }

    /// Advances the state machine to the control sample at `t`: a motion that has ended
    /// starts the next buffered one (at the instant the last ended) or brings the group to rest.
    pub fn tick(&mut self, t: f64) {
        while let Some(m) = self.motion.as_ref().filter(|m| t >= m.plan.end_s()) {
            let end = m.plan.end_s();
            self.rest = m.plan.sample(end);
            if let Some(done) = self.motion.take() {
                self.planner.recycle(done.plan);
            }
            while let Some(next) = self.queue.pop_front() {
                if let Some(open) = next.jet {
                    self.jet_open = open;
                    continue;
                }
                match LinearMove::plan_with(&mut self.planner, &self.rest, next.target, &next.limits, end) {
                    Ok(plan) => self.motion = Some(Motion { plan, block: next.block, id: next.id }),
                    Err(e) => self.trip(ErrorId::PlantFault, format!("{} #{}: {}", next.block, next.id, e.0), t),
                }
                break;
            }
        }
        if self.motion.is_none() {
            self.state = match self.state {
                GroupState::GroupMoving | GroupState::GroupHoming | GroupState::GroupStopping => GroupState::GroupStandby,
                s => s,
            };
            if self.drives_off_at_standstill {
                self.drives_off_at_standstill = false;
                self.drives_on = false;
            }
        }
    }

    /// Goes to GroupErrorStop: stops on the path at the stop limits, closes the jet, and
    /// turns the drives off at standstill (IEC 60204-1 stop Category 1).
    pub fn trip(&mut self, id: ErrorId, text: String, t: f64) {
        if self.state == GroupState::GroupErrorStop && self.error.is_some() {
            return; // the first cause is the one reported
        }
        self.jet_open = false;
        self.queue.clear();
        if self.drives_on {
            self.stop_at(self.settings.stop, "EmergencyStop", t);
            self.drives_off_at_standstill = true;
        }
        self.state = GroupState::GroupErrorStop;
        self.error = Some((id, text));
    }

    /// Takes a command at `t`; returns its id (for moves, the id its progress reports) or why not.
    pub fn command(&mut self, command: &GroupCommand, t: f64) -> Result<u32, Refusal> {
        use GroupState::*;
        let refuse = |reason: String| Err(Refusal::new(RefusalKind::InvalidState, reason));
        let in_state = format!("{} is not allowed in {}", command.name(), self.state.name());
        let id = self.next_id;
        match *command {
            GroupCommand::Enable => match self.state {
                GroupDisabled => {
                    self.state = GroupStandby;
                    self.drives_on = true;
                    self.rest = self.sample(t);
                }
                GroupStandby => {}
                _ => return refuse(in_state),
            },
            GroupCommand::Disable => match self.state {
                GroupStandby | GroupDisabled => {
                    self.state = GroupDisabled;
                    self.drives_on = false;
                    self.jet_open = false;
                }
                _ => return refuse(format!("{in_state}: stop the group first")),
            },
            GroupCommand::Reset => match self.state {
                GroupErrorStop if self.motion.is_some() => {
                    return refuse("MC_GroupReset waits for standstill: the stop is still in progress".into())
                }
                GroupErrorStop => {
                    self.error = None;
                    self.state = if self.drives_on { GroupStandby } else { GroupDisabled };
                }
                _ => {}
            },
            GroupCommand::Home => match self.state {
                GroupStandby => {
                    let home = Vector3::zeros();
                    self.check_target(&self.sample(t).position, &home, &self.settings.homing)?;
                    self.start(home, self.settings.homing, "MC_GroupHome", t)?;
                    self.state = GroupHoming;
                }
                _ => return refuse(in_state),
            },
            GroupCommand::MoveAbsolute { position_m, limits, buffer } => {
                self.accept_move(None, position_m, limits, buffer, command.name(), t, &in_state)?
            }
            GroupCommand::MoveRelative { distance_m, limits, buffer } => {
                self.accept_move(Some(distance_m), distance_m, limits, buffer, command.name(), t, &in_state)?
            }
            GroupCommand::Stop { deceleration_m_s2, jerk_m_s3 } => {
                if !matches!(self.state, GroupStandby | GroupMoving | GroupHoming) {
                    return refuse(in_state);
                }
                let limits = MoveLimits::from_mm(1.0, deceleration_m_s2 * 1e3, jerk_m_s3 * 1e3).map_err(|(k, r)| {
                    Refusal::new(RefusalKind::InvalidArgument, format!("{}: {r}", k.replace("acceleration", "deceleration")))
                })?;
                self.queue.clear();
                self.stop_at(limits, "MC_GroupStop", t);
                self.state = GroupStopping;
            }
            GroupCommand::EmergencyStop => self.trip(ErrorId::EmergencyStop, "emergency stop".into(), t),
            GroupCommand::SetJet { open, buffer } => {
                if open && !matches!(self.state, GroupStandby | GroupMoving | GroupHoming) {
                    return refuse(format!("the jet may open only with the group enabled and not stopping, not in {}", self.state.name()));
                }
                if buffer == BufferMode::Buffered && self.motion.is_some() {
                    if self.queue.len() >= self.settings.queue_capacity {
                        return Err(Refusal::new(
                            RefusalKind::QueueFull,
                            format!("{} buffered blocks are waiting already", self.queue.len()),
                        ));
                    }
                    self.queue.push_back(Queued {
                        jet: Some(open),
                        target: Vector3::zeros(),
                        limits: self.settings.homing,
                        block: "SetJet",
                        id,
                    });
                } else {
                    self.jet_open = open;
                }
            }
        }
        self.next_id += 1;
        Ok(id)
    }

    #[allow(clippy::too_many_arguments)]
    fn accept_move(
        &mut self,
        relative: Option<Vector3<f64>>,
        value: Vector3<f64>,
        limits: MoveLimits,
        buffer: BufferMode,
        block: &'static str,
        t: f64,
        in_state: &str,
    ) -> Result<(), Refusal> {
        if !matches!(self.state, GroupState::GroupStandby | GroupState::GroupMoving) {
            return Err(Refusal::new(RefusalKind::InvalidState, in_state.to_string()));
        }
        if !value.iter().all(|v| v.is_finite()) {
            return Err(Refusal::new(RefusalKind::InvalidArgument, "the position must be three finite numbers"));
        }
        MoveLimits::from_mm(limits.velocity_m_s * 1e3, limits.acceleration_m_s2 * 1e3, limits.jerk_m_s3 * 1e3)
            .map_err(|(k, r)| Refusal::new(RefusalKind::InvalidArgument, format!("{k}: {r}")))?;
        let queues = buffer == BufferMode::Buffered && self.motion.is_some();
        // where the move starts: after the buffered ones, or here and now
        let start = if queues {
            let last_move = self.queue.iter().rev().find(|q| q.jet.is_none()).map(|q| q.target);
            last_move.unwrap_or_else(|| self.motion.as_ref().map(|m| m.plan.target()).unwrap_or_default())
        } else {
            self.sample(t).position
        };
        let target = relative.map_or(value, |d| start + d);
        self.check_target(&start, &target, &limits)?;
        if queues {
            if self.queue.len() >= self.settings.queue_capacity {
                return Err(Refusal::new(RefusalKind::QueueFull, format!("{} buffered moves are waiting already", self.queue.len())));
            }
            self.queue.push_back(Queued { jet: None, target, limits, block, id: self.next_id });
        } else {
            self.queue.clear();
            self.start(target, limits, block, t)?;
        }
        self.state = GroupState::GroupMoving;
        Ok(())
    }

    fn start(&mut self, target: Vector3<f64>, limits: MoveLimits, block: &'static str, t: f64) -> Result<(), Refusal> {
        let from = self.sample(t);
        let plan =
            LinearMove::plan_with(&mut self.planner, &from, target, &limits, t).map_err(|e| Refusal::new(RefusalKind::OutOfRange, e.0))?;
        if let Some(old) = self.motion.replace(Motion { plan, block, id: self.next_id }) {
            self.planner.recycle(old.plan);
        }
        Ok(())
    }

    /// Brings the motion in progress to standstill at `limits` (velocity to zero); at rest, holds.
    fn stop_at(&mut self, limits: MoveLimits, block: &'static str, t: f64) {
        let from = self.sample(t);
        let stop = LinearMove::stop(&mut self.planner, &from, &limits, t).ok().map(|plan| Motion { plan, block, id: self.next_id });
        if let Some(old) = std::mem::replace(&mut self.motion, stop) {
            self.planner.recycle(old.plan);
        }
        if self.motion.is_none() {
            self.rest = ReferenceSample { velocity: Vector3::zeros(), acceleration: Vector3::zeros(), ..from };
        }
    }

    /// Checks a straight move from `start` to `target` (work frame, m): every point of
    /// the line inside the workspace, and the joint speeds the path speed asks within the
    /// motors' no-load speed.
    fn check_target(&self, start: &Vector3<f64>, target: &Vector3<f64>, limits: &MoveLimits) -> Result<(), Refusal> {
        let kin = &self.model.kinematics;
        let path = target - start;
        let length = path.norm();
        let direction = if length > 0.0 { path / length } else { Vector3::zeros() };
        // a point every millimetre, and at least the two ends
        let n = ((length / 1e-3).ceil() as usize).clamp(1, 2000);
        for k in 0..=n {
            let w = start + path * (k as f64 / n as f64);
            let p = kin.work_to_base(w);
            let here = || format!("({:.3}, {:.3}, {:.3}) mm", w.x * 1e3, w.y * 1e3, w.z * 1e3);
            let theta = check_point(kin, &self.model.geometry, &p, f64::INFINITY)
                .map_err(|e| Refusal::new(RefusalKind::OutOfRange, format!("the path leaves the workspace at {}: {e}", here())))?
                .theta_rad;
            if let Some(inv) = kin.inverse_jacobian(&theta, &p) {
                let rates = inv * direction * limits.velocity_m_s;
                for (i, act) in self.model.mechanism.actuators.iter().enumerate() {
                    let max = act.no_load_joint_speed_rad_s();
                    if rates[i].abs() > max {
                        return Err(Refusal::new(
                            RefusalKind::OutOfRange,
                            format!(
                                "at {:.0} mm/s the path needs arm {} at {:.1} deg/s at {}, over its motor's no-load {:.1} deg/s",
                                limits.velocity_m_s * 1e3,
                                i + 1,
                                rates[i].abs().to_degrees(),
                                here(),
                                max.to_degrees()
                            ),
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}

impl crate::signals::ReferenceSource for AxesGroup<'_> {
    fn sample(&self, t: f64) -> ReferenceSample {
        AxesGroup::sample(self, t)
    }
}
