//! The twin of one machine: a designed excitation run on a hidden-parameter plant,
//! logged with noise, identifies that plant; the identified twin then follows a held-out
//! log far closer than the nominal one.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_delta-twin"))
}

fn ok(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

/// The hidden machine: every identifiable key off nominal.
const HIDDEN: &str = "
[plant]
upper_arm_mass_scale = [1.08, 0.94, 1.05]
unknown_payload_kg = 0.4
coulomb_friction_scale = [1.3, 0.8, 1.1]
viscous_damping_scale = [1.2, 0.85, 1.1]
static_friction_scale = [1.1, 0.95, 1.05]
stribeck_velocity_scale = [1.2, 0.9, 1.1]
backlash_scale = [1.1, 0.9, 1.2]
gear_stiffness_scale = [0.9, 1.1, 1.05]
torque_constant_scale = [0.95, 1.04, 0.98]
winding_resistance_scale = [1.1, 1.15, 1.05]
";

/// `scenario`'s text as the hidden machine: its deviations, and its motors' windings
/// advanced in 5 µs sub-steps. At the default 50 µs each winding sees the back-EMF of a
/// sub-step's start, which leaves the currents a first-order error: 0.11 / 0.06 / 0.17 %
/// low in the resistances identified from them (6.1 / 2.6 / 9.4 standard errors); at
/// 5 µs 0.015 / 0.008 / 0.030 % (docs/twin-your-machine.md). A log standing for a real
/// machine is written converged.
fn as_hidden_machine(text: &str) -> String {
    as_hidden_machine_at(text, "5e-6")
}

/// The hidden machine with its windings in sub-steps of `contact_step_s`.
fn as_hidden_machine_at(text: &str, contact_step_s: &str) -> String {
    assert!(text.contains("[physics]\n"), "the scenario has a [physics] table");
    format!("{}{HIDDEN}", text.replacen("[physics]\n", &format!("[physics]\ncontact_step_s = {contact_step_s}\n"), 1))
}

/// `scenario`'s text on the analytic engine (the model identification assumes), with the
/// drives' current measured to 1 % of their 30 A full scale and both encoders logged.
fn on_the_machine(text: &str) -> String {
    with_sensors(&text.replacen("[physics]\n", "[physics]\nengine = \"analytic\"\n", 1))
}

/// The same sensors on the scenario's own engine.
fn with_sensors(text: &str) -> String {
    let sensors = match text.contains("encoders = ") {
        true => "current_noise_a = 0.3\n",
        false => "current_noise_a = 0.3\nencoders = [\"motor\", \"arm\"]\n",
    };
    match text.contains("[sensors]\n") {
        true => text.replacen("[sensors]\n", &format!("[sensors]\n{sensors}"), 1),
        false => format!("{text}\n[sensors]\n{sensors}"),
    }
}

/// Every identifiable key of `report` within 3 standard errors of the hidden machine's
/// value (the Stribeck velocities where kept) and within 5 % (the windings and the
/// gears), 10 % (the masses and the Coulomb and static levels) and `friction` (the
/// viscous dampings and Stribeck velocities) of it; the rods' missing inertia, none on
/// the analytic engine, within 3 standard errors of zero.
fn identified_within(report: &serde_json::Value, friction: f64) {
    let keys: [(&str, &[f64], f64); 10] = [
        ("torque_constant_scale", &[0.95, 1.04, 0.98], 0.05),
        ("winding_resistance_scale", &[1.1, 1.15, 1.05], 0.05),
        ("backlash_scale", &[1.1, 0.9, 1.2], 0.05),
        ("gear_stiffness_scale", &[0.9, 1.1, 1.05], 0.05),
        ("upper_arm_mass_scale", &[1.08, 0.94, 1.05], 0.10),
        ("unknown_payload_kg", &[0.4], 0.10),
        ("coulomb_friction_scale", &[1.3, 0.8, 1.1], 0.10),
        ("static_friction_scale", &[1.1, 0.95, 1.05], 0.10),
        ("viscous_damping_scale", &[1.2, 0.85, 1.1], friction),
        ("stribeck_velocity_scale", &[1.2, 0.9, 1.1], friction),
    ];
    for (key, truth, tolerance) in keys {
        if tolerance.is_finite() {
            within(report, key, truth, tolerance);
        }
        within_sigmas(report, key, truth, 3.0);
    }
    let (rods, rods_se) = value(report, "rod_rotational_inertia_kg_m2", None);
    assert!(rods.abs() <= 3.0 * rods_se, "the rods' missing inertia on the analytic engine: {rods} ± {rods_se}");
}

fn value(report: &serde_json::Value, key: &str, arm: Option<usize>) -> (f64, f64) {
    let e = report["identification"]["estimates"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["key"] == key && e["arm"].as_u64().map(|a| a as usize) == arm)
        .unwrap_or_else(|| panic!("{key} {arm:?} not identified"));
    (e["value"].as_f64().unwrap(), e["std_error"].as_f64().unwrap())
}

/// Each arm's (or the machine-wide) estimate of `key` in `report` within `tolerance`
/// (relative) of `truth`.
fn within(report: &serde_json::Value, key: &str, truth: &[f64], tolerance: f64) {
    for (i, t) in truth.iter().enumerate() {
        let arm = (truth.len() == 3).then_some(i + 1);
        let (v, se) = value(report, key, arm);
        assert!((v / t - 1.0).abs() <= tolerance, "{key} {arm:?}: {v} ± {se} against {t} (tolerance {tolerance})");
    }
}

/// Each arm's (or the machine-wide) estimate of `key` within `sigmas` of its standard
/// errors of `truth`; a key the fit left at nominal (`kept: false`, as a Stribeck
/// velocity the data do not pin) is not an estimate.
fn within_sigmas(report: &serde_json::Value, key: &str, truth: &[f64], sigmas: f64) {
    for (i, t) in truth.iter().enumerate() {
        let arm = (truth.len() == 3).then_some(i + 1);
        let e = report["identification"]["estimates"]
            .as_array()
            .unwrap()
            .iter()
            .find(|e| e["key"] == key && e["arm"].as_u64().map(|a| a as usize) == arm)
            .unwrap();
        let (v, se) = (e["value"].as_f64().unwrap(), e["std_error"].as_f64().unwrap());
        assert!(
            !e["kept"].as_bool().unwrap_or(true) || (v - t).abs() <= sigmas * se,
            "{key} {arm:?}: {v} ± {se} against {t} ({:.1} σ)",
            (v - t) / se
        );
    }
}

#[test]
fn a_hidden_machine_is_identified_and_its_twin_follows_a_held_out_log() {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("identify");
    std::fs::create_dir_all(&d).unwrap();
    // the experiment, designed on the nominal model
    let (exc, design) = designed(&d, &[]);
    // the start (every coefficient equal) leaves the gears' torques on one side of their
    // play and pays the penalty; the search ends well conditioned (5.6 measured)
    let (cond, start) = (design["design"]["condition"].as_f64().unwrap(), design["design"]["start_condition"].as_f64().unwrap());
    assert!(start >= 1e6, "the start is penalized: {start}");
    assert!(cond < 10.0, "the search conditions the regressor: {cond}");
    // within half the URDF's 8.5 rad/s, and 70 % of the drives' peak torque (22.5 N m),
    // the rotors' own inertial torque counted (14.6 N m measured)
    assert!(design["design"]["peak_rate_rad_s"].as_f64().unwrap() <= 0.5 * 8.5 + 1e-9);
    assert!(design["design"]["peak_torque_nm"].as_f64().unwrap() <= 0.7 * 22.5 + 1e-9);

    // run on the hidden machine, logged
    let (twin, log, exc_text) = logged_on_the_hidden_machine(&d, &exc, "5e-6");

    // a held-out log: the cleaning pass (without its jet, which the twin's scenario lacks)
    let pass = std::fs::read_to_string(common::root().join("scenarios/cleaning_pass.toml")).unwrap();
    let pass = pass[..pass.find("[[disturbances]]").unwrap()].to_string() + &pass[pass.find("[outputs]").unwrap()..];
    let pass = pass.replace("compare = [\"pid\", \"fuzzy_pid\"]", "compare = [\"pid\"]");
    let pass = as_hidden_machine(&format!("model = \"{}\"\n{}", common::root().join("models/delta.urdf").display(), on_the_machine(&pass)));
    let held = d.join("held_out.toml");
    std::fs::write(&held, pass).unwrap();
    let held_log = d.join("held_out.csv");
    ok(bin().arg("run").arg(&held).arg("--log").arg(&held_log));

    let machine = d.join("machine.toml");
    let report: serde_json::Value = serde_json::from_str(&ok(bin()
        .arg("identify")
        .arg(&log)
        .arg("--scenario")
        .arg(&twin)
        .arg("--out")
        .arg(&machine)
        .arg("--validate")
        .arg(&held_log)
        .arg("--json")))
    .unwrap();

    // the viscous dampings and Stribeck velocities are known to 7–9 % and 7–15 % (one
    // standard error) from this 190 s experiment at this current noise, so their 10 % is
    // met on a longer one (below), not on every draw of this one
    identified_within(&report, f64::INFINITY);

    let v = &report["validation"];
    let (nominal, identified) = (v["nominal_rms_deg"].as_f64().unwrap(), v["identified_rms_deg"].as_f64().unwrap());
    assert!(identified * 5.0 <= nominal, "free run on the held-out log: nominal {nominal}°, identified {identified}°");

    // the output-error refinement on the same log: the simulations follow the log more
    // closely than the least squares' machine, the refined twin follows the held-out log
    // no worse, and the keys stay within their bounds (measured: cost 8.16 -> 5.71 noise
    // units, the held-out free run 0.00697° -> 0.00667°, masses within 0.3 %)
    let refined: serde_json::Value = serde_json::from_str(&ok(bin()
        .arg("identify")
        .arg(&log)
        .arg("--scenario")
        .arg(&twin)
        .arg("--out")
        .arg(d.join("machine_refined.toml"))
        .arg("--validate")
        .arg(&held_log)
        .args(["--refine", "--json"])))
    .unwrap();
    let r = &refined["identification"]["refinement"];
    assert!(r["kept"].as_bool().unwrap() && r["cost"].as_f64().unwrap() < r["start_cost"].as_f64().unwrap(), "{r}");
    let on_held_out = refined["validation"]["identified_rms_deg"].as_f64().unwrap();
    assert!(on_held_out <= identified, "held-out free run: refined {on_held_out}°, least squares {identified}°");
    within(&refined, "backlash_scale", &[1.1, 0.9, 1.2], 0.05);
    within(&refined, "gear_stiffness_scale", &[0.9, 1.1, 1.05], 0.05);
    within(&refined, "upper_arm_mass_scale", &[1.08, 0.94, 1.05], 0.03);
    within(&refined, "unknown_payload_kg", &[0.4], 0.03);

    // the identified machine is a plant a scenario loads, and one key twice is refused
    let both = d.join("both.toml");
    std::fs::write(&both, format!("machine = \"{}\"\n{exc_text}\n[plant]\nbacklash_scale = 2.0\n", machine.display())).unwrap();
    let out = bin().arg("run").arg(&both).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("plant.backlash_scale") && err.contains("machine file"), "{err}");

    // the identified machine as the controllers' model, on the hidden machine: the paper
    // step's feedforward (statics, with Ki = 0) then carries the true load
    let step = std::fs::read_to_string(common::root().join("scenarios/paper_step.toml")).unwrap();
    let step = as_hidden_machine(&format!("model = \"{}\"\n{}", common::root().join("models/delta.urdf").display(), on_the_machine(&step)));
    let step = step.replace("compare = [\"pid\", \"fuzzy_pid\"]", "compare = [\"pid\"]");
    let errors = |text: String, name: &str| -> Vec<(f64, f64)> {
        let path = d.join(name);
        std::fs::write(&path, text).unwrap();
        let r: serde_json::Value = serde_json::from_str(&ok(bin().arg("run").arg(&path).arg("--json"))).unwrap();
        let axes = &r["results"][0]["physics_axes"];
        ["x", "y", "z"].iter().map(|a| (axes[*a]["steady_state_error_mm"].as_f64().unwrap(), axes[*a]["iae"].as_f64().unwrap())).collect()
    };
    let nominal = errors(step.clone(), "step_nominal.toml");
    let informed = errors(format!("nominal_machine = \"{}\"\n{step}", machine.display()), "step_identified.toml");
    for (axis, (n, i)) in nominal.iter().zip(&informed).enumerate() {
        assert!(
            i.0.abs() < 0.6 * n.0.abs(),
            "axis {axis}: steady-state error {} mm on the identified model, {} mm on the nominal",
            i.0,
            n.0
        );
        assert!(i.1 < n.1, "axis {axis}: IAE {} on the identified model, {} on the nominal", i.1, n.1);
    }

    // a sweep's sample of a scenario naming the machine relatively runs from elsewhere
    let without_plant = &step[..step.find("[plant]").unwrap()];
    let sweep_file = d.join("sweep_on_machine.toml");
    std::fs::write(
        &sweep_file,
        format!("machine = \"machine.toml\"\n{without_plant}\n[uncertainty]\nencoder_noise_counts = {{ uniform = [0.0, 1.0] }}\n[goals]\nsettling_time_s = {{ max = 1.0 }}\n"),
    )
    .unwrap();
    let elsewhere = d.join("elsewhere");
    ok(bin().arg("sweep").arg(&sweep_file).args(["--samples", "2", "--sample", "0", "--out"]).arg(&elsewhere));
    ok(bin().arg("run").arg(elsewhere.join("sample_0.toml")));

    // tuned on the identified machine against tuned on the nominal one, on the paper's three
    // experiments at the shipped budget, each judged by its cost on the true (hidden) machine
    let (on_nominal, on_identified) = tuned_costs(&d, &machine);
    eprintln!("the tuned PID's cost on the true machine: tuned on the nominal {on_nominal:.4}, on the identified {on_identified:.4}");
    assert!(on_identified < on_nominal, "cost on the true machine: tuned on the identified {on_identified}, on the nominal {on_nominal}");

    // a log shorter than the experiment is refused
    let text = std::fs::read_to_string(&log).unwrap();
    let short = d.join("short.csv");
    std::fs::write(&short, text.lines().take(30_000).collect::<Vec<_>>().join("\n") + "\n").unwrap();
    short_is_refused(&short, &twin);
}

/// The friction's 10 %, on the same design run longer: 400 periods and eight rounds of
/// slow sweeps (2 984 s), with the machine's windings at 1 µs (at 5 µs their sub-step
/// error, −0.01 % in the resistances, is 1.5–2 standard errors at this length). Every
/// key comes back within 3 σ and its tolerance, the viscous dampings and the Stribeck
/// velocities within 10 % among them (measured: viscous +3.4 / −3.6 / −0.2 %, σ 2.6–3.4 %;
/// Stribeck −0.9 / −0.7 / +1.1 %, σ 1.3–3.7 %; the largest z the resistance 3's −2.7).
#[test]
fn fifty_minutes_of_experiment_pin_the_friction_within_ten_per_cent() {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("identify_long");
    std::fs::create_dir_all(&d).unwrap();
    let (exc, design) = designed(&d, &["--periods", "400", "--slow-sweeps", "8"]);
    assert_eq!(design["duration_s"].as_f64().unwrap(), 2984.0);
    let (twin, log, _) = logged_on_the_hidden_machine(&d, &exc, "1e-6");
    let report = identified(&log, &twin, &d.join("machine.toml"));
    // the log is 1.4 GB
    std::fs::remove_file(&log).unwrap();
    identified_within(&report, 0.10);
}

/// The PID tuned (budget 200, seed 1, as `scenarios/tune_paper.toml` ships) on the paper's
/// step, disturbance and sine on the nominal machine and on the identified one, each
/// tune's best judged on the hidden machine with the same cost: (nominal, identified).
fn tuned_costs(d: &Path, machine: &Path) -> (f64, f64) {
    use delta_twin_core::sim::CancelToken;
    use delta_twin_core::study::tune::{optimize, Tuning};
    let experiments = ["paper_step", "paper_disturbance", "paper_sine"];
    for e in experiments {
        let text = std::fs::read_to_string(common::root().join(format!("scenarios/{e}.toml"))).unwrap();
        let text = format!("model = \"{}\"\n{}", common::root().join("models/delta.urdf").display(), on_the_machine(&text))
            .replace("compare = [\"pid\", \"fuzzy_pid\"]", "compare = [\"pid\"]");
        std::fs::write(d.join(format!("tune_{e}_nominal.toml")), &text).unwrap();
        std::fs::write(d.join(format!("tune_{e}_identified.toml")), format!("machine = \"{}\"\n{text}", machine.display())).unwrap();
        std::fs::write(d.join(format!("tune_{e}_true.toml")), as_hidden_machine(&text)).unwrap();
    }
    let paper = std::fs::read_to_string(common::root().join("scenarios/tune_paper.toml")).unwrap();
    let tune_file = |on: &str| {
        let names: Vec<String> = experiments.iter().map(|e| format!("\"tune_{e}_{on}.toml\"")).collect();
        let text = paper
            .replace(
                "scenarios = [\"paper_step.toml\", \"paper_disturbance.toml\", \"paper_sine.toml\"]",
                &format!("scenarios = [{}]", names.join(", ")),
            )
            .replace("search_physics = { substeps = 2, pgs_iterations = 1 }\n", "")
            .replace("finalists = 3", "finalists = 1");
        let path = d.join(format!("tune_{on}.toml"));
        std::fs::write(&path, format!("model = \"{}\"\n{text}", common::root().join("models/delta.urdf").display())).unwrap();
        Tuning::load(&path, "pid", None, 1).unwrap()
    };
    let judge = tune_file("true");
    let best_on = |t: &Tuning| {
        let start = t.space.unit_of(&t.base);
        let history = optimize(&start, 200, 1, 2, &CancelToken::default(), &|u: &[f64]| t.cost(&t.space.values(u), false), |_| {}).unwrap();
        let best = history.iter().min_by(|a, b| a.cost.total_cmp(&b.cost)).unwrap();
        judge.cost(&t.space.values(&best.unit), false)
    };
    (best_on(&tune_file("nominal")), best_on(&tune_file("identified")))
}

/// The same hidden machine on rapier, whose rods are real bodies: the closed form leaves
/// their rotational inertia out, and the mechanism's fit takes it as a column of its own
/// (`kinematics/rod_rotation.rs`), so the masses stay true. Measured: the rods' column
/// −0.0088 ± 0.0003 kg m² against the URDF's −0.00939, the masses within 0.7 % and the
/// payload within 0.9 % (without the column: +6 … +9 % and −12 %).
#[test]
fn on_rapier_the_rods_inertia_comes_back_and_the_masses_stay_true() {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("identify_rapier");
    std::fs::create_dir_all(&d).unwrap();
    let exc = d.join("excitation.toml");
    ok(bin()
        .args(["identify", "design"])
        .arg(common::root().join("scenarios/paper_step.toml"))
        .arg("--out")
        .arg(&exc)
        .args(["--budget", "800"]));
    let text = with_sensors(&std::fs::read_to_string(&exc).unwrap());
    let (twin, hidden, log) = (d.join("twin.toml"), d.join("hidden.toml"), d.join("excitation.csv"));
    std::fs::write(&twin, &text).unwrap();
    std::fs::write(&hidden, format!("{text}{HIDDEN}")).unwrap();
    ok(bin().arg("run").arg(&hidden).arg("--log").arg(&log));
    let report = identified(&log, &twin, &d.join("m.toml"));
    // the URDF's rods (models/delta.urdf): 0.074 kg over 0.8 m, 0.00714706 kg m² about
    // their cross axes, split evenly by the lever rule (m L²/4 each), two a parallelogram
    let urdf = 2.0 * (0.00714706266666667 - 0.074 * 0.8 * 0.8 / 4.0);
    let (rods, se) = value(&report, "rod_rotational_inertia_kg_m2", None);
    assert!((rods / urdf - 1.0).abs() <= 0.10, "the rods' missing inertia {rods} ± {se} against the URDF's {urdf}");
    within(&report, "upper_arm_mass_scale", &[1.08, 0.94, 1.05], 0.10);
    within(&report, "unknown_payload_kg", &[0.4], 0.10);
    within(&report, "torque_constant_scale", &[0.95, 1.04, 0.98], 0.05);
    within(&report, "backlash_scale", &[1.1, 0.9, 1.2], 0.05);
    within(&report, "gear_stiffness_scale", &[0.9, 1.1, 1.05], 0.05);
}

/// `identify design` of the paper step (budget 800, seed 1) with `more` arguments, into
/// `d`: the experiment's file and the command's report.
fn designed(d: &Path, more: &[&str]) -> (PathBuf, serde_json::Value) {
    let exc = d.join("excitation.toml");
    let out = ok(bin()
        .args(["identify", "design"])
        .arg(common::root().join("scenarios/paper_step.toml"))
        .arg("--out")
        .arg(&exc)
        .args(["--budget", "800", "--json"])
        .args(more));
    (exc, serde_json::from_str(&out).unwrap())
}

/// The experiment `exc` as the twin runs it (`on_the_machine`), and run on the hidden
/// machine with its windings at `contact_step_s`, logged: (the twin's file, the log, the
/// twin's text).
fn logged_on_the_hidden_machine(d: &Path, exc: &Path, contact_step_s: &str) -> (PathBuf, PathBuf, String) {
    let exc_text = on_the_machine(&std::fs::read_to_string(exc).unwrap());
    let twin = d.join("excitation_twin.toml");
    std::fs::write(&twin, &exc_text).unwrap();
    let hidden = d.join("hidden.toml");
    std::fs::write(&hidden, as_hidden_machine_at(&exc_text, contact_step_s)).unwrap();
    let log = d.join("excitation.csv");
    ok(bin().arg("run").arg(&hidden).arg("--log").arg(&log));
    (twin, log, exc_text)
}

/// `identify LOG --scenario SCENARIO --out OUT --json`'s report.
fn identified(log: &Path, scenario: &Path, out: &Path) -> serde_json::Value {
    serde_json::from_str(&ok(bin().arg("identify").arg(log).arg("--scenario").arg(scenario).arg("--out").arg(out).arg("--json"))).unwrap()
}

fn short_is_refused(short: &Path, scenario: &Path) {
    let out =
        bin().arg("identify").arg(short).arg("--scenario").arg(scenario).arg("--out").arg(short.with_extension("toml")).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("short.csv") && err.contains("column `t_s`") && err.contains("shorter than the experiment"), "{err}");
}

/// The study over the shipped spread: plant i follows from (file, seed, i), whatever the
/// thread count; every plant is identified against its own truth.
#[test]
fn the_study_does_not_depend_on_the_job_count() {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("identify_study");
    std::fs::create_dir_all(&d).unwrap();
    let text = std::fs::read_to_string(common::root().join("scenarios/identify/excitation.toml")).unwrap();
    let text = text
        .replace("model = \"../../models/delta.urdf\"", &format!("model = \"{}\"", common::root().join("models/delta.urdf").display()))
        .replacen("[physics]\n", "[physics]\nengine = \"analytic\"\n", 1);
    let file = d.join("excitation.toml");
    std::fs::write(&file, text).unwrap();
    let study = |jobs: &str| -> serde_json::Value {
        let out = d.join(format!("jobs{jobs}"));
        let r: serde_json::Value = serde_json::from_str(&ok(bin()
            .args(["identify", "study"])
            .arg(&file)
            .args(["--plants", "3", "--jobs", jobs, "--json", "--out"])
            .arg(&out)))
        .unwrap();
        assert!(out.join("identify_study.png").exists());
        r["study"].clone()
    };
    let (one, two) = (study("1"), study("2"));
    assert_eq!(one, two, "the study depends on the thread count");
    // plant 1 written as a plain scenario replays: run and logged, then identified, it
    // gives the study's estimates to the bit
    let out = d.join("sample");
    ok(bin().args(["identify", "study"]).arg(&file).args(["--plants", "3", "--sample", "1", "--out"]).arg(&out));
    let plant = out.join("plant_1.toml");
    let log = out.join("plant_1.csv");
    ok(bin().arg("run").arg(&plant).arg("--log").arg(&log));
    let again = identified(&log, &plant, &out.join("m.toml"));
    let replayed: Vec<&serde_json::Value> = again["identification"]["estimates"].as_array().unwrap().iter().collect();
    let studied: Vec<&serde_json::Value> = one["plants"][1]["estimates"].as_array().unwrap().iter().map(|e| &e[0]).collect();
    assert_eq!(replayed, studied, "plant 1 of the study does not replay");
    let plants = one["plants"].as_array().unwrap();
    assert_eq!(plants.len(), 3);
    for p in plants {
        assert!(p["error"].is_null(), "{p}");
        // the torque constants come back within 1 % on every plant of the spread
        for (e, truth) in p["estimates"].as_array().unwrap().iter().map(|e| (&e[0], e[1].as_f64().unwrap())) {
            if e["key"] == "torque_constant_scale" {
                assert!((e["value"].as_f64().unwrap() / truth - 1.0).abs() < 0.01, "{e} against {truth}");
            }
        }
    }
}
