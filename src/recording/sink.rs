//! Rerun telemetry: the twin's 3D state and its signals, on the `sim_time` timeline,
//! Z up. Each controller of a comparison is its own entity subtree
//! (`world/<controller>/…`, `signals/<controller>/…`).
//!
//! Every value is logged once, so a recording grows linearly with the run and the
//! observer keeps no history:
//! - the links' shapes, the closure anchors and the nozzle tip are static, in their
//!   link's frame; per 3D frame only the links' poses and the reference point change;
//! - the trails are one segment per 3D frame, drawn whole by the layout's visible time
//!   range (`rerun_layout`);
//! - the signals are buffered a few hundred rows at a time and sent as columns, one
//!   entity per plot group with one scalar per series (`send_columns`).

use re_sdk_types::archetypes::{
    Boxes3D, Cylinders3D, Ellipsoids3D, LineStrips3D, Points3D, Scalars, SeriesLines, Transform3D, ViewCoordinates,
};
use re_sdk_types::components::{Color, FillMode};
use re_sdk_types::datatypes::Quaternion;
use rerun::{RecordingStream, RecordingStreamBuilder};
use std::path::{Path, PathBuf};

use super::layout::{self, Container, Item, View};
use delta_twin_core::control::GAIN_SIGNALS;
use delta_twin_core::plant::DeltaPlant;
use delta_twin_core::plant::LampSpec;
use delta_twin_core::robot::ShapeKind;
use delta_twin_core::sim::{Frame, Observer};
use delta_twin_core::DeltaModel;
use delta_twin_core::{Error, Result};

/// Where a recording goes.
#[derive(Debug, Clone, PartialEq)]
pub enum RerunTarget {
    Save(PathBuf),
    Spawn,
    Connect(Option<String>),
}

pub const VIEWER_INSTALL_HINT: &str = "install the matching viewer with `pip install rerun-sdk==0.36.3` (it puts `rerun` on PATH)";

const APP_ID: &str = "delta-twin";
const TIMELINE: &str = "sim_time";

fn rr_err(what: &str, e: impl std::fmt::Display) -> Error {
    Error::Runtime(format!("rerun {what}: {e}"))
}

/// True when an executable `rerun` is on PATH.
pub fn viewer_on_path() -> bool {
    std::env::var_os("PATH").is_some_and(|paths| std::env::split_paths(&paths).any(|dir| dir.join("rerun").is_file()))
}

/// Opens the recording stream for `target`, with the default layout.
pub fn open(target: &RerunTarget, name: &str, controllers: &[&str]) -> Result<RecordingStream> {
    let builder = RecordingStreamBuilder::new(APP_ID).recording_name(name);
    let rec = match target {
        RerunTarget::Save(path) => {
            if path.is_dir() {
                return Err(Error::Input(format!("{}: is a directory; --rerun takes a file (FILE.rrd)", path.display())));
            }
            if let Some(dir) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir).map_err(|e| Error::Write { file: path.clone(), reason: e.to_string() })?;
            }
            // chunks cut by size, not by wall-clock ticks: a file's bytes then follow from
            // the data alone (a faster machine writes the same file), in fewer, larger chunks
            let batching =
                rerun::log::ChunkBatcherConfig { flush_tick: std::time::Duration::MAX, ..rerun::log::ChunkBatcherConfig::DEFAULT };
            builder.batcher_config(batching).save(path).map_err(|e| Error::Write { file: path.clone(), reason: e.to_string() })?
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
    layout::send(&rec, APP_ID, layout(controllers), TIMELINE).map_err(|e| rr_err("layout", e))?;
    rec.log_static("world", &ViewCoordinates::RIGHT_HAND_Z_UP()).map_err(|e| rr_err("log", e))?;
    Ok(rec)
}

/// One plot of the layout: its title, the signal group it shows, and the series'
/// names and values of one frame.
struct SignalGroup {
    title: &'static str,
    leaf: &'static str,
    /// The series' names, from the first frame (a controller's signals are its own).
    names: fn(&Frame) -> Vec<String>,
    values: fn(&Frame, &mut Vec<f64>),
}

fn per_axis(what: &[&str]) -> Vec<String> {
    ["x", "y", "z"].iter().flat_map(|a| what.iter().map(move |w| if w.is_empty() { a.to_string() } else { format!("{a} {w}") })).collect()
}

fn per_motor(what: &str) -> Vec<String> {
    (1..=3).map(|j| format!("{what}{j}")).collect()
}

const GROUPS: [SignalGroup; 10] = [
    SignalGroup {
        title: "position vs reference (mm)",
        leaf: "position",
        names: |_| per_axis(&["reference", "actual"]),
        values: |f, v| (0..3).for_each(|a| v.extend([f.reference[a] * 1e3, f.fk_position[a] * 1e3])),
    },
    SignalGroup {
        title: "tracking error (mm)",
        leaf: "error",
        names: |_| per_axis(&[""]),
        values: |f, v| v.extend((0..3).map(|a| (f.reference[a] - f.fk_position[a]) * 1e3)),
    },
    SignalGroup {
        title: "joint angle vs reference (deg)",
        leaf: "joint",
        names: |_| (1..=3).flat_map(|j| [format!("θ{j} reference"), format!("θ{j} actual")]).collect(),
        values: |f, v| (0..3).for_each(|i| v.extend([f.theta_ref[i].to_degrees(), f.theta[i].to_degrees()])),
    },
    SignalGroup { title: "motor voltage (V)", leaf: "voltage", names: |_| per_motor("motor "), values: |f, v| v.extend(f.voltage) },
    SignalGroup { title: "motor current (A)", leaf: "current", names: |_| per_motor("motor "), values: |f, v| v.extend(f.current) },
    SignalGroup {
        title: "motor and gear torque (N m)",
        leaf: "torque",
        names: |_| [per_motor("motor "), per_motor("gear ")].concat(),
        values: |f, v| v.extend(f.joint_torque.iter().chain(&f.gear_torque)),
    },
    SignalGroup {
        title: "gains Kp Ki Kd",
        leaf: "gains",
        names: |_| GAIN_SIGNALS.map(String::from).to_vec(),
        values: |f, v| v.extend(GAIN_SIGNALS.map(|g| f.signals.get(g).unwrap_or(f64::NAN))),
    },
    SignalGroup {
        title: "controller signals",
        leaf: "controller",
        names: |f| f.signals.beyond_gains().map(|(n, _)| n.to_string()).collect(),
        values: |f, v| v.extend(f.signals.beyond_gains().map(|(_, x)| x)),
    },
    SignalGroup {
        title: "disturbance torque (N m)",
        leaf: "disturbance",
        names: |_| per_motor("motor "),
        values: |f, v| v.extend(f.disturbance_torque),
    },
    SignalGroup {
        title: "closure residual (mm)",
        leaf: "closure",
        names: |_| vec!["max".into()],
        values: |f, v| v.push(f.max_closure_m.map_or(f64::NAN, |c| c * 1e3)),
    },
];

/// A 3D view per controller (its trails drawn whole) beside the grouped time series.
fn layout(controllers: &[&str]) -> Container {
    let views3d = controllers
        .iter()
        .map(|c| {
            let view =
                View::spatial_3d(&format!("{c}: mechanism"), "world", vec![format!("+ world/{c}/**"), "+ world/lamp/**".to_string()]);
            Item::View(view.with_history(format!("world/{c}/trail/actual")).with_history(format!("world/{c}/trail/reference")))
        })
        .collect();
    let plots = GROUPS
        .iter()
        .map(|g| {
            Item::View(View::time_series(g.title, "signals", controllers.iter().map(|c| format!("+ signals/{c}/{}", g.leaf)).collect()))
        })
        .collect();
    Container::horizontal(
        "root",
        vec![Item::Container(Container::vertical("mechanisms", views3d)), Item::Container(Container::grid("signals", 2, plots))],
    )
    .with_column_shares(&[0.42, 0.58])
}

/// Static scene pieces shared by the controllers: the lamp.
pub fn log_lamp(rec: &RecordingStream, model: &DeltaModel, lamp: &LampSpec) -> Result<()> {
    let top = model.kinematics.work_to_base(nalgebra::Vector3::from(lamp.centre_mm) * 1e-3);
    let h = lamp.height_mm * 1e-3;
    rec.log_static(
        "world/lamp",
        &Cylinders3D::from_lengths_and_radii([h as f32], [(lamp.radius_mm * 1e-3) as f32])
            .with_centers([[top.x as f32, top.y as f32, (top.z - h / 2.0) as f32]])
            .with_colors([Color::from_rgb(250, 210, 60)])
            .with_fill_mode(FillMode::Solid),
    )
    .map_err(|e| rr_err("log", e))
}

fn f32s(v: &nalgebra::Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn transform(p: &nalgebra::Isometry3<f64>) -> Transform3D {
    let (t, q) = (p.translation.vector, p.rotation);
    Transform3D::from_translation_rotation(f32s(&t), Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32]))
}

/// Signal rows buffered until the next flush: one time column, and per group its
/// values row after row.
#[derive(Default)]
struct SignalBuffer {
    times: Vec<f64>,
    values: Vec<Vec<f64>>,
}

/// Rows sent per column batch.
const FLUSH_EVERY: usize = 500;

/// Logs one controller's run.
pub struct RerunObserver {
    rec: RecordingStream,
    prefix: String,
    /// Log 3D every `every_3d`-th control sample, and the signals every `every_signal`-th.
    every_3d: usize,
    every_signal: usize,
    count: usize,
    /// The previous 3D frame's physics platform and reference (base frame), where the
    /// next trail segments start.
    last: Option<([f32; 3], [f32; 3])>,
    buffer: SignalBuffer,
    started: bool,
    error: Option<String>,
}

impl RerunObserver {
    /// `rate_3d_hz` and `signal_rate_hz` are capped at the control rate.
    pub fn new(rec: &RecordingStream, controller: &str, control_rate_hz: f64, rate_3d_hz: f64, signal_rate_hz: f64) -> Self {
        let every = |hz: f64| (control_rate_hz / hz.min(control_rate_hz)).round().max(1.0) as usize;
        RerunObserver {
            rec: rec.clone(),
            prefix: controller.to_string(),
            every_3d: every(rate_3d_hz),
            every_signal: every(signal_rate_hz),
            count: 0,
            last: None,
            buffer: SignalBuffer { times: Vec::new(), values: vec![Vec::new(); GROUPS.len()] },
            started: false,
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

    /// Everything that does not change: shapes, anchors and the nozzle tip in their
    /// links' frames, colours and sizes of the moving markers, the series' names.
    fn log_static(&mut self, model: &DeltaModel, first: &Frame) {
        let c = self.prefix.clone();
        let m = &model.mechanism;
        let r = self.rec.log_static(format!("world/{c}/links/{}", m.links[m.root].name), &transform(&m.links[m.root].zero_pose));
        self.note(r);
        for link in &m.links {
            for (k, shape) in link.visuals.iter().enumerate() {
                let path = format!("world/{c}/links/{}/visual_{k}", link.name);
                let rgba = shape.rgba.unwrap_or([0.7, 0.7, 0.7, 1.0]).map(|v| (v * 255.0) as u8);
                let color = Color::from_unmultiplied_rgba(rgba[0], rgba[1], rgba[2], rgba[3]);
                let r = self.rec.log_static(path.clone(), &transform(&shape.origin));
                self.note(r);
                let r = match &shape.kind {
                    ShapeKind::Box { size } => {
                        self.rec.log_static(path, &Boxes3D::from_sizes([f32s(size)]).with_colors([color]).with_fill_mode(FillMode::Solid))
                    }
                    ShapeKind::Cylinder { radius, length } => self.rec.log_static(
                        path,
                        &Cylinders3D::from_lengths_and_radii([*length as f32], [*radius as f32])
                            .with_colors([color])
                            .with_fill_mode(FillMode::Solid),
                    ),
                    ShapeKind::Sphere { radius } => self
                        .rec
                        .log_static(path, &Ellipsoids3D::from_radii([*radius as f32]).with_colors([color]).with_fill_mode(FillMode::Solid)),
                };
                self.note(r);
            }
        }
        // each closure's two anchors, on their own links: they coincide while the loop is closed
        let red = Color::from_rgb(230, 60, 60);
        for (id, link) in m.links.iter().enumerate() {
            let anchors: Vec<[f32; 3]> = m
                .closures
                .iter()
                .flat_map(|cl| [(cl.link1, &cl.anchor1), (cl.link2, &cl.anchor2)])
                .filter(|(l, _)| *l == id)
                .map(|(_, a)| f32s(&a.translation.vector))
                .collect();
            if !anchors.is_empty() {
                let r = self.rec.log_static(
                    format!("world/{c}/links/{}/anchors", link.name),
                    &Points3D::new(anchors).with_radii([0.006]).with_colors([red]),
                );
                self.note(r);
            }
        }
        let tool = &m.links[model.geometry.tool_link(m)].name;
        let r = self.rec.log_static(
            format!("world/{c}/links/{tool}/nozzle_tip"),
            &Points3D::new([[0.0f32; 3]]).with_radii([0.006]).with_colors([Color::from_rgb(255, 140, 0)]),
        );
        self.note(r);
        let r = self.rec.log_static(
            format!("world/{c}/reference"),
            &Points3D::update_fields().with_radii([0.008]).with_colors([Color::from_rgb(40, 200, 80)]),
        );
        self.note(r);
        for (leaf, rgb) in [("actual", (31, 119, 180)), ("reference", (40, 200, 80))] {
            let r = self.rec.log_static(
                format!("world/{c}/trail/{leaf}"),
                &LineStrips3D::update_fields().with_colors([Color::from_rgb(rgb.0, rgb.1, rgb.2)]),
            );
            self.note(r);
        }
        for g in &GROUPS {
            let names: Vec<String> = (g.names)(first).into_iter().map(|n| format!("{c}: {n}")).collect();
            let r = self.rec.log_static(format!("signals/{c}/{}", g.leaf), &SeriesLines::new().with_names(names));
            self.note(r);
        }
        self.started = true;
    }

    fn buffer_signals(&mut self, f: &Frame) {
        self.buffer.times.push(f.t);
        for (g, values) in GROUPS.iter().zip(self.buffer.values.iter_mut()) {
            (g.values)(f, values);
        }
    }

    /// Sends the buffered rows as one column chunk per group.
    pub fn flush(&mut self) {
        let rows = self.buffer.times.len();
        if rows == 0 {
            return;
        }
        let times = std::mem::take(&mut self.buffer.times);
        let buffered: Vec<Vec<f64>> = self.buffer.values.iter_mut().map(std::mem::take).collect();
        for (group, values) in GROUPS.iter().zip(buffered) {
            // a signal the plant or the controller does not have (no closures on the surrogate)
            if values.is_empty() || values.iter().all(|v| v.is_nan()) {
                continue;
            }
            let per_row = values.len() / rows;
            let path = format!("signals/{}/{}", self.prefix, group.leaf);
            let time = rerun::log::TimeColumn::new_duration_secs(TIMELINE, times.iter().copied());
            let r = Scalars::new(values)
                .columns(std::iter::repeat_n(per_row, rows))
                .map_err(|e| e.to_string())
                .and_then(|cols| self.rec.send_columns(path, [time], cols).map_err(|e| e.to_string()));
            self.note(r);
        }
    }

    fn log_3d(&mut self, model: &DeltaModel, pose: &dyn Fn(usize) -> nalgebra::Isometry3<f64>, f: &Frame) {
        let c = self.prefix.clone();
        // the root (the base) never moves: its pose is static, logged once
        for (id, link) in model.mechanism.links.iter().enumerate().filter(|(id, _)| *id != model.mechanism.root) {
            let r = self.rec.log(format!("world/{c}/links/{}", link.name), &transform(&pose(id)));
            self.note(r);
        }
        let home = model.kinematics.home;
        let to_base = |p: [f64; 3]| f32s(&(nalgebra::Vector3::from(p) + home));
        let (actual, reference) = (to_base(f.physics_position), to_base(f.reference));
        let r = self.rec.log(format!("world/{c}/reference"), &Points3D::update_fields().with_positions([reference]));
        self.note(r);
        if let Some((a0, r0)) = self.last {
            for (leaf, from, to) in [("actual", a0, actual), ("reference", r0, reference)] {
                let r = self.rec.log(format!("world/{c}/trail/{leaf}"), &LineStrips3D::update_fields().with_strips([[from, to]]));
                self.note(r);
            }
        }
        self.last = Some((actual, reference));
    }
}

impl RerunObserver {
    /// A sample from a machine served elsewhere: its frame and its links' poses.
    pub fn observe_served(&mut self, model: &DeltaModel, state: &delta_twin_core::sim::MachineState) {
        let links = state.links;
        self.observe_posed(model, &|id| links.poses.get(id).copied().unwrap_or_else(nalgebra::Isometry3::identity), &state.frame);
    }

    fn observe_posed(&mut self, model: &DeltaModel, pose: &dyn Fn(usize) -> nalgebra::Isometry3<f64>, frame: &Frame) {
        if !self.started {
            self.log_static(model, frame);
        }
        if self.count.is_multiple_of(self.every_signal) {
            self.buffer_signals(frame);
        }
        if self.count.is_multiple_of(self.every_3d) {
            self.rec.set_duration_secs(TIMELINE, frame.t);
            self.log_3d(model, pose, frame);
        }
        self.count += 1;
        if self.buffer.times.len() >= FLUSH_EVERY {
            self.flush();
        }
    }
}

impl Observer for RerunObserver {
    fn observe(&mut self, model: &DeltaModel, plant: &dyn DeltaPlant, frame: &Frame) {
        self.observe_posed(model, &|id| plant.link_pose(id), frame);
    }
}

impl Drop for RerunObserver {
    fn drop(&mut self) {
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

/// The machine from a log, drawn as a ghost in a twin's 3D view (`replay`): each
/// arm's shoulder, elbow and wrist and the platform at the logged angles, in grey.
pub struct GhostMachine {
    rec: RecordingStream,
    path: String,
    every: usize,
    count: usize,
    error: Option<String>,
}

impl GhostMachine {
    pub fn new(rec: &RecordingStream, controller: &str, control_rate_hz: f64, rate_3d_hz: f64) -> Self {
        let every = (control_rate_hz / rate_3d_hz.min(control_rate_hz)).round().max(1.0) as usize;
        GhostMachine { rec: rec.clone(), path: format!("world/{controller}/ghost"), every, count: 0, error: None }
    }

    /// The machine at logged arm angles `theta` (rad) at time `t`.
    pub fn observe(&mut self, model: &DeltaModel, t: f64, theta: &[f64; 3]) {
        let k = &model.kinematics;
        let due = self.count.is_multiple_of(self.every);
        self.count += 1;
        let Some(p) = due.then(|| k.fk(theta).ok()).flatten() else { return };
        let strips: Vec<Vec<[f32; 3]>> = (0..3)
            .map(|i| {
                let u = nalgebra::Vector3::new(k.phi[i].cos(), k.phi[i].sin(), 0.0);
                let shoulder = u * k.base_radius;
                let elbow = shoulder + k.upper_arm * (theta[i].cos() * u - theta[i].sin() * nalgebra::Vector3::z());
                vec![f32s(&shoulder), f32s(&elbow), f32s(&(p + u * k.platform_radius))]
            })
            .collect();
        self.rec.set_duration_secs(TIMELINE, t);
        let grey = Color::from_unmultiplied_rgba(120, 120, 120, 160);
        let r = self.rec.log(format!("{}/arms", self.path), &LineStrips3D::new(strips).with_colors([grey]).with_radii([0.004]));
        if let (Err(e), None) = (r, &self.error) {
            self.error = Some(e.to_string());
        }
        let r = self.rec.log(format!("{}/platform", self.path), &Points3D::new([f32s(&p)]).with_colors([grey]).with_radii([0.012]));
        if let (Err(e), None) = (r, &self.error) {
            self.error = Some(e.to_string());
        }
    }

    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }
}
