"""What naga's runtime checks cost (issue 12, item 4): the same frames on two renderers, one built
as usual and one with `debug={"unchecked_shaders": 1}` (`create_shader_module_trusted` with
every check off: bounds checks and loop bounding), alternating frame by frame in one run, with
the images compared byte for byte. The renderer's indices are in range by construction, so the
unchecked build must give the same pixels; this only measures the time.

    .venv/bin/python benchmarks/bounds_checks.py [--size 1920x1080] [--frames 6]

Not a test: it prints a table (best and median GPU ms of each pass kind, both builds).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np
import rrm
from rrm.cli import _pair

CASES = (
    # (name, scene factory, schedule)
    ("whitted depth 0, full", lambda: rrm.scenes.whitted(0), {"group": (1, 1)}),
    ("whitted depth 3, full", lambda: rrm.scenes.whitted(3), {"group": (1, 1)}),
    ("whitted depth 3, RRM N=12", lambda: rrm.scenes.whitted(3), {"group": (3, 4)}),
    ("lumpy mesh, full", rrm.scenes.lumpy, {"group": (1, 1)}),
    ("lumpy mirror depth 3, full", lambda: rrm.scenes.lumpy_mirror(depth=3), {"group": (1, 1)}),
)


def frame_ms(r: rrm.Renderer) -> float:
    t = time.perf_counter()
    r.step(readback=False)
    return 1e3 * (time.perf_counter() - t)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--size", type=_pair, default=(1920, 1080))
    p.add_argument("--frames", type=int, default=6, help="measured frames per build and case")
    a = p.parse_args(argv)
    w, h = a.size
    print(f"naga runtime checks: {w}x{h}, {a.frames} frames per build, alternating")
    print(f"{'case':<28} {'checked ms':>11} {'unchecked ms':>13} {'ratio':>7}  same image")
    adapter = "?"
    for name, scene, cfg in CASES:
        rs = {}
        for label, debug in (("checked", {}), ("unchecked", {"unchecked_shaders": 1})):
            r = rrm.Renderer(scene(), w, h, debug=debug)
            r.configure(**cfg)
            r.step(readback=False)  # the driver compiles on the first dispatch
            rs[label] = r
            adapter = r.adapter
        times: dict[str, list[float]] = {k: [] for k in rs}
        for _ in range(a.frames):
            for k, r in rs.items():
                times[k].append(frame_ms(r))
        same = np.array_equal(rs["checked"].render_full(), rs["unchecked"].render_full())
        c, u = (statistics.median(times[k]) for k in ("checked", "unchecked"))
        print(f"{name:<28} {c:>11.2f} {u:>13.2f} {u / c:>6.3f}x  {same}", flush=True)
        if not same:
            print("  the unchecked build drew a different image", file=sys.stderr)
            return 1
    print(f"adapter: {adapter}; median wall time of step() per frame (it waits for the GPU)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
