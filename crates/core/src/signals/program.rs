//! A motion program: the group blocks a PLC sends, each at its time, as a trajectory
//! kind (`[trajectory] kind = "program"`). `motion::ProgramPlayer` executes it through
//! the same axes group that `serve` feeds from the wire.

use serde::{Deserialize, Serialize};

/// PLCopen's buffer modes: how a move meets the one in progress.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum BufferMode {
    /// The move starts at once, from the motion in progress (which it aborts).
    Aborting,
    /// The move starts when the moves before it are done.
    #[default]
    Buffered,
}

/// The blocks a program may send.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProgramBlock {
    Enable,
    Disable,
    Home,
    Reset,
    MoveAbsolute,
    MoveRelative,
    Stop,
    EmergencyStop,
    JetOn,
    JetOff,
}

/// One block of a program, at its time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProgramStep {
    /// When the PLC sends it (s); it takes effect at the first control sample at or after.
    pub at_s: f64,
    pub block: ProgramBlock,
    /// move_absolute: the target; move_relative: the distance (work frame, mm).
    #[serde(default)]
    pub position_mm: Option<[f64; 3]>,
    /// Path limits of a move; a stop's deceleration is its acceleration_mm_per_s2.
    #[serde(default)]
    pub velocity_mm_per_s: Option<f64>,
    #[serde(default)]
    pub acceleration_mm_per_s2: Option<f64>,
    #[serde(default)]
    pub jerk_mm_per_s3: Option<f64>,
    /// Moves and the jet: start now, or when the moves before are done (the default).
    #[serde(default)]
    pub buffer: BufferMode,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProgramSpec {
    pub steps: Vec<ProgramStep>,
}

impl ProgramStep {
    /// Checks the fields its block needs; Err((field, reason)).
    pub fn validate(&self) -> Result<(), (String, String)> {
        let positive = |v: Option<f64>, key: &str| match v {
            None => Err((key.to_string(), format!("{:?} needs {key}", self.block))),
            Some(x) if !(x > 0.0) || !x.is_finite() => Err((key.to_string(), format!("must be finite and > 0, got {x}"))),
            Some(_) => Ok(()),
        };
        match self.block {
            ProgramBlock::MoveAbsolute | ProgramBlock::MoveRelative => {
                match self.position_mm {
                    None => return Err(("position_mm".into(), format!("{:?} needs position_mm", self.block))),
                    Some(p) if !p.iter().all(|v| v.is_finite()) => return Err(("position_mm".into(), "must be finite".into())),
                    Some(_) => {}
                }
                positive(self.velocity_mm_per_s, "velocity_mm_per_s")?;
                positive(self.acceleration_mm_per_s2, "acceleration_mm_per_s2")?;
                positive(self.jerk_mm_per_s3, "jerk_mm_per_s3")
            }
            ProgramBlock::Stop => {
                positive(self.acceleration_mm_per_s2, "acceleration_mm_per_s2")?;
                positive(self.jerk_mm_per_s3, "jerk_mm_per_s3")
            }
            _ => Ok(()),
        }
    }
}

impl ProgramSpec {
    /// Checks every step (key `steps[k].field`); the times must not go back.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let mut last = 0.0;
        for (k, step) in self.steps.iter().enumerate() {
            let key = |f: &str| format!("steps[{k}].{f}");
            if !(step.at_s >= last) || !step.at_s.is_finite() {
                return Err((key("at_s"), format!("must be finite, >= 0 and not before the step before ({last} s)")));
            }
            last = step.at_s;
            step.validate().map_err(|(f, r)| (key(&f), r))?;
        }
        Ok(())
    }
}
