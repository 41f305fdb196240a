"""The cleaning pass as a PLC program runs it, over OPC UA (asyncua), on a twin served
on the wall clock (`delta-twin serve`, docs/commissioning.md):

    enable, home, approach above the lamp, lower to the stand-off, two circles with the
    jet on, retract, home; waiting for each move's end as a PLC waits for Done.

    python clients/python/plc_cleaning_pass.py opc.tcp://127.0.0.1:4840/ \\
        --cert plc.der --key plc.pem --user plc --password ... [--passes 0] [--subscribe-ms 10]

A subscription at --subscribe-ms watches the platform, the axes and the group state, as
an HMI would; --passes 0 repeats forever. Positions are the platform centre's, work
frame, mm (the nozzle tip is 86 mm below it)."""

import argparse
import asyncio
import json
import math
from pathlib import Path

from asyncua import Client, ua
from asyncua.crypto.security_policies import SecurityPolicyBasic256Sha256

NAMESPACE = "urn:delta-twin:machine"
LAMP_XY, RADIUS, ABOVE, LOW = (60.0, -40.0), 60.0, -84.0, -144.0
FAST, CLEAN = (200.0, 2000.0, 40000.0), (200.0, 3000.0, 60000.0)


class Watch:
    """Counts the subscription's notifications and keeps the latest values."""

    def __init__(self):
        self.count, self.latest = 0, {}

    def datachange_notification(self, node, val, data):
        self.count += 1
        self.latest[node.nodeid.Identifier] = val


async def main(args):
    c = Client(args.url, timeout=30)
    c.application_uri = "urn:delta-twin:plc-example"
    c.set_user(args.user)
    c.set_password(args.password)
    await c.set_security(SecurityPolicyBasic256Sha256, args.cert, args.key, mode=ua.MessageSecurityMode.SignAndEncrypt)
    async with c:
        ns = await c.get_namespace_index(NAMESPACE)
        node = lambda s: c.get_node(f"ns={ns};s={s}")
        group = node("AxesGroup")

        async def call(name, *a):
            return await group.call_method(node(f"AxesGroup.{name}"), *a)

        async def heartbeat():
            while True:
                await call("Heartbeat")
                await asyncio.sleep(0.1)

        async def move(p, limits):
            args_ = [ua.Variant(float(x), ua.VariantType.Double) for x in (*p, *limits)]
            await call("MC_MoveLinearAbsolute", *args_, ua.Variant(1, ua.VariantType.UInt32))

        async def done():  # a PLC's wait for Done: the group back in standby
            while await node("AxesGroup.GroupState").read_value() != "GroupStandby":
                await asyncio.sleep(0.01)

        watch = Watch()
        sub = await c.create_subscription(args.subscribe_ms, watch)
        names = ["Delta.Platform.X", "Delta.Platform.Y", "Delta.Platform.Z", "AxesGroup.GroupState", "AxesGroup.Progress"]
        names += [f"Delta.Axes.Axis{i}.ParameterSet.ActualPosition" for i in (1, 2, 3)]
        await sub.subscribe_data_change([node(n) for n in names])
        beat = asyncio.create_task(heartbeat())
        await call("MC_GroupEnable")
        await call("MC_GroupHome")
        await done()
        passes = 0
        while args.passes == 0 or passes < args.passes:
            cx, cy = LAMP_XY
            await move((cx + RADIUS, cy, ABOVE), FAST)
            await move((cx + RADIUS, cy, LOW), FAST)
            await done()
            await call("SetJet", ua.Variant(True, ua.VariantType.Boolean), ua.Variant(0, ua.VariantType.UInt32))
            for k in range(1, 25):
                a = 2 * math.pi * k / 12
                await move((cx + RADIUS * math.cos(a), cy + RADIUS * math.sin(a), LOW), CLEAN)
            await done()
            await call("SetJet", ua.Variant(False, ua.VariantType.Boolean), ua.Variant(0, ua.VariantType.UInt32))
            await move((cx + RADIUS, cy, ABOVE), FAST)
            await move((0.0, 0.0, 0.0), FAST)
            await done()
            passes += 1
            print(json.dumps({"passes": passes, "notifications": watch.count}), flush=True)
        beat.cancel()
        await call("MC_GroupDisable")
        print(json.dumps({"passes": passes, "notifications": watch.count, "state": await node("AxesGroup.GroupState").read_value()}))


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("url")
    ap.add_argument("--cert", required=True)
    ap.add_argument("--key", required=True)
    ap.add_argument("--user", default="plc")
    ap.add_argument("--password", required=True)
    ap.add_argument("--passes", type=int, default=1)
    ap.add_argument("--subscribe-ms", type=float, default=10.0)
    asyncio.run(main(ap.parse_args()))
