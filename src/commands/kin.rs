//! `delta-twin kin ik|fk|paper`: the analytic kinematics at the command line.

use clap::{Subcommand, ValueEnum};
use nalgebra::Vector3;
use serde::Serialize;

use crate::cli::{print_json, CommonArgs};
use delta_twin_core::kinematics::{paper_equations, Branch};
use delta_twin_core::{Error, Result};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Frame {
    /// Origin at the centre of the static platform, z up.
    Base,
    /// Parallel to the base frame, origin at the platform's home pose.
    Work,
}

#[derive(Debug, Subcommand)]
pub enum KinOp {
    /// Inverse kinematics: platform position (mm) → arm angles theta (deg, below the base plane).
    #[command(allow_negative_numbers = true)]
    Ik {
        #[command(flatten)]
        point: PointArgs,
        #[command(flatten)]
        calibration: CalibrationArg,
    },
    /// Forward kinematics: arm angles theta (deg) → platform position (mm).
    #[command(allow_negative_numbers = true)]
    Fk {
        theta1_deg: f64,
        theta2_deg: f64,
        theta3_deg: f64,
        /// Frame of the printed position.
        #[arg(long, value_enum, default_value = "base")]
        frame: Frame,
        #[command(flatten)]
        common: CommonArgs,
        #[command(flatten)]
        calibration: CalibrationArg,
    },
    /// The paper's printed IK, eq. (2)–(3), beside the corrected form, at a point (mm).
    #[command(allow_negative_numbers = true)]
    Paper {
        #[command(flatten)]
        point: PointArgs,
    },
}

/// A platform position (mm) in a chosen frame, and the model options.
#[derive(Debug, clap::Args)]
pub struct PointArgs {
    x_mm: f64,
    y_mm: f64,
    z_mm: f64,
    /// Frame of the input point.
    #[arg(long, value_enum, default_value = "base")]
    frame: Frame,
    #[command(flatten)]
    common: CommonArgs,
}

/// A calibrated model instead of the URDF's drawn one.
#[derive(Debug, clap::Args)]
pub struct CalibrationArg {
    /// A calibration.toml from `calibrate`: the calibrated machine's kinematics; angles
    /// are then what its encoders read (the identified homing offsets included).
    #[arg(long, value_name = "FILE")]
    calibration: Option<std::path::PathBuf>,
}

impl CalibrationArg {
    fn apply(&self, model: delta_twin_core::DeltaModel) -> Result<delta_twin_core::DeltaModel> {
        let Some(path) = &self.calibration else { return Ok(model) };
        let c = delta_twin_core::config::ModelCalibration::load(path)?;
        c.apply(&model, c.encoder_location).map_err(|(key, reason)| Error::Scenario {
            file: path.clone(),
            location: String::new(),
            key,
            reason,
        })
    }
}

impl PointArgs {
    /// The loaded model and the point in the base frame (m).
    fn resolve(&self, calibration: Option<&CalibrationArg>) -> Result<(delta_twin_core::DeltaModel, Vector3<f64>)> {
        finite(&[self.x_mm, self.y_mm, self.z_mm], "X Y Z")?;
        let model = self.common.load_model()?;
        let model = match calibration {
            Some(c) => c.apply(model)?,
            None => model,
        };
        let p_in = Vector3::new(self.x_mm, self.y_mm, self.z_mm) * 1e-3;
        let p = if self.frame == Frame::Work { model.kinematics.work_to_base(p_in) } else { p_in };
        Ok((model, p))
    }
}

#[derive(Serialize)]
struct IkOut {
    theta_deg: [f64; 3],
    other_branch_deg: [f64; 3],
    frame: Frame,
    point_base_mm: [f64; 3],
    point_work_mm: [f64; 3],
    condition_number: f64,
    within_joint_limits: bool,
}

#[derive(Serialize)]
struct FkOut {
    position_mm: [f64; 3],
    frame: Frame,
    position_base_mm: [f64; 3],
    theta_deg: [f64; 3],
    condition_number: f64,
}

#[derive(Serialize)]
struct PaperArm {
    arm: usize,
    derived_deg: f64,
    printed_deg: [Option<f64>; 2],
    printed_loop_residual_mm: [Option<f64>; 2],
    corrected_deg: [Option<f64>; 2],
    corrected_loop_residual_mm: [Option<f64>; 2],
}

fn mm(v: &Vector3<f64>) -> [f64; 3] {
    [v.x * 1e3, v.y * 1e3, v.z * 1e3]
}

fn finite(values: &[f64], what: &str) -> Result<()> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(Error::Input(format!("{what} must be finite numbers")))
    }
}

pub fn run(op: KinOp) -> Result<()> {
    match op {
        KinOp::Ik { point, calibration } => {
            let (model, p) = point.resolve(Some(&calibration))?;
            let (frame, common) = (point.frame, &point.common);
            let kin = &model.kinematics;
            let theta = kin.ik(&p)?;
            let other = kin.ik_branch(&p, Branch::ElbowIn)?;
            let within = model.geometry.arms.iter().zip(theta).all(|(a, t)| t >= a.theta_min_rad && t <= a.theta_max_rad);
            let out = IkOut {
                theta_deg: theta.map(f64::to_degrees),
                other_branch_deg: other.map(f64::to_degrees),
                frame,
                point_base_mm: mm(&p),
                point_work_mm: mm(&kin.base_to_work(p)),
                condition_number: kin.condition_number(&theta, &p),
                within_joint_limits: within,
            };
            if common.json {
                print_json(&out);
            } else {
                println!("theta = ({:.6}, {:.6}, {:.6}) deg   [elbow-out]", out.theta_deg[0], out.theta_deg[1], out.theta_deg[2]);
                println!(
                    "other branch (elbow-in) = ({:.6}, {:.6}, {:.6}) deg",
                    other[0].to_degrees(),
                    other[1].to_degrees(),
                    other[2].to_degrees()
                );
                println!("Jacobian condition number = {:.4}", out.condition_number);
                if !within {
                    println!("warning: outside the shoulder limits of the model");
                }
            }
        }
        KinOp::Fk { theta1_deg, theta2_deg, theta3_deg, frame, common, calibration } => {
            finite(&[theta1_deg, theta2_deg, theta3_deg], "angles")?;
            let model = calibration.apply(common.load_model()?)?;
            let kin = &model.kinematics;
            let theta = [theta1_deg, theta2_deg, theta3_deg].map(f64::to_radians);
            let p = kin.fk(&theta).map_err(|e| Error::Input(e.to_string()))?;
            let shown = if frame == Frame::Work { kin.base_to_work(p) } else { p };
            let out = FkOut {
                position_mm: mm(&shown),
                frame,
                position_base_mm: mm(&p),
                theta_deg: [theta1_deg, theta2_deg, theta3_deg],
                condition_number: kin.condition_number(&theta, &p),
            };
            if common.json {
                print_json(&out);
            } else {
                let f = if frame == Frame::Work { "work" } else { "base" };
                println!("position = ({:.6}, {:.6}, {:.6}) mm ({f} frame)", out.position_mm[0], out.position_mm[1], out.position_mm[2]);
                println!("Jacobian condition number = {:.4}", out.condition_number);
            }
        }
        KinOp::Paper { point } => {
            let (model, p) = point.resolve(None)?;
            let common = &point.common;
            let kin = &model.kinematics;
            let derived = kin.ik(&p)?;
            let deg = |v: [Option<f64>; 2]| v.map(|t| t.map(f64::to_degrees));
            let res = |i: usize, v: [Option<f64>; 2]| v.map(|t| t.map(|t| paper_equations::loop_residual(kin, i, &p, t) * 1e3));
            let arms: Vec<PaperArm> = (0..3)
                .map(|i| {
                    let printed = paper_equations::printed_theta(kin, i, &p);
                    let corrected = paper_equations::corrected_theta(kin, i, &p);
                    PaperArm {
                        arm: i + 1,
                        derived_deg: derived[i].to_degrees(),
                        printed_deg: deg(printed),
                        printed_loop_residual_mm: res(i, printed),
                        corrected_deg: deg(corrected),
                        corrected_loop_residual_mm: res(i, corrected),
                    }
                })
                .collect();
            if common.json {
                print_json(&arms);
            } else {
                let show = |v: [Option<f64>; 2]| v.map(|t| t.map_or("none".to_string(), |t| format!("{t:.4}"))).join(" / ");
                for a in &arms {
                    println!("arm {}: derived {:.4} deg", a.arm, a.derived_deg);
                    println!("  printed eq.(2)   {} deg, loop residual {} mm", show(a.printed_deg), show(a.printed_loop_residual_mm));
                    println!("  corrected form   {} deg, loop residual {} mm", show(a.corrected_deg), show(a.corrected_loop_residual_mm));
                }
            }
        }
    }
    Ok(())
}
