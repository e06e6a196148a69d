"""`rrm gaze relay SPEC --to udp:PORT`: gaze from an LSL stream or Pupil Capture, read by the
same code as `rrm.gaze.LslSource` and `PupilSource`, sent on as native datagrams to a UDP port,
so that anything that takes ``--gaze udp:PORT`` (the Rust viewer) follows those trackers too.
`rrm view --gaze lsl:...|pupil:...` starts one in a child process.

SPEC:

    lsl:NAME[,OPTION=VALUE...]          the stream named NAME (empty: any stream of the type)
        type=Gaze  coords=pixels|normalised  y_up=0|1  channels=X:Y (indices or labels)
        confidence=CHANNEL  min_confidence=0.5  timeout=5
    pupil:[HOST[:PORT]][,OPTION=VALUE...]  Pupil Remote (default 127.0.0.1:50020)
        topic=gaze.|surfaces.NAME  min_confidence=0.6  timeout=5

Datagrams carry a sequence number, the sample's time in microseconds on this machine's
CLOCK_MONOTONIC, and the position in tracker pixels (or normalised, flags bit 1): the viewer
maps pixels with its ``--tracker-size``.
"""

from __future__ import annotations

import os
import signal
import socket
import struct
import sys
import threading
import time
from typing import Any, TextIO

import numpy as np

from . import gaze
from ._reader import Reader, monotonic_us

__all__ = [
    "RELAYED",
    "bench_relay",
    "free_udp_port",
    "open_reader",
    "parse_spec",
    "parse_target",
    "relay_command",
    "relay_view_args",
    "run_relay",
]

# The --gaze kinds the relay serves.
RELAYED = ("lsl", "pupil")


def _bool(v: str) -> bool:
    if v.lower() in ("1", "true", "yes", "on"):
        return True
    if v.lower() in ("0", "false", "no", "off"):
        return False
    raise ValueError(f"expected 0 or 1, got '{v}'")


def _channel(v: str) -> int | str:
    return int(v) if v.isdigit() else v


_LSL_OPTIONS: dict[str, tuple[str, Any]] = {
    "type": ("type", str),
    "coords": ("coords", str),
    "y_up": ("y_up", _bool),
    "channels": ("channels", lambda v: tuple(_channel(c) for c in v.split(":"))),
    "confidence": ("confidence_channel", _channel),
    "min_confidence": ("min_confidence", float),
    "timeout": ("timeout", float),
}
_PUPIL_OPTIONS: dict[str, tuple[str, Any]] = {
    "topic": ("topic", str),
    "min_confidence": ("min_confidence", float),
    "timeout": ("timeout", float),
}


def parse_spec(spec: str) -> tuple[str, dict[str, Any]]:
    """("lsl" or "pupil", the reader's keyword arguments) of a relay SPEC; ValueError when
    malformed."""
    kind, sep, rest = spec.partition(":")
    if kind not in RELAYED or not sep:
        raise ValueError(
            f"a relayed gaze source is lsl:NAME[,OPTION=VALUE...] or "
            f"pupil:[HOST[:PORT]][,OPTION=VALUE...], got '{spec}'"
        )
    head, *opts = rest.split(",")
    table = _LSL_OPTIONS if kind == "lsl" else _PUPIL_OPTIONS
    kw: dict[str, Any] = {}
    if kind == "lsl":
        kw["name"] = head or None
    else:
        host, _, port = head.partition(":")
        kw["host"] = host or "127.0.0.1"
        try:
            kw["port"] = int(port) if port else 50020
        except ValueError:
            raise ValueError(f"pupil:HOST:PORT needs a port number, got '{port}'") from None
    for opt in opts:
        key, eq, value = opt.partition("=")
        if key not in table or not eq:
            raise ValueError(
                f"unknown {kind} option '{opt}' in '{spec}'; options: {', '.join(table)} "
                "(as OPTION=VALUE)"
            )
        name, conv = table[key]
        try:
            kw[name] = conv(value)
        except ValueError as e:
            raise ValueError(f"{kind} option {key}: {e}") from None
    return kind, kw


def open_reader(spec: str) -> Reader:
    """The reader of a relay SPEC, connected (not started)."""
    kind, kw = parse_spec(spec)
    if kind == "lsl":
        from .lsl import LslReader

        return LslReader(**kw)
    from .pupil import PupilReader

    return PupilReader(**kw)


def parse_target(to: str) -> tuple[str, int]:
    """(host, port) of ``udp:PORT`` or ``udp:HOST:PORT``."""
    kind, _, rest = to.partition(":")
    host, _, port = rest.rpartition(":")
    try:
        p = int(port)
    except ValueError:
        p = -1
    if kind != "udp" or not 0 < p < 65536:
        raise ValueError(f"--to takes udp:PORT or udp:HOST:PORT (port 1..65535), got '{to}'")
    return host or "127.0.0.1", p


class _Sender:
    """Native datagrams to one address, numbered from 0."""

    def __init__(self, host: str, port: int) -> None:
        self.addr = (host, port)
        fam = socket.AF_INET6 if ":" in host else socket.AF_INET
        self.sock = socket.socket(fam, socket.SOCK_DGRAM)
        self.seq = 0
        self.sent = 0
        self.send_errors = 0

    def __call__(self, x: float, y: float, t_us: int, valid: bool, normalised: bool) -> None:
        d = gaze.native_datagram(self.seq, t_us, x, y, valid, normalised)
        self.seq = (self.seq + 1) & 0xFFFFFFFF
        try:
            self.sock.sendto(d, self.addr)
            self.sent += 1
        except OSError:  # nobody listening yet (ICMP refused), or a full buffer
            self.send_errors += 1

    def close(self) -> None:
        self.sock.close()


def run_relay(
    spec: str,
    to: str,
    *,
    duration_s: float | None = None,
    out: TextIO | None = None,
    stop: threading.Event | None = None,
    parent: int | None = None,
) -> dict[str, Any]:
    """Relays until SIGTERM or SIGINT (or ``duration_s``, or ``stop`` set, or the process
    ``parent`` ends: `rrm view` passes its own, so a relay never outlives its viewer). Prints
    one line, ``relaying SPEC -> udp:HOST:PORT``, once the source is connected, and returns the
    reader's counters with ``sent`` and ``send_errors``."""
    out = sys.stdout if out is None else out
    host, port = parse_target(to)
    reader = open_reader(spec)
    sender = _Sender(host, port)
    stop = threading.Event() if stop is None else stop
    old: list[tuple[int, Any]] = []
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGTERM, signal.SIGINT):
            old.append((sig, signal.signal(sig, lambda *_: stop.set())))
    try:
        reader.start(sender, monotonic_us)
        print(f"relaying {spec} -> udp:{host}:{port}", file=out, flush=True)
        end = None if duration_s is None else time.monotonic() + duration_s
        while not stop.wait(0.1):
            if not reader.running:
                raise RuntimeError(f"the {spec} reader stopped: {reader.last_error}")
            if end is not None and time.monotonic() >= end:
                break
            if parent is not None and os.getppid() != parent:  # reparented: the parent ended
                break
    finally:
        reader.close()
        sender.close()
        for sig, h in old:
            signal.signal(sig, h)
    s = reader.stats()
    s.update(sent=sender.sent, send_errors=sender.send_errors)
    return s


def relay_command(spec: str, port: int) -> list[str]:
    """The child process `rrm view` starts for a relayed --gaze (it ends with this process)."""
    to = f"udp:127.0.0.1:{port}"
    return [
        sys.executable,
        "-m",
        "rrm",
        "gaze",
        "relay",
        spec,
        "--to",
        to,
        "--parent",
        str(os.getpid()),
    ]


def free_udp_port() -> int:
    """A UDP port free now on every address (the viewer binds 0.0.0.0). Another program could
    take it before the viewer does; the viewer then says the port is in use."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("0.0.0.0", 0))
        return int(s.getsockname()[1])


def relay_view_args(argv: list[str]) -> tuple[list[str], list[str] | None]:
    """The viewer's arguments with a relayed ``--gaze lsl:...|pupil:...`` turned into
    ``--gaze udp:PORT`` on a free port, and the relay's command line (None when the gaze needs
    no relay)."""
    out = list(argv)
    for i, a in enumerate(out):
        if a == "--gaze" and i + 1 < len(out):
            j, value, inline = i + 1, out[i + 1], False
        elif a.startswith("--gaze="):
            j, value, inline = i, a[len("--gaze=") :], True
        else:
            continue
        if value.partition(":")[0] not in RELAYED:
            return out, None
        parse_spec(value)  # a malformed spec is an error here, before anything starts
        port = free_udp_port()
        out[j] = f"--gaze=udp:{port}" if inline else f"udp:{port}"
        return out, relay_command(value, port)
    return out, None


# ---- latency ------------------------------------------------------------------------------

_DATAGRAM = struct.Struct("<4sHHIIQff")


def _pct(a: np.ndarray) -> tuple[float, float, float]:
    return float(np.percentile(a, 50)), float(np.percentile(a, 99)), float(a.max())


def bench_relay(n: int = 5000, rate_hz: float = 1000.0, quiet: bool = False) -> dict[str, Any]:
    """The relay's added latency: an LSL outlet here pushes ``n`` samples at ``rate_hz``, the
    relay runs as `rrm view` starts it (a child process), and a UDP socket here receives its
    datagrams. Per sample: push -> datagram arrival (one clock, this process's), and the
    datagram's timestamp against the push time (the clock mapping: LSL timestamp ->
    time_correction -> CLOCK_MONOTONIC in the relay). Returns both as p50/p99/max in ms.
    LSL is kept on this machine (``LSLAPICFG``: `rrm.lsl.local_only_config`) unless the
    variable is set already."""
    import subprocess

    from .lsl import _pylsl, local_only_config

    os.environ.setdefault("LSLAPICFG", local_only_config())  # the relay inherits it
    pylsl = _pylsl("the relay bench")
    name = f"rrm-relay-bench-{time.monotonic_ns()}"
    info = pylsl.StreamInfo(name, "Gaze", 2, rate_hz, pylsl.cf_double64, name)
    outlet = pylsl.StreamOutlet(info)
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.bind(("127.0.0.1", 0))
    rx.settimeout(0.2)
    port = rx.getsockname()[1]
    cmd = [sys.executable, "-m", "rrm", "gaze", "relay", f"lsl:{name}", "--to", f"udp:{port}"]
    relay = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    push_ns = np.zeros(n, dtype=np.int64)
    arrive_ns = np.full(n, -1, dtype=np.int64)
    stamp_us = np.zeros(n, dtype=np.int64)
    done = threading.Event()

    def receive() -> None:
        while not done.is_set():
            try:
                d = rx.recv(64)
            except TimeoutError:
                continue
            t = time.monotonic_ns()
            _, _, _, _, _, t_us, x, _ = _DATAGRAM.unpack(d)
            i = int(x)
            if 0 <= i < n:
                arrive_ns[i], stamp_us[i] = t, t_us

    try:
        assert relay.stdout is not None
        line = relay.stdout.readline()
        if not line.startswith("relaying"):
            raise RuntimeError(f"the relay did not start: {line.strip() or 'no output'}")
        th = threading.Thread(target=receive, daemon=True)
        th.start()
        start = time.perf_counter()
        for i in range(n):
            # Pacing at rate_hz (not synchronisation): sleep until the sample is due.
            delay = start + i / rate_hz - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            push_ns[i] = time.monotonic_ns()
            outlet.push_sample([float(i), 0.0], push_ns[i] / 1e9)
        deadline = time.monotonic() + 5.0
        while (arrive_ns < 0).any() and time.monotonic() < deadline:
            time.sleep(0.01)  # waiting for the last datagrams, bounded by the deadline
        done.set()
        th.join()
    finally:
        relay.terminate()
        relay.wait(10)
        rx.close()
    got = arrive_ns >= 0
    lat = (arrive_ns[got] - push_ns[got]) / 1e6
    # push_ns is CLOCK_MONOTONIC (time.monotonic_ns, = the LSL clock on Linux, which the
    # stamps were pushed on): the datagram's stamp minus it is the mapping's error.
    err = (stamp_us[got] - push_ns[got] / 1e3) / 1e3
    res = {
        "n": n,
        "received": int(got.sum()),
        "rate_hz": rate_hz,
        "latency_ms": _pct(lat) if got.any() else None,
        "stamp_error_ms": _pct(np.abs(err)) if got.any() else None,
    }
    if not quiet:
        print(f"relay lsl -> udp, {n} samples at {rate_hz:g} Hz: {res['received']} arrived")
        if got.any():
            p50, p99, mx = res["latency_ms"]
            print(f"  push -> datagram arrival  p50 {p50:.3f} ms  p99 {p99:.3f} ms  max {mx:.3f}")
            p50, p99, mx = res["stamp_error_ms"]
            print(f"  |stamp - push time|       p50 {p50:.3f} ms  p99 {p99:.3f} ms  max {mx:.3f}")
    return res
