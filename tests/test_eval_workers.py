"""`rrm eval --workers N` and `--cluster ray`: the error pass in other processes gives the serial
run's report, byte for byte but for the run's own seconds; a configuration's result does not
depend on what its renderer rendered before; bad counts and clusters are refused."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest
import rrm.eval
from rrm.cli import main
from rrm.eval import Settings, baseline, metrics, sequences, sweep
from rrm.eval.report import RUN_META, run_sentence
from rrm.eval.workers import RayPool
from rrm.speed import FULL, Speed, rays_traced

CLUSTER_HINT = "pip install 'rrm[cluster]'"
WORKERS = 2


def _tiny() -> Settings:
    """The quick eval smaller still: RRM at N = 4 plain, reprojected and adaptive (the two
    that keep state from frame to frame), the baseline at N = 1 and 4, 8 moving frames at
    128x72. FovVideoVDP off: where pyfvvdp is installed it would take most of the time."""
    s = Settings.for_quick()
    s.size, s.moving_frames, s.stride, s.vdp = (128, 72), 8, 4, False
    s.speed_size, s.speed_grid = (128, 72), (1, 1)
    s.configs = [
        baseline.Config("rrm", 4),
        baseline.Config("degraded", 1),
        baseline.Config("degraded", 4),
        baseline.Config("rrm", 4, reproject=True),
        baseline.Config("rrm", 4, reproject=True, adaptive=True),
    ]
    return s


def _rays_as_time(r, configs, grid, frames=None, log=None):
    """`rrm.speed.measure_speed`'s stand-in: a frame's time is its rays (every speedup the
    ideal one). Measured speedups differ from run to run as timings do, and the comparisons at
    equal speedup, the headline and the Pareto plot follow them; with this stand-in, in the
    parent like the real one, the whole report must match byte for byte."""

    def rays(keywords) -> float:
        r.configure(**keywords)
        r.step(readback=False)
        r.step(readback=False)  # the second: reprojection's first frame traces every pixel
        return rays_traced(r.stats())

    full = rays(FULL)
    return [Speed(full, v, full, v) for v in (rays(c) for c in configs)]


def _run(out: Path, **where) -> tuple[Path, list[str]]:
    lines: list[str] = []
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(rrm.eval, "measure_speed", _rays_as_time)
        rrm.eval.run(out, settings=_tiny(), log=lines.append, **where)
    return out, lines


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    return _run(tmp_path_factory.mktemp("serial") / "eval")


def _without_the_run(path: Path) -> bytes:
    """A report file's bytes without what belongs to the run, not the sweep (report.RUN_META):
    in results.json those meta keys, in report.md `run_sentence` (which must be there, once).
    No other file holds any of it."""
    if path.name == "results.json":
        data = json.loads(path.read_text())
        for k in RUN_META:
            data["meta"].pop(k)
        return json.dumps(data).encode()  # NaN stays "NaN": compared as text, equal to itself
    if path.name == "report.md":
        meta = json.loads((path.parent / "results.json").read_text())["meta"]
        md, sentence = path.read_text(), run_sentence(meta)
        assert md.count(sentence) == 1, sentence
        return md.replace(sentence, "").encode()
    return path.read_bytes()


def _assert_same_report(a: Path, b: Path) -> None:
    files = sorted(p.name for p in a.iterdir())
    assert files == sorted(p.name for p in b.iterdir())
    assert {"report.md", "results.json", "results.csv"} < set(files)
    assert sum(f.endswith(".png") for f in files) >= 4
    for name in files:
        assert _without_the_run(a / name) == _without_the_run(b / name), name


def _progress(lines: list[str]) -> list[str]:
    return [m for m in lines if m.startswith("[")]


def _execution(out: Path) -> str:
    return json.loads((out / "results.json").read_text())["meta"]["execution"]


def test_local_workers_give_the_serial_report(serial, tmp_path):
    out, lines = _run(tmp_path / "eval", workers=WORKERS)
    _assert_same_report(serial[0], out)
    assert _execution(serial[0]) == "in this process"
    assert _execution(out) == f"in {WORKERS} local worker processes"
    # One progress line per job, each naming the worker that computed it.
    progress = _progress(lines)
    assert len(progress) == len(_progress(serial[1])) > len(_tiny().configs)
    names = {m.split("(")[-1].split(",")[0] for m in progress}
    assert names <= {f"worker {i + 1}" for i in range(WORKERS)} and names


def test_ray_actors_give_the_serial_report(serial, tmp_path):
    ray = pytest.importorskip("ray", reason=f"Ray is not installed: {CLUSTER_HINT}")
    ray.init(num_cpus=WORKERS, include_dashboard=False)
    try:
        # Actors beyond the cluster's CPUs would wait for ever: refused, Ray left running.
        with pytest.raises(ValueError, match="CPUs"):
            RayPool(None, WORKERS + 1)
        assert ray.is_initialized()
        out, lines = _run(tmp_path / "eval", cluster="ray", workers=WORKERS)
    finally:
        ray.shutdown()
    _assert_same_report(serial[0], out)
    assert _execution(out) == f"in {WORKERS} Ray actors"
    names = {m.split("(")[-1].split(",")[0] for m in _progress(lines)}
    assert names <= {f"ray actor {i + 1}" for i in range(WORKERS)} and names


@pytest.fixture(scope="module")
def small():
    d = metrics.Display(160, 96)
    seq = sequences.whitted_sequence(3, moving_frames=6)
    r = sweep.new_renderer(seq, d, "auto")
    refs = sweep.render_references(r, seq)
    gaze = sequences.gaze_per_frame("synthetic", 6 + 9 + 2, d)
    return d, seq, r, refs, gaze


def _same(a: sweep.ErrorResult, b: sweep.ErrorResult) -> bool:
    arrays = [(a.ecc_flip, b.ecc_flip), (a.snapshot, b.snapshot)]
    for m in ("mse", "psnr", "ssim", "flip"):
        arrays += [(getattr(a, m)[k], getattr(b, m)[k]) for k in getattr(a, m)]
    return a.rays == b.rays and all(np.array_equal(x, y, equal_nan=True) for x, y in arrays)


@pytest.mark.parametrize(
    "cfg",
    [
        baseline.Config("rrm", 4),
        baseline.Config("rrm", 4, order="scattered"),
        baseline.Config("rrm", 4, reproject=True),
        baseline.Config("rrm", 4, reproject=True, adaptive=True),
        baseline.Config("degraded", 4),
    ],
    ids=lambda c: c.label,
)
def test_a_result_does_not_depend_on_the_renderer_s_past(small, cfg):
    # What lets the workers split the sweep: the same configuration on a new renderer and on
    # one that has rendered something else (another phase of the cycle, reprojection's
    # surfaces and adaptive refresh's credits of another motion) gives the same numbers.
    d, seq, used, refs, gaze = small
    other = baseline.Config("rrm", 4, reproject=True, adaptive=True)
    sweep.run_config(used, seq, other, refs, gaze, d, 3, 2)
    if used.frame % cfg.n == 0:
        used.step(readback=False)  # so the cycle's phase is not a new renderer's
    fresh = sweep.new_renderer(seq, d, "auto")
    a = sweep.run_config(fresh, seq, cfg, refs, gaze, d, 3, 2)
    b = sweep.run_config(used, seq, cfg, refs, gaze, d, 3, 2)
    assert a.moving_mean("flip") > 0  # stale blocks: errors that a wrong phase would change
    assert _same(a, b)


@pytest.mark.parametrize("n", ["0", "-1", "two", "1.5"])
def test_a_bad_worker_count_is_refused_by_the_command_line(n, tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        main(["eval", "--quick", "--workers", n, "--out", str(tmp_path / "eval")])
    assert e.value.code == 2
    assert "workers must be a whole number of processes, 1 or more" in capsys.readouterr().err
    assert not (tmp_path / "eval").exists()


@pytest.mark.parametrize("n", [0, -1, 1.5, "2", True])
def test_a_bad_worker_count_is_refused_by_run(n, tmp_path):
    with pytest.raises(ValueError, match="workers must be a whole number"):
        rrm.eval.run(tmp_path / "eval", quick=True, workers=n)
    assert not (tmp_path / "eval").exists()  # refused before rendering


@pytest.mark.parametrize("cluster", ["foo", "ray:/", "ray://", "dask"])
def test_a_bad_cluster_is_refused(cluster, tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        main(["eval", "--quick", "--cluster", cluster, "--out", str(tmp_path / "eval")])
    assert e.value.code == 2
    assert "cluster must be 'ray' or 'ray://ADDRESS'" in capsys.readouterr().err
    with pytest.raises(ValueError, match="cluster must be"):
        rrm.eval.run(tmp_path / "eval", quick=True, cluster=cluster)
    assert not (tmp_path / "eval").exists()


def test_cluster_without_ray_names_the_extra(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` fails as if missing
    assert main(["eval", "--quick", "--cluster", "ray", "--out", str(tmp_path / "eval")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "rrm eval --cluster" in err[0] and CLUSTER_HINT in err[0]
    assert not (tmp_path / "eval").exists()


def test_the_command_line_hands_workers_and_cluster_on(monkeypatch, tmp_path):
    got = {}
    monkeypatch.setattr(rrm.eval, "run", lambda *a, **kw: got.update(kw))
    out = str(tmp_path / "eval")
    assert (
        main(["eval", "--quick", "--workers", "3", "--cluster", "ray://h:10001", "--out", out]) == 0
    )
    assert got["workers"] == 3 and got["cluster"] == "ray://h:10001"
    assert "--workers" not in got["command"]  # the command names what decides the numbers
    assert main(["eval", "--quick", "--out", out]) == 0
    assert got["workers"] is None and got["cluster"] is None
