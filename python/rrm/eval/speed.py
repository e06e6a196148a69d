"""Speedups with the paper's frame-rate method: the frame time averaged over foveal positions on a
grid covering the screen, full refresh and every configuration measured side by side at each
position, so drift in the machine's speed affects all of them alike (as `rrm bench` does)."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .._core import Renderer
from ..bench import gaze_grid, rays_traced
from .baseline import BLOCK, Config


@dataclass
class Speed:
    full_ms: float
    ms: float
    full_rays: float
    rays: float

    @property
    def speedup(self) -> float:
        return self.full_ms / self.ms

    @property
    def ideal(self) -> float:
        return self.full_rays / self.rays


def _frames(r: Renderer, k: int) -> tuple[list[float], list[float]]:
    times, rays = [], []
    for _ in range(k):
        t = time.perf_counter()
        r.step(readback=False)  # returns once the GPU has finished the frame
        times.append(time.perf_counter() - t)
        rays.append(rays_traced(r.stats()))
    return times, rays


def measure_speed(
    scene,
    configs: Sequence[Config],
    width: int,
    height: int,
    grid: tuple[int, int],
    frames: int,
    device: str = "auto",
    setup: Callable[[Renderer], None] | None = None,
    log: Callable[[str], None] | None = None,
) -> tuple[dict[Config, Speed], str]:
    """Mean frame time and rays of full refresh and of each configuration over the grid of foveal
    positions; `frames` frames of each at each position (the phase runs on, so over the grid the
    phases mix). Returns the speeds and the adapter."""
    r = Renderer(scene, width, height, device=device)
    if setup:
        setup(r)
    full = Config("rrm", 1, fovea_deg=0.0, order="horizontal")
    for c in [full, *configs]:  # warm up: the first dispatches compile the pipelines
        c.apply(r)
        r.step(readback=False)
    t_full: list[float] = []
    r_full: list[float] = []
    acc = {c: ([], []) for c in configs}
    positions = gaze_grid(width, height, *grid)
    for p, (gx, gy) in enumerate(positions):
        if log:
            log(f"  speed: foveal position {p + 1}/{len(positions)}")
        r.set_gaze(gx, gy)
        full.apply(r)
        t, n = _frames(r, 2)
        t_full += t
        r_full += n
        for c in configs:
            c.apply(r)
            t, n = _frames(r, frames)
            acc[c][0].extend(t)
            acc[c][1].extend(n)
    fm, fr = 1e3 * float(np.mean(t_full)), float(np.mean(r_full))
    out = {
        c: Speed(fm, 1e3 * float(np.mean(t)), fr, float(np.mean(n))) for c, (t, n) in acc.items()
    }
    return out, r.adapter


__all__ = ["BLOCK", "Speed", "measure_speed"]
