"""The demo: the Whitted scene under a moving gaze, full-refresh vs RRM images, the bench table."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from ._core import Renderer
from .bench import run_bench
from .png import write_png
from .scenes import orbit, whitted


def outline_fovea(img: np.ndarray, r: Renderer, color=(255, 255, 255, 255)) -> np.ndarray:
    """A copy of `img` (the last frame) with the foveal rectangle that frame traced drawn in
    (`stats()["fovea"]`, clipped to the image; none when it was empty or off screen)."""
    out = img.copy()
    rect = r.stats()["fovea"]
    if rect is None:
        return out
    x0, y0, x1, y1 = rect  # [x0, x1) x [y0, y1)
    # Two pixels thick, inside the rectangle.
    ys = sorted({y for y in (y0, y0 + 1, y1 - 2, y1 - 1) if y0 <= y < y1})
    xs = sorted({x for x in (x0, x0 + 1, x1 - 2, x1 - 1) if x0 <= x < x1})
    out[ys, x0:x1] = color
    out[y0:y1, xs] = color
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
    start = r.camera
    print(f"rrm demo: {r}", flush=True)
    # The gaze sweeps an ellipse while the camera orbits slowly: RRM's fragmentation shows only
    # under motion; the last 12 frames are still and the image resolves to the full render.
    moving = frames - 12
    for f in range(frames):
        a = 2 * math.pi * min(f, moving) / 48
        r.set_gaze(width * (0.5 + 0.3 * math.cos(a)), height * (0.5 + 0.3 * math.sin(a)))
        r.set_camera(**orbit(start, 0.25 * math.sin(2 * math.pi * min(f, moving) / 96)))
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
