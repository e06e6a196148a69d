"""Traces: the synthetic generator, CSV loading (the real 1000 Hz recording) and mapping."""

import math

import numpy as np
import pytest
import rrm.gaze
from conftest import REC_SCREEN


def eccentricity_deg(x, y, size_px, screen_m, distance_m):
    mx = (np.asarray(x) / size_px[0] - 0.5) * screen_m[0]
    my = (np.asarray(y) / size_px[1] - 0.5) * screen_m[1]
    return np.degrees(np.arctan(np.hypot(mx, my) / distance_m))


def test_synthetic_trace_shape_and_units():
    tr = rrm.gaze.synthetic_trace(3.0, 500.0, width=800, height=600, seed=4)
    assert set(tr) >= {"t_us", "x", "y", "valid"}
    assert tr["t_us"].dtype == np.int64 and tr["x"].dtype == np.float64
    assert tr["valid"].dtype == np.bool_ and tr["valid"].all()
    assert len(tr["x"]) == 1500 and tr["t_us"][1] == 2000
    assert np.all(np.diff(tr["t_us"]) == 2000)
    # Starts at the centre (within noise and drift: 0.3 degrees is ~5 px at 800 px on 0.53 m).
    assert abs(tr["x"][0] - 400) < 10 and abs(tr["y"][0] - 300) < 10
    assert (tr["x"] >= 0).all() and (tr["x"] < 800).all()
    assert (tr["y"] >= 0).all() and (tr["y"] < 600).all()


def test_synthetic_trace_is_seeded():
    a = rrm.gaze.synthetic_trace(1.0, seed=1)
    b = rrm.gaze.synthetic_trace(1.0, seed=1)
    c = rrm.gaze.synthetic_trace(1.0, seed=2)
    np.testing.assert_array_equal(a["x"], b["x"])
    assert not np.array_equal(a["x"], c["x"])


def test_synthetic_saccades_have_main_sequence_amplitudes():
    tr = rrm.gaze.synthetic_trace(60.0, 1000.0, seed=9)
    sac = tr["saccade"].astype(np.int8)
    starts = np.flatnonzero(np.diff(sac) == 1) + 1
    ends = np.flatnonzero(np.diff(sac) == -1) + 1
    ends = ends[ends > starts[0]]
    n = min(len(starts), len(ends))
    starts, ends = starts[:n], ends[:n]
    assert n > 150, n  # one saccade per ~300 ms
    geo = ((1920, 1080), rrm.gaze.DEFAULT_SCREEN_M, rrm.gaze.DEFAULT_DISTANCE_M)

    def direction(i):
        mx = (tr["x"][i] / 1920 - 0.5) * geo[1][0]
        my = (tr["y"][i] / 1080 - 0.5) * geo[1][1]
        v = np.stack([mx, my, np.full_like(mx, geo[2])], -1)
        return v / np.linalg.norm(v, axis=-1, keepdims=True)

    a, b = direction(starts - 1), direction(ends)
    amp = np.degrees(np.arccos(np.clip((a * b).sum(-1), -1, 1)))
    dur_ms = (ends - starts).astype(float)
    assert 3.0 < np.median(amp) < 7.5, np.median(amp)
    assert amp.max() < 16.0 and amp.min() > 1.0
    # Duration 2.2 ms/deg * A + 21 ms, to within 4 samples (the noise moves the measured ends).
    assert np.abs(dur_ms - (2.2 * amp + 21)).max() < 4.0
    fix_ms = (starts[1:] - ends[:-1]).astype(float)
    assert 200 <= np.median(fix_ms) <= 320, np.median(fix_ms)


@pytest.mark.parametrize(
    "kw",
    [
        dict(duration_s=-1.0),
        dict(duration_s=float("nan")),
        dict(duration_s=1.0, rate_hz=0.0),
        dict(duration_s=1.0, width=0),
        dict(duration_s=1.0, viewing_distance_m=-0.6),
        dict(duration_s=1.0, seed=-1),
        dict(duration_s=1.0, blinks_per_min=float("inf")),
    ],
)
def test_synthetic_trace_rejects_bad_arguments(kw):
    with pytest.raises(ValueError):
        rrm.gaze.synthetic_trace(**kw)


def test_load_recording(trace_file):
    tr = rrm.gaze.load_trace(trace_file)
    n = len(tr["t_us"])
    assert n > 8000
    assert tr["t_us"].dtype == np.int64
    assert np.all(np.diff(tr["t_us"]) > 0)
    # 1000 Hz: the median interval is exactly 1 ms.
    assert np.median(np.diff(tr["t_us"])) == 1000
    v = tr["valid"]
    assert 0.5 < v.mean() <= 1.0
    assert (tr["x"][v] >= 0).all() and (tr["x"][v] <= 576).all()
    assert (tr["y"][v] >= 0).all() and (tr["y"][v] <= 304).all()


def test_map_trace_keeps_eccentricity(trace_file):
    tr = rrm.gaze.load_trace(trace_file)
    m = rrm.gaze.map_trace(tr, **REC_SCREEN, width=1920, height=1080)
    v = tr["valid"]
    e_src = eccentricity_deg(tr["x"][v], tr["y"][v], (576, 304), (0.475, 0.2506), 0.753)
    e_dst = eccentricity_deg(
        m["x"][v], m["y"][v], (1920, 1080), rrm.gaze.DEFAULT_SCREEN_M, rrm.gaze.DEFAULT_DISTANCE_M
    )
    np.testing.assert_allclose(e_dst, e_src, atol=1e-9)
    np.testing.assert_array_equal(m["t_us"], tr["t_us"])
    np.testing.assert_array_equal(m["valid"], tr["valid"])
    # The centre maps to the centre; a smaller render scales pixels, not angles.
    c = rrm.gaze.map_trace(
        {"x": np.array([288.0]), "y": np.array([152.0])}, **REC_SCREEN, width=640, height=360
    )
    assert c["x"][0] == pytest.approx(320) and c["y"][0] == pytest.approx(180)
    # The input is not modified.
    assert tr["x"][0] == pytest.approx(float(trace_file.read_text().split("\n")[1].split(",")[1]))
    # 1 degree right of centre on the source lands 1 degree right on the destination.
    x1 = 288 + 0.753 * math.tan(math.radians(1)) / 0.475 * 576
    d = rrm.gaze.map_trace(
        {"x": np.array([x1]), "y": np.array([152.0])}, **REC_SCREEN, width=1920, height=1080
    )
    w_m, d_m = rrm.gaze.DEFAULT_SCREEN_M[0], rrm.gaze.DEFAULT_DISTANCE_M
    x_expect = 960 + d_m * math.tan(math.radians(1)) / w_m * 1920
    # 1e-5 px: the display geometry is held in f32 (6e-8 relative) over a 38 px offset.
    assert d["x"][0] == pytest.approx(x_expect, abs=1e-5)


def test_load_trace_errors(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("t_ms,x,y\n0,1,2\n1,oops,2\n")
    with pytest.raises(ValueError, match="line 3"):
        rrm.gaze.load_trace(p)
    with pytest.raises(ValueError, match="cannot read"):
        rrm.gaze.load_trace(tmp_path / "missing.csv")
    with pytest.raises(ValueError, match="'x' and 'y'"):
        rrm.gaze.map_trace({"t_us": np.zeros(1)}, **REC_SCREEN, width=10, height=10)
