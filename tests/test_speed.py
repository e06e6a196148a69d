"""The paper's frame-rate method (`rrm.speed`), which `rrm bench` and `rrm eval` share: what it
steps and what it reports, on a real renderer (its timings are not checked, only their shape)."""

import math

import pytest
from conftest import make
from rrm.speed import FULL, gaze_grid, measure_speed


def test_the_grid_covers_the_screen_cell_by_cell():
    assert gaze_grid(40, 20, 2, 1) == [(10.0, 10.0), (30.0, 10.0)]
    assert len(gaze_grid(1920, 1080, 4, 3)) == 12


def test_each_configuration_runs_a_whole_cycle_per_position_against_full_refresh():
    r = make(0)
    configs = [
        {"preset": "rrm", "group": (3, 4), "fovea_deg": 5.0, "order": "serpentine"},
        {"preset": "degraded", "group": (2, 2), "fovea_deg": 5.0},
        FULL,
    ]
    start = r.frame
    speeds = measure_speed(r, configs, (2, 1), full_frames=2, upsample=True)
    # Warm-up: one frame of full refresh and of each; then per position two of full refresh, a
    # cycle of each (12, 4 and 1 frames) and one read-back frame of the degraded one.
    assert r.frame - start == (1 + 3) + 2 * (2 + 12 + 4 + 1 + 1)
    rrm, degraded, full = speeds
    assert full.ideal == pytest.approx(1.0, rel=1e-12), "full refresh traces what it traces"
    assert rrm.ideal > 1.0 and degraded.ideal > 1.0
    for s in speeds:
        assert s.ms > 0 and s.full_ms > 0 and s.cpu_ms > 0
        assert s.speedup == s.full_ms / s.ms and s.efficiency == s.speedup / s.ideal
    assert rrm.upsample_ms is None and full.upsample_ms is None
    assert degraded.upsample_ms is None or degraded.upsample_ms > 0  # no timestamps: None


def test_a_fixed_frame_count_replaces_the_cycle():
    r = make(0)
    start = r.frame
    (s,) = measure_speed(r, [{"preset": "rrm", "group": (3, 4)}], (1, 1), frames=3)
    assert r.frame - start == 2 + (2 + 3)
    assert not math.isnan(s.cpu_ms)


def test_a_reprojecting_configuration_is_timed_in_its_steady_state():
    """Switched on after full refresh, reprojection has no surfaces: its first frame traces
    every pixel. The method steps that frame untimed, so the rays it reports are the steady
    state's, a fraction of full refresh's (N = 12: about 1/12 plus the fovea and the holes)."""
    r = make(0)
    start = r.frame
    (s,) = measure_speed(r, [{"preset": "reproject", "group": (3, 4)}], (2, 1), frames=2)
    assert r.frame - start == 2 + 2 * (2 + 1 + 2)
    # Counting the first frame would put the mean at above half of full refresh's rays.
    assert s.ideal > 3.0, s


def test_a_reprojecting_configuration_is_timed_with_its_reprojection_running():
    """A still scene's frames skip reprojection (nothing moved), which would time it as free:
    the method nudges the eye by NUDGE on each of its timed frames, and puts it back after."""
    r = make(0)
    cam = r.camera
    measure_speed(r, [{"preset": "reproject", "group": (3, 4)}], (1, 1), frames=3)
    assert r.stats()["reprojected"] and r.stats()["reprojection"] == "warp"
    assert r.camera == cam
    r.step(readback=False)  # the eye moved back: this frame reprojects too
    r.step(readback=False)
    assert not r.stats()["reprojected"], "the same still scene, not nudged, skips it"
