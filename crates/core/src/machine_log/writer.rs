//! Writing a log: the header and one row per sample, every float in its shortest form
//! that reads back to the same bits, so a replay of the twin's own log is exact.

use std::fmt::Write;

use super::columns::{self, axes};
use crate::model::DeltaModel;
use crate::plant::{EncoderLocation, EncoderReadings};
use crate::signals::{JointTargets, ReferenceSample};

/// What a drive logs at one sample.
#[derive(Debug, Clone, Copy)]
pub struct LogRow {
    pub t_s: f64,
    pub encoders: EncoderReadings,
    pub current_a: [f64; 3],
    /// The voltage commanded at this sample, held to the next.
    pub voltage_v: [f64; 3],
    pub reference: JointTargets,
    pub work_reference: ReferenceSample,
    pub jet: bool,
}

/// Formats rows for the encoders a machine carries.
#[derive(Debug, Clone)]
pub struct LogWriter {
    encoders: Vec<EncoderLocation>,
    motor_per_count: [f64; 3],
    arm_per_count: [f64; 3],
    /// The arm encoders' counts per turn (a single-turn absolute count wraps there).
    arm_full_turn: [f64; 3],
}

impl LogWriter {
    pub fn new(model: &DeltaModel, encoders: &[EncoderLocation]) -> Self {
        let a = &model.mechanism.actuators;
        LogWriter {
            encoders: encoders.to_vec(),
            motor_per_count: EncoderLocation::Motor.rad_per_count(a),
            arm_per_count: EncoderLocation::Arm.rad_per_count(a),
            arm_full_turn: [0, 1, 2].map(|i| a[i].arm_encoder.as_ref().map_or(0.0, |e| e.counts_per_rev as f64)),
        }
    }

    /// The `#` header and the column names, each line ending in a newline.
    pub fn header(&self, model_path: &str, sample_rate_hz: f64) -> String {
        let names: Vec<&str> = self.encoders.iter().map(|l| if *l == EncoderLocation::Motor { "\"motor\"" } else { "\"arm\"" }).collect();
        let mut out = String::new();
        let _ = writeln!(out, "# format = \"{}\"  # docs/twin-your-machine.md", super::header::FORMAT);
        let _ = writeln!(out, "# model = {}", toml::Value::String(model_path.to_string()));
        let _ = writeln!(out, "# sample_rate_hz = {sample_rate_hz:?}");
        let _ = writeln!(out, "# encoders = [{}]", names.join(", "));
        let mut cols = vec![columns::TIME.to_string()];
        for l in &self.encoders {
            cols.extend(axes(if *l == EncoderLocation::Motor { columns::MOTOR_COUNTS } else { columns::ARM_COUNTS }));
        }
        for stem in [columns::CURRENT, columns::VOLTAGE, columns::REFERENCE, columns::REFERENCE_RATE, columns::REFERENCE_ACCELERATION] {
            cols.extend(axes(stem));
        }
        cols.extend(columns::WORK_REFERENCE.iter().flatten().map(|s| s.to_string()));
        cols.push(columns::JET.to_string());
        let _ = writeln!(out, "{}", cols.join(","));
        out
    }

    /// One row, appended to `out`.
    pub fn row(&self, r: &LogRow, out: &mut String) {
        let _ = write!(out, "{}", r.t_s);
        for l in &self.encoders {
            let reading = r.encoders.at(*l).unwrap_or([f64::NAN; 3]);
            for (i, angle) in reading.iter().enumerate() {
                let counts = match l {
                    EncoderLocation::Motor => whole(angle / self.motor_per_count[i]),
                    EncoderLocation::Arm => {
                        let c = whole(angle / self.arm_per_count[i]);
                        if c < 0.0 {
                            c + self.arm_full_turn[i]
                        } else {
                            c
                        }
                    }
                };
                let _ = write!(out, ",{counts}");
            }
        }
        let reference = [r.reference.theta, r.reference.rate, r.reference.acceleration];
        for v in [r.current_a, r.voltage_v].iter().chain(&reference).flatten() {
            let _ = write!(out, ",{v}");
        }
        let w = &r.work_reference;
        for v in w.position.iter().chain(w.velocity.iter()).chain(w.acceleration.iter()) {
            let _ = write!(out, ",{v}");
        }
        let _ = writeln!(out, ",{}", u8::from(r.jet));
    }
}

/// A count that is whole but for the division's rounding, made whole (a quantized,
/// noise-free reading reads back to the same bits); a noisy one stays fractional.
fn whole(c: f64) -> f64 {
    let r = c.round();
    if (c - r).abs() < 1e-6 {
        r
    } else {
        c
    }
}
