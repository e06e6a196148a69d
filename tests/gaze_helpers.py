"""Helpers for the gaze tests: datagrams packed here from the documented layout (independently
of the Rust encoder), and waiting on conditions with a deadline."""

import socket
import struct
import time

NATIVE = struct.Struct("<4sHHIIQff")  # magic, version, flags, seq, reserved, t_us, x, y
assert NATIVE.size == 32


def pack(seq, t_us, x, y, flags=1, magic=b"RRMG", version=1, reserved=0):
    return NATIVE.pack(magic, version, flags, seq, reserved, t_us, x, y)


def wait_until(pred, what, timeout_s=10.0):
    """Polls `pred` until it returns something truthy; fails after `timeout_s`."""
    deadline = time.monotonic() + timeout_s
    while True:
        v = pred()
        if v:
            return v
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")
        time.sleep(0.0005)  # polling interval, not synchronisation: the condition decides


class Sender:
    def __init__(self, port, host="127.0.0.1"):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.addr = (host, port)

    def send(self, data):
        self.sock.sendto(data, self.addr)

    def close(self):
        self.sock.close()


def received(src, n):
    return wait_until(lambda: src.stats()["received"] >= n, f"{n} inputs received")
