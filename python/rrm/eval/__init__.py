"""Speed against error: RRM and the spatial-degradation baseline on the same frames.

    import rrm.eval
    report = rrm.eval.run("out/eval", quick=True)   # -> Path of report.md

`rrm eval [--quick] --out DIR` runs the same from the command line. Modules: metrics (PSNR, SSIM,
FLIP over masks), sequences (scenes in motion, gaze per frame), baseline (the configurations, the
equal-speedup comparison), sweep (the error pass), report (Markdown, plots, JSON/CSV); the
speed is `rrm.speed`'s, the paper's frame-rate method that `rrm bench` uses too.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

from .._core import DEFAULT_SCREEN_SIZE_M, DEFAULT_SIZE, DEFAULT_VIEWING_DISTANCE_M, Renderer
from .._extras import require
from ..scenes import models_dir
from ..speed import measure_speed
from .baseline import (
    BRACKET_NS,
    GROUPS,
    RRM_FAMILY,
    VDP_NS,
    Config,
    default_configs,
    vdp_selected,
)
from .metrics import Display, fovvdp_available
from .report import write_report
from .sequences import default_sequences, gaze_per_frame, has_bunny
from .sweep import new_renderer, render_references, run_config

__all__ = ["Config", "Settings", "run"]


@dataclass
class Settings:
    """What a run does. The defaults fit the 20-minute budget on the project's 2-core lavapipe
    machine, FovVideoVDP included: errors at 640x360 (FLIP on every 10th moving frame), speed at
    1080p over a 3x2 grid of foveal positions. FovVideoVDP (`vdp`: None = where pyfvvdp is
    installed) takes about 6 of those minutes: the configurations `baseline.vdp_selected` picks
    with N in `vdp_ns`, on the last `vdp_frames` moving frames of each sequence (the second
    sequence also runs RRM at every N of `vdp_ns`, for the curve of JOD against N)."""

    size: tuple[int, int] = (640, 360)
    screen_size_m: tuple[float, float] = DEFAULT_SCREEN_SIZE_M
    viewing_distance_m: float = DEFAULT_VIEWING_DISTANCE_M
    moving_frames: int = 120
    still_tail: int = 2
    stride: int = 10
    gaze: str = "synthetic"
    speed_size: tuple[int, int] = DEFAULT_SIZE
    speed_grid: tuple[int, int] = (3, 2)
    speed_frames: int = 2
    quick: bool = False
    configs: list[Config] = field(default_factory=default_configs)
    vdp: bool | None = None
    vdp_frames: int = 40  # 0.67 s at 60 Hz
    vdp_ns: tuple[int, ...] = VDP_NS

    @classmethod
    def for_quick(cls) -> Settings:
        return cls(
            size=(192, 108),
            moving_frames=16,
            stride=4,
            speed_size=(320, 180),
            speed_grid=(2, 1),
            speed_frames=2,
            quick=True,
            vdp_frames=16,
            configs=default_configs(quick=True),
        )


def _stderr(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def run(
    out: str | Path,
    quick: bool = False,
    *,
    gaze: str = "synthetic",
    device: str = "auto",
    vdp: bool | None = None,
    settings: Settings | None = None,
    log: Callable[[str], None] | None = _stderr,
    command: str = "rrm.eval.run",
) -> Path:
    """Runs the evaluation and writes `out`/report.md with its plots; returns the report's path.
    `vdp`: FovVideoVDP on (needs pyfvvdp), off, or None: where pyfvvdp is installed (overrides
    the settings' own when given)."""
    # Fail before minutes of rendering, not at the first metric or plot.
    require("flip_evaluator", "FLIP (rrm eval)")
    require("matplotlib", "the report's plots (rrm eval)")
    s = settings or (Settings.for_quick() if quick else Settings())
    s.gaze = gaze
    if vdp is not None:
        s.vdp = vdp
    if s.vdp:
        require("pyfvvdp", "FovVideoVDP (rrm eval)")
    use_vdp = fovvdp_available() if s.vdp is None else s.vdp
    vdp_window = range(max(0, s.moving_frames - s.vdp_frames), s.moving_frames)
    vdp_s = 0.0
    say = log or (lambda m: None)
    t0 = time.perf_counter()
    display = Display(s.size[0], s.size[1], tuple(s.screen_size_m), s.viewing_distance_m)
    max_n = max(c.max_period for c in s.configs)
    results, speeds, refs, adapter = [], {}, {}, "?"
    seqs = default_sequences(s.moving_frames)
    if not has_bunny():
        say(
            f"rrm eval: the bunny model is not in {models_dir()} (the shared data); the mesh "
            "sequence orbits the procedural lumpy torus instead"
        )
    for seq in seqs:
        # The curve of JOD against N on the mesh sequence only (FovVideoVDP's time).
        curve = s.vdp_ns if use_vdp and seq is seqs[1] else ()
        configs = s.configs if seq is seqs[0] else _subset(s.configs, curve)
        say(
            f"rrm eval: {seq.name}: speed of {len(configs)} configurations at "
            f"{s.speed_size[0]}x{s.speed_size[1]} ({time.perf_counter() - t0:.0f} s)"
        )

        r = Renderer(seq.scene(), *s.speed_size, device=device)
        r.configure(screen_size_m=s.screen_size_m, viewing_distance_m=s.viewing_distance_m)
        seq.apply(r, 0)
        sp = dict(
            zip(
                configs,
                measure_speed(
                    r, [c.keywords for c in configs], s.speed_grid, s.speed_frames, log=say
                ),
                strict=True,
            )
        )
        adapter = r.adapter
        for c, v in sp.items():
            speeds[(seq.name, c)] = v
        say(f"rrm eval: {seq.name}: references ({time.perf_counter() - t0:.0f} s)")
        r = new_renderer(seq, display, device)
        ref = render_references(r, seq, say)
        refs[seq.name] = ref[seq.moving_frames - 1]
        g = gaze_per_frame(gaze, s.moving_frames + max_n + s.still_tail, display, seq.fps)
        for i, c in enumerate(configs):
            t = time.perf_counter()
            window = vdp_window if use_vdp and vdp_selected(c, s.vdp_ns) else None
            res = run_config(r, seq, c, ref, g, display, s.stride, s.still_tail, window)
            results.append(res)
            vdp_s += res.extra.get("vdp_s", 0.0)
            jod = f", JOD {res.jod:.2f}" if window is not None else ""
            say(
                f"[{i + 1}/{len(configs)}] {seq.name}: {c.label}: speedup "
                f"{sp[c].speedup:.2f}x, peripheral FLIP {res.moving_mean('flip'):.3f}{jod} "
                f"({time.perf_counter() - t:.1f} s, total {time.perf_counter() - t0:.0f} s)"
            )
    meta = {
        **asdict(s),
        "configs": len(s.configs),
        "adapter": adapter,
        "quick": s.quick,
        "ppd": display.pixels_per_degree,
        "fovvdp": use_vdp,
        "vdp_window": [vdp_window.start, vdp_window.stop] if use_vdp else None,
        "vdp_configs": sum(1 for x in results if x.jod_frames is not None),
        "vdp_s": vdp_s,
        "vdp_version": _version("pyfvvdp") if use_vdp else None,
        "elapsed_s": time.perf_counter() - t0,
        "command": command,
        "sequences": [q.name for q in seqs],
        "groups": {str(k): v for k, v in GROUPS.items()},
    }
    path = write_report(Path(out), results, speeds, refs, meta)
    say(f"rrm eval: wrote {path} ({time.perf_counter() - t0:.0f} s)")
    return path


def _version(dist: str) -> str | None:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(dist)
    except PackageNotFoundError:
        return None


def _subset(configs: list[Config], curve_ns: tuple[int, ...] = ()) -> list[Config]:
    """The later sequences' configurations: 5 degrees, N in {4, 12, 48} where present, the
    baselines also at BRACKET_NS (around reprojection's speedup), and RRM serpentine at every N
    of `curve_ns` (the curve of JOD against N)."""
    keep = [
        c
        for c in configs
        if c.fovea_deg == 5.0
        and (
            c.n in (4, 12, 48)
            or (c.mode == "degraded" and c.n in BRACKET_NS)
            or (c.family == RRM_FAMILY and c.n in curve_ns)
        )
    ]
    keep = [c for c in keep if c.mode == "degraded" or c.order == "serpentine"]
    return keep or configs
