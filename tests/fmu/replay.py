"""Open-loop replay: feed the voltage commands of a `delta-twin run --csv` (one row per
control sample) into the FMU through FMPy's simulate_fmu, and compare its encoder
angles with the run's. Prints one JSON document."""

import csv
import json
import sys

import numpy as np
from fmpy import simulate_fmu


def main(csv_path, fmu_path, controller):
    rows = [r for r in csv.DictReader(open(csv_path)) if r["controller"] == controller]
    t = np.array([float(r["t_s"]) for r in rows])
    step = float(np.round(t[1] - t[0], 9))
    names = [f"voltage{i}_V" for i in (1, 2, 3)]
    # every input gets a column: the commands, and zero for what the run did not apply
    others = [f"{k}{i}_Nm" for k in ("joint_torque", "load_torque") for i in (1, 2, 3)] + [f"force_{a}_N" for a in "xyz"]
    assert all(float(r[f"disturbance{i}_nm"]) == 0.0 for r in rows for i in (1, 2, 3)), "replay a run without load torques"
    signals = np.zeros(len(rows), dtype=[("time", np.float64)] + [(n, np.float64) for n in names + others])
    signals["time"] = np.arange(len(rows)) * step
    for i, n in enumerate(names):
        signals[n] = [float(r[f"voltage_cmd{i + 1}_v"]) for r in rows]
    outputs = [f"theta{i}_deg" for i in (1, 2, 3)]
    result = simulate_fmu(fmu_path, start_time=0.0, stop_time=signals["time"][-1], step_size=step, output_interval=step, input=signals, output=outputs)
    run = np.array([[float(r[f"theta{i}_deg"]) for i in (1, 2, 3)] for r in rows])
    fmu = np.column_stack([result[o] for o in outputs])
    n = min(len(run), len(fmu))
    err = np.abs(fmu[:n] - run[:n])
    moved = float(np.max(np.abs(run[:n] - run[0])))
    print(json.dumps({"samples": n, "max_error_deg": float(err.max()), "range_deg": moved, "step_s": step}))


if __name__ == "__main__":
    main(*sys.argv[1:4])
