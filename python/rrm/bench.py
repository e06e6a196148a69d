"""Frame-rate benchmark with the paper's method: the frame time averaged over foveal positions on
a grid covering the screen, full refresh and RRM (or the spatial-degradation baseline, `mode=
"degraded"`) measured side by side in one run."""

from __future__ import annotations

import sys
from dataclasses import dataclass

from . import scenes
from ._core import DEFAULT_SIZE, PRESETS, SCHEDULE_DEFAULTS, Renderer, Scene
from .speed import FULL_FRAMES, Speed, gaze_grid, measure_speed, rays_traced

# The paper's speedups at N = 12, 1080p: (scene, depth) -> speedup.
PAPER_SPEEDUP = {("whitted", 0): 3.2, ("whitted", 3): 6.3, ("bunny", 0): 2.8}
SCENES = scenes.NAMES
# What `--mode` measures against full refresh: the core's presets but full refresh itself.
MODES = tuple(m for m in PRESETS if m != "full")
# The foveal positions the frame time is averaged over (the paper's method).
GRID = (4, 3)


def make_scene(name: str, depth: int) -> Scene:
    """A bench scene by name (`rrm.scenes.registry()`) at `depth`: a mesh scene at depth 0 stands
    on the floor, above 0 beside a mirror sphere; "lumpy" and "lumpy-mirror" have a procedural
    mesh (no model file needed)."""
    return scenes.build(name, depth)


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

    @classmethod
    def of(cls, depth: int, s: Speed) -> BenchRow:
        return cls(depth, s.full_ms, s.ms, s.full_rays, s.rays, s.cpu_ms, s.upsample_ms)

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
    full_frames: int = FULL_FRAMES,
    log=None,
    scene: str = "whitted",
    mode: str = "rrm",
) -> tuple[BenchRow, str]:
    """Full refresh against `mode` (a preset: "rrm", "reproject", "adaptive", or "degraded":
    the same rays spread one per cell and upsampled), interleaved per foveal position, one whole
    cycle of `mode` at each (`rrm.speed.measure_speed`)."""
    r = Renderer(make_scene(scene, depth), width, height, device=device)
    if block is not None:
        r.configure(block=block)
    if log:
        what = {"rrm": "RRM", "degraded": "the degraded baseline"}.get(mode, f"RRM ({mode})")
        n = group[0] * group[1]
        log(
            f"  depth {depth}: full refresh and {what} (N={n}) at {grid[0]}x{grid[1]} "
            "foveal positions"
        )
    config = {"preset": mode, "group": group, "order": order, "fovea_deg": fovea_deg}
    (speed,) = measure_speed(r, [config], grid, full_frames=full_frames, upsample=True)
    return BenchRow.of(depth, speed), r.adapter


def run_bench(
    width: int = DEFAULT_SIZE[0],
    height: int = DEFAULT_SIZE[1],
    depths: tuple[int, ...] | None = None,
    group: tuple[int, int] = SCHEDULE_DEFAULTS["group"],
    order: str = SCHEDULE_DEFAULTS["order"],
    fovea_deg: float = SCHEDULE_DEFAULTS["fovea_deg"],
    grid: tuple[int, int] = GRID,
    device: str = "auto",
    block: tuple[int, int] | None = None,
    out=None,
    scene: str = "whitted",
    mode: str = "rrm",
) -> list[BenchRow]:
    out = out or sys.stdout  # looked up per call, so a redirected stdout is honoured

    def log(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    if depths is None:
        depths = tuple(scenes.registry()[scenes.NAMES.index(scene)]["bench_depths"])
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


__all__ = [
    "GRID",
    "MODES",
    "PAPER_SPEEDUP",
    "SCENES",
    "BenchRow",
    "bench_depth",
    "gaze_grid",
    "make_scene",
    "rays_traced",
    "run_bench",
]
