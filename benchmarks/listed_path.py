"""What the listed path costs (issue 27): plain RRM, the same schedule through the listed path
(`saccade_refresh=True` with no saccade: every group one block a frame, planned on the host by
`schedule::rates::Credits` and read from the block list), and eccentricity-graded rates (the
rates computed for the frame's gaze, then the same planner), on one renderer, interleaved in
rounds of `--frames` frames with the gaze moving every frame, so each configuration's frame
time and its host time (`stats()["cpu_ms"]`: planning and upload) are measured side by side.

    .venv/bin/python benchmarks/listed_path.py [--size 1920x1080] [--frames 12] [--rounds 4]

Not a test: it prints a table (median frame ms, host ms, rays, against plain RRM).
"""

from __future__ import annotations

import argparse
import statistics
import time

import rrm
from rrm.cli import _pair

SCHEDULE = {"preset": "rrm", "group": (3, 4), "fovea_deg": 5.0, "block": (2, 2)}
CONFIGS = {
    "plain RRM": {"rates": "uniform", "saccade_refresh": False},
    "listed, uniform": {"rates": "uniform", "saccade_refresh": True},
    "eccentricity rates": {"rates": "eccentricity", "saccade_refresh": False},
}
SCENES = {"whitted depth 3": lambda: rrm.scenes.whitted(3), "bunny": lambda: rrm.scenes.bunny()}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--size", type=_pair, default=(1920, 1080))
    p.add_argument("--frames", type=int, default=12)
    p.add_argument("--rounds", type=int, default=4)
    a = p.parse_args(argv)
    w, h = a.size
    for name, scene in SCENES.items():
        r = rrm.Renderer(scene(), w, h)
        for c in CONFIGS.values():  # compile the pipelines
            r.configure(**SCHEDULE, **c)
            r.step(readback=False)
        ms = {k: [] for k in CONFIGS}
        cpu = {k: [] for k in CONFIGS}
        rays = {k: [] for k in CONFIGS}
        for _ in range(a.rounds):
            for k, c in CONFIGS.items():
                r.configure(**SCHEDULE, **c)
                for i in range(a.frames):
                    # A slow pursuit across the screen: the rates change every frame.
                    r.set_gaze(w * (0.2 + 0.05 * i), h * (0.3 + 0.03 * i))
                    t = time.perf_counter()
                    r.step(readback=False)
                    ms[k].append(1e3 * (time.perf_counter() - t))
                    s = r.stats()
                    cpu[k].append(s["cpu_ms"])
                    rays[k].append(sum(s["rays"]))
        base = statistics.median(ms["plain RRM"])
        print(f"{name}, {w}x{h}, {r.adapter}, {a.rounds} rounds of {a.frames} frames each")
        print(f"  {'configuration':20} {'frame ms':>9} {'host ms':>8} {'rays':>10} {'vs plain':>9}")
        for k in CONFIGS:
            m = statistics.median(ms[k])
            print(
                f"  {k:20} {m:9.2f} {statistics.median(cpu[k]):8.2f} "
                f"{statistics.mean(rays[k]):10.0f} {base / m:8.2f}x"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
