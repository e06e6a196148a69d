"""The live view's cost (`make bench-view`, under a display): at 1920x1080, depth 3, N = 12, the
viewer's frame time against `rrm bench`'s RRM frame time in the same run, where the rest goes,
and the age of the gaze sample at encode with a 250 Hz UDP sender. A benchmark, not a test."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

from ._core import gaze_native_datagram
from .bench import bench_depth, gaze_grid

W, H, DEPTH, GROUP, GRID = 1920, 1080, 3, (3, 4), (4, 3)
SENDER_HZ = 250.0
# Each foveal position of the grid is held this long by the sender, so the viewer's frames
# cover the same positions as the bench's.
HOLD_S = 1.5
WARMUP_FRAMES = 10


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _send(port: int, stop: threading.Event) -> None:
    """Native datagrams at 250 Hz, hopping over the bench's grid of foveal positions."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    grid = gaze_grid(W, H, *GRID)
    t0 = time.monotonic()
    seq = 0
    while not stop.is_set():
        now = time.monotonic()
        x, y = grid[int((now - t0) / HOLD_S) % len(grid)]
        seq += 1
        d = gaze_native_datagram(seq, time.monotonic_ns() // 1000, x, y, True, False)
        sock.sendto(bytes(d), ("127.0.0.1", port))
        # Pacing the sender at its rate (a benchmark): next tick, not a synchronisation.
        time.sleep(max(0.0, t0 + seq / SENDER_HZ - time.monotonic()))
    sock.close()


def main(out_dir: str = "out") -> int:
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    row, adapter = bench_depth(DEPTH, W, H, GROUP, "serpentine", 5.0, GRID, "auto")
    frames = int(HOLD_S * len(gaze_grid(W, H, *GRID)) * 2 / (row.rrm_ms * 1e-3)) + WARMUP_FRAMES
    frames = max(60, min(frames, 600))
    log = Path(out_dir) / "view-bench.jsonl"
    port = _free_port()
    stop = threading.Event()
    tx = threading.Thread(target=_send, args=(port, stop), daemon=True)
    tx.start()
    cmd = [sys.executable, "-m", "rrm", "view", "--size", f"{W}x{H}", "--depth", str(DEPTH)]
    cmd += ["--group", f"{GROUP[0]}x{GROUP[1]}", "--gaze", f"udp:{port}", "--present"]
    cmd += ["immediate", "--frames", str(frames), "--stats-json", str(log)]
    t = time.monotonic()
    p = subprocess.run(cmd)
    wall = time.monotonic() - t
    stop.set()
    tx.join()
    if p.returncode != 0:
        return p.returncode
    recs = [json.loads(ln) for ln in log.read_text().splitlines()][WARMUP_FRAMES:]
    col = {
        k: np.array([r[k] for r in recs if r[k] is not None], float)
        for k in recs[0]
        if k in ("frame_ms", "cpu_ms", "gpu_ms", "present_ms", "gaze_age_ms")
    }
    frame = col["frame_ms"].mean()
    print(
        f"rrm bench-view: whitted, {W}x{H}, depth {DEPTH}, N={GROUP[0] * GROUP[1]}, "
        f"{len(recs)} frames after {WARMUP_FRAMES} warm-up, {wall:.0f} s\nadapter: {adapter}"
    )
    print(f"rrm bench RRM frame (step, same run): {row.rrm_ms:.1f} ms")
    print(f"viewer frame: {frame:.1f} ms ({100 * (frame / row.rrm_ms - 1):+.1f}% on top)")
    step = frame - col["present_ms"].mean()
    print(
        f"  of which: renderer step + stats + UI {step:.1f} ms "
        f"(renderer cpu {col['cpu_ms'].mean():.2f} ms, gpu passes {col['gpu_ms'].mean():.1f} ms), "
        f"egui paint + present {col['present_ms'].mean():.1f} ms"
    )
    age = col["gaze_age_ms"]
    print(
        f"gaze sample age at encode ({SENDER_HZ:.0f} Hz sender): "
        f"p50 {np.percentile(age, 50):.2f} ms, p99 {np.percentile(age, 99):.2f} ms, "
        f"max {age.max():.2f} ms"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
