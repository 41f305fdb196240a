#!/usr/bin/env python3
"""The design study of docs/controllers.md ("What meets the paper's goals").

Every built-in controller with motor-side, arm-side and both encoders (the dual loop
needs both; a single-loop law on both reads the arm's, which is "arm"), on the GP 42 C's
1 degree of play and on a reduced-backlash gear (0.3 degree: the middle of the 0.15-0.5
degree average backlash maxon quotes for its backlash-reduced planetary design, the
GP 32 BZ; the GP 42 C's stiffness and ratings are kept, so only the play changes). Each
configuration is tuned at one budget on controllers_disturbance.toml's cost (chatter
priced) from the file's own values, swept over its 100 plants and judged by the paper's
goals; the tune's comparison.md has the paper's three experiments, and the jet's
reversal is run with the tuned controller on the same machine.

    python3 scenarios/design/run.py [OUT]    (default out/design; about 15 minutes on 2 cores)

Needs tomli_w (pip install tomli_w) and a built `delta-twin` (DELTA_TWIN, default
target/release/delta-twin).
"""
import json, os, subprocess, sys, tomllib
from pathlib import Path

import tomli_w

ROOT = Path(__file__).resolve().parents[2]
OUT = Path(sys.argv[1] if len(sys.argv) > 1 else ROOT / "out/design")
BIN = os.environ.get("DELTA_TWIN", str(ROOT / "target/release/delta-twin"))
BUDGET = os.environ.get("BUDGET", "200")
KINDS = ["pid", "fuzzy_pid", "computed_torque", "adrc", "dual_loop"]
GEARS = {"standard": 1.0, "reduced": 0.3}
DUAL_LOOP_DEFAULTS = {"velocity_bandwidth_hz": 8.0, "velocity_integral_hz": 2.0, "position_bandwidth_hz": 2.0, "rate_filter_s": 0.002}


def load(name):
    with open(ROOT / "scenarios" / name, "rb") as f:
        return tomllib.load(f)


def machine(doc, setup, backlash):
    """`doc` on the study's machine: its encoders and its gear's play."""
    doc["model"] = str(ROOT / "models/delta.urdf")
    sensors = doc.setdefault("sensors", {})
    sensors["encoder_location"] = "motor" if setup == "motor" else "arm"
    sensors["encoders"] = ["motor", "arm"] if setup == "both" else [sensors["encoder_location"]]
    doc.setdefault("plant", {})["backlash_scale"] = backlash
    return doc


def cli(*args, out):
    with open(out, "w") as f:
        subprocess.run([BIN, *args], check=True, stdout=f, cwd=ROOT)


for gear, backlash in GEARS.items():
    for setup in ["motor", "arm", "both"]:
        for kind in KINDS:
            if (kind == "dual_loop") != (setup == "both"):
                continue
            name = f"{kind}_{setup}_{gear}"
            d = OUT / name
            d.mkdir(parents=True, exist_ok=True)
            doc = machine(load("controllers_disturbance.toml"), setup, backlash)
            doc["name"], doc["compare"] = name, [kind]
            if kind == "dual_loop":
                doc.setdefault("controller", {})["dual_loop"] = dict(DUAL_LOOP_DEFAULTS)
            (d / "scenario.toml").write_text(tomli_w.dumps(doc))
            cli("tune", str(d / "scenario.toml"), "--controller", kind, "--budget", BUDGET, "--seed", "1", "--jobs", "2",
                "--out", str(d / "tune"), "--json", out=d / "tune.json")
            cli("sweep", str(d / "tune/best.toml"), "--samples", "100", "--seed", "1", "--jobs", "2", "--out", str(d / "sweep"),
                "--json", out=d / "sweep.json")
            with open(d / "tune/best.toml", "rb") as f:
                tuned = tomllib.load(f)["controller"][kind]
            jet = machine(load("jet_reversal.toml"), setup, backlash)
            jet["compare"] = [kind]
            jet["controller"] = {kind: tuned}
            (d / "jet.toml").write_text(tomli_w.dumps(jet))
            cli("run", str(d / "jet.toml"), "--json", "--csv", str(d / "jet.csv"), out=d / "jet.json")
            print(name, "done", flush=True)
