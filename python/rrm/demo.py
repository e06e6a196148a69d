"""The demo: the Whitted scene under a moving gaze, full-refresh vs RRM images, the bench table."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from ._core import Renderer
from .bench import run_bench
from .png import write_png
from .scenes import whitted


def outline_fovea(img: np.ndarray, r: Renderer, color=(255, 255, 255, 255)) -> np.ndarray:
    """A copy of `img` with the foveal rectangle of the current gaze drawn in."""
    out = img.copy()
    cfg = r.config
    bw, bh = cfg["block"]
    rx, ry = cfg["fovea_radius_px"]
    fw, fh = cfg["fovea_blocks"]
    gx, gy = r.gaze
    x0 = int(math.floor((gx - rx) / bw)) * bw
    y0 = int(math.floor((gy - ry) / bh)) * bh
    x1, y1 = x0 + fw * bw - 1, y0 + fh * bh - 1
    h, w = out.shape[:2]
    for t in range(2):  # two pixels thick
        for y in (y0 + t, y1 - t):
            if 0 <= y < h:
                out[y, max(x0, 0) : min(x1 + 1, w)] = color
        for x in (x0 + t, x1 - t):
            if 0 <= x < w:
                out[max(y0, 0) : min(y1 + 1, h), x] = color
    return out


def run_demo(
    out_dir: str = "out",
    width: int = 960,
    height: int = 540,
    frames: int = 48,
    device: str = "auto",
    bench: bool = True,
) -> Path:
    out = Path(out_dir)
    r = Renderer(whitted(3), width, height, device=device)
    r.configure(group=(3, 4), order="serpentine", fovea_deg=5.0)
    print(f"rrm demo: {r}", flush=True)
    # The gaze sweeps an ellipse while the camera orbits slowly: RRM's fragmentation shows only
    # under motion; the last 12 frames are still and the image resolves to the full render.
    moving = frames - 12
    for f in range(frames):
        a = 2 * math.pi * min(f, moving) / 48
        r.set_gaze(width * (0.5 + 0.3 * math.cos(a)), height * (0.5 + 0.3 * math.sin(a)))
        cam = 0.25 * math.sin(2 * math.pi * min(f, moving) / 96)
        r.set_camera(eye=(5.5 * math.sin(cam), 1.6, 5.5 * math.cos(cam)), target=(0, 0.9, 0))
        img = r.step()
        if f == moving - 1:
            write_png(out / "rrm_moving.png", img)
            write_png(out / "rrm_moving_fovea.png", outline_fovea(img, r))
            write_png(out / "full_moving.png", r.render_full())
    full = r.render_full()
    write_png(out / "rrm_still.png", img)
    write_png(out / "full_still.png", full)
    same = bool(np.array_equal(img, full))
    print(f"wrote {out}/{{rrm,full}}_moving.png, rrm_moving_fovea.png, {{rrm,full}}_still.png")
    print(f"still scene after N=12 frames: RRM == full render: {same}")
    if bench:
        print("", flush=True)
        run_bench(device=device)
    if not same:
        print("error: the still RRM image differs from the full render", file=sys.stderr)
        sys.exit(1)
    return out
