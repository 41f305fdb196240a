"""The reference Ruckig (pantor/ruckig's Python package) on the moves the twin plans.

Reads JSON on stdin: a list of {current, velocity, acceleration, target, max_velocity,
max_acceleration, max_jerk, times}; writes, for each, the duration and the positions,
velocities and accelerations at the times (relative to the move's start)."""
import json
import sys

from ruckig import InputParameter, Result, Ruckig, Synchronization, Trajectory

out = []
for case in json.load(sys.stdin):
    inp = InputParameter(3)
    inp.synchronization = Synchronization.Phase
    inp.current_position = case["current"]
    inp.current_velocity = case["velocity"]
    inp.current_acceleration = case["acceleration"]
    inp.target_position = case["target"]
    inp.target_velocity = [0.0] * 3
    inp.target_acceleration = [0.0] * 3
    inp.max_velocity = case["max_velocity"]
    inp.max_acceleration = case["max_acceleration"]
    inp.max_jerk = case["max_jerk"]
    traj = Trajectory(3)
    result = Ruckig(3).calculate(inp, traj)
    assert result in (Result.Working, Result.Finished), result
    samples = [traj.at_time(t) for t in case["times"]]
    out.append({
        "duration": traj.duration,
        "position": [list(s[0]) for s in samples],
        "velocity": [list(s[1]) for s in samples],
        "acceleration": [list(s[2]) for s in samples],
    })
json.dump(out, sys.stdout)
