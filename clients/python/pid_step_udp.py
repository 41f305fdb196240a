"""The paper's step with a PID written in Python, closing the loop over delta-twin's UDP
process data, as a servo controller on the wire would:

    delta-twin serve scenarios/paper_step.toml --process-data-port 50000 --lockstep &
    python clients/python/pid_step_udp.py --port 50000 --delta-twin ./target/release/delta-twin

The same PID as scenarios/fmu/pid_step.py (clients/python/pid.py). In lockstep each
exchange is one control sample, so the run is deterministic; on the wall clock the
twin runs at 1 kHz and this script must keep up (Python's does, just)."""

import argparse
import json
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from delta_twin_pd import ENABLE, HOLD, ProcessData  # noqa: E402
from pid import ShoulderPid, joint_targets  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--host", default="127.0.0.1")
    ap.add_argument("--port", type=int, required=True)
    ap.add_argument("--delta-twin", default="delta-twin")
    ap.add_argument("--target-mm", nargs=3, type=float, default=[200.0, 150.0, -100.0])
    ap.add_argument("--duration-s", type=float, default=3.0)
    ap.add_argument("--step-s", type=float, default=1e-3)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()

    pid = ShoulderPid(joint_targets(args.delta_twin, args.target_mm), args.step_s)
    pd = ProcessData(args.host, args.port)
    state = pd.exchange([0.0] * 3, ENABLE | HOLD)  # enable the drives, read the encoders at t = 0
    trace = []
    for _ in range(round(args.duration_s / args.step_s)):
        u = pid.update(list(state.theta_rad))
        state = pd.exchange(u)
        trace.append((state.t_s, list(state.theta_rad), state.drives_on))
    pd.close()
    result = {
        "samples": len(trace),
        "final_t_s": trace[-1][0],
        "final_theta_deg": [math.degrees(x) for x in trace[-1][1]],
        "theta_ref_deg": [math.degrees(x) for x in pid.theta_ref],
        "drives_on": trace[-1][2],
        "trace_theta_rad": [t[1] for t in trace],
    }
    print(json.dumps(result if args.json else {k: v for k, v in result.items() if k != "trace_theta_rad"}))


if __name__ == "__main__":
    main()
