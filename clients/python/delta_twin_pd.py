"""delta-twin's cyclic UDP process data (`delta-twin serve --process-data-port P`):
the datagrams' layout (docs/commissioning.md) and a master's exchange."""

import socket
import struct
from dataclasses import dataclass

IN_MAGIC, OUT_MAGIC, VERSION = 0x49505444, 0x4F505444, 1
IN = struct.Struct("<IHHI3d")  # 36 bytes
OUT = struct.Struct("<IHHIHBBQd3q3q3d3d")  # 128 bytes
ENABLE, RESET, HOLD = 1, 2, 4


@dataclass
class ProcessOutput:
    status: int
    sequence: int
    error_id: int
    group_state: int
    sample: int
    t_s: float
    motor_counts: tuple
    arm_counts: tuple
    current_a: tuple
    theta_rad: tuple

    @property
    def drives_on(self):
        return bool(self.status & 1)

    @property
    def error_stop(self):
        return bool(self.status & 2)

    @property
    def refused(self):
        return bool(self.status & 4)


class ProcessData:
    """One master: send voltages, get the twin's answer (one exchange per control cycle)."""

    def __init__(self, host="127.0.0.1", port=0, timeout_s=5.0):
        self.address = (host, port)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.settimeout(timeout_s)
        self.sequence = 0

    def exchange(self, voltage_v, control=ENABLE):
        self.sequence = (self.sequence + 1) & 0xFFFFFFFF
        self.sock.sendto(IN.pack(IN_MAGIC, VERSION, control, self.sequence, *voltage_v), self.address)
        while True:
            data, _ = self.sock.recvfrom(512)
            out = decode(data)
            if out.sequence == self.sequence:
                return out

    def send_raw(self, data: bytes):
        self.sock.sendto(data, self.address)
        return decode(self.sock.recvfrom(512)[0])

    def close(self):
        self.sock.close()


def decode(data: bytes) -> ProcessOutput:
    f = OUT.unpack(data)
    assert f[0] == OUT_MAGIC and f[1] == VERSION, "not a delta-twin answer"
    return ProcessOutput(f[2], f[3], f[4], f[5], f[7], f[8], f[9:12], f[12:15], f[15:18], f[18:21])
