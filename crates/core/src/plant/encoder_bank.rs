//! The encoders fitted to the machine, by where they sit: on the motor shaft, before
//! the gear's play, and on the arm, after it. A drive with dual feedback reads both (a
//! direct measuring system in Siemens SINAMICS terms, dual feedback in Beckhoff's,
//! dual-loop in Kollmorgen's and Elmo's): the velocity loop on the motor encoder, the
//! position loop on the load's. `[sensors] encoders` fits them; `encoder_location` is
//! the one the position loop reads (`ControlInput::theta_rad`).
//!
//! Each set has its own quantization, noise stream and homing error (the plant's offset
//! in that encoder's counts) and the plant's measurement delay. The set the loop reads
//! draws its noise from the scenario's seed exactly as when it was the only one, so
//! fitting a second encoder changes no reading of the first.

use serde::Serialize;

use super::delay::MeasurementDelay;
use super::drivetrain::Drivetrain;
use super::settings::{EncoderLocation, SensorSettings};
use super::true_plant::TruePlant;
use crate::plant::Encoder;

/// Each fitted encoder's reading of the three joints (rad, θ convention); None where
/// none is fitted.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct EncoderReadings {
    pub motor: Option<[f64; 3]>,
    pub arm: Option<[f64; 3]>,
}

impl EncoderReadings {
    pub fn at(&self, location: EncoderLocation) -> Option<[f64; 3]> {
        match location {
            EncoderLocation::Motor => self.motor,
            EncoderLocation::Arm => self.arm,
        }
    }

    fn set(&mut self, location: EncoderLocation, reading: [f64; 3]) {
        match location {
            EncoderLocation::Motor => self.motor = Some(reading),
            EncoderLocation::Arm => self.arm = Some(reading),
        }
    }
}

/// The fitted encoder sets, the one the loop reads first.
pub struct EncoderBank {
    sets: Vec<(EncoderLocation, Vec<Encoder>, MeasurementDelay)>,
}

impl EncoderBank {
    pub fn new(truth: &TruePlant, sensors: &SensorSettings) -> Self {
        let sets = sensors
            .fitted()
            .into_iter()
            .enumerate()
            .map(|(k, location)| {
                // the read set keeps the scenario's seed; each further set takes the next three streams
                let seed = sensors.seed.wrapping_add(3 * k as u64);
                let encoders = truth.encoders(sensors.encoder, sensors.noise_counts, seed, location);
                (location, encoders, MeasurementDelay::new(truth.measurement_delay_samples))
            })
            .collect();
        EncoderBank { sets }
    }

    /// One sample of every fitted encoder (noise and delay advance here): the arms at
    /// `arm_theta`, the motor sides where `drivetrains` hold them.
    pub fn sample(&mut self, arm_theta: [f64; 3], drivetrains: &[Drivetrain; 3]) -> EncoderReadings {
        let mut readings = EncoderReadings::default();
        for (location, encoders, delay) in &mut self.sets {
            let sensed = [0, 1, 2].map(|i| match location {
                EncoderLocation::Motor => drivetrains[i].motor_reading(arm_theta[i]),
                EncoderLocation::Arm => arm_theta[i],
            });
            let now = [0, 1, 2].map(|i| encoders[i].measure(sensed[i]));
            readings.set(*location, delay.push(now));
        }
        readings
    }

    /// Where the loop's encoders sit.
    pub fn read(&self) -> EncoderLocation {
        self.sets[0].0
    }
}
