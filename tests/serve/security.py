"""Who may do what (asyncua). Prints JSON: for each attempt, "ok" or the status's name.

usage: security.py URL FOLDER TRUSTED_CERT TRUSTED_KEY UNTRUSTED_CERT UNTRUSTED_KEY"""
import asyncio
import json
import sys
from pathlib import Path

from asyncua import Client, ua

from client_common import APP_URI, NAMESPACE, Machine, secured


def outcome(e: Exception) -> str:
    return type(e).__name__


async def attempt(coro):
    try:
        await coro
        return "ok"
    except Exception as e:  # the status's name is the result
        return outcome(e)


async def session(url, cert, key, user, password, body):
    client = await secured(url, Path(cert), Path(key), user, password)
    async with client:
        return await body(Machine(client, await client.get_namespace_index(NAMESPACE)))


async def main(url, cert, key, bad_cert, bad_key):
    out = {}
    probe = Client(url, timeout=10)
    endpoints = await probe.connect_and_get_server_endpoints()
    out["endpoints"] = sorted({f"{e.SecurityPolicyUri.split('#')[-1]}/{e.SecurityMode.name}" for e in endpoints})

    async def reads(m):
        return await m.read("AxesGroup.GroupState")

    out["operator_reads"] = await attempt(session(url, cert, key, "plc", "plc-secret", reads))
    out["wrong_password"] = await attempt(session(url, cert, key, "plc", "not-the-password", reads))
    out["unknown_user"] = await attempt(session(url, cert, key, "mallory", "plc-secret", reads))
    out["untrusted_certificate"] = await attempt(session(url, bad_cert, bad_key, "plc", "plc-secret", reads))

    async def observer(m):
        res = {"read": await attempt(m.read("Delta.Axes.Axis1.ParameterSet.ActualPosition"))}
        res["call"] = await attempt(m.call("MC_GroupEnable"))
        res["write"] = await attempt(m.node("AxesGroup.JetOpen").write_value(ua.DataValue(ua.Variant(True, ua.VariantType.Boolean))))
        return res

    out["observer"] = await session(url, cert, key, "hmi", "hmi-secret", observer)

    async def operator(m):
        res = {"call": await attempt(m.call("MC_GroupEnable"))}
        res["write"] = await attempt(m.node("AxesGroup.JetOpen").write_value(ua.DataValue(ua.Variant(True, ua.VariantType.Boolean))))
        res["jet_after_write"] = await m.read("AxesGroup.JetOpen")
        await m.node("AxesGroup.JetOpen").write_value(ua.DataValue(ua.Variant(False, ua.VariantType.Boolean)))
        await m.call("MC_GroupDisable")
        return res

    out["operator"] = await session(url, cert, key, "plc", "plc-secret", operator)

    # anonymous, without security (only where the server offers it)
    async def anonymous():
        c = Client(url, timeout=10)
        c.application_uri = APP_URI
        async with c:
            m = Machine(c, await c.get_namespace_index(NAMESPACE))
            return {
                "read": await attempt(m.read("AxesGroup.GroupState")),
                "call": await attempt(m.call("MC_GroupEnable")),
                "write": await attempt(m.node("AxesGroup.JetOpen").write_value(ua.DataValue(ua.Variant(True, ua.VariantType.Boolean)))),
            }

    try:
        out["anonymous"] = await anonymous()
    except Exception as e:
        out["anonymous"] = outcome(e)
    print(json.dumps(out))


if __name__ == "__main__":
    asyncio.run(main(*sys.argv[1:6]))
