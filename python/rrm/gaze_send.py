"""`rrm gaze send`: stream a gaze trace over UDP, as a tracker would, so a renderer or viewer in
another process can be driven from it."""

from __future__ import annotations

import socket
import time

import numpy as np

from . import gaze


def smi_line(t_us: int, x: float, y: float, valid: bool) -> bytes:
    """A binocular iView X sample line (both eyes at the same point; zeros for a lost eye)."""
    if not valid:
        x = y = 0.0
    return f"ET_SPL {t_us} b {x:.2f} {x:.2f} {y:.2f} {y:.2f} 4.00 4.00\n".encode()


def run_send(
    fmt: str,
    port: int,
    host: str = "127.0.0.1",
    trace_path: str | None = None,
    rate_hz: float = 1000.0,
    duration_s: float | None = None,
    width: int = 1920,
    height: int = 1080,
    seed: int = 0,
    quiet: bool = False,
) -> int:
    """Sends a recorded trace (at its own timing) or a synthetic one (at ``rate_hz``) to
    host:port; returns the number of datagrams sent."""
    if fmt not in ("native", "smi"):
        raise ValueError(f"format must be 'native' or 'smi', got '{fmt}'")
    if not 0 < port < 65536:
        raise ValueError(f"port must be in 1..65535, got {port}")
    if trace_path is not None:
        tr = gaze.load_trace(trace_path)
        if duration_s is not None:
            keep = tr["t_us"] - tr["t_us"][0] <= duration_s * 1e6
            tr = {k: v[keep] for k, v in tr.items()}
    else:
        tr = gaze.synthetic_trace(
            10.0 if duration_s is None else duration_s,
            rate_hz,
            width=width,
            height=height,
            seed=seed,
        )
    t_us = np.asarray(tr["t_us"], dtype=np.int64)
    if len(t_us) == 0:
        raise ValueError("the trace has no samples")
    t_us = t_us - t_us[0]
    xs, ys, valid = tr["x"], tr["y"], tr["valid"]
    sock = socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET, socket.SOCK_DGRAM)
    addr = (host, port)
    start = time.perf_counter()
    sent = 0
    try:
        for i in range(len(t_us)):
            # Pacing to the trace's clock (not synchronisation): sleep until the sample is due.
            due = start + t_us[i] * 1e-6
            delay = due - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            x = float(xs[i]) if np.isfinite(xs[i]) else 0.0
            y = float(ys[i]) if np.isfinite(ys[i]) else 0.0
            v = bool(valid[i])
            if fmt == "native":
                d = gaze.native_datagram(i & 0xFFFFFFFF, int(t_us[i]), x, y, v)
            else:
                d = smi_line(int(t_us[i]), x, y, v)
            sock.sendto(d, addr)
            sent += 1
    finally:
        sock.close()
    if not quiet:
        took = time.perf_counter() - start
        print(f"sent {sent} {fmt} samples to {host}:{port} in {took:.2f} s")
    return sent
