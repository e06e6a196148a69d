"""What reprojection costs and what it buys: plain RRM; RRM with reprojection by backward warping
(the default) and with adaptive refresh on top; and the reference reprojection, the scatter and
gather, in one pass where the device has 64-bit atomics and through the two-pass scatter of
devices without; and the floor of any reprojection, every stale pixel's state moved where it
was with nothing searched (frames as plain RRM's). Six renderers step the same moving sequence
(the eval's Whitted swing), frame by frame interleaved, timed side by side; with the
reprojection passes' GPU times, the holes traced and the gaps filled, and each one's error
against the full render of the same frame (wrong pixels, and FLIP where flip-evaluator is
installed: pip install 'rrm[eval]').

    python -m rrm.bench_reproject [--size 1920x1080] [--depth 3] [--frames 48]
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from . import scenes
from ._core import Renderer
from ._extras import MissingExtra
from .cli import _pair
from .eval.metrics import Display, flip
from .eval.sequences import whitted_sequence

# A pixel counts as wrong when a channel is off by more than this (of 255): well above the
# sRGB rounding of equal colours, below any visible edge.
WRONG_LEVELS = 8
# The reprojection passes are those whose names in stats()["gpu_ms"] start with this.
REPROJECT_PREFIX = "reproject_"
SCATTER = {"scatter_reprojection": 1}
# name -> (the core's preset, debug options)
CONFIGS = {
    "plain": ("rrm", {}),
    "reproject": ("reproject", {}),
    "adaptive": ("adaptive", {}),
    "scatter": ("reproject", SCATTER),
    "two-pass": ("reproject", {"two_pass_scatter": 1, **SCATTER}),
    # No reprojection: each stale pixel's colour, age and surface moved where it was, the least
    # any method that moves them pays (its frames are plain RRM's).
    "copy": ("reproject", {"reproject_copy": 1}),
}
# The configurations whose reprojection passes are timed.
TIMED = ("reproject", "scatter", "two-pass", "copy")


def run(width: int, height: int, depth: int, frames: int, every: int, device: str) -> dict:
    seq = whitted_sequence(depth, moving_frames=10_000)  # moving all along
    rs = {}
    for name, (preset, debug) in CONFIGS.items():
        r = Renderer(scenes.whitted(depth), width, height, device=device, debug=debug)
        r.configure(preset=preset)
        rs[name] = r
    n = rs["plain"].config["n"]
    ms: dict[str, list[float]] = {k: [] for k in rs}
    rays: dict[str, list[int]] = {k: [] for k in rs}
    wrong: dict[str, list[float]] = {k: [] for k in rs}
    flips: dict[str, list[float]] = {k: [] for k in rs}
    ppd = Display(width, height).pixels_per_degree
    # The reprojection passes' GPU ms, of the warp and of the reference's two scatters.
    passes: dict[str, dict[str, list[float]]] = {k: {} for k in TIMED}
    holes, filled = [], []
    for i in range(n + frames):
        measured = i >= n  # the first cycle fills both buffers
        check = measured and (i - n) % every == every - 1
        for name, r in rs.items():
            seq.apply(r, i)
            t = time.perf_counter()
            img = r.step(readback=check)
            dt = time.perf_counter() - t
            if not measured:
                continue
            s = r.stats()
            ms[name].append(1e3 * dt)
            rays[name].append(int(s["rays"][0]))
            if name == "reproject":
                holes.append(int(s["holes"]))
                filled.append(int(s["filled"]))
            for p, v in s["gpu_ms"].items():
                if name in passes and p.startswith(REPROJECT_PREFIX):
                    passes[name].setdefault(p, []).append(v)
            if check:
                full = r.render_full()
                d = np.abs(img[..., :3].astype(np.int16) - full[..., :3].astype(np.int16))
                wrong[name].append(float((d.max(axis=2) > WRONG_LEVELS).mean()))
                try:
                    flips[name].append(flip(full, img, ppd))
                except MissingExtra:
                    pass
        if measured and (i - n) % 12 == 0:
            print(f"  frame {i - n + 1}/{frames}", file=sys.stderr, flush=True)
    out: dict = {
        "adapter": rs["plain"].adapter,
        "size": [width, height],
        "depth": depth,
        "n": n,
        "frames": frames,
        **{k + "_ms": float(np.mean(v)) for k, v in ms.items()},
        **{k + "_rays": float(np.mean(v)) for k, v in rays.items()},
        **{k + "_wrong": float(np.mean(v)) for k, v in wrong.items()},
        **{k + "_flip": float(np.mean(v)) if v else None for k, v in flips.items()},
        "holes": float(np.mean(holes)),
        "filled": float(np.mean(filled)),
        "pass_ms": {k: {p: float(np.mean(v)) for p, v in ps.items()} for k, ps in passes.items()},
    }
    for k in CONFIGS:
        # What a frame costs beyond plain RRM's, and beyond the rays it adds priced at plain
        # RRM's cost per ray (the measure).
        extra_rays = out[k + "_rays"] / out["plain_rays"]
        out[k + "_cost"] = out[k + "_ms"] / out["plain_ms"] - 1.0
        out[k + "_cost_beyond_rays"] = out[k + "_ms"] / (out["plain_ms"] * extra_rays) - 1.0
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m rrm.bench_reproject", description=__doc__)
    p.add_argument("--size", type=_pair, default=(1920, 1080))
    p.add_argument("--depth", type=int, default=3)
    p.add_argument("--frames", type=int, default=48, help="measured frames (after one cycle)")
    p.add_argument("--every", type=int, default=12, help="compare with render_full every K")
    p.add_argument("--device", default="auto")
    a = p.parse_args(argv)
    r = run(a.size[0], a.size[1], a.depth, a.frames, a.every, a.device)
    w, h = r["size"]
    print(f"rrm bench_reproject: whitted depth {r['depth']}, {w}x{h}, N={r['n']}, camera moving")
    print(f"adapter: {r['adapter']}")
    print(
        f"{'':>10} {'frame ms':>9} {'rays':>9} {'wrong px':>9} {'FLIP':>7} {'cost':>8} "
        f"{'beyond rays':>12}"
    )
    for k in CONFIGS:
        fl = r[k + "_flip"]
        print(
            f"{k:>10} {r[k + '_ms']:>9.2f} {r[k + '_rays']:>9.0f} {100 * r[k + '_wrong']:>8.2f}% "
            f"{'-' if fl is None else f'{fl:.4f}':>7} {100 * r[k + '_cost']:>+7.1f}% "
            f"{100 * r[k + '_cost_beyond_rays']:>+11.1f}%"
        )
    for k in TIMED:
        ps = r["pass_ms"][k]
        got = ", ".join(f"{p.removeprefix(REPROJECT_PREFIX)} {v:.2f}" for p, v in ps.items())
        print(f"{k} passes, GPU ms: {got or 'no timestamps'}")
    print(
        f"warp: holes traced {r['holes']:.0f}, pixels repeating a neighbour's source "
        f"{r['filled']:.0f} per frame; wrong px = a channel off by > {WRONG_LEVELS} against "
        "render_full(); cost beyond rays = frame ms / (plain ms x rays / plain rays) - 1"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
