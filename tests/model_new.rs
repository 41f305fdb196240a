//! Your own Delta: `model new` makes the shipped URDF from its design file to the byte,
//! makes a desktop and an industrial Delta that pass `validate` at the solver setting its
//! search picked, refuses bad designs naming the key, and a run less accurate than the
//! target warns with the setting that meets it.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_delta-twin"))
}

fn ok(cmd: &mut Command) -> (String, String) {
    let out = cmd.output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(out.status.success(), "{err}");
    (String::from_utf8(out.stdout).unwrap(), err)
}

fn dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("model_new").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn the_shipped_design_makes_the_shipped_urdf_to_the_byte() {
    let out = dir("shipped");
    ok(bin().args(["model", "new"]).arg(common::root().join("models/delta.design.toml")).arg("--out").arg(&out).arg("--no-search"));
    let made = std::fs::read(out.join("delta.urdf")).unwrap();
    let shipped = std::fs::read(common::root().join("models/delta.urdf")).unwrap();
    assert!(made == shipped, "models/delta.design.toml no longer makes models/delta.urdf");
    // the starter scenarios run as written
    for kind in ["step", "disturbance", "cleaning_pass"] {
        assert!(out.join("delta_scenarios").join(format!("{kind}.toml")).is_file(), "{kind}");
    }
    assert!(std::fs::read_to_string(out.join("delta.report.md")).unwrap().contains("## Drivetrain"));
    // and the shipped machine's starter step is the paper's, uncut
    let step: toml::Table = toml::from_str(&std::fs::read_to_string(out.join("delta_scenarios/step.toml")).unwrap()).unwrap();
    let target: Vec<f64> = step["trajectory"]["target_mm"].as_array().unwrap().iter().map(|v| v.as_float().unwrap()).collect();
    assert_eq!(target, [200.0, 150.0, -100.0]);
}

/// `model new` on `design` (with the search), then `validate` at the setting it picked.
fn made_and_validated(design: &Path, name: &str) -> (serde_json::Value, serde_json::Value) {
    let out = dir(name);
    let (made, _) = ok(bin().args(["model", "new"]).arg(design).arg("--out").arg(&out).arg("--json"));
    let made: serde_json::Value = serde_json::from_str(&made).unwrap();
    let chosen = &made["search"]["chosen"];
    assert!(chosen.is_object(), "{name}: the search found no setting within 10 µm: {}", made["search"]);
    let urdf = made["urdf"].as_str().unwrap().to_string();
    let validated = bin()
        .args(["validate", "--model", &urdf, "--json"])
        .args(["--substeps", &chosen["substeps"].to_string(), "--pgs-iterations", &chosen["pgs_iterations"].to_string()])
        .args(["--dt-s", &chosen["dt_s"].to_string()])
        .output()
        .unwrap();
    let report: serde_json::Value =
        serde_json::from_slice(&validated.stdout).unwrap_or_else(|_| panic!("{name}: validate printed no report"));
    (made, report)
}

#[test]
fn three_sizes_pass_validate_at_the_setting_the_search_picked() {
    let designs = [
        ("desktop", common::root().join("models/designs/desktop.design.toml")),
        ("delta", common::root().join("models/delta.design.toml")),
        ("industrial", common::root().join("models/designs/industrial.design.toml")),
    ];
    for (name, design) in designs {
        let (made, report) = made_and_validated(&design, name);
        let check = |k: &str| report["checks"][k]["pass"].as_bool().unwrap_or(false);
        for k in ["max_closure_error_mm", "fk_max_error_mm", "ik_max_error_mm", "statics_max_rel_error"] {
            assert!(check(k), "{name}: {k} = {} at {}", report["checks"][k]["value"], made["search"]["chosen"]);
        }
        // the closed-form dynamics within 5 % of what the physics needs (3.9 / 3.1 / 3.5 %)
        assert!(check("inverse_dynamics_rms_rel_error"), "{name}: {}", report["checks"]["inverse_dynamics_rms_rel_error"]);
        // the frontier: cheaper settings that miss the target, then the one picked
        let frontier = made["search"]["frontier"].as_array().unwrap();
        assert!(frontier.iter().any(|r| r["meets_target"] == false), "{name}: the grid's cheapest settings should miss 10 µm");
    }
}

#[test]
fn a_run_past_the_accuracy_target_warns_with_the_setting_that_meets_it() {
    let out = dir("coarse");
    ok(bin()
        .args(["model", "new"])
        .arg(common::root().join("models/designs/industrial.design.toml"))
        .arg("--out")
        .arg(&out)
        .arg("--no-search"));
    let step = std::fs::read_to_string(out.join("industrial_scenarios/step.toml")).unwrap();
    let at = |substeps: usize, pgs: usize| {
        let text = step
            .replace("substeps = 4\n", &format!("substeps = {substeps}\n"))
            .replace("pgs_iterations = 10\n", &format!("pgs_iterations = {pgs}\n"))
            .replace("compare = [\"pid\", \"fuzzy_pid\"]", "compare = [\"pid\"]");
        let path = out.join(format!("industrial_scenarios/step_{substeps}x{pgs}.toml"));
        std::fs::write(&path, text).unwrap();
        let (json, err) = ok(bin().arg("run").arg(&path).arg("--json"));
        (serde_json::from_str::<serde_json::Value>(&json).unwrap(), err)
    };
    let (coarse, err) = at(2, 1);
    let w = &coarse["accuracy_warning"];
    assert!(w.is_object(), "no warning at 2 x 1: closure {}", coarse["max_closure_error_mm"]);
    assert!(w["closure_mm"].as_f64().unwrap() > 0.01);
    assert!(err.contains("warning:") && err.contains("accuracy target") && err.contains("substeps ="), "{err}");
    // the suggestion is unchecked, and says so
    assert!(err.contains("is an estimate of a setting that meets it") && err.contains("run it to check"), "{err}");
    // the setting it names meets the target
    let (n, p) = (w["suggested_substeps"].as_u64().unwrap() as usize, w["suggested_pgs_iterations"].as_u64().unwrap() as usize);
    let (better, err) = at(n, p);
    assert!(better["accuracy_warning"].is_null() && !err.contains("warning"), "{n} x {p}: {}", better["max_closure_error_mm"]);
    assert!(better["max_closure_error_mm"].as_f64().unwrap() <= 0.01);
}

/// A design with `edit` applied to the shipped one exits 2, naming the key and the reason.
fn refused(name: &str, edit: impl Fn(&str) -> String, key: &str, reason: &str) {
    let d = dir(&format!("bad_{name}"));
    let design = d.join(format!("{name}.design.toml"));
    std::fs::write(&design, edit(&std::fs::read_to_string(common::root().join("models/delta.design.toml")).unwrap())).unwrap();
    let out = bin().args(["model", "new"]).arg(&design).arg("--out").arg(&d).arg("--no-search").output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{name}: {err}");
    assert!(err.contains(&format!("{name}.design.toml")) && err.contains(key) && err.contains(reason), "{name}: {err}");
    assert!(!d.join(format!("{name}.urdf")).exists(), "{name}: a refused design wrote its URDF");
}

#[test]
fn bad_designs_exit_2_naming_the_key() {
    refused("unreachable", |t| t.replace("home_z_mm = -650.0", "home_z_mm = -100.0"), "geometry.home_z_mm", "unreachable");
    refused("short_forearm", |t| t.replace("forearm_mm = 800.0", "forearm_mm = 250.0"), "geometry.forearm_mm", "shorter than needed");
    refused("negative_mass", |t| t.replace("mass_kg = 0.700", "mass_kg = -0.7"), "parts.platform.mass_kg", "must be positive");
    refused("unknown_motor", |t| t.replace("\"maxon RE 40 148867\"", "\"maxon RE 99\""), "drivetrain.motor", "not in the catalogue");
    refused("unknown_key", |t| t.replace("[geometry]\n", "[geometry]\nbase_diameter_mm = 400.0\n"), "geometry", "unknown field");
    refused("shadowing", |t| format!("{t}{}", own_motor("maxon RE 40 148867")), "catalogue", "give yours another");
    // a wall of half the profile or more is a solid bar, or heavier than one
    let walled = |t: &str| t.replacen("mass_kg = 0.216", "wall_mm = 10.0\nmaterial = \"aluminium 6063\"", 1);
    refused("thick_wall", walled, "parts.upper_arm_tube.wall_mm", "under half the profile's smaller side (20 mm)");
    // an own gearhead's figures are checked with its key and line
    let geared = |field: &str, value: &str| {
        let gear = own_gearhead().replacen(&format!("\n{field} = "), &format!("\n{field} = {value}\n# was "), 1);
        move |t: &str| t.replace("gearhead = \"maxon GP 42 C 91:1\"", "gearhead = \"my 55\"") + &gear
    };
    refused("ratio_zero", geared("ratio", "0"), "catalogue.gearheads.my 55.ratio", "its ratio is 1 or more");
    refused("efficiency", geared("efficiency", "1.5"), "catalogue.gearheads.my 55.efficiency", "an efficiency lies in (0, 1]");
    refused(
        "comment",
        |t| t.replace("description = \"Default delta-twin mechanism\"", "description = \"a -- b\""),
        "description",
        "XML comment",
    );
    let long = "x".repeat(3000);
    refused("long", move |t: &str| t.replace("Default delta-twin mechanism", &long), "description", "at most 2000");
    // and a design file is at most 1 MiB, like an input of its kind
    let big = dir("bad_big").join("big.design.toml");
    std::fs::write(&big, " ".repeat(2 * 1024 * 1024)).unwrap();
    let out = bin().args(["model", "new"]).arg(&big).arg("--no-search").output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("big.design.toml") && err.contains("1048576-byte limit"), "{err}");
}

/// A gearhead of one's own, 55:1, under the name "my 55".
fn own_gearhead() -> String {
    "\n[catalogue.gearheads.\"my 55\"]\npart = \"my own 55:1\"\nsource = \"its builder's sheet\"\n\
     stiffness_source = \"its builder's sheet\"\nratio = 55\nefficiency = 0.9\ninertia_kg_m2 = 0.000002\n\
     continuous_torque_nm = 20.0\nintermittent_torque_nm = 30.0\nbacklash_deg = 0.1\ntorsional_stiffness_nm_per_arcmin = 2.0\n"
        .to_string()
}

/// A name with XML's special characters is escaped in the URDF, which then loads; an
/// `--out` that is a file is refused before anything is written.
#[test]
fn xml_characters_are_escaped_and_an_out_file_is_refused() {
    let d = dir("xml_name");
    let design = d.join("xml.design.toml");
    let shipped = std::fs::read_to_string(common::root().join("models/delta.design.toml")).unwrap();
    std::fs::write(&design, shipped.replace("name = \"delta_cleaner\"", "name = \"a\\\"&<b\"")).unwrap();
    ok(bin().args(["model", "new"]).arg(&design).arg("--out").arg(&d).arg("--no-search"));
    let urdf = std::fs::read_to_string(d.join("xml.urdf")).unwrap();
    assert!(urdf.contains("<robot name=\"a&quot;&amp;&lt;b\">"), "escaped");
    ok(bin().args(["model", "--model"]).arg(d.join("xml.urdf")).arg("--json"));
    let file = d.join("a_file");
    std::fs::write(&file, "").unwrap();
    let out = bin().args(["model", "new"]).arg(&design).arg("--out").arg(&file).arg("--no-search").output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("--out") && err.contains("is a file"), "{err}");
}

/// A motor entry of one's own under `name`: the RE 40's figures with a stronger winding.
fn own_motor(name: &str) -> String {
    format!(
        "\n[catalogue.motors.\"{name}\"]\npart = \"my motor\"\nsource = \"my bench\"\nresistance_ohm = 0.25\ninductance_h = 0.00008\n\
         torque_constant_nm_per_a = 0.035\nspeed_constant_rpm_per_v = 273\nrotor_inertia_kg_m2 = 0.0000142\nnominal_current_a = 6.0\n\
         no_load_current_a = 0.14\n"
    )
}

#[test]
fn a_design_may_bring_its_own_parts() {
    let d = dir("own_part");
    let shipped = std::fs::read_to_string(common::root().join("models/delta.design.toml")).unwrap();
    let design = d.join("own.design.toml");
    let text = shipped.replace("motor = \"maxon RE 40 148867\"", "motor = \"my RE 40\"") + &own_motor("my RE 40");
    std::fs::write(&design, text).unwrap();
    ok(bin().args(["model", "new"]).arg(&design).arg("--out").arg(&d).arg("--no-search"));
    let urdf = std::fs::read_to_string(d.join("own.urdf")).unwrap();
    assert!(urdf.contains("part=\"my motor\"") && urdf.contains("torque_constant_nm_per_a=\"0.035\""), "the own motor is in the URDF");
    // and the model it makes loads and knows the motor
    let (summary, _) = ok(bin().args(["model", "--model"]).arg(d.join("own.urdf")).arg("--json"));
    assert!(summary.contains("\"torque_constant_nm_per_a\": 0.035"), "{summary}");
}

/// An industrial Delta of a published geometry (base 330, upper arm 420, forearm 1055,
/// platform 125 mm, its builder's own 55:1, 300 °/s shoulders): its starter step is cut
/// to the design's slower shoulders, and every starter runs on rapier at the setting the
/// search picked, to its end, within the accuracy target.
#[test]
fn a_published_geometry_gets_starters_that_run_on_its_machine() {
    let out = dir("published");
    let (made, _) = ok(bin()
        .args(["model", "new"])
        .arg(common::root().join("models/designs/published.design.toml"))
        .arg("--out")
        .arg(&out)
        .arg("--json"));
    let made: serde_json::Value = serde_json::from_str(&made).unwrap();
    let step = made["scale"]["step"].as_f64().unwrap();
    assert!(step < 1.0, "the step is cut for 300 °/s shoulders: {step}");
    assert!(made["search"]["chosen"].is_object(), "{}", made["search"]);
    let limit = made["sizing"]["ratings"]["speed_limit_rad_s"].as_f64().unwrap();
    for needs in made["sizing"]["needs"].as_array().unwrap() {
        assert!(needs["stopped"].is_null(), "{needs}");
        for arm in needs["arms"].as_array().unwrap() {
            assert!(arm["peak_speed_rad_s"].as_f64().unwrap() <= 0.83 * limit, "{needs}");
        }
    }
    for kind in ["step", "disturbance", "cleaning_pass"] {
        let (json, err) = ok(bin().arg("run").arg(out.join(format!("published_scenarios/{kind}.toml"))).arg("--json"));
        let run: serde_json::Value = serde_json::from_str(&json).unwrap();
        for r in run["results"].as_array().unwrap() {
            assert!(r["aborted"].is_null(), "{kind}: {}", r["aborted"]);
            assert!(r["max_closure_error_mm"].as_f64().unwrap() <= 0.01, "{kind}: {}", r["max_closure_error_mm"]);
        }
        assert!(!err.contains("warning: ") || !err.contains("accuracy target"), "{kind}: {err}");
    }
}
