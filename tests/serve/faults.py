"""Stops, refusals and abuse (asyncua). Prints JSON.

usage: faults.py MODE URL CERT KEY
  estop      a move at 300 mm/s, the emergency stop, the time and distance to standstill
  refusals   commands in the wrong state, and their reasons
  fuzz       1000 malformed calls and writes, then a read
  commander  enable, heartbeat, a long move; prints "moving" and heartbeats until killed
  observe    the group's state and error"""
import asyncio
import json
import math
import random
import sys
from pathlib import Path

from asyncua import ua

from client_common import NAMESPACE, Machine, secured


async def physics(m):
    return [await m.read(f"Delta.Platform.Physics{a}") for a in "XYZ"]


async def estop(m):
    await m.call("MC_GroupEnable")
    await m.move((0.0, 0.0, -120.0), 300.0, 3000.0, 60000.0, buffered=False)
    # cruising at 300 mm/s (down) by 0.25 s: the reference's speed, from two samples
    await m.step(250)
    a = await m.read("Delta.Platform.ReferenceZ")
    await m.step(1)
    b = await m.read("Delta.Platform.ReferenceZ")
    speed = (b - a) / 1e-3
    at_stop = await physics(m)
    t_stop = await m.read("AxesGroup.SimulatedTime")
    await m.call("EmergencyStop")
    track, drives, k = [at_stop], [True], 0
    while k < 2000:
        await m.step(1)
        k += 1
        track.append(await physics(m))
        drives.append(await m.read("SafetyState.DrivesOn"))
        if k > 20 and not drives[-1] and math.dist(track[-1], track[-21]) < 0.01:  # under 0.5 mm/s over 20 ms
            break
    # the time to standstill: when the platform came within 0.01 mm of where it ended
    end = track[-1]
    settle = next(i for i, p in enumerate(track) if all(math.dist(q, end) < 0.05 for q in track[i:]))
    out = {
        "speed_mm_s": speed,
        "stop_time_s": settle * 1e-3,
        "stop_distance_mm": math.dist(at_stop, end),
        "state": await m.read("AxesGroup.GroupState"),
        "error_id": await m.read("AxesGroup.ErrorID"),
        "error_text": await m.read("AxesGroup.ErrorText"),
        "emergency_stop": await m.read("SafetyState.EmergencyStop"),
        "t_stop": t_stop,
        # the drives go off at the reference's standstill: the platform's speed then, and
        # how far it sags before the brakes hold it
        "drives_off_s": drives.index(False) * 1e-3,
        "speed_at_drives_off_mm_s": math.dist(track[drives.index(False)], track[drives.index(False) - 1]) / 1e-3,
        "sag_after_drives_off_mm": math.dist(track[drives.index(False)], end),
    }
    await m.step(200)
    out["drives_on_after"] = await m.read("SafetyState.DrivesOn")
    drift = math.dist(end, await physics(m))
    out["drift_with_brakes_mm"] = drift
    out["move_before_reset"] = await refusal(m, m.move((0.0, 0.0, -10.0), 100.0, 1000.0, 20000.0))
    await m.call("MC_GroupReset")
    out["state_after_reset"] = await m.read("AxesGroup.GroupState")
    return out


async def refusal(m, coro):
    try:
        await coro
        return {"status": "ok"}
    except ua.UaStatusCodeError as e:
        return {"status": type(e).__name__, "reason": await m.read("AxesGroup.LastRefusal")}


async def refusals(m):
    out = {"move_disabled": await refusal(m, m.move((10.0, 0.0, 0.0), 100.0, 1000.0, 20000.0))}
    out["home_disabled"] = await refusal(m, m.call("MC_GroupHome"))
    await m.call("MC_GroupEnable")
    out["unreachable"] = await refusal(m, m.move((0.0, 0.0, -900.0), 100.0, 1000.0, 20000.0))
    out["nan"] = await refusal(m, m.move((math.nan, 0.0, 0.0), 100.0, 1000.0, 20000.0))
    out["zero_limit"] = await refusal(m, m.move((10.0, 0.0, 0.0), 0.0, 1000.0, 20000.0))
    out["too_fast"] = await refusal(m, m.move((50.0, 0.0, 0.0), 50000.0, 1000.0, 20000.0))
    out["bad_buffer_mode"] = await refusal(m, m.call("MC_MoveLinearAbsolute", *[ua.Variant(1.0, ua.VariantType.Double)] * 6, ua.Variant(7, ua.VariantType.UInt32)))
    out["no_buffer_mode"] = await refusal(m, m.call("MC_MoveLinearAbsolute", *[ua.Variant(1.0, ua.VariantType.Double)] * 6))
    out["jet_no_buffer_mode"] = await refusal(m, m.call("SetJet", ua.Variant(True, ua.VariantType.Boolean)))
    out["step_no_samples"] = await refusal(m, m.call("Step"))
    out["stop_nan"] = await refusal(m, m.call("MC_GroupStop", ua.Variant(math.nan, ua.VariantType.Double), ua.Variant(1.0, ua.VariantType.Double)))
    out["step_huge"] = await refusal(m, m.step(4294967295))
    await m.move((30.0, 0.0, -20.0), 100.0, 1000.0, 20000.0)
    await m.step(50)
    out["home_moving"] = await refusal(m, m.call("MC_GroupHome"))
    out["disable_moving"] = await refusal(m, m.call("MC_GroupDisable"))
    await m.call("MC_GroupStop", ua.Variant(500.0, ua.VariantType.Double), ua.Variant(10000.0, ua.VariantType.Double))
    out["move_stopping"] = await refusal(m, m.move((0.0, 0.0, 0.0), 100.0, 1000.0, 20000.0))
    await m.step(1000)
    out["state_after_stop"] = await m.read("AxesGroup.GroupState")
    return out


async def fuzz(m):
    rng = random.Random(20261218)
    methods = ["MC_GroupEnable", "MC_GroupDisable", "MC_GroupHome", "MC_GroupReset", "MC_GroupStop", "MC_MoveLinearAbsolute",
               "MC_MoveLinearRelative", "SetJet", "MC_GroupReadActualPosition", "Heartbeat", "Step", "EmergencyStop", "NoSuchMethod"]
    writable = ["AxesGroup.JetOpen", "AxesGroup.GroupState", "Delta.Platform.X", "Delta.Axes.Axis1.ParameterSet.ActualPosition", "AxesGroup.Sample"]

    def value():
        kind = rng.randrange(11)
        if kind == 0:
            return ua.Variant(rng.choice([math.nan, math.inf, -math.inf, 1e308, -1e308, 0.0, -0.0]), ua.VariantType.Double)
        if kind == 1:
            return ua.Variant(rng.uniform(-1e6, 1e6), ua.VariantType.Double)
        if kind == 2:
            return ua.Variant(rng.randrange(0, 2**32), ua.VariantType.UInt32)
        if kind == 3:
            return ua.Variant(rng.randrange(-2**31, 2**31), ua.VariantType.Int32)
        if kind == 4:
            return ua.Variant("x" * rng.randrange(0, 5000), ua.VariantType.String)
        if kind == 5:
            return ua.Variant(rng.random() < 0.5, ua.VariantType.Boolean)
        if kind == 6:
            return ua.Variant([rng.random() for _ in range(rng.randrange(0, 300))], ua.VariantType.Double)
        if kind == 7:
            return ua.Variant(bytes(rng.randrange(256) for _ in range(rng.randrange(0, 2000))), ua.VariantType.ByteString)
        if kind == 8:
            return ua.Variant(None, ua.VariantType.Null)
        if kind == 9:
            return ua.Variant(rng.randrange(0, 3), ua.VariantType.UInt32)
        return ua.Variant(rng.randrange(0, 2**64), ua.VariantType.UInt64)

    counts = {}
    for i in range(1000):
        try:
            if i % 3 == 2:
                await m.node(rng.choice(writable)).write_value(ua.DataValue(value()))
            else:
                name = rng.choice(methods)
                args = [value() for _ in range(rng.randrange(0, 10))]
                if name == "Step":  # a few real steps, never a huge one
                    args = [ua.Variant(rng.randrange(0, 5), ua.VariantType.UInt32)] if rng.random() < 0.5 else args
                    if args and args[0].VariantType == ua.VariantType.UInt32 and args[0].Value > 1000:
                        args = [ua.Variant(3, ua.VariantType.UInt32)]
                await m.call(name, *args)
            counts["ok"] = counts.get("ok", 0) + 1
        except ua.UaStatusCodeError as e:
            counts[type(e).__name__] = counts.get(type(e).__name__, 0) + 1
    return {"outcomes": counts, "state_after": await m.read("AxesGroup.GroupState"), "sample_after": await m.read("AxesGroup.Sample")}


async def commander(m):
    await m.call("MC_GroupEnable")
    await m.call("Heartbeat")
    await m.move((0.0, 0.0, -80.0), 10.0, 500.0, 10000.0, buffered=False)  # 8 s: still moving when killed
    print("moving", flush=True)
    while True:
        await m.call("Heartbeat")
        await asyncio.sleep(0.02)


async def observe(m):
    return {k: await m.read(f"AxesGroup.{k}") for k in ("GroupState", "ErrorID", "ErrorText", "SimulatedTime")} | {
        "drives_on": await m.read("SafetyState.DrivesOn")
    }


async def main(mode, url, cert, key):
    client = await secured(url, Path(cert), Path(key), "plc", "plc-secret")
    async with client:
        m = Machine(client, await client.get_namespace_index(NAMESPACE))
        out = await {"estop": estop, "refusals": refusals, "fuzz": fuzz, "commander": commander, "observe": observe}[mode](m)
    print(json.dumps(out))


if __name__ == "__main__":
    asyncio.run(main(*sys.argv[1:5]))
