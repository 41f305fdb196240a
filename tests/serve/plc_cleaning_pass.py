"""A PLC's cleaning pass over OPC UA (asyncua): enable, home, then the scenario's motion
program block by block at its sample (MC_MoveLinearAbsolute, SetJet), stepping the
machine in lockstep; prints JSON: the physics platform (mm) every `every` samples.

usage: plc_cleaning_pass.py URL SCENARIO.toml CERT KEY USER PASSWORD EVERY"""
import asyncio
import json
import sys
import tomllib
from pathlib import Path

from asyncua import ua

from client_common import NAMESPACE, Machine, secured

BLOCKS = {"enable": "MC_GroupEnable", "home": "MC_GroupHome", "reset": "MC_GroupReset", "disable": "MC_GroupDisable"}


async def main(url, scenario, cert, key, user, password, every):
    program = tomllib.loads(Path(scenario).read_text())
    dt = 1.0 / program["control"]["rate_hz"]
    duration = program["duration_s"]
    client = await secured(url, Path(cert), Path(key), user, password)
    out = {"samples": [], "refused": []}
    async with client:
        m = Machine(client, await client.get_namespace_index(NAMESPACE))
        sample = 0
        record = lambda k, p: out["samples"].append([k, *p])
        record(0, [await m.read(f"Delta.Platform.Physics{a}") for a in "XYZ"])
        for step in program["trajectory"]["steps"]:
            due = round(step["at_s"] / dt)
            if due > sample:
                sample = await m.step(due - sample)
            block = step["block"]
            buffered = step.get("buffer", "buffered") == "buffered"
            if block in BLOCKS:
                await m.call(BLOCKS[block])
            elif block in ("jet_on", "jet_off"):
                await m.jet(block == "jet_on", buffered)
            elif block == "move_absolute":
                await m.move(step["position_mm"], step["velocity_mm_per_s"], step["acceleration_mm_per_s2"], step["jerk_mm_per_s3"], buffered)
        out["state_after_program"] = await m.read("AxesGroup.GroupState")
        end = round(duration / dt)
        while sample < end:
            n = min(every - sample % every, end - sample)
            sample = await m.step(n)
            if sample % every == 0:
                record(sample, [await m.read(f"Delta.Platform.Physics{a}") for a in "XYZ"])
        out["final_state"] = await m.read("AxesGroup.GroupState")
        out["jet_open"] = await m.read("AxesGroup.JetOpen")
        out["min_z"] = min(s[3] for s in out["samples"])
    print(json.dumps(out))


if __name__ == "__main__":
    a = sys.argv[1:]
    asyncio.run(main(a[0], a[1], a[2], a[3], a[4], a[5], int(a[6])))
