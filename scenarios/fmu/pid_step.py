"""Close a PID loop around the delta-twin FMU with FMPy and step to the paper's target.

    cargo build --release
    ./target/release/delta-twin export fmu --out out/delta_twin.fmu
    python scenarios/fmu/pid_step.py out/delta_twin.fmu --delta-twin ./target/release/delta-twin

The controller is this script, the plant is the FMU: one PID per shoulder on the
encoder angles, at the communication step (1 kHz), commanding the motor voltages.
The joint targets come from the twin's nominal IK (`delta-twin kin ik`), as a
controller on the real machine would get them; success is judged on the physics
platform (x_mm, y_mm, z_mm), the truth, with the FK figure beside it.

On the motor encoders (the default) the loop cannot see the gear's play and twist:
the platform then stops about 0.2 mm from the target while FK says 0.02 mm;
`--arm-encoders` closes the loop after the play.
The PID has no gravity feedforward, so unlike the paper_step scenario it needs an
integral term; the integrator stops while the command is beyond the supply
(conditional anti-windup). A co-simulation master adds one step of delay: the voltage
set before doStep(t) is held until t + h, computed from the angles read at t.
"""

import argparse
import json
import math
import sys
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

# the PID, shared with the UDP process data's example (clients/python/pid_step_udp.py)
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "clients" / "python"))
from pid import ShoulderPid, joint_targets  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("fmu")
    ap.add_argument("--delta-twin", default="delta-twin", help="the delta-twin binary, for the IK of the target")
    ap.add_argument("--target-mm", nargs=3, type=float, default=[200.0, 150.0, -100.0], help="work frame (the paper's step)")
    ap.add_argument("--duration-s", type=float, default=3.0)
    ap.add_argument("--step-s", type=float, default=1e-3, help="communication step (a whole multiple of the physics step)")
    ap.add_argument("--kp", type=float, default=80.0, help="V/rad")
    ap.add_argument("--ki", type=float, default=800.0, help="V/(rad s)")
    ap.add_argument("--kd", type=float, default=1.5, help="V s/rad")
    ap.add_argument("--supply-v", type=float, default=24.0, help="where the integrator stops")
    ap.add_argument("--arm-encoders", action="store_true", help="close the loop on the arm-side encoders (after the gear's play)")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--trace", action="store_true", help="with --json: the encoder angles after every step")
    args = ap.parse_args()

    theta_ref = joint_targets(args.delta_twin, args.target_mm)
    md = read_model_description(args.fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(args.fmu), modelIdentifier=md.coSimulation.modelIdentifier, instanceName="pid_step")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    if args.arm_encoders:
        fmu.setBoolean([vr["arm_encoders"]], [True])
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()

    theta_vr = [vr[f"theta{i}_deg"] for i in (1, 2, 3)]
    volt_vr = [vr[f"voltage{i}_V"] for i in (1, 2, 3)]
    pos_vr = [vr[n] for n in ("x_mm", "y_mm", "z_mm", "x_fk_mm", "y_fk_mm", "z_fk_mm")]
    h, n = args.step_s, round(args.duration_s / args.step_s)
    pid = ShoulderPid(theta_ref, h, args.kp, args.ki, args.kd, args.supply_v)
    trace, thetas = [], []
    for k in range(n):
        theta = [math.radians(d) for d in fmu.getReal(theta_vr)]
        u = pid.update(theta)
        fmu.setReal(volt_vr, u)
        fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        trace.append(((k + 1) * h, fmu.getReal(pos_vr)))
        thetas.append([math.radians(d) for d in fmu.getReal(theta_vr)])
    fmu.terminate()
    fmu.freeInstance()

    def error_mm(p):
        return math.dist(p, args.target_mm)

    settle_from = args.duration_s - 0.5
    last = [p for t, p in trace if t >= settle_from]
    result = {
        "target_mm": args.target_mm,
        "final_physics_mm": trace[-1][1][:3],
        "final_error_mm": error_mm(trace[-1][1][:3]),
        "max_error_last_0_5_s_mm": max(error_mm(p[:3]) for p in last),
        "max_fk_error_last_0_5_s_mm": max(error_mm(p[3:]) for p in last),
        "time_to_1mm_s": next((t for t, p in trace if all(error_mm(q[:3]) <= 1.0 for s, q in trace if s >= t)), None),
    }
    if args.trace:
        result["trace_theta_rad"] = thetas
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print(f"physics platform at {[round(c, 4) for c in result['final_physics_mm']]} mm, "
              f"{result['final_error_mm']:.4f} mm from the target; within 1 mm from t = {result['time_to_1mm_s']} s; "
              f"worst over the last 0.5 s {result['max_error_last_0_5_s_mm']:.4f} mm (FK {result['max_fk_error_last_0_5_s_mm']:.4f} mm)")


if __name__ == "__main__":
    main()
