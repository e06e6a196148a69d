"""Speed against error: RRM and the spatial-degradation baseline on the same frames.

    import rrm.eval
    report = rrm.eval.run("out/eval", quick=True)   # -> Path of report.md

`rrm eval [--quick] --out DIR` runs the same from the command line. Modules: metrics (PSNR, SSIM,
FLIP over masks), sequences (scenes in motion, gaze per frame), baseline (the configurations, the
equal-speedup comparison), sweep (the error pass), workers (the error pass in other processes:
`--workers`, `--cluster`), report (Markdown, plots, JSON/CSV); the speed is `rrm.speed`'s, the
paper's frame-rate method that `rrm bench` uses too.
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
from .sequences import (
    Sequence,
    default_sequences,
    gaze_trace,
    has_bunny,
    saccade_marks,
    sample_trace,
)
from .sweep import ErrorResult, new_renderer, render_references
from .workers import Done, InProcess, Job, backend, check_workers, parse_cluster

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

    @property
    def vdp_window(self) -> tuple[int, int]:
        """The moving frames [start, stop) FovVideoVDP scores: the last `vdp_frames`."""
        return max(0, self.moving_frames - self.vdp_frames), self.moving_frames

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
    workers: int | None = None,
    cluster: str | None = None,
) -> Path:
    """Runs the evaluation and writes `out`/report.md with its plots; returns the report's path.
    `vdp`: FovVideoVDP on (needs pyfvvdp), off, or None: where pyfvvdp is installed (overrides
    the settings' own when given). `workers`: the error pass in that many local processes
    (None or 1: in this one); `cluster` ("ray" or "ray://ADDRESS", needs rrm[cluster]): in Ray
    actors instead, `workers` of them (None: one per CPU of the cluster). The speed is measured
    here first, alone, either way (`workers.py` says what runs where); the report is the serial
    run's but for what is timed. A script calling this with workers needs the
    `if __name__ == "__main__":` guard: the local workers are spawned, and import the script."""
    # Fail before minutes of rendering, not at the first metric or plot.
    require("flip_evaluator", "FLIP (rrm eval)")
    require("matplotlib", "the report's plots (rrm eval)")
    check_workers(workers)
    if cluster is not None:
        parse_cluster(cluster)
        require("ray", "rrm eval --cluster")
    s = settings or (Settings.for_quick() if quick else Settings())
    s.gaze = gaze
    if vdp is not None:
        s.vdp = vdp
    if s.vdp:
        require("pyfvvdp", "FovVideoVDP (rrm eval)")
    use_vdp = fovvdp_available() if s.vdp is None else s.vdp
    say = log or (lambda m: None)
    t0 = time.perf_counter()
    display = Display(s.size[0], s.size[1], tuple(s.screen_size_m), s.viewing_distance_m)
    seqs = default_sequences(s.moving_frames)
    if not has_bunny():
        say(
            f"rrm eval: the bunny model is not in {models_dir()} (the shared data); the mesh "
            "sequence orbits the procedural lumpy torus instead"
        )
    plan = [(q, _configs_of(q, seqs, s, use_vdp)) for q in seqs]
    speeds, adapter = _measure_speeds(plan, s, device, say, t0)
    # Made after the speed measurement, so that no worker (nor Ray's daemons) shares its cores.
    ex = backend(workers, cluster)
    try:
        say(f"rrm eval: the error pass {ex.label}")
        progress = _Progress(plan, speeds, say, t0, show_worker=not isinstance(ex, InProcess))
        results, refs = _error_pass(ex, plan, s, display, device, use_vdp, progress)
    finally:
        ex.close()
    meta = {
        **asdict(s),
        "configs": len(s.configs),
        "adapter": adapter,
        "quick": s.quick,
        "ppd": display.pixels_per_degree,
        "fovvdp": use_vdp,
        "vdp_window": list(s.vdp_window) if use_vdp else None,
        "vdp_configs": sum(1 for x in results if x.jod_frames is not None),
        "vdp_s": sum(x.extra.get("vdp_s", 0.0) for x in results),
        "vdp_version": _version("pyfvvdp") if use_vdp else None,
        "elapsed_s": time.perf_counter() - t0,
        "execution": ex.label,
        "command": command,
        "sequences": [q.name for q in seqs],
        "groups": {str(k): v for k, v in GROUPS.items()},
    }
    path = write_report(Path(out), results, speeds, refs, meta)
    say(f"rrm eval: wrote {path} ({time.perf_counter() - t0:.0f} s)")
    return path


def _configs_of(seq: Sequence, seqs: list[Sequence], s: Settings, use_vdp: bool) -> list[Config]:
    """The first sequence's configurations are all of them, the others' a subset."""
    if seq is seqs[0]:
        return s.configs
    # The curve of JOD against N on the mesh sequence only (FovVideoVDP's time).
    return _subset(s.configs, s.vdp_ns if use_vdp and seq is seqs[1] else ())


def _error_pass(ex, plan, s: Settings, display: Display, device: str, use_vdp: bool, progress):
    """Every configuration's errors on every sequence (`sweep.run_config`) on `ex`: a job each,
    submitted in the serial order after its sequence's references; returns the results in that
    order, whatever order they finished in, and each sequence's last moving reference."""
    jobs: list[Job] = []
    results: dict[int, ErrorResult] = {}
    refs = {}
    frames = s.moving_frames + max(c.max_period for c in s.configs) + s.still_tail
    for seq, configs in plan:
        progress.say(f"rrm eval: {seq.name}: references ({progress.elapsed():.0f} s)")
        r = new_renderer(seq, display, device)
        ref = render_references(r, seq, progress.say)
        refs[seq.name] = ref[seq.moving_frames - 1]
        shared = ex.share(seq, ref, r)
        tr = gaze_trace(s.gaze, frames, display, seq.fps)  # read once: the gaze and saccades
        g = sample_trace(tr, frames, seq.fps)
        sacc = saccade_marks(tr, display, frames, seq.fps)
        for c in configs:
            window = s.vdp_window if use_vdp and vdp_selected(c, s.vdp_ns) else None
            job = Job(
                len(jobs),
                seq.name,
                seq.moving_frames,
                c,
                g,
                display,
                s.stride,
                s.still_tail,
                window,
                device,
                sacc,
            )
            jobs.append(job)
            ex.submit(job, shared)
            for d in ex.finished(block=False):
                results[d.index] = progress(jobs[d.index], d)
    for d in ex.finished(block=True):
        results[d.index] = progress(jobs[d.index], d)
    return [results[i] for i in range(len(jobs))], refs


class _Progress:
    """One line on stderr per finished configuration: its sequence's count, its speedup and
    error, and (in parallel) the worker that computed it."""

    def __init__(self, plan, speeds, say, t0: float, show_worker: bool) -> None:
        self.say, self._speeds, self._t0, self._show_worker = say, speeds, t0, show_worker
        self._total = {q.name: len(c) for q, c in plan}
        self._done = dict.fromkeys(self._total, 0)

    def elapsed(self) -> float:
        return time.perf_counter() - self._t0

    def __call__(self, job: Job, d: Done) -> ErrorResult:
        res, q = d.result, job.sequence
        self._done[q] += 1
        jod = f", JOD {res.jod:.2f}" if res.jod_frames is not None else ""
        who = f"{d.worker}, " if self._show_worker else ""
        self.say(
            f"[{self._done[q]}/{self._total[q]}] {q}: {job.config.label}: speedup "
            f"{self._speeds[(q, job.config)].speedup:.2f}x, peripheral FLIP "
            f"{res.moving_mean('flip'):.3f}{jod} ({who}{d.seconds:.1f} s, total "
            f"{self.elapsed():.0f} s)"
        )
        return res


def _measure_speeds(plan, s: Settings, device: str, say, t0: float):
    """Every sequence's configurations timed against full refresh (`rrm.speed`), in this
    process, before any worker starts: {(sequence, config): Speed} and the adapter's name."""
    speeds = {}
    adapter = "?"
    for seq, configs in plan:
        say(
            f"rrm eval: {seq.name}: speed of {len(configs)} configurations at "
            f"{s.speed_size[0]}x{s.speed_size[1]} ({time.perf_counter() - t0:.0f} s)"
        )
        r = Renderer(seq.scene(), *s.speed_size, device=device)
        r.configure(screen_size_m=s.screen_size_m, viewing_distance_m=s.viewing_distance_m)
        seq.apply(r, 0)
        measured = measure_speed(
            r, [c.keywords for c in configs], s.speed_grid, s.speed_frames, log=say
        )
        for c, v in zip(configs, measured, strict=True):
            speeds[(seq.name, c)] = v
        adapter = r.adapter
    return speeds, adapter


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
