"""A second, independent client stack: o6 (open62541). Browses the model from Objects,
reads ActualPosition, runs one move in lockstep. Prints JSON.

usage: o6_client.py URL CERT KEY SERVER_CERT"""
import json
import sys

import o6

NAMESPACE = "urn:delta-twin:machine"


def main(url, cert, key, server_cert):
    client = o6.Client(url, certificate=cert, privateKey=key, trustList=[server_cert], securityMode=3, securityPolicy="http://opcfoundation.org/UA/SecurityPolicy#Basic256Sha256",
                       applicationUri="urn:delta-twin:test-client", username="plc", password="plc-secret")
    client.connect(createDefaultSubscription=False)
    try:
        ns = list(client.read("i=2255")).index(NAMESPACE)  # Server.NamespaceArray
        # browse: Objects → DeviceSet → MotionDeviceSystem → MotionDevices → Delta → Axes
        path, node = [], "i=85"
        for name in ["DeviceSet", "MotionDeviceSystem", "MotionDevices", "Delta", "Axes", "Axis1", "ParameterSet", "ActualPosition"]:
            refs = client.browse(node, resultMask=o6.ns.ns0.datatypes.BrowseResultMask.ALL)
            hit = next(r for r in refs if r.browseName.name == name)
            node = hit.nodeId
            path.append(name)
        before = client.read(node)
        group = f"ns={ns};s=AxesGroup"
        call = lambda m, args=[]: client.call(group, f"ns={ns};s=AxesGroup.{m}", args)
        results = {"enable": str(call("MC_GroupEnable")[0])}
        move = call("MC_MoveLinearAbsolute", [o6.Double(0.0), o6.Double(30.0), o6.Double(-40.0), o6.Double(100.0), o6.Double(1000.0), o6.Double(20000.0), o6.UInt32(0)])
        results["move"] = str(move[0])
        results["step"] = str(call("Step", [o6.UInt32(2000)])[0])
        after = client.read(node)
        platform = [client.read(f"ns={ns};s=Delta.Platform.{a}") for a in "XYZ"]
        print(json.dumps({"path": path, "actual_position_before_deg": before, "actual_position_after_deg": after,
                          "platform_mm": platform, "results": results, "state": client.read(f"ns={ns};s=AxesGroup.GroupState")}))
    finally:
        client.disconnect()


if __name__ == "__main__":
    main(*sys.argv[1:5])
