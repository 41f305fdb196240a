//! The house rules, checked on the sources: the core library's rooms import only the
//! rooms below them (no cycles, no upward imports), and the core depends on no
//! command-line, recording or plotting crate.

mod common;

use std::path::{Path, PathBuf};

/// The core's rooms from the bottom up: each may import only those before it. The
/// reference (signals) sits below the controllers, which read it, as in the loop's chain.
/// Reading an input file and reading a fixed-length array sit at the bottom with the
/// error: the URDF loader and every config type use them.
/// The axes group (motion) reads the reference's types and sits below the controllers.
const ROOMS: [&str; 15] = [
    "error",
    "input_file",
    "fixed_array",
    "robot",
    "kinematics",
    "model",
    "plant",
    "signals",
    "motion",
    "control",
    "config",
    "machine_log",
    "sim",
    "study",
    "fmi",
];

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The code of a file without comments and without its test module.
fn code(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    let text = text.split("#[cfg(test)]").next().unwrap_or_default();
    text.lines().map(|l| l.split("//").next().unwrap_or_default()).collect::<Vec<_>>().join("\n")
}

/// The rooms `code` names through `crate::…`.
fn rooms_named(code: &str) -> Vec<&'static str> {
    let mut out = Vec::new();
    for (at, _) in code.match_indices("crate::") {
        let rest = &code[at + "crate::".len()..];
        let name: String = rest.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
        let room = match name.as_str() {
            "Error" | "Result" => "error",
            "DeltaModel" | "DEFAULT_MODEL" => "model",
            "read_bytes" | "read_text" | "MAX_INPUT_BYTES" => "input_file",
            other => match ROOMS.iter().find(|r| **r == other) {
                Some(r) => r,
                None => continue,
            },
        };
        if !out.contains(&room) {
            out.push(room);
        }
    }
    out
}

#[test]
fn core_rooms_import_only_the_rooms_below_them() {
    let src = common::root().join("crates/core/src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    assert!(files.len() > 40, "{} source files", files.len());
    let mut checked = 0;
    for f in &files {
        let rel = f.strip_prefix(&src).unwrap();
        let first = rel.components().next().unwrap().as_os_str().to_string_lossy().trim_end_matches(".rs").to_string();
        if first == "lib" {
            continue;
        }
        let room = ROOMS.iter().position(|r| *r == first).unwrap_or_else(|| panic!("{}: not in a known room", rel.display()));
        for named in rooms_named(&code(f)) {
            let other = ROOMS.iter().position(|r| *r == named).unwrap();
            assert!(other <= room, "{} (room `{}`) imports the higher room `{named}`", rel.display(), ROOMS[room]);
        }
        checked += 1;
    }
    assert!(checked > 40);
}

#[test]
fn the_core_depends_on_no_cli_recording_or_plotting_crate() {
    let root = common::root();
    let manifest = std::fs::read_to_string(root.join("crates/core/Cargo.toml")).unwrap();
    let mut files = Vec::new();
    sources(&root.join("crates/core/src"), &mut files);
    // nor any async runtime or protocol stack: those live in crates/serve
    for krate in ["clap", "rerun", "re_sdk", "plotters", "indicatif", "signal-hook", "signal_hook", "tokio", "async-opcua", "opcua"] {
        assert!(!manifest.lines().any(|l| l.trim_start().starts_with(krate)), "crates/core/Cargo.toml depends on {krate}");
        for f in &files {
            assert!(!code(f).contains(&format!("{krate}::")), "{} uses {krate}", f.display());
        }
    }
    // and only the FMU crate is a shared library
    for manifest in ["Cargo.toml", "crates/core/Cargo.toml"] {
        assert!(!std::fs::read_to_string(root.join(manifest)).unwrap().contains("cdylib"), "{manifest}");
    }
    assert!(std::fs::read_to_string(root.join("crates/fmu/Cargo.toml")).unwrap().contains("crate-type = [\"cdylib\"]"));
}
