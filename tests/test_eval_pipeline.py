"""The evaluation pipeline: the still phase, gaze per frame, the equal-speedup comparison, and the
quick report end to end through the command line."""

import csv
import json
import math
import sys

import numpy as np
import pytest
from conftest import REQUIRE_SHARED, shared_file
from rrm import _core
from rrm.cli import main
from rrm.eval import baseline, metrics, sequences, sweep
from rrm.eval.report import parse_tables


@pytest.fixture(scope="module")
def small():
    d = metrics.Display(160, 96)
    seq = sequences.whitted_sequence(3, moving_frames=6)
    r = sweep.new_renderer(seq, d, "auto")
    refs = sweep.render_references(r, seq)
    gaze = sequences.gaze_per_frame("synthetic", 6 + 48 + 2, d)
    return d, seq, r, refs, gaze


@pytest.mark.parametrize(
    "cfg",
    [baseline.Config("rrm", n, order=o) for n in (2, 12) for o in baseline.ORDERS]
    + [baseline.Config("rrm", 48), baseline.Config("rrm", 4, fovea_deg=2.5)],
    ids=lambda c: c.label,
)
def test_rrm_is_exact_n_frames_after_the_motion_stops(small, cfg):
    d, seq, r, refs, gaze = small
    res = sweep.run_config(r, seq, cfg, refs, gaze, d, stride=3, still_tail=2)
    n = cfg.n
    mse = res.mse["overall"][res.moving :]
    assert len(mse) == n + 2
    assert mse[n - 2] > 0  # one frame short of a full cycle, a stale block is still visible
    assert (mse[n - 1 :] == 0).all()  # N frames after the stop: exactly the full render
    assert res.zero_after() == n
    assert res.still("flip", n - 1) == 0.0 and res.still("psnr", n - 1) == math.inf
    assert res.moving_mean("flip") > 0  # the moving frames do show stale blocks


def test_baseline_never_reaches_zero_and_n1_is_exact_at_once(small):
    d, seq, r, refs, gaze = small
    res = sweep.run_config(r, seq, baseline.Config("degraded", 4), refs, gaze, d, 3, 2)
    assert res.zero_after() is None and res.still("mse", 3) > 0
    res1 = sweep.run_config(r, seq, baseline.Config("degraded", 1), refs, gaze, d, 3, 2)
    assert res1.zero_after() == 1 and res1.moving_mean("flip") == 0.0


def test_sample_trace_holds_the_newest_valid_sample():
    tr = {
        "t_us": np.array([0, 10_000, 20_000, 30_000, 40_000]),
        "x": np.array([1.0, 2.0, 3.0, np.nan, 5.0]),
        "y": np.array([10.0, 20.0, 30.0, 40.0, 50.0]),
        "valid": np.array([True, True, False, True, True]),
    }
    g = sequences.sample_trace(tr, 4, fps=50.0)  # frames at 0, 20, 40, 60 ms
    assert g.tolist() == [[1, 10], [2, 20], [5, 50], [5, 50]]


@pytest.mark.parametrize("kind", ["synthetic", "recorded"])
def test_gaze_per_frame_recorded_and_synthetic(kind):
    if kind == "recorded":
        shared_file("gaze/freeview-1000hz-576x304.csv")
    d = metrics.Display(320, 180)
    g = sequences.gaze_per_frame(kind, 120, d)
    assert g.shape == (120, 2) and np.isfinite(g).all()
    assert np.ptp(g[:, 0]) > 5  # the eye moves


def test_gaze_per_frame_errors():
    d = metrics.Display(320, 180)
    with pytest.raises(ValueError):
        sequences.gaze_per_frame("mouse", 10, d)


def test_equal_speedup_interpolates_in_log_speedup():
    s, e = np.array([1.0, 4.0]), np.array([0.0, 0.2])
    got = baseline.at_equal_speedup(s, e, 2.0)
    assert got is not None and got[0] == pytest.approx(0.1)
    assert baseline.at_equal_speedup(s, e, 5.0) is None
    assert baseline.at_equal_speedup(s, e, 4.0)[0] == pytest.approx(0.2)


def test_quick_eval_writes_the_whole_report(tmp_path, capsys):
    out = tmp_path / "eval"
    assert main(["eval", "--quick", "--out", str(out)]) == 0
    n_configs = len(baseline.default_configs(quick=True))
    assert f"[{n_configs}/{n_configs}]" in capsys.readouterr().err  # one line per configuration
    md = (out / "report.md").read_text()
    tables = parse_tables(md)
    # One "every configuration" table per sequence: the Whitted scene with every configuration,
    # then with the 5 degree subset a mesh (the bunny, or without the shared data a procedural
    # mesh; CI, which has the data, must use the bunny) and the camera pan.
    everies = [t for t in tables if t and "exact after (frames)" in t[0]]
    names = [q.name for q in sequences.default_sequences()]
    assert len(everies) == len(names) == 3
    assert names[1] == ("bunny" if sequences.has_bunny() or REQUIRE_SHARED else "lumpy")
    assert names[2] == "pan3"
    configs = baseline.default_configs(quick=True)
    assert len(everies[0]) == len(configs)
    assert all(0 < len(t) <= len(configs) for t in everies[1:])
    # RRM with reprojection is in every sequence's table.
    assert all(any("reprojection" in r["family"] for r in t) for t in everies)
    every_row = [r for t in everies for r in t]
    for row in every_row:
        assert float(row["speedup"]) > 0 and float(row["ideal"]) >= 1.0
    rrm_rows = [r for r in every_row if r["family"].startswith("RRM")]
    assert rrm_rows
    for row in rrm_rows:
        # The still phase reaches zero error after N frames; with graded rates (adaptive
        # refresh, eccentricity or both) within their longest period (config["max_period"]: a
        # group refreshed at a lower rate waits longer); with the saccade refresh a saccade
        # after the stop may refresh the periphery sooner.
        n, exact, fam = int(row["N"]), row["exact after (frames)"], row["family"]
        rates = "eccentricity" if "eccentricity" in fam else "uniform"
        repay = 1.0 if "repay 1" in fam else 0.0
        period = _core.max_period(n, "adaptive" in fam, rates, saccade_repay=repay)
        if "saccade" in fam:
            assert exact != "never" and 1 <= int(exact) <= period, row
        elif period > n:
            assert exact != "never" and n <= int(exact) <= period, row
        else:
            assert exact == row["N"], row
    # The perceptual schedules' table, beside uniform RRM at N = 12.
    sched = [t for t in tables if t and "FLIP after landing" in t[0]]
    assert len(sched) == 3
    names = {r["schedule"] for r in sched[0]}
    assert {"plain", "reprojected", "eccentricity rates", "saccade refresh"} <= names
    for r in sched[0]:
        # The same ray budget as uniform RRM within 2%; the saccade refresh spends more.
        if r["schedule"] == "eccentricity rates":
            assert abs(float(r["rays vs RRM"]) - 1) <= 0.02, r
        if r["schedule"].startswith("saccade refresh"):
            assert float(r["rays vs RRM"]) > 1, r
    budgets = [t for t in tables if t and "nearest speedup" in t[0]]
    assert len(budgets) == 3
    assert {"N", "RRM FLIP", "reprojection FLIP", "nearest FLIP"} <= set(budgets[0][0])
    pngs = [p for p in md.split("(") if p.split(")")[0].endswith(".png")]
    assert len(pngs) >= 4
    for name in (p.split(")")[0] for p in pngs):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    data = json.loads((out / "results.json").read_text())
    rows = sum(len(t) for t in everies)
    assert len(data["rows"]) == rows and data["meta"]["quick"] is True
    with open(out / "results.csv") as fh:
        assert len(list(csv.DictReader(fh))) == rows
    # FovVideoVDP where pyfvvdp is installed (rrm[vdp]), on the configurations it picks alone.
    vdp = metrics.fovvdp_available()
    assert data["meta"]["fovvdp"] is vdp
    for r in data["rows"]:
        picked = vdp and r["fovea_deg"] == baseline.HEADLINE_FOVEA_DEG and r["order"] != "scattered"
        if not picked:
            assert r["moving_jod"] is None
        elif r["n"] == 1:
            assert r["moving_jod"] == 10.0  # exact: the full render
        else:
            assert 0.0 < r["moving_jod"] < 10.0, r
    assert ("JOD" in everies[0][0]) is vdp
    assert ("![JOD against N](jod-vs-n.png)" in md) is vdp
    if not vdp:
        assert "pip install 'rrm[vdp]'" in md


def test_rrm_eval_vdp_without_pyfvvdp_names_the_extra(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "pyfvvdp", None)  # `import pyfvvdp` fails as if missing
    assert main(["eval", "--quick", "--vdp", "--out", str(tmp_path / "eval")]) == 2
    err = capsys.readouterr().err
    assert "FovVideoVDP" in err and "pip install 'rrm[vdp]'" in err
    assert not (tmp_path / "eval").exists()  # refused before rendering


def test_rrm_eval_is_reachable_from_the_package():
    # In a fresh interpreter: here rrm.eval is already imported, which would hide a failure.
    import subprocess

    code = "import rrm, sys; rrm.eval.run; sys.exit('rrm.eval' not in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0


def test_ivt_finds_the_synthetic_traces_saccades():
    # The synthetic trace marks its saccades; I-VT at the gaze filter's 100 deg/s finds their
    # fast middle (not the slow start and end of each) and nothing in the fixations.
    d = metrics.Display(640, 360)
    tr = sequences.gaze_trace("synthetic", 300, d)
    found, marked = sequences.ivt(tr, d), tr["saccade"]
    assert found.sum() >= 0.5 * marked.sum() and not (found & ~marked).any()
    per_frame = sequences.saccade_per_frame("synthetic", 300, d)
    assert per_frame.shape == (300,) and 5 <= per_frame.sum() < 100


def test_post_landing_marks_the_frames_after_each_landing():
    s = np.zeros(30, bool)
    s[3:5] = True  # a saccade over frames 3 and 4: lands on 5
    s[20] = True  # lands on 21; frames 21 .. 26
    post = sweep.post_landing(s)
    want = np.zeros(30, bool)
    want[5 : 5 + sweep.POST_LANDING_FRAMES] = True
    want[21 : 21 + sweep.POST_LANDING_FRAMES] = True
    assert np.array_equal(post, want)
    s[8] = True  # a saccade inside the window is not "after landing"
    assert not sweep.post_landing(s)[8]


def test_the_schedules_focus_runs_its_configurations_alone(tmp_path, capsys):
    out = tmp_path / "eval"
    assert main(["eval", "--quick", "--configs", "schedules", "--no-vdp", "--out", str(out)]) == 0
    n = len(baseline.focus_configs(quick=True))
    assert f"[{n}/" in capsys.readouterr().err
    md = (out / "report.md").read_text()
    assert "--configs schedules" in md
    sched = [t for t in parse_tables(md) if t and "FLIP after landing" in t[0]]
    assert len(sched) == 3 and all(len(t) == 7 for t in sched)
