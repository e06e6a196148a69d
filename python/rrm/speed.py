"""The paper's frame-rate method, the one implementation `rrm bench` and `rrm eval` both use: the
frame time averaged over foveal positions on a grid covering the screen, full refresh and every
configuration measured side by side at each position, so drift in the machine's speed affects all
of them alike."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._core import Renderer

# Full refresh (the core's preset): every block every frame, no fovea, the same pipeline.
FULL: dict[str, Any] = {"preset": "full"}
# Frames of full refresh timed at each foveal position, by default.
FULL_FRAMES = 2
# Reprojection skips a frame where nothing moved, which a still scene's every frame is; so that
# the method prices it, each timed frame of a reprojecting configuration moves the eye by this
# much (scene units, a few thousandths of a pixel in the built-in scenes): the warp runs
# on every frame, as under motion, while the image stays what the still scene's would be.
NUDGE = 1e-5


@dataclass
class Speed:
    """A configuration's mean frame time and rays against full refresh's."""

    full_ms: float
    ms: float
    full_rays: float
    rays: float
    cpu_ms: float = math.nan
    # The degraded baseline's upsample (GPU ms of the pass): it runs where the image is wanted
    # (a readback, the window's draw), not in the frame, so it is measured apart. None for RRM.
    upsample_ms: float | None = None

    @property
    def speedup(self) -> float:
        return self.full_ms / self.ms

    @property
    def ideal(self) -> float:
        return self.full_rays / self.rays

    @property
    def efficiency(self) -> float:
        return self.speedup / self.ideal


def gaze_grid(width: int, height: int, nx: int, ny: int) -> list[tuple[float, float]]:
    """Centres of an nx x ny grid of cells covering the screen."""
    xs = (np.arange(nx) + 0.5) * width / nx
    ys = (np.arange(ny) + 0.5) * height / ny
    return [(float(x), float(y)) for y in ys for x in xs]


def rays_traced(stats: dict) -> float:
    """Rays a frame traced at every level: what an ideal speedup divides. (A sparse frame's
    secondary rays per primary ray differ from a full frame's, by where its samples fall on
    mirrors and glass, so its primary rays alone would misstate its ideal.)"""
    return float(sum(stats["rays"]))


@dataclass
class _Samples:
    times: list[float]
    rays: list[float]
    cpu: list[float]
    upsample: list[float]

    @classmethod
    def empty(cls) -> _Samples:
        return cls([], [], [], [])

    def time(self, r: Renderer, frames: int) -> None:
        nudge = r.config["reproject"]
        cam = r.camera
        for i in range(frames):
            if nudge:
                (x, y, z) = cam["eye"]
                r.set_camera(**{**cam, "eye": (x + NUDGE * (i % 2 * 2 - 1), y, z)})
            t = time.perf_counter()
            r.step(readback=False)  # returns once the GPU has finished the frame
            self.times.append(time.perf_counter() - t)
            s = r.stats()
            self.rays.append(rays_traced(s))
            self.cpu.append(s["cpu_ms"])
        if nudge:
            r.set_camera(**cam)


def measure_speed(
    r: Renderer,
    configs: Sequence[Mapping[str, Any]],
    grid: tuple[int, int],
    frames: int | None = None,
    full_frames: int = FULL_FRAMES,
    upsample: bool = False,
    log: Callable[[str], None] | None = None,
) -> list[Speed]:
    """Full refresh against each configuration (keywords of `r.configure`, complete enough to
    set it after full refresh: a preset, a group, a fovea, an order) on `r`, interleaved per
    foveal position: at each, `full_frames` frames of full refresh, then `frames` frames of each
    configuration (None: one whole cycle of it, N frames; the phase runs on, so over the grid
    the phases mix). A reprojecting configuration first steps one frame untimed: switched on
    after full refresh, reprojection has no surfaces to move, so that frame traces every pixel,
    and the steady state is what is timed. With `upsample`, a degraded configuration's upsample
    is timed on one more frame whose image is read back. Returns one Speed per configuration,
    in order."""
    for c in [FULL, *configs]:  # warm up: the first dispatches compile the pipelines
        r.configure(**c)
        r.step(readback=False)
    full = _Samples.empty()
    acc = [_Samples.empty() for _ in configs]
    positions = gaze_grid(r.width, r.height, *grid)
    for p, (gx, gy) in enumerate(positions):
        if log:
            log(f"  speed: foveal position {p + 1}/{len(positions)}")
        r.set_gaze(gx, gy)
        r.configure(**FULL)
        full.time(r, full_frames)
        for c, a in zip(configs, acc, strict=True):
            r.configure(**c)
            if r.config["reproject"]:
                r.step(readback=False)
            a.time(r, frames if frames is not None else int(r.config["n"]))
            if upsample and r.config["mode"] == "degraded":
                r.step()  # a frame whose image is wanted: the upsample runs, timed on its own
                a.upsample.extend(v for k, v in r.stats()["gpu_ms"].items() if k == "upsample")
    fm, fr = 1e3 * float(np.mean(full.times)), float(np.mean(full.rays))
    return [
        Speed(
            fm,
            1e3 * float(np.mean(a.times)),
            fr,
            float(np.mean(a.rays)),
            float(np.mean(a.cpu)),
            float(np.mean(a.upsample)) if a.upsample else None,
        )
        for a in acc
    ]


__all__ = ["FULL", "FULL_FRAMES", "NUDGE", "Speed", "gaze_grid", "measure_speed", "rays_traced"]
