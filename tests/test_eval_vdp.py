"""FovVideoVDP in the evaluation (the optional extra rrm[vdp]): the real pyfvvdp on small videos
with known orderings, foveated on the gaze of every frame, and its place in the sweep. Without
pyfvvdp the tests that need it skip with the reason; the rest run everywhere.

Sizes: 128x72 frames on a screen 0.1062 m wide at 0.6 m, the eval's 12.6 pixels per degree
(128 pixels = 10 degrees), 10 frames; each metric call takes well under a second on one core."""

import math
import os
import sys

import numpy as np
import pytest
from conftest import seeded_rng
from rrm._extras import MissingExtra
from rrm.eval import baseline, metrics, sequences, sweep

SKIP_REASON = "pyfvvdp not installed: pip install 'rrm[vdp]'"
W, H, F = 128, 72, 10
DISPLAY = metrics.Display(W, H, (0.1062, 0.0598), 0.6)
LEFT, RIGHT = (16, 36), (112, 36)  # 7.6 degrees apart
# The noise seed of the distortions (the orderings below hold for any; the margins were
# measured with this one: 0.30 JOD fovea against periphery, 0.25 gaze following against not).
NOISE_SEED = 2
MARGIN_JOD = 0.1


@pytest.fixture(scope="module")
def vdp():
    if not metrics.fovvdp_available():
        if os.environ.get("RRM_REQUIRE_VDP") == "1":  # CI installs it (make test with the flag)
            pytest.fail(f"RRM_REQUIRE_VDP=1 but {SKIP_REASON}")
        pytest.skip(SKIP_REASON)
    import torch

    torch.set_num_threads(1)  # the machine is shared; the videos are tiny
    return metrics


@pytest.fixture(scope="module")
def video() -> np.ndarray:
    """(F, H, W, 3) uint8: a still, blocky texture of mid-range values (4x4-pixel blocks)."""
    g = seeded_rng(1)  # its own seed: the scores the tests expect were measured on this texture
    tex = g.integers(60, 196, size=(H // 4, W // 4, 3)).astype(np.uint8)
    return np.repeat(tex.repeat(4, axis=0).repeat(4, axis=1)[None], F, axis=0)


def distort(frames: np.ndarray, at: tuple[int, int], r: int = 8, amp: int = 40) -> np.ndarray:
    """Pixel noise of +-`amp` on a 2r x 2r square centred `at`, the same on every frame."""
    out = frames.astype(np.int32)
    x, y = at
    noise = seeded_rng(NOISE_SEED).integers(-amp, amp + 1, size=(2 * r, 2 * r, 3))
    out[:, y - r : y + r, x - r : x + r] += noise
    return np.clip(out, 0, 255).astype(np.uint8)


def gaze_at(*points: tuple[int, int]) -> np.ndarray:
    """(F, 2): the frames split evenly between `points`, in order."""
    return np.array([points[i * len(points) // F] for i in range(F)], dtype=np.float64)


def test_identical_videos_score_the_maximum(vdp, video):
    q = vdp.fovvdp(video, video, gaze_at(LEFT), 60.0, DISPLAY)
    assert q == pytest.approx(10.0, abs=1e-4)


def test_a_degraded_video_scores_lower(vdp, video):
    worse = distort(video, LEFT)
    q = vdp.fovvdp(video, worse, gaze_at(LEFT), 60.0, DISPLAY)
    assert q < 10.0 - MARGIN_JOD
    much_worse = distort(video, LEFT, amp=80)
    assert vdp.fovvdp(video, much_worse, gaze_at(LEFT), 60.0, DISPLAY) < q - MARGIN_JOD


def test_a_distortion_at_the_gaze_costs_more_than_in_the_periphery(vdp, video):
    test = distort(video, LEFT)
    fovea = vdp.fovvdp(video, test, gaze_at(LEFT), 60.0, DISPLAY)
    periphery = vdp.fovvdp(video, test, gaze_at(RIGHT), 60.0, DISPLAY)
    assert fovea < periphery - MARGIN_JOD


def test_the_gaze_of_every_frame_is_used(vdp, video):
    # The distortion is on the left for the first half, on the right for the second. A gaze
    # that follows it and one that is always on the other side have the same mean gaze (the
    # centre), so only a metric that takes each frame's gaze tells them apart. At 20 Hz the
    # metric's 250 ms temporal filter spans 5 frames, so little of one half leaks into the other.
    test = video.copy()
    half = F // 2
    test[:half] = distort(video[:half], LEFT)
    test[half:] = distort(video[half:], RIGHT)
    following = gaze_at(LEFT, RIGHT)
    away = gaze_at(RIGHT, LEFT)
    assert following.mean(axis=0).tolist() == away.mean(axis=0).tolist()
    q_follow = vdp.fovvdp(video, test, following, 20.0, DISPLAY)
    q_away = vdp.fovvdp(video, test, away, 20.0, DISPLAY)
    assert q_follow < q_away - MARGIN_JOD


def test_the_geometry_is_the_displays_own(vdp):
    for d in (DISPLAY, metrics.Display(640, 360)):
        geom = vdp.fovvdp_geometry(d)
        assert tuple(geom.resolution) == (d.width_px, d.height_px)
        assert geom.display_size_m[0] == pytest.approx(d.screen_size_m[0], rel=1e-9)
        assert geom.display_size_m[1] == pytest.approx(d.screen_size_m[1], rel=5e-3)
        assert geom.distance_m == d.viewing_distance_m
        assert geom.get_ppd() == pytest.approx(d.pixels_per_degree, rel=1e-4)


def test_bad_input_is_refused(vdp, video):
    g = gaze_at(LEFT)
    with pytest.raises(ValueError, match="gaze"):
        vdp.fovvdp(video, video, g[:-1], 60.0, DISPLAY)
    with pytest.raises(ValueError, match="gaze"):
        vdp.fovvdp(video, video, np.full((F, 2), math.nan), 60.0, DISPLAY)
    with pytest.raises(ValueError, match="uint8"):
        vdp.fovvdp(video.astype(np.float32), video, g, 60.0, DISPLAY)
    with pytest.raises(ValueError, match="display"):
        vdp.fovvdp(video, video, g, 60.0, metrics.Display(W * 2, H * 2))
    with pytest.raises(ValueError, match="per second"):
        vdp.fovvdp(video, video, g, 0.0, DISPLAY)


def test_without_pyfvvdp_the_metric_names_the_extra(monkeypatch, video):
    # sys.modules[name] = None makes `import name` raise ImportError, as when it is missing.
    monkeypatch.setitem(sys.modules, "pyfvvdp", None)
    assert not metrics.fovvdp_available()
    with pytest.raises(MissingExtra, match=r"pip install 'rrm\[vdp\]'"):
        metrics.fovvdp(video, video, gaze_at(LEFT), 60.0, DISPLAY)


def test_the_subset_is_chosen_by_fovea_and_n_alone():
    sel = baseline.vdp_selected
    assert sel(baseline.Config("rrm", 12)) and sel(baseline.Config("degraded", 12, upsample="blur"))
    assert not sel(baseline.Config("rrm", 12, fovea_deg=2.5))
    assert not sel(baseline.Config("rrm", 12, order="scattered"))  # the order study is FLIP's
    assert not sel(baseline.Config("rrm", 12), ns=(4,))
    assert sel(baseline.Config("degraded", 2)) and not sel(baseline.Config("rrm", 2))
    picked = [c for c in baseline.default_configs() if sel(c)]
    assert {c.n for c in picked} == set(baseline.VDP_NS) | set(baseline.BRACKET_NS)


@pytest.fixture(scope="module")
def small():
    d = metrics.Display(160, 96)
    seq = sequences.whitted_sequence(3, moving_frames=8)
    r = sweep.new_renderer(seq, d, "auto")
    refs = sweep.render_references(r, seq)
    gaze = sequences.gaze_per_frame("synthetic", 8 + 12 + 2, d)
    return d, seq, r, refs, gaze


def test_the_sweep_gives_any_configuration_a_jod(vdp, small):
    d, seq, r, refs, gaze = small
    window = range(0, seq.moving_frames)
    # Not one of vdp_selected's: run_config computes JOD for whatever it is asked to.
    cfg = baseline.Config("rrm", 12, order="scattered")
    res = sweep.run_config(r, seq, cfg, refs, gaze, d, 3, 2, window)
    assert res.jod_frames == (0, seq.moving_frames)
    assert 0.0 < res.jod < 10.0 - MARGIN_JOD  # stale blocks while moving
    exact = sweep.run_config(r, seq, baseline.Config("degraded", 1), refs, gaze, d, 3, 2, window)
    assert exact.jod == 10.0  # identical to the references
    plain = sweep.run_config(r, seq, baseline.Config("rrm", 12), refs, gaze, d, 3, 2)
    assert plain.jod_frames is None and math.isnan(plain.jod)
    with pytest.raises(ValueError, match="vdp_frames"):
        sweep.run_config(r, seq, baseline.Config("rrm", 4), refs, gaze, d, 3, 2, range(0, 99))
