"""An older build against this one in one process, frame for frame: both extensions are loaded
(the old package under another name), and each measurement alternates between them, so load
drifts on a shared machine hit both alike. For refactors that must cost nothing (issue 10).

    cp -r python/rrm /tmp/ab/rrm_old      # before rebuilding: the old package and its _core
    ... rebuild ...
    python benchmarks/ab_builds.py /tmp/ab [--rounds 15]

Prints the median time of each measurement per build and the new/old ratio: Whitted at 1080p
(full refresh and RRM steps at depth 0 and 3, the degraded baseline at depth 3) and primary-ray
queries against a lumpy torus of 200k triangles (stack and stackless traversal).
"""

from __future__ import annotations

import argparse
import importlib
import statistics
import sys
import time

import numpy as np


def load(parent: str):
    sys.path.insert(0, parent)
    try:
        return importlib.import_module("rrm_old")
    finally:
        sys.path.pop(0)


def frame_cases(m, w: int, h: int):
    """(name, callable) pairs timing one frame each on package `m`."""
    cases = []
    for depth in (0, 3):
        r = m.Renderer(m.scenes.whitted(depth), w, h)
        r.step(readback=False)
        r.render_full()
        cases.append((f"whitted{depth} full", lambda r=r: r.render_full()))
        cases.append((f"whitted{depth} rrm step", lambda r=r: r.step(readback=False)))
    d = m.Renderer(m.scenes.whitted(3), w, h)
    d.configure(mode="degraded")
    d.step(readback=False)
    cases.append(("whitted3 degraded step", lambda: d.step(readback=False)))
    mesh = m.Mesh.lumpy_torus(500, 200)
    rng = np.random.default_rng(1)
    o = np.tile(np.array([[0.0, 0.0, 4.0]], np.float32), (1 << 20, 1))
    dirs = (rng.normal(size=o.shape) * 0.15 + [0, 0, -1]).astype(np.float32)
    for t in ("stack", "stackless"):
        m.trace(mesh, o, dirs, traversal=t)
        cases.append((f"trace 1M rays {t}", lambda t=t: m.trace(mesh, o, dirs, traversal=t)))
    return cases


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old_parent", help="directory holding the old package as rrm_old/")
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--size", default="1920x1080")
    a = ap.parse_args()
    w, h = (int(v) for v in a.size.split("x"))
    import rrm

    old = load(a.old_parent)
    builds = {"old": frame_cases(old, w, h), "new": frame_cases(rrm, w, h)}
    times: dict[tuple[str, str], list[float]] = {}
    for k in range(a.rounds):
        order = ("old", "new") if k % 2 == 0 else ("new", "old")  # neither always runs first
        for i in range(len(builds["new"])):
            for b in order:
                name, f = builds[b][i]
                t0 = time.perf_counter()
                f()
                times.setdefault((b, name), []).append((time.perf_counter() - t0) * 1e3)
    adapter = rrm.adapters()[0]["name"]
    print(f"{a.rounds} rounds, alternating builds per measurement; median ms; adapter {adapter}")
    print(f"{'measurement':>26} {'old':>9} {'new':>9} {'new/old':>8}")
    for name, _ in builds["new"]:
        o, n = (statistics.median(times[(b, name)]) for b in ("old", "new"))
        print(f"{name:>26} {o:>9.2f} {n:>9.2f} {n / o:>8.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
