"""Frame-rate benchmark with the paper's method: the frame time averaged over foveal positions on
a grid covering the screen, full refresh and RRM (or the spatial-degradation baseline, `mode=
"degraded"`) measured side by side in one run."""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass

import numpy as np

from . import scenes
from ._core import Renderer, Scene

# The paper's speedups at N = 12, 1080p: (scene, depth) -> speedup.
PAPER_SPEEDUP = {("whitted", 0): 3.2, ("whitted", 3): 6.3, ("bunny", 0): 2.8}
SCENES = ("whitted", "bunny", "bunny-mirror", "lumpy", "lumpy-mirror")


def make_scene(name: str, depth: int) -> Scene:
    """A bench scene by name: the Whitted scene at `depth`, the 5k bunny (depth 0), or the
    bunny beside a mirror sphere at `depth` (at least 1); "lumpy" and "lumpy-mirror" are the
    same with a procedural mesh (no model file needed)."""
    if name == "whitted":
        return scenes.whitted(depth)
    if name in ("bunny", "lumpy"):
        if depth != 0:
            raise ValueError(f"the {name} scene has no secondary rays: use --depth 0")
        return scenes.bunny() if name == "bunny" else scenes.lumpy()
    if name == "bunny-mirror":
        return scenes.bunny_mirror(depth=max(depth, 1))
    if name == "lumpy-mirror":
        return scenes.lumpy_mirror(depth=max(depth, 1))
    raise ValueError(f"unknown scene '{name}'; choose from {', '.join(SCENES)}")


@dataclass
class BenchRow:
    depth: int
    full_ms: float
    rrm_ms: float
    full_rays: float
    rrm_rays: float
    cpu_ms: float
    # The degraded baseline's upsample (GPU ms of the pass): it runs where the image is wanted
    # (a readback, the window's draw), not in the frame, so it is measured apart. None for RRM.
    upsample_ms: float | None = None

    @property
    def speedup(self) -> float:
        return self.full_ms / self.rrm_ms

    @property
    def ideal(self) -> float:
        return self.full_rays / self.rrm_rays

    @property
    def efficiency(self) -> float:
        return self.speedup / self.ideal

    @property
    def efficiency_upsampled(self) -> float | None:
        """The efficiency were the upsample paid in every frame."""
        if self.upsample_ms is None:
            return None
        return self.full_ms / (self.rrm_ms + self.upsample_ms) / self.ideal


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


def _time_frames(r: Renderer, frames: int, times: list, rays: list, cpu: list) -> None:
    for _ in range(frames):
        t = time.perf_counter()
        r.step(readback=False)  # returns once the GPU has finished the frame
        times.append(time.perf_counter() - t)
        s = r.stats()
        rays.append(rays_traced(s))
        cpu.append(s["cpu_ms"])


def bench_depth(
    depth: int,
    width: int,
    height: int,
    group: tuple[int, int],
    order: str,
    fovea_deg: float,
    grid: tuple[int, int],
    device: str,
    block: tuple[int, int] | None = None,
    full_frames: int = 2,
    log=None,
    scene: str = "whitted",
    mode: str = "rrm",
) -> tuple[BenchRow, str]:
    """Full refresh against `mode` ("rrm", or "degraded": the same rays spread one per cell and
    upsampled), interleaved per foveal position."""
    r = Renderer(make_scene(scene, depth), width, height, device=device)
    r.configure(fovea_deg=fovea_deg, order=order)
    if block is not None:
        r.configure(block=block)
    n = group[0] * group[1]
    # Warm up both schedules: the first dispatches compile the pipelines in the driver.
    for g, m in (((1, 1), "rrm"), (group, mode)):
        r.configure(group=g, mode=m)
        r.step(readback=False)
    if log:
        what = "RRM" if mode == "rrm" else "the degraded baseline"
        log(
            f"  depth {depth}: full refresh and {what} (N={n}) at {grid[0]}x{grid[1]} "
            "foveal positions"
        )
    full: tuple[list, list, list] = ([], [], [])
    rrm: tuple[list, list, list] = ([], [], [])
    upsample: list[float] = []
    # Interleaved per foveal position, so drift in the machine's speed affects both alike.
    for gx, gy in gaze_grid(width, height, *grid):
        r.set_gaze(gx, gy)
        r.configure(group=(1, 1), mode="rrm")
        _time_frames(r, full_frames, *full)
        r.configure(group=group, mode=mode)
        _time_frames(r, n, *rrm)  # one full cycle
        if mode == "degraded":
            r.step()  # a frame whose image is wanted: the upsample runs, timed on its own
            upsample.extend(v for k, v in r.stats()["gpu_ms"].items() if k == "upsample")
    mean = [float(np.mean(x)) for x in (*full, *rrm)]
    row = BenchRow(depth, 1e3 * mean[0], 1e3 * mean[3], mean[1], mean[4], mean[5])
    if upsample:
        row.upsample_ms = float(np.mean(upsample))
    return row, r.adapter


def run_bench(
    width: int = 1920,
    height: int = 1080,
    depths: tuple[int, ...] = (0, 3),
    group: tuple[int, int] = (3, 4),
    order: str = "serpentine",
    fovea_deg: float = 5.0,
    grid: tuple[int, int] = (4, 3),
    device: str = "auto",
    block: tuple[int, int] | None = None,
    out=None,
    scene: str = "whitted",
    mode: str = "rrm",
) -> list[BenchRow]:
    out = out or sys.stdout  # looked up per call, so a redirected stdout is honoured

    def log(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    rows, adapter = [], "?"
    for d in depths:
        row, adapter = bench_depth(
            d,
            width,
            height,
            group,
            order,
            fovea_deg,
            grid,
            device,
            block,
            log=log,
            scene=scene,
            mode=mode,
        )
        rows.append(row)
    n = group[0] * group[1]
    print(
        f"rrm bench: {scene} scene, {width}x{height}, {mode} N={n} "
        f"({group[0]}x{group[1]}, {order}), fovea {fovea_deg} deg, "
        f"{grid[0]}x{grid[1]} foveal positions\nadapter: {adapter}",
        file=out,
    )
    upsampled = any(row.upsample_ms is not None for row in rows)
    extra = f" {'upsample ms':>11} {'eff. with it':>12}" if upsampled else ""
    print(
        f"{'depth':>5} {'full ms':>9} {mode + ' ms':>8} {'speedup':>8} {'ideal':>7} "
        f"{'efficiency':>10} {'cpu ms':>7} {'paper':>6}{extra}",
        file=out,
    )
    for row in rows:
        paper = PAPER_SPEEDUP.get((scene, row.depth)) if mode == "rrm" else None
        up = ""
        if row.upsample_ms is not None and row.efficiency_upsampled is not None:
            up = f" {row.upsample_ms:>11.2f} {row.efficiency_upsampled:>12.2f}"
        print(
            f"{row.depth:>5} {row.full_ms:>9.1f} {row.rrm_ms:>8.2f} {row.speedup:>7.2f}x "
            f"{row.ideal:>6.2f}x {row.efficiency:>10.2f} {row.cpu_ms:>7.3f} "
            f"{(f'{paper}x' if paper else '-'):>6}{up}",
            file=out,
        )
    if upsampled:
        print(
            "the baseline's upsample runs where its image is wanted (a readback, the window's "
            "draw), not in the frame, as RRM's display copy is not in its frame; 'eff. with it' "
            "charges its GPU time to every frame",
            file=out,
        )
    return rows
