"""`rrm gaze bench`: gaze latency.

1. Datagram arrival to sample available: a native datagram is sent on loopback, the receiver
   thread stamps its arrival (``arrival_ns``) and publication (``available_ns``) on the same
   monotonic clock as the sender's ``rrm.gaze.clock_ns()``; Python polls ``latest()`` until it
   sees it.
2. Sent sample to the first frame whose fovea reflects it: a renderer with the source attached
   steps continuously while another thread sends gaze jumps at random moments; the latency is
   from the send to the end of the first ``step()`` whose gaze is at the new position.
"""

from __future__ import annotations

import random
import socket
import threading
import time

import numpy as np

from . import gaze


def _pct(v: list[float]) -> tuple[float, float, float]:
    a = np.asarray(v, dtype=float)
    return float(np.percentile(a, 50)), float(np.percentile(a, 99)), float(a.max())


def _wait(pred, what: str, timeout_s: float = 5.0):
    deadline = time.perf_counter() + timeout_s
    while True:
        v = pred()
        if v:
            return v
        if time.perf_counter() > deadline:
            raise RuntimeError(f"timed out waiting for {what}")


def arrival_latency(n: int = 5000) -> dict[str, list[float]]:
    """Per-sample latencies in microseconds, measured one datagram at a time."""
    src = gaze.UdpSource(port=0, format="native")
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    out: dict[str, list[float]] = {"send->arrival": [], "arrival->available": [], "send->seen": []}
    try:
        for i in range(n):
            t0 = gaze.clock_ns()
            tx.sendto(gaze.native_datagram(i, 1000 * i, 960.0, 540.0), ("127.0.0.1", src.port))
            s = _wait(lambda i=i: (x := src.latest()) is not None and x.seq == i and x, "a sample")
            seen = gaze.clock_ns()
            out["send->arrival"].append((s.arrival_ns - t0) / 1e3)
            out["arrival->available"].append((s.available_ns - s.arrival_ns) / 1e3)
            out["send->seen"].append((seen - t0) / 1e3)
    finally:
        tx.close()
        src.close()
    return out


def frame_latency(width: int, height: int, jumps: int, device: str) -> tuple[list[float], float]:
    """Send -> end of the first frame at the new gaze, microseconds; and the mean frame time."""
    import rrm

    src = gaze.UdpSource(
        port=0,
        format="native",
        mapping=gaze.Mapping(tracker_size=(width, height), render_size=(width, height)),
    )
    r = rrm.Renderer(rrm.scenes.whitted(0), width, height, device=device)
    r.attach_gaze(src)
    targets = [(width * 0.2, height * 0.3), (width * 0.8, height * 0.7)]
    sends: list[tuple[int, tuple[float, float]]] = []
    done = threading.Event()

    def sender() -> None:
        tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        rnd = random.Random(1)
        t_us = 0
        for k in range(jumps):
            time.sleep(0.02 + 0.03 * rnd.random())  # a random phase against the frame loop
            tgt = targets[k % 2]
            t_us += 40_000
            t0 = gaze.clock_ns()
            tx.sendto(gaze.native_datagram(k, t_us, *tgt), ("127.0.0.1", src.port))
            sends.append((t0, tgt))
        tx.close()
        done.set()

    frames: list[tuple[int, tuple[float, float]]] = []
    th = threading.Thread(target=sender)
    r.step(readback=False)
    th.start()
    t_start = time.perf_counter()
    while not done.is_set() or len(frames) < 3:
        r.step(readback=False)
        frames.append((gaze.clock_ns(), r.gaze))
    for _ in range(3):
        r.step(readback=False)
        frames.append((gaze.clock_ns(), r.gaze))
    th.join()
    frame_ms = (time.perf_counter() - t_start) * 1e3 / max(1, len(frames))
    src.close()
    lat = []
    for t0, (tx_, ty_) in sends:
        for t_end, (gx, gy) in frames:
            if t_end > t0 and abs(gx - tx_) < 1.0 and abs(gy - ty_) < 1.0:
                lat.append((t_end - t0) / 1e3)
                break
    return lat, frame_ms


def run_gaze_bench(
    n: int = 5000, size: tuple[int, int] = (320, 180), jumps: int = 100, device: str = "auto"
) -> None:
    print(
        f"gaze latency on loopback: {n} datagrams one at a time; {jumps} gaze jumps into a "
        f"{size[0]}x{size[1]} render (depth 0)"
    )
    print()
    print("| path | n | p50 us | p99 us | max us |")
    print("|---|---|---|---|---|")
    for k, v in arrival_latency(n).items():
        p50, p99, mx = _pct(v)
        print(f"| {k} | {len(v)} | {p50:.1f} | {p99:.1f} | {mx:.1f} |")
    lat, frame_ms = frame_latency(size[0], size[1], jumps, device)
    if lat:
        p50, p99, mx = _pct(lat)
        print(f"| send->frame with fovea at it | {len(lat)} | {p50:.0f} | {p99:.0f} | {mx:.0f} |")
    print()
    print(f"mean frame time {frame_ms:.2f} ms while measuring (the frame latency includes the")
    print("frame in flight when the sample arrived, and the frame that then uses it)")
