"""The error pass in other processes: `rrm eval --workers N` (local processes) and
`--cluster ray` / `--cluster ray://ADDRESS` (Ray actors, the optional extra rrm[cluster]).

What is distributed: each configuration's error pass on one sequence (`sweep.run_config`: its
frames rendered and compared with the references by PSNR, SSIM, FLIP and FovVideoVDP), which is
nearly all of the eval's time. What stays in the parent: the speed measurement, before any
worker starts (`rrm.speed` times full refresh and every configuration side by side in one
process on an otherwise idle machine; frame times taken in processes that share the cores would
measure the sharing), the references (rendered once per sequence and handed to every worker),
and the report.

Each worker keeps a renderer per sequence, made for its first configuration of that sequence and
reused for the next ones, as the serial run reuses one. `sweep.start_afresh` makes a
configuration's result independent of what its renderer rendered before, so it does not matter
which worker gets which configuration; results are put back in the serial order whatever order
they finish in. So the report is the serial run's, byte for byte, but for what is timed: the
speeds (which differ as much between two serial runs) and the run's seconds (`report.RUN_META`).
"""

from __future__ import annotations

import concurrent.futures as cf
import functools
import multiprocessing
import os
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._core import Renderer
from .._extras import require
from ..scenes import models_dir
from .baseline import Config
from .metrics import Display
from .sequences import Sequence, default_sequences
from .sweep import ErrorResult, new_renderer, run_config

# `--cluster`'s values: Ray started here (or the cluster RAY_ADDRESS names), or a Ray client
# address.
RAY = "ray"
RAY_CLIENT = "ray://"
# What a Ray actor asks of its node (lavapipe renders on every core of the node regardless).
RAY_ACTOR_CPUS = 1


@dataclass
class Job:
    """One configuration on one sequence: what a worker needs besides the references."""

    index: int  # its place in the serial order
    sequence: str
    moving_frames: int
    config: Config
    gaze: np.ndarray
    display: Display
    stride: int
    still_tail: int
    vdp_frames: tuple[int, int] | None  # [start, stop) of the moving frames, or None
    device: str
    saccades: np.ndarray | None = None  # per frame, sequences.saccade_per_frame


@dataclass
class Done:
    index: int
    result: ErrorResult
    worker: str
    seconds: float


def check_workers(workers: int | None) -> int | None:
    """`workers` if it is a whole number of processes (None: the default), else ValueError."""
    if workers is None:
        return None
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be a whole number of processes, 1 or more, got {workers!r}")
    return workers


def parse_cluster(cluster: str | None) -> str | None:
    """The Ray address of `--cluster` (None for a local instance, or the cluster RAY_ADDRESS
    names), or ValueError for anything but 'ray' and 'ray://ADDRESS'."""
    if cluster == RAY:
        return None
    if isinstance(cluster, str) and cluster.startswith(RAY_CLIENT) and len(cluster) > 6:
        return cluster
    raise ValueError(f"cluster must be '{RAY}' or '{RAY_CLIENT}ADDRESS', got {cluster!r}")


def _sequence(name: str, moving_frames: int) -> Sequence:
    for seq in default_sequences(moving_frames):
        if seq.name == name:
            return seq
    # Only the mesh sequence varies: the bunny where its model is found, else a procedural one.
    raise ValueError(
        f"the sequence {name!r} is not available in worker process {os.getpid()} (the bunny "
        f"model is looked for in {models_dir()}; set $RRM_MODELS there)"
    )


class Worker:
    """Runs jobs on renderers of its own, one per sequence, each made when first needed."""

    def __init__(self, name: str) -> None:
        self.name = name
        self._renderers: dict[str, tuple[Sequence, Renderer]] = {}

    def adopt(self, seq: Sequence, renderer: Renderer) -> None:
        """Uses `renderer` (at the jobs' display size) for `seq` instead of making one."""
        self._renderers[seq.name] = (seq, renderer)

    def run(self, job: Job, refs: Any) -> Done:
        t = time.perf_counter()
        if job.sequence not in self._renderers:
            seq = _sequence(job.sequence, job.moving_frames)
            self._renderers[seq.name] = (seq, new_renderer(seq, job.display, job.device))
        seq, r = self._renderers[job.sequence]
        window = range(*job.vdp_frames) if job.vdp_frames is not None else None
        res = run_config(
            r,
            seq,
            job.config,
            refs,
            job.gaze,
            job.display,
            job.stride,
            job.still_tail,
            window,
            job.saccades,
        )
        return Done(job.index, res, self.name, time.perf_counter() - t)


class InProcess:
    """The serial run: each job runs here as it is submitted, on the references' renderer."""

    label = "in this process"

    def __init__(self) -> None:
        self._worker = Worker("main")
        self._done: list[Done] = []

    def share(self, seq: Sequence, refs: list[np.ndarray], renderer: Renderer) -> Any:
        self._worker.adopt(seq, renderer)
        return refs

    def submit(self, job: Job, refs: Any) -> None:
        self._done.append(self._worker.run(job, refs))

    def finished(self, block: bool) -> Iterator[Done]:
        while self._done:
            yield self._done.pop(0)

    def close(self) -> None:
        pass


# The worker of a local pool's process (`_pool_start`).
_WORKER: Worker | None = None


def _pool_start(numbers) -> None:
    global _WORKER
    # Each process takes the next of 1 .. N: how the progress lines name it.
    _WORKER = Worker(f"worker {numbers.get()}")


@functools.lru_cache(maxsize=4)
def _load_refs(path: str) -> np.ndarray:
    # Mapped, not read: the workers of one machine share the pages.
    return np.load(path, mmap_mode="r")


def _pool_run(job: Job, refs_path: str) -> Done:
    assert _WORKER is not None, "the pool's initializer makes the worker"
    return _WORKER.run(job, _load_refs(refs_path))


class LocalPool:
    """`workers` local processes (spawned: a fresh interpreter each, no forked GPU state); the
    references go to them as .npy files in a temporary folder, which each maps once."""

    def __init__(self, workers: int) -> None:
        self.label = f"in {workers} local worker processes"
        self._tmp = tempfile.TemporaryDirectory(prefix="rrm-eval-")
        ctx = multiprocessing.get_context("spawn")
        numbers = ctx.SimpleQueue()
        for i in range(workers):
            numbers.put(i + 1)
        self._pool = cf.ProcessPoolExecutor(
            workers, mp_context=ctx, initializer=_pool_start, initargs=(numbers,)
        )
        self._futures: set[cf.Future] = set()

    def share(self, seq: Sequence, refs: list[np.ndarray], renderer: Renderer) -> Any:
        path = Path(self._tmp.name) / f"{seq.name}.npy"
        np.save(path, np.stack(refs))
        return str(path)

    def submit(self, job: Job, refs: Any) -> None:
        self._futures.add(self._pool.submit(_pool_run, job, refs))

    def finished(self, block: bool) -> Iterator[Done]:
        """The jobs finished so far (`block`: every job, as each finishes)."""
        while self._futures:
            done, self._futures = cf.wait(
                self._futures, timeout=None if block else 0, return_when=cf.FIRST_COMPLETED
            )
            if not done:
                return
            for f in done:
                yield f.result()

    def close(self) -> None:
        # After a failure the jobs not started are dropped, not run to the end.
        self._pool.shutdown(wait=True, cancel_futures=True)
        self._tmp.cleanup()


class RayPool:
    """An actor per worker on a Ray cluster (started here for `address` None, unless Ray is
    already initialised or RAY_ADDRESS names one), each holding its renderers like a local
    worker; the references go to the object store once per sequence. `workers` None: one actor
    per CPU of the cluster."""

    def __init__(self, address: str | None, workers: int | None) -> None:
        ray = require("ray", "rrm eval --cluster")
        self._ray = ray
        self._started = not ray.is_initialized()
        if self._started:
            # A Ray client (ray://) takes no dashboard flag; a local instance needs none.
            ray.init(address=address, **({} if address else {"include_dashboard": False}))
        cpus = int(ray.cluster_resources().get("CPU", 0))
        n = workers or max(1, cpus // RAY_ACTOR_CPUS)
        if n * RAY_ACTOR_CPUS > cpus:
            self.close()
            # Actors beyond the cluster's CPUs would wait for them, and the sweep with them.
            raise ValueError(
                f"{n} Ray workers need {n * RAY_ACTOR_CPUS} CPUs, the cluster has {cpus}"
            )
        actor = ray.remote(num_cpus=RAY_ACTOR_CPUS)(Worker)
        self._idle = [actor.remote(f"ray actor {i + 1}") for i in range(n)]
        self._actors = list(self._idle)
        self._backlog: list[tuple[Job, Any]] = []
        self._running: dict[Any, Any] = {}  # ObjectRef of a Done -> the actor computing it
        self.label = f"in {n} Ray actors"

    def share(self, seq: Sequence, refs: list[np.ndarray], renderer: Renderer) -> Any:
        return self._ray.put(np.stack(refs))

    def submit(self, job: Job, refs: Any) -> None:
        self._backlog.append((job, refs))
        self._dispatch()

    def _dispatch(self) -> None:
        # Jobs go to idle actors in the serial order, so the first sequences finish first.
        while self._idle and self._backlog:
            actor = self._idle.pop(0)
            job, refs = self._backlog.pop(0)
            # `refs` as an argument of its own: Ray hands the actor the array, not the ObjectRef.
            self._running[actor.run.remote(job, refs)] = actor

    def finished(self, block: bool) -> Iterator[Done]:
        while self._running:
            ready, _ = self._ray.wait(
                list(self._running), num_returns=1, timeout=None if block else 0
            )
            if not ready:
                return
            for ref in ready:
                self._idle.append(self._running.pop(ref))
                try:
                    done = self._ray.get(ref)
                except self._ray.exceptions.RayError as e:
                    raise RuntimeError(f"a Ray worker failed: {e}") from e
                self._dispatch()
                yield done

    def close(self) -> None:
        for a in getattr(self, "_actors", []):
            self._ray.kill(a)
        if self._started:
            self._ray.shutdown()


def backend(workers: int | None, cluster: str | None) -> InProcess | LocalPool | RayPool:
    """Where the error pass runs: here (no cluster, at most 1 worker), in local processes, or on
    Ray. Arguments checked by `check_workers` and `parse_cluster`."""
    if cluster is not None:
        return RayPool(parse_cluster(cluster), workers)
    if workers is None or workers == 1:
        return InProcess()
    return LocalPool(workers)
