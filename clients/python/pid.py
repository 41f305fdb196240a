"""The shoulder PID the example masters close around the twin (the FMU, the UDP process
data): one PID per shoulder on the encoder angles, commanding motor voltages.

No gravity feedforward, so it needs an integral term; the integrator stops while the
command is beyond the supply (conditional anti-windup); a 2 ms first-order filter on the
derivative of the measurement."""

import json
import math
import subprocess


def joint_targets(delta_twin, target_mm):
    """The nominal IK of a work-frame target (rad), as a controller on the machine gets it."""
    out = subprocess.run([delta_twin, "kin", "ik", *map(str, target_mm), "--frame", "work", "--json"], check=True, capture_output=True, text=True).stdout
    return [math.radians(t) for t in json.loads(out)["theta_deg"]]


class ShoulderPid:
    def __init__(self, theta_ref, h, kp=80.0, ki=800.0, kd=1.5, supply_v=24.0):
        self.theta_ref, self.h = theta_ref, h
        self.kp, self.ki, self.kd, self.supply_v = kp, ki, kd, supply_v
        self.integral, self.previous, self.rate = [0.0] * 3, None, [0.0] * 3
        self.alpha = h / (0.002 + h)

    def update(self, theta):
        """Voltages (V) from the encoder angles (rad) read at this sample."""
        h = self.h
        if self.previous is not None:
            self.rate = [r + self.alpha * ((a - b) / h - r) for r, a, b in zip(self.rate, theta, self.previous)]
        self.previous = theta
        u = []
        for i in range(3):
            e = self.theta_ref[i] - theta[i]
            v = self.kp * e + self.ki * self.integral[i] - self.kd * self.rate[i]
            if abs(v) < self.supply_v:
                self.integral[i] += e * h
            u.append(v)
        return u
