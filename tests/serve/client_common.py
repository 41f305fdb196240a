"""What the OPC UA client tests share: a client certificate, a secured connection."""
import asyncio
from pathlib import Path

from asyncua import Client, ua
from asyncua.crypto.cert_gen import setup_self_signed_certificate
from asyncua.crypto.security_policies import SecurityPolicyBasic256Sha256
from cryptography.x509.oid import ExtendedKeyUsageOID

APP_URI = "urn:delta-twin:test-client"
NAMESPACE = "urn:delta-twin:machine"


async def make_certificate(folder: Path, name: str):
    cert, key = folder / f"{name}.der", folder / f"{name}.pem"
    if not cert.exists():
        await setup_self_signed_certificate(
            key, cert, APP_URI, "localhost", [ExtendedKeyUsageOID.CLIENT_AUTH],
            {"countryName": "DE", "organizationName": "delta-twin tests", "commonName": name},
        )
    return cert, key


async def secured(url: str, cert: Path, key: Path, user: str, password: str) -> Client:
    c = Client(url, timeout=30)
    c.application_uri = APP_URI
    c.set_user(user)
    c.set_password(password)
    await c.set_security(SecurityPolicyBasic256Sha256, str(cert), str(key), mode=ua.MessageSecurityMode.SignAndEncrypt)
    return c


class Machine:
    """The AxesGroup's methods and variables by name."""

    def __init__(self, client: Client, ns: int):
        self.client, self.ns = client, ns
        self.group = client.get_node(f"ns={ns};s=AxesGroup")

    def node(self, path: str):
        return self.client.get_node(f"ns={self.ns};s={path}")

    async def call(self, name: str, *args):
        return await self.group.call_method(ua.QualifiedName(name, self.ns), *args)

    async def read(self, path: str):
        return await self.node(path).read_value()

    async def step(self, n: int) -> int:
        return await self.call("Step", ua.Variant(n, ua.VariantType.UInt32))

    async def move(self, xyz, v, a, j, buffered=True, relative=False):
        block = "MC_MoveLinearRelative" if relative else "MC_MoveLinearAbsolute"
        args = [ua.Variant(float(x), ua.VariantType.Double) for x in (*xyz, v, a, j)]
        return await self.call(block, *args, ua.Variant(1 if buffered else 0, ua.VariantType.UInt32))

    async def jet(self, open_: bool, buffered=True):
        return await self.call("SetJet", ua.Variant(open_, ua.VariantType.Boolean), ua.Variant(1 if buffered else 0, ua.VariantType.UInt32))
