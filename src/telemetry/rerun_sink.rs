//! Rerun telemetry: the twin's 3D state and its signals, on the `sim_time` timeline,
//! Z up. Each controller of a comparison is its own entity subtree
//! (`world/<controller>/…`, `signals/<controller>/…`). 3D state is logged live at the
//! 3D rate; the time series are buffered and sent in column batches (`send_columns`),
//! since one `log` call costs microseconds.

use rerun::{RecordingStream, RecordingStreamBuilder};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::model::mechanism::ShapeKind;
use crate::model::DeltaModel;
use crate::sim::DeltaPlant;
use crate::scenario::lamp::LampSpec;
use crate::sim::{Frame, Observer};

/// Where a recording goes.
#[derive(Debug, Clone, PartialEq)]
pub enum RerunTarget {
    Save(PathBuf),
    Spawn,
    Connect(Option<String>),
}

pub const VIEWER_INSTALL_HINT: &str = "install the matching viewer with `pip install rerun-sdk==0.36.3` (it puts `rerun` on PATH)";

fn rr_err(what: &str, e: impl std::fmt::Display) -> Error {
    Error::Runtime(format!("rerun {what}: {e}"))
}

/// True when an executable `rerun` is on PATH.
pub fn viewer_on_path() -> bool {
    std::env::var_os("PATH").is_some_and(|paths| std::env::split_paths(&paths).any(|dir| dir.join("rerun").is_file()))
}

/// Opens the recording stream for `target`, with the default layout.
pub fn open(target: &RerunTarget, name: &str, controllers: &[&str]) -> Result<RecordingStream> {
    let builder = RecordingStreamBuilder::new("delta-twin").recording_name(name).with_blueprint(blueprint(controllers));
    let rec = match target {
        RerunTarget::Save(path) => {
            if let Some(dir) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir).map_err(|e| Error::Write { file: path.clone(), reason: e.to_string() })?;
            }
            builder.save(path).map_err(|e| Error::Write { file: path.clone(), reason: e.to_string() })?
        }
        RerunTarget::Spawn => {
            if !viewer_on_path() {
                return Err(Error::Input(format!("--spawn: no `rerun` viewer found on PATH; {VIEWER_INSTALL_HINT}")));
            }
            builder.spawn().map_err(|e| rr_err("spawn", e))?
        }
        RerunTarget::Connect(url) => match url {
            Some(u) => builder.connect_grpc_opts(u.clone()).map_err(|e| rr_err("connect", e))?,
            None => builder.connect_grpc().map_err(|e| rr_err("connect", e))?,
        },
    };
    rec.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP()).map_err(|e| rr_err("log", e))?;
    Ok(rec)
}

/// A 3D view per controller beside grouped time-series views.
fn blueprint(controllers: &[&str]) -> rerun::blueprint::Blueprint {
    use rerun::blueprint::{Blueprint, ContainerLike, Grid, Horizontal, Spatial3DView, TimeSeriesView, Vertical};
    let views3d: Vec<ContainerLike> = controllers
        .iter()
        .map(|c| Spatial3DView::new(format!("{c}: mechanism")).with_origin("world").with_contents([format!("+ world/{c}/**"), "+ world/lamp/**".to_string()]).into())
        .collect();
    let series = |title: &str, leaf: &str| -> ContainerLike {
        TimeSeriesView::new(title).with_origin("signals").with_contents(controllers.iter().map(|c| format!("+ signals/{c}/{leaf}/**")).collect::<Vec<_>>()).into()
    };
    let grid = Grid::new([
        series("position vs reference (mm)", "position"),
        series("tracking error (mm)", "error"),
        series("joint angle vs reference (deg)", "joint"),
        series("motor voltage (V)", "voltage"),
        series("motor current (A)", "current"),
        series("joint torque (N m)", "torque"),
        series("gains Kp Ki Kd", "gains"),
        series("fuzzy ΔKp ΔKi ΔKd", "delta"),
        series("disturbance torque (N m)", "disturbance"),
        series("closure residual (mm)", "closure"),
    ])
    .with_grid_columns(2);
    Blueprint::new(Horizontal::new([Vertical::new(views3d).into(), grid.into()]).with_column_shares([0.42, 0.58])).with_auto_views(false)
}

/// Static scene pieces shared by the controllers: the lamp.
pub fn log_lamp(rec: &RecordingStream, model: &DeltaModel, lamp: &LampSpec) -> Result<()> {
    let top = model.kinematics.work_to_base(nalgebra::Vector3::from(lamp.centre_mm) * 1e-3);
    let h = lamp.height_mm * 1e-3;
    rec.log_static(
        "world/lamp",
        &rerun::Cylinders3D::from_lengths_and_radii([h as f32], [(lamp.radius_mm * 1e-3) as f32])
            .with_centers([[top.x as f32, top.y as f32, (top.z - h / 2.0) as f32]])
            .with_colors([rerun::Color::from_rgb(250, 210, 60)])
            .with_fill_mode(rerun::FillMode::Solid),
    )
    .map_err(|e| rr_err("log", e))
}

/// Series buffered until the next flush: entity path → (times, values).
#[derive(Default)]
struct SeriesBuffer {
    times: Vec<f64>,
    series: BTreeMap<String, Vec<f64>>,
}

/// Logs one controller's run.
pub struct RerunObserver {
    rec: RecordingStream,
    prefix: String,
    /// Log 3D every `every`-th control sample.
    every: usize,
    count: usize,
    trail: Vec<[f32; 3]>,
    reference_trail: Vec<[f32; 3]>,
    buffer: SeriesBuffer,
    geometry_logged: bool,
    error: Option<String>,
}

const FLUSH_EVERY: usize = 1000;

impl RerunObserver {
    pub fn new(rec: &RecordingStream, controller: &str, control_rate_hz: f64, rate_3d_hz: f64) -> Self {
        let every = (control_rate_hz / rate_3d_hz.min(control_rate_hz)).round().max(1.0) as usize;
        RerunObserver {
            rec: rec.clone(),
            prefix: controller.to_string(),
            every,
            count: 0,
            trail: Vec::new(),
            reference_trail: Vec::new(),
            buffer: SeriesBuffer::default(),
            geometry_logged: false,
            error: None,
        }
    }

    /// The first logging error, if any (logging never stops the simulation).
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }

    fn note<T, E: std::fmt::Display>(&mut self, r: std::result::Result<T, E>) {
        if let (Err(e), None) = (r, &self.error) {
            self.error = Some(e.to_string());
        }
    }

    fn log_geometry(&mut self, model: &DeltaModel) {
        for link in &model.mechanism.links {
            for (k, shape) in link.visuals.iter().enumerate() {
                let path = format!("world/{}/links/{}/visual_{k}", self.prefix, link.name);
                let (t, q) = (shape.origin.translation.vector, shape.origin.rotation);
                let pose = rerun::Transform3D::from_translation_rotation(
                    [t.x as f32, t.y as f32, t.z as f32],
                    rerun::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32]),
                );
                let rgba = shape.rgba.unwrap_or([0.7, 0.7, 0.7, 1.0]);
                let color = rerun::Color::from_unmultiplied_rgba((rgba[0] * 255.0) as u8, (rgba[1] * 255.0) as u8, (rgba[2] * 255.0) as u8, (rgba[3] * 255.0) as u8);
                let r = self.rec.log_static(path.clone(), &pose);
                self.note(r);
                let r = match &shape.kind {
                    ShapeKind::Box { size } => self.rec.log_static(
                        path,
                        &rerun::Boxes3D::from_sizes([[size.x as f32, size.y as f32, size.z as f32]]).with_colors([color]).with_fill_mode(rerun::FillMode::Solid),
                    ),
                    ShapeKind::Cylinder { radius, length } => self.rec.log_static(
                        path,
                        &rerun::Cylinders3D::from_lengths_and_radii([*length as f32], [*radius as f32]).with_colors([color]).with_fill_mode(rerun::FillMode::Solid),
                    ),
                    ShapeKind::Sphere { radius } => {
                        self.rec.log_static(path, &rerun::Ellipsoids3D::from_radii([*radius as f32]).with_colors([color]).with_fill_mode(rerun::FillMode::Solid))
                    }
                };
                self.note(r);
            }
        }
        self.geometry_logged = true;
    }

    fn push(&mut self, name: String, value: f64) {
        self.buffer.series.entry(name).or_default().push(value);
    }

    fn buffer_signals(&mut self, f: &Frame) {
        self.buffer.times.push(f.t);
        let c = self.prefix.clone();
        for (a, axis) in ["x", "y", "z"].iter().enumerate() {
            self.push(format!("signals/{c}/position/{axis}/reference"), f.reference[a] * 1e3);
            self.push(format!("signals/{c}/position/{axis}/actual"), f.fk_position[a] * 1e3);
            self.push(format!("signals/{c}/error/{axis}"), (f.reference[a] - f.fk_position[a]) * 1e3);
        }
        for i in 0..3 {
            let j = i + 1;
            self.push(format!("signals/{c}/joint/theta{j}/reference"), f.theta_ref[i].to_degrees());
            self.push(format!("signals/{c}/joint/theta{j}/actual"), f.theta[i].to_degrees());
            self.push(format!("signals/{c}/voltage/motor{j}"), f.voltage[i]);
            self.push(format!("signals/{c}/current/motor{j}"), f.current[i]);
            self.push(format!("signals/{c}/torque/motor{j}"), f.joint_torque[i]);
            self.push(format!("signals/{c}/disturbance/motor{j}"), f.disturbance_torque[i]);
            for (g, name) in ["kp", "ki", "kd"].iter().enumerate() {
                self.push(format!("signals/{c}/gains/{name}{j}"), f.gains[i][g]);
                self.push(format!("signals/{c}/delta/d{name}{j}"), f.delta_gains[i][g]);
            }
        }
        if let Some(closure) = f.max_closure_m {
            self.push(format!("signals/{c}/closure/max_mm"), closure * 1e3);
        }
    }

    /// Sends the buffered series as one column chunk per entity.
    pub fn flush(&mut self) {
        if self.buffer.times.is_empty() {
            return;
        }
        let buffer = std::mem::take(&mut self.buffer);
        for (path, values) in buffer.series {
            let time = rerun::TimeColumn::new_duration_secs("sim_time", buffer.times.iter().copied());
            let r = rerun::Scalars::new(values).columns_of_unit_batches().map_err(|e| e.to_string()).and_then(|cols| self.rec.send_columns(path, [time], cols).map_err(|e| e.to_string()));
            self.note(r);
        }
    }

    fn log_3d(&mut self, model: &DeltaModel, plant: &DeltaPlant, f: &Frame) {
        let c = self.prefix.clone();
        for (id, link) in model.mechanism.links.iter().enumerate() {
            let p = plant.link_pose(id);
            let (t, q) = (p.translation.vector, p.rotation);
            let r = self.rec.log(
                format!("world/{c}/links/{}", link.name),
                &rerun::Transform3D::from_translation_rotation(
                    [t.x as f32, t.y as f32, t.z as f32],
                    rerun::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32]),
                ),
            );
            self.note(r);
        }
        // only the physics has loop closures to show
        if let Some(physics) = plant.rapier() {
            let anchors: Vec<[f32; 3]> = physics.closure_anchors_world().flat_map(|(a, b)| [a, b]).map(|v| [v.x as f32, v.y as f32, v.z as f32]).collect();
            let r = self.rec.log(format!("world/{c}/anchors"), &rerun::Points3D::new(anchors).with_radii([0.006]).with_colors([rerun::Color::from_rgb(230, 60, 60)]));
            self.note(r);
        }
        let home = model.kinematics.home;
        let to_base = |p: [f64; 3]| [(p[0] + home.x) as f32, (p[1] + home.y) as f32, (p[2] + home.z) as f32];
        let reference = to_base(f.reference);
        let r = self.rec.log(format!("world/{c}/reference"), &rerun::Points3D::new([reference]).with_radii([0.008]).with_colors([rerun::Color::from_rgb(40, 200, 80)]));
        self.note(r);
        let tip = plant.link_pose(model.geometry.tool_link(&model.mechanism)).translation.vector;
        let r = self.rec.log(format!("world/{c}/nozzle_tip"), &rerun::Points3D::new([[tip.x as f32, tip.y as f32, tip.z as f32]]).with_radii([0.006]).with_colors([rerun::Color::from_rgb(255, 140, 0)]));
        self.note(r);
        self.trail.push(to_base(f.physics_position));
        self.reference_trail.push(reference);
        // the trails grow, so re-sending them every 3D frame would cost O(n²): every 10th
        if self.trail.len() % 10 == 1 {
            self.log_trails();
        }
    }

    fn log_trails(&mut self) {
        let c = self.prefix.clone();
        let r = self.rec.log(format!("world/{c}/trail/actual"), &rerun::LineStrips3D::new([self.trail.clone()]).with_colors([rerun::Color::from_rgb(31, 119, 180)]));
        self.note(r);
        let r = self.rec.log(format!("world/{c}/trail/reference"), &rerun::LineStrips3D::new([self.reference_trail.clone()]).with_colors([rerun::Color::from_rgb(40, 200, 80)]));
        self.note(r);
    }
}

impl Observer for RerunObserver {
    fn observe(&mut self, model: &DeltaModel, plant: &DeltaPlant, frame: &Frame) {
        if !self.geometry_logged {
            self.log_geometry(model);
        }
        self.buffer_signals(frame);
        if self.count % self.every == 0 {
            self.rec.set_duration_secs("sim_time", frame.t);
            self.log_3d(model, plant, frame);
        }
        self.count += 1;
        if self.buffer.times.len() >= FLUSH_EVERY {
            self.flush();
        }
    }
}

impl Drop for RerunObserver {
    fn drop(&mut self) {
        self.log_trails();
        self.flush();
    }
}

/// How long a streamed recording may take to reach the viewer at the end of a run.
const STREAM_FLUSH_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(10);

/// Flushes and closes a recording so that a saved file has its footer. A stream to a
/// viewer that never answers fails after a timeout instead of hanging.
pub fn finish(rec: RecordingStream, target: &RerunTarget) -> Result<()> {
    let flushed = match target {
        RerunTarget::Save(_) => rec.flush_blocking().map_err(|e| rr_err("flush", e)),
        RerunTarget::Spawn | RerunTarget::Connect(_) => rec.flush_with_timeout(STREAM_FLUSH_TIMEOUT).map_err(|e| {
            Error::Runtime(format!(
                "rerun: the recording did not reach a viewer within {} s ({e}); start one with `rerun` ({VIEWER_INSTALL_HINT})",
                STREAM_FLUSH_TIMEOUT.as_secs()
            ))
        }),
    };
    if flushed.is_ok() {
        rec.disconnect();
    } else {
        // disconnecting or dropping would wait on the unreachable viewer again; the
        // process is about to report the error and exit
        std::mem::forget(rec);
    }
    flushed
}

/// Default recording path of a scenario run from the main command.
pub fn default_recording(scenario_name: &str) -> PathBuf {
    Path::new("out").join(format!("{scenario_name}.rrd"))
}
