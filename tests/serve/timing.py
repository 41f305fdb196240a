"""Subscriptions and the answers' timing (asyncua). Prints JSON.

usage: timing.py MODE URL CERT KEY
  subscribe_lockstep, subscribe_clocked
                  a 10 ms subscription to AxesGroup.Sample over one simulated second
                  (stepped in lockstep, or waited for on the wall clock): how many
                  notifications came, and their source timestamps' spacing
  estop_in_step   one client's Step(60000) runs while a second client calls Heartbeat,
                  reads and calls EmergencyStop: each answer's wall time"""
import asyncio
import json
import sys
import time
from pathlib import Path

from asyncua import ua

from client_common import NAMESPACE, Machine, secured


class Notes:
    def __init__(self):
        self.values, self.stamps = [], []

    def datachange_notification(self, node, value, data):
        self.values.append(value)
        self.stamps.append(data.monitored_item.Value.SourceTimestamp)


async def subscribe(m, lockstep):
    notes = Notes()
    sub = await m.client.create_subscription(ua.CreateSubscriptionParameters(RequestedPublishingInterval=10, RequestedMaxKeepAliveCount=100, RequestedLifetimeCount=1000), notes)
    await sub.subscribe_data_change(m.node("AxesGroup.Sample"), sampling_interval=10, queuesize=100)
    await asyncio.sleep(0.3)
    t0 = await m.read("AxesGroup.SimulatedTime")
    first = len(notes.values)
    if lockstep:
        for _ in range(100):
            await m.step(10)
    else:
        await asyncio.sleep(1.0)
    await asyncio.sleep(0.5)
    t1 = await m.read("AxesGroup.SimulatedTime")
    got = notes.stamps[first:]
    gaps = [(b - a).total_seconds() for a, b in zip(got, got[1:])]
    return {
        "simulated_s": t1 - t0,
        "notifications": len(got),
        "per_simulated_second": len(got) / (t1 - t0),
        "median_gap_s": sorted(gaps)[len(gaps) // 2] if gaps else None,
    }


async def estop_in_step(m, url, cert, key):
    await m.call("MC_GroupEnable")
    await m.move((0.0, 0.0, -80.0), 10.0, 500.0, 10000.0, buffered=False)
    other = await secured(url, Path(cert), Path(key), "plc", "plc-secret")
    async with other:
        o = Machine(other, m.ns)

        async def timed(coro):
            t = time.perf_counter()
            value = await coro
            return time.perf_counter() - t, value

        step = asyncio.create_task(timed(m.step(60000)))
        await asyncio.sleep(0.5)
        running = not step.done()
        heartbeat, _ = await timed(o.call("Heartbeat"))
        read, sample = await timed(o.read("AxesGroup.Sample"))
        estop, _ = await timed(o.call("EmergencyStop"))
        state = await o.read("AxesGroup.GroupState")
        step_s, reached = await step
    return {
        "step_running_when_called": running,
        "heartbeat_s": heartbeat,
        "read_s": read,
        "sample_read_mid_step": sample,
        "estop_s": estop,
        "state_after_estop": state,
        "step_s": step_s,
        "step_reached": reached,
    }


async def main(mode, url, cert, key):
    client = await secured(url, Path(cert), Path(key), "plc", "plc-secret")
    async with client:
        m = Machine(client, await client.get_namespace_index(NAMESPACE))
        if mode == "estop_in_step":
            out = await estop_in_step(m, url, cert, key)
        else:
            out = await subscribe(m, mode == "subscribe_lockstep")
    print(json.dumps(out))


if __name__ == "__main__":
    asyncio.run(main(*sys.argv[1:5]))
