"""Two instances of the FMU in one process, stepped in turn with different inputs,
against a third run alone; then fmi2Reset brings the first back home. Prints JSON."""

import json
import math
import sys

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


def main(fmu_path):
    md = read_model_description(fmu_path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    where = extract(fmu_path)

    def start(name):
        f = FMU2Slave(guid=md.guid, unzipDirectory=where, modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        f.instantiate()
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        f.exitInitializationMode()
        return f

    volts = [vr[f"voltage{i}_V"] for i in (1, 2, 3)]
    pos = [vr[n] for n in ("x_mm", "y_mm", "z_mm", "theta1_deg", "theta2_deg", "theta3_deg")]
    a, b = start("a"), start("b")
    home = a.getReal(pos)
    h = 1e-3
    pattern = lambda k: [6.0 * math.sin(k * 0.01), -3.0, 2.0 * math.cos(k * 0.02)]
    trace_a, trace_b = [], []
    for k in range(400):
        a.setReal(volts, pattern(k))
        b.setReal(volts, [-5.0, 4.0, 1.0])
        a.doStep(k * h, h)
        b.doStep(k * h, h)
        trace_a.append(a.getReal(pos))
        trace_b.append(b.getReal(pos))
    c = start("alone")
    trace_c = []
    for k in range(400):
        c.setReal(volts, pattern(k))
        c.doStep(k * h, h)
        trace_c.append(c.getReal(pos))
    a.reset()
    a.setupExperiment(startTime=0.0)
    a.enterInitializationMode()
    a.exitInitializationMode()
    after_reset = a.getReal(pos)
    for f in (a, b, c):
        f.terminate()
        f.freeInstance()
    print(json.dumps({
        "a_equals_alone": trace_a == trace_c,
        "a_differs_from_b": trace_a[-1] != trace_b[-1],
        "a_moved_mm": math.dist(trace_a[-1][:3], home[:3]),
        "b_moved_mm": math.dist(trace_b[-1][:3], home[:3]),
        "reset_is_home": after_reset == home,
    }))


if __name__ == "__main__":
    main(sys.argv[1])
