//! `delta-twin model new DESIGN.toml --out DIR`: a Delta from its design file. Writes
//! the URDF, the starter scenarios (the paper's step, its load disturbance and the
//! cleaning pass, made to the machine's size) on the solver setting the search picks for
//! it, and the sizing report. The work is in the library: `robot::design` (the design
//! and the URDF), `config::starter_scenario`, `study::solver_search`, `study::sizing`.

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::cli::print_json;
use crate::outputs::atomic::write_bytes;
use delta_twin_core::config::{starter_scenario, DesignFile, Scenario, StarterScale};
use delta_twin_core::plant::PhysicsConfig;
use delta_twin_core::robot::design::urdf_text;
use delta_twin_core::sim::prepare;
use delta_twin_core::study::sizing::{shipped_model, size, starter_scale, step_cut, validation_scale, Sizing};
use delta_twin_core::study::solver_search::{search, SolverSearch, ACCURACY_TARGET_MM};
use delta_twin_core::{DeltaModel, Error, Result};

#[derive(Debug, clap::Args)]
pub struct NewArgs {
    /// The design file (docs/your-own-delta.md; models/delta.design.toml is the shipped one).
    pub design: PathBuf,
    /// Where to write the model and its scenarios (default: the design's folder).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Skip the solver search: the starter scenarios keep the default solver setting.
    #[arg(long)]
    pub no_search: bool,
    /// Parallel solver settings in the search (default: the available cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Serialize)]
struct NewModel {
    urdf: PathBuf,
    scenarios: Vec<PathBuf>,
    report: PathBuf,
    scale: StarterScale,
    search: Option<SolverSearch>,
    physics: PhysicsConfig,
    sizing: Sizing,
}

/// The design's name for its files: `delta.design.toml` → `delta`.
fn stem(design: &Path) -> String {
    let name = design.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_else(|| "delta".into());
    name.trim_end_matches(".toml").trim_end_matches(".design").to_string()
}

pub fn run(args: NewArgs) -> Result<()> {
    let file = DesignFile::load(&args.design)?;
    let out = args.out.clone().unwrap_or_else(|| args.design.parent().map(Path::to_path_buf).unwrap_or_default());
    if out.exists() && !out.is_dir() {
        return Err(Error::Input(format!(
            "--out {}: is a file; give a folder, where the URDF, its scenarios and its report go",
            out.display()
        )));
    }
    let name = stem(&args.design);
    let design_name = args.design.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
    let text = urdf_text(&file.resolved, &file.design.description, &format!("`delta-twin model new` from {design_name}"));
    // the model must load before anything is written
    let urdf = out.join(format!("{name}.urdf"));
    let model = DeltaModel::from_text(&text, &urdf).map_err(|e| Error::Scenario {
        file: args.design.clone(),
        location: String::new(),
        key: "<design>".into(),
        reason: format!("the URDF it would make does not load, so nothing was written: {e}"),
    })?;
    std::fs::create_dir_all(&out).map_err(|e| Error::Write { file: out.clone(), reason: e.to_string() })?;
    write_bytes(&urdf, text.as_bytes())?;
    let shipped = shipped_model()?;
    let mut scale = starter_scale(&model, &shipped);
    let dir = out.join(format!("{name}_scenarios"));
    std::fs::create_dir_all(&dir).map_err(|e| Error::Write { file: dir.clone(), reason: e.to_string() })?;
    let model_ref = format!("../{name}.urdf");
    let scenarios_at = |physics: &PhysicsConfig, scale: StarterScale| -> Result<Vec<(PathBuf, Scenario)>> {
        ["step", "disturbance", "cleaning_pass"]
            .iter()
            .map(|kind| {
                let path = dir.join(format!("{kind}.toml"));
                let text = starter_scenario(kind, &model_ref, &name, scale, physics)?;
                write_bytes(&path, text.as_bytes())?;
                // as `run` would: the tool's offset on the trajectory, and every point reachable
                let mut s = Scenario::parse(&text, &path)?;
                prepare(&mut s)?;
                Ok((path.clone(), s))
            })
            .collect()
    };
    let mut physics = PhysicsConfig::default();
    let mut written = scenarios_at(&physics, scale)?;
    // the starters run on the machine they are made for: the step is cut until no arm
    // passes its share of the design's speed limit (a few rounds; the first suffices
    // unless the speed is far past)
    for _ in 0..4 {
        let all: Vec<Scenario> = written.iter().map(|(_, s)| s.clone()).collect();
        let first = size(&model, &all)?;
        let cut = step_cut(&first.needs, &first.ratings);
        if cut >= 1.0 {
            break;
        }
        scale.step *= cut;
        written = scenarios_at(&physics, scale)?;
    }
    let search = if args.no_search {
        None
    } else {
        let jobs = args.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
        // every starter scenario is judged: a setting is picked for all that are written
        let judged: Vec<Scenario> = written.iter().map(|(_, s)| s.clone()).collect();
        let bar = search_progress(args.json);
        let found = search(&model, &judged, &validation_scale(&model, &shipped), ACCURACY_TARGET_MM, jobs, &|| bar.inc(1))?;
        bar.finish_and_clear();
        if let Some(c) = &found.chosen {
            physics = delta_twin_core::study::solver_search::at(&physics, c.dt_s, c.substeps, c.pgs_iterations);
            written = scenarios_at(&physics, scale)?;
        }
        Some(found)
    };
    let judged: Vec<Scenario> = written.iter().map(|(_, s)| s.clone()).collect();
    let sizing = size(&model, &judged)?;
    let report = out.join(format!("{name}.report.md"));
    write_bytes(&report, report_text(&design_name, &model, &scale, search.as_ref(), &physics, &sizing).as_bytes())?;
    let result = NewModel { urdf, scenarios: written.into_iter().map(|(p, _)| p).collect(), report, scale, search, physics, sizing };
    if args.json {
        print_json(&result);
    } else {
        print!("{}", report_text(&design_name, &model, &scale, result.search.as_ref(), &result.physics, &result.sizing));
        println!("wrote {}, {} and {}", result.urdf.display(), dir.display(), result.report.display());
    }
    for w in &result.sizing.warnings {
        eprintln!("warning: {w}");
    }
    if let Some(found) = result.search.as_ref().filter(|s| s.chosen.is_none()) {
        eprintln!("warning: {}; the starter scenarios keep the default", no_setting(found));
    }
    Ok(())
}

/// Why the search picked nothing: a run that stopped (a limit of the design crossed) is
/// not a target missed, and the two are told apart.
fn no_setting(found: &SolverSearch) -> String {
    let stopped: Vec<&str> = found.tried.iter().filter_map(|r| r.stopped.as_deref()).collect();
    match stopped.first() {
        Some(first) if stopped.len() == found.tried.len() => format!(
            "every one of the {} solver settings tried stopped before the end, so none could be judged on its closure: \
             the starter scenarios cross a limit of the design (first: {first})",
            found.tried.len()
        ),
        Some(first) => format!(
            "no solver setting on the grid keeps the closure within {} mm; {} of the {} tried stopped before the end (first: {first})",
            found.target_mm,
            stopped.len(),
            found.tried.len()
        ),
        None => format!("no solver setting on the grid keeps the closure within {} mm", found.target_mm),
    }
}

fn capitalized(text: &str) -> String {
    let mut c = text.chars();
    c.next().map_or_else(String::new, |f| f.to_uppercase().chain(c).collect())
}

/// A bar over the grid's settings on a terminal (hidden otherwise, and with `--json`).
pub fn search_progress(json: bool) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if json || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(delta_twin_core::study::solver_search::GRID_SIZE as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("solver search [{bar:40}] {pos}/{len} settings ({elapsed})")
            .expect("a fixed template")
            .progress_chars("=> "),
    );
    bar
}

fn report_text(
    design: &str,
    model: &DeltaModel,
    scale: &StarterScale,
    search: Option<&SolverSearch>,
    physics: &PhysicsConfig,
    s: &Sizing,
) -> String {
    let g = &model.geometry;
    let mut o = format!(
        "# {design}: sizing report\n\n\
         Geometry: R {:.1} mm, r {:.1} mm, upper arm {:.1} mm, forearm {:.1} mm; moving mass {:.3} kg.\n\n\
         ## Workspace\n\n\
         - along the axis, from {:.0} to {:.0} mm about home (work frame z);\n\
         - a circle of {:.0} mm radius at home height, every point reachable within the shoulders' stops;\n\
         - Jacobian condition number {:.2} at home, {:.2} at worst on that circle (the distance from a singularity).\n\n",
        g.base_radius_m * 1e3,
        g.platform_radius_m * 1e3,
        g.upper_arm_m * 1e3,
        g.forearm_m * 1e3,
        model.mechanism.moving_mass_kg(),
        s.workspace.axis_z_mm[0],
        s.workspace.axis_z_mm[1],
        s.workspace.radius_at_home_mm,
        s.workspace.home_condition,
        s.workspace.worst_condition
    );
    o += &format!(
        "## Starter scenarios\n\nThe shipped ones made to this machine: lengths x{:.4}, loads x{:.4}, gains x{:.4}.\n\n",
        scale.length, scale.torque, scale.gains
    );
    o += "## Solver\n\n";
    match search {
        None => o += "Not searched (`--no-search`): the default setting.\n\n",
        Some(found) => {
            match &found.chosen {
                Some(c) => {
                    o += &format!(
                        "The cheapest setting within the {} mm closure target on every starter scenario: dt {} ms, {} substeps x {} PGS \
                         iterations (closure {:.4} mm).\n\n",
                        found.target_mm,
                        c.dt_s * 1e3,
                        c.substeps,
                        c.pgs_iterations,
                        c.closure_mm.unwrap_or(f64::NAN)
                    )
                }
                None => o += &format!("{}.\n\n", capitalized(&no_setting(found))),
            }
            o += "The frontier (each setting better in closure than every cheaper one):\n\n| dt (ms) | substeps x PGS | closure (mm) | real-time factor | meets |\n|---|---|---|---|---|\n";
            for r in &found.frontier {
                o += &format!(
                    "| {} | {} x {} | {:.4} | {:.1} | {} |\n",
                    r.dt_s * 1e3,
                    r.substeps,
                    r.pgs_iterations,
                    r.closure_mm.unwrap_or(f64::NAN),
                    r.real_time_factor,
                    if r.meets_target { "yes" } else { "no" }
                );
            }
            o += "\n";
        }
    }
    o += &format!("Starter scenarios run on dt {} ms, {} x {}.\n\n", physics.dt_s * 1e3, physics.substeps, physics.pgs_iterations);
    let r = &s.ratings;
    o += &format!(
        "## Drivetrain\n\nRatings at the output: {:.2} N m intermittent, {:.2} N m continuous, {:.2} rad/s, drive peak {:.1} A.\n\n\
         | scenario | arm | peak gear torque (N m) | RMS (N m) | peak speed (rad/s) | peak current (A) | at the current limit (s) |\n|---|---|---|---|---|---|---|\n",
        r.intermittent_torque_nm, r.continuous_torque_nm, r.speed_limit_rad_s, r.drive_peak_current_a
    );
    for n in &s.needs {
        for (i, a) in n.arms.iter().enumerate() {
            o += &format!(
                "| {} | {} | {:.2} | {:.2} | {:.2} | {:.1} | {:.3} |\n",
                n.scenario,
                i + 1,
                a.peak_torque_nm,
                a.rms_torque_nm,
                a.peak_speed_rad_s,
                a.peak_current_a,
                a.saturation_time_s
            );
        }
    }
    o += "\n";
    if s.warnings.is_empty() {
        o += "Every need is within the parts' ratings.\n";
    } else {
        o += "Warnings:\n\n";
        for w in &s.warnings {
            o += &format!("- {w}\n");
        }
    }
    o
}
