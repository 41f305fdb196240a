//! One jerk-limited move in the work frame: a time-optimal profile from the group's
//! state (position, velocity, acceleration) to a target at rest, under path limits.
//!
//! The profile is Ruckig's (Berscheid & Kröger, "Jerk-limited real-time trajectory
//! generation with arbitrary target states", RSS 2021) through `rsruckig`, a pure-Rust
//! port: time-optimal, from any state, tested against the reference implementation in
//! `tests/motion.rs` (the `ruckig` package from PyPI). The three axes are phase
//! synchronised, so a move that starts at rest runs on the straight line to its target
//! (MC_MoveLinear's path); each axis's limit is the path limit times the line's direction
//! cosine, so the path speed, acceleration and jerk reach the limits and never exceed them.
//! A move that starts in motion (an Aborting command) blends from that motion to the line.

use nalgebra::Vector3;
use rsruckig::prelude::*;

use super::move_limits::MoveLimits;
use crate::signals::ReferenceSample;

/// A planned move: the profile and the time it starts at.
#[derive(Debug, Clone)]
pub struct LinearMove {
    trajectory: Trajectory<3>,
    start_s: f64,
    target: Vector3<f64>,
}

/// Why a move cannot be planned (an input Ruckig refuses).
#[derive(Debug, Clone, PartialEq)]
pub struct PlanError(pub String);

/// Ruckig's calculator and a few trajectories, made once: planning a move in the loop
/// then allocates nothing (a move's trajectory comes from here and goes back when it ends).
pub struct Planner {
    otg: Ruckig<3, ThrowErrorHandler>,
    spares: Vec<Trajectory<3>>,
}

impl Default for Planner {
    fn default() -> Self {
        Planner { otg: Ruckig::new(None, 1e-3), spares: (0..4).map(|_| Trajectory::new(None)).collect() }
    }
}

impl Planner {
    fn calculate(&mut self, input: &InputParameter<3>) -> Result<Trajectory<3>, String> {
        let mut trajectory = self.spares.pop().unwrap_or_else(|| Trajectory::new(None));
        match self.otg.calculate(input, &mut trajectory) {
            Ok(RuckigResult::Working) | Ok(RuckigResult::Finished) => Ok(trajectory),
            other => {
                self.spares.push(trajectory);
                Err(match other {
                    Ok(r) => format!("{r:?}"),
                    Err(e) => e.to_string(),
                })
            }
        }
    }

    /// Takes back a move that ended, for the next.
    pub fn recycle(&mut self, done: LinearMove) {
        if self.spares.len() < self.spares.capacity() {
            self.spares.push(done.trajectory);
        }
    }
}

impl LinearMove {
    /// Plans from `from` (sampled at `start_s`) to `target` at rest.
    pub fn plan(from: &ReferenceSample, target: Vector3<f64>, limits: &MoveLimits, start_s: f64) -> Result<LinearMove, PlanError> {
        Self::plan_with(&mut Planner::default(), from, target, limits, start_s)
    }

    /// The same, with `planner`'s calculator and trajectories.
    pub fn plan_with(
        planner: &mut Planner,
        from: &ReferenceSample,
        target: Vector3<f64>,
        limits: &MoveLimits,
        start_s: f64,
    ) -> Result<LinearMove, PlanError> {
        let mut input = InputParameter::<3>::new(None);
        input.synchronization = Synchronization::Phase;
        let path = target - from.position;
        let length = path.norm();
        let direction = if length > 0.0 { path / length } else { Vector3::zeros() };
        // a move that starts in motion (an aborted one) may also use the limits of the
        // direction it is moving in, to bring that motion round; every axis keeps a
        // small share, so Ruckig can bring it to rest
        let speed = from.velocity.norm();
        let moving = if speed > 0.0 { from.velocity / speed } else { Vector3::zeros() };
        for i in 0..3 {
            input.current_position[i] = from.position[i];
            input.current_velocity[i] = from.velocity[i];
            input.current_acceleration[i] = from.acceleration[i];
            input.target_position[i] = target[i];
            let share = direction[i].abs().max(moving[i].abs()).max(1e-3);
            input.max_velocity[i] = limits.velocity_m_s * share;
            input.max_acceleration[i] = limits.acceleration_m_s2 * share;
            input.max_jerk[i] = limits.jerk_m_s3 * share;
        }
        match planner.calculate(&input) {
            Ok(trajectory) => Ok(LinearMove { trajectory, start_s, target }),
            Err(e) => Err(PlanError(format!("the jerk-limited profile failed: {e}"))),
        }
    }

    /// Brings `from`'s velocity to zero at the deceleration and jerk of `limits`, along
    /// the direction it is moving in (MC_GroupStop, and the emergency stop).
    pub fn stop(planner: &mut Planner, from: &ReferenceSample, limits: &MoveLimits, start_s: f64) -> Result<LinearMove, PlanError> {
        let speed = from.velocity.norm();
        if speed == 0.0 && from.acceleration.norm() == 0.0 {
            return Err(PlanError("already at rest".into()));
        }
        let direction = if speed > 0.0 { from.velocity / speed } else { from.acceleration.normalize() };
        let mut input = InputParameter::<3>::new(None);
        input.control_interface = ControlInterface::Velocity;
        input.synchronization = Synchronization::Phase;
        for i in 0..3 {
            let share = direction[i].abs().max(1e-3);
            input.current_position[i] = from.position[i];
            input.current_velocity[i] = from.velocity[i];
            input.current_acceleration[i] = from.acceleration[i];
            input.max_velocity[i] = 1e3;
            input.max_acceleration[i] = limits.acceleration_m_s2 * share;
            input.max_jerk[i] = limits.jerk_m_s3 * share;
        }
        match planner.calculate(&input) {
            Ok(trajectory) => {
                let mut stopped = LinearMove { trajectory, start_s, target: from.position };
                stopped.target = stopped.sample_profile(stopped.duration_s()).position;
                Ok(stopped)
            }
            Err(e) => Err(PlanError(format!("the stopping profile failed: {e}"))),
        }
    }

    pub fn start_s(&self) -> f64 {
        self.start_s
    }

    pub fn duration_s(&self) -> f64 {
        self.trajectory.get_duration()
    }

    pub fn end_s(&self) -> f64 {
        self.start_s + self.duration_s()
    }

    pub fn target(&self) -> Vector3<f64> {
        self.target
    }

    /// The reference at time `t` (clamped to the move: before it, its start; after, its target at rest).
    pub fn sample(&self, t: f64) -> ReferenceSample {
        if t >= self.end_s() {
            return ReferenceSample { position: self.target, velocity: Vector3::zeros(), acceleration: Vector3::zeros() };
        }
        self.sample_profile((t - self.start_s).max(0.0))
    }

    fn sample_profile(&self, local_s: f64) -> ReferenceSample {
        let (mut p, mut v, mut a) =
            (DataArrayOrVec::<f64, 3>::new(None, 0.0), DataArrayOrVec::new(None, 0.0), DataArrayOrVec::new(None, 0.0));
        self.trajectory.at_time(local_s, &mut Some(&mut p), &mut Some(&mut v), &mut Some(&mut a), &mut None, &mut None);
        ReferenceSample {
            position: Vector3::new(p[0], p[1], p[2]),
            velocity: Vector3::new(v[0], v[1], v[2]),
            acceleration: Vector3::new(a[0], a[1], a[2]),
        }
    }

    /// The fraction of the move done at `t`, 0 to 1.
    pub fn progress(&self, t: f64) -> f64 {
        let d = self.duration_s();
        if d > 0.0 {
            ((t - self.start_s) / d).clamp(0.0, 1.0)
        } else {
            1.0
        }
    }
}
