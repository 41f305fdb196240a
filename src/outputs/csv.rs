//! Time-series CSV of a run at a chosen rate. Each controller's rows stream to an
//! anonymous temporary file while it runs (memory stays flat however long the run);
//! at the end the header and the parts, in `compare` order, are written atomically.
//!
//! The columns are fixed up to the commands; each controller's own signals (beyond
//! kp1..kd3, which are empty for a controller without them) follow as named columns,
//! the union over the file's controllers, empty where a controller has no such signal.

use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Seek, Write};
use std::path::Path;

use super::atomic::write_atomically;
use delta_twin_core::control::GAIN_SIGNALS;
use delta_twin_core::plant::DeltaPlant;
use delta_twin_core::sim::{Frame, Observer};
use delta_twin_core::DeltaModel;
use delta_twin_core::{Error, Result};

const HEADER: &str = "controller,t_s,ref_x_mm,ref_y_mm,ref_z_mm,fk_x_mm,fk_y_mm,fk_z_mm,phys_x_mm,phys_y_mm,phys_z_mm,\
theta_ref1_deg,theta_ref2_deg,theta_ref3_deg,theta1_deg,theta2_deg,theta3_deg,\
voltage1_v,voltage2_v,voltage3_v,current1_a,current2_a,current3_a,torque1_nm,torque2_nm,torque3_nm,\
disturbance1_nm,disturbance2_nm,disturbance3_nm,kp1,ki1,kd1,kp2,ki2,kd2,kp3,ki3,kd3,max_closure_mm,\
arm_theta1_deg,arm_theta2_deg,arm_theta3_deg,motor_theta1_deg,motor_theta2_deg,motor_theta3_deg,\
gear_torque1_nm,gear_torque2_nm,gear_torque3_nm,disturbance_fx_n,disturbance_fy_n,disturbance_fz_n,\
voltage_cmd1_v,voltage_cmd2_v,voltage_cmd3_v,mean_torque1_nm,mean_torque2_nm,mean_torque3_nm";

/// One row of the CSV.
fn write_row(out: &mut impl Write, name: &str, f: &Frame) -> std::io::Result<()> {
    write!(out, "{name},{:.6}", f.t)?;
    for v in f.reference.iter().chain(&f.fk_position).chain(&f.physics_position) {
        write!(out, ",{:.6}", v * 1e3)?;
    }
    for v in f.theta_ref.iter().chain(&f.theta) {
        write!(out, ",{:.6}", v.to_degrees())?;
    }
    for v in f.voltage.iter().chain(&f.current).chain(&f.joint_torque).chain(&f.disturbance_torque) {
        write!(out, ",{v:.6}")?;
    }
    for g in GAIN_SIGNALS {
        match f.signals.get(g) {
            Some(v) => write!(out, ",{v:.6}")?,
            None => write!(out, ",")?,
        }
    }
    match f.max_closure_m {
        Some(c) => write!(out, ",{:.6}", c * 1e3)?,
        None => write!(out, ",")?,
    }
    for v in f.arm_theta.iter().chain(&f.motor_theta) {
        write!(out, ",{:.6}", v.to_degrees())?;
    }
    for v in f.gear_torque.iter().chain(&f.disturbance_force) {
        write!(out, ",{v:.6}")?;
    }
    // the commands in full (shortest round-trip form), so a replay is exact
    let [v1, v2, v3] = f.voltage_command;
    write!(out, ",{v1},{v2},{v3}")?;
    for v in f.mean_joint_torque {
        write!(out, ",{v:.6}")?;
    }
    for (_, v) in f.signals.beyond_gains() {
        write!(out, ",{v:.6}")?;
    }
    writeln!(out)
}

/// One controller's rows, every `every`-th control sample, streamed as the run goes.
pub struct CsvRows {
    name: String,
    /// This controller's signals after the commands, in its own order.
    extras: Vec<&'static str>,
    every: usize,
    count: usize,
    out: BufWriter<File>,
    error: Option<std::io::Error>,
}

impl CsvRows {
    pub fn new(name: &str, every: usize) -> Result<Self> {
        let file = tempfile::tempfile().map_err(|e| Error::Runtime(format!("CSV buffer: {e}")))?;
        Ok(CsvRows { name: name.to_string(), extras: Vec::new(), every: every.max(1), count: 0, out: BufWriter::new(file), error: None })
    }

    pub fn push(&mut self, f: &Frame) {
        if self.count == 0 {
            self.extras = f.signals.beyond_gains().map(|(n, _)| n).collect();
        }
        if self.count.is_multiple_of(self.every) && self.error.is_none() {
            self.error = write_row(&mut self.out, &self.name, f).err();
        }
        self.count += 1;
    }
}

impl Observer for CsvRows {
    fn observe(&mut self, _: &DeltaModel, _: &dyn DeltaPlant, frame: &Frame) {
        self.push(frame);
    }
}

/// Writes the header and every part in order to `dest`, atomically.
pub fn assemble(dest: &Path, parts: Vec<CsvRows>) -> Result<()> {
    let fail = |e: std::io::Error| Error::Write { file: dest.into(), reason: e.to_string() };
    write_atomically(dest, |tmp| {
        let mut out = BufWriter::new(File::create(tmp).map_err(fail)?);
        let mut union: Vec<&str> = Vec::new();
        for n in parts.iter().flat_map(|p| &p.extras) {
            if !union.contains(n) {
                union.push(n);
            }
        }
        write!(out, "{HEADER}").map_err(fail)?;
        union.iter().try_for_each(|n| write!(out, ",{n}")).map_err(fail)?;
        writeln!(out).map_err(fail)?;
        for part in parts {
            if let Some(e) = part.error {
                return Err(fail(e));
            }
            let mut file = part.out.into_inner().map_err(|e| fail(e.into_error()))?;
            file.rewind().map_err(fail)?;
            if part.extras == union {
                std::io::copy(&mut file, &mut out).map_err(fail)?;
                continue;
            }
            // this part's signals moved into the union's columns
            let slot: Vec<Option<usize>> = union.iter().map(|n| part.extras.iter().position(|e| e == n)).collect();
            for line in BufReader::new(file).lines() {
                let line = line.map_err(fail)?;
                let fields: Vec<&str> = line.split(',').collect();
                let (fixed, own) = fields.split_at(fields.len() - part.extras.len());
                write!(out, "{}", fixed.join(",")).map_err(fail)?;
                for s in &slot {
                    write!(out, ",{}", s.map_or("", |k| own[k])).map_err(fail)?;
                }
                writeln!(out).map_err(fail)?;
            }
        }
        out.flush().map_err(fail)
    })
}
