"""Perceptual scheduling beyond the paper (schedule/rates.rs): refresh rates graded by
eccentricity (`configure(rates="eccentricity")`) at uniform RRM's ray budget, and a periphery
refresh on each saccade's landing frame (`configure(saccade_refresh=True)`), driven by
`set_gaze(saccade=...)` and by a real gaze feed (UDP on 127.0.0.1) whose I-VT filter reports the
saccades."""

import math

import numpy as np
import pytest
import rrm.gaze as G
import rrm.viewer
from conftest import REC_SCREEN, H, W, Waits, make, recording
from gaze_helpers import Sender, pack, wait_until
from rrm import _core
from rrm.eval.sequences import whitted_sequence

# RRM and its motion options, each with graded rates.
COMBOS = {
    "rrm": {},
    "reproject": {"reproject": True},
    "adaptive": {"reproject": True, "adaptive": True},
}
# Gaze positions that put the fovea at the centre, in corners and off-centre.
GAZES = [(80.0, 48.0), (10.0, 10.0), (150.0, 90.0), (40.0, 70.0)]


def traced(r) -> int:
    """The frame's primary rays the schedule chose (reprojection's holes are traced on top)."""
    s = r.stats()
    return s["rays"][0] - s["holes"]


def cycle_pixels(r) -> int:
    """The pixels of one whole cycle of every group: the image's blocks, overhang included."""
    bw, bh = r.config["block"]
    return math.ceil(W / bw) * bw * math.ceil(H / bh) * bh


@pytest.mark.parametrize("combo", list(COMBOS))
def test_graded_rates_keep_uniform_rrms_ray_budget(combo):
    # The bound: rays per frame within 2% of uniform RRM at the same N, as stats()
    # counts them, over a run with the fovea in four places (each held 48 frames).
    per_frame = {}
    for rates in ("uniform", "eccentricity"):
        r = make(0, rates=rates, **COMBOS[combo])
        rays = []
        for gx, gy in GAZES:
            for _ in range(48):
                r.set_gaze(gx, gy)
                r.step(readback=False)
                rays.append(traced(r))
        per_frame[rates] = np.mean(rays)
    ratio = per_frame["eccentricity"] / per_frame["uniform"]
    assert abs(ratio - 1) <= 0.02, per_frame


def test_graded_rates_spend_more_near_the_fovea():
    # The model: a block near the gaze is refreshed more often than one far out, uniform RRM
    # refreshes both once every N frames.
    r = make(0, rates="eccentricity")
    n, frames = r.config["n"], 4 * r.config["max_period"]
    count = np.zeros((H, W))
    for _ in range(frames):
        r.set_gaze(10.0, 10.0)  # the fovea in the top-left corner
        r.step(readback=False)
        count += r.last_refresh() == r.frame - 1
    near = count[20:40, 20:40].mean()  # just outside the 5 degree fovea
    far = count[70:, 120:].mean()  # the far corner
    assert near > frames / n > far, (near, frames / n, far)


@pytest.mark.parametrize("combo", list(COMBOS))
def test_every_pixel_is_refreshed_within_the_longest_period(combo):
    r = make(0, rates="eccentricity", **COMBOS[combo])
    period = r.config["max_period"]
    assert period == _core.max_period(r.config["n"], "adaptive" in combo, rates="eccentricity")
    assert period > r.config["n"]
    frames = 3 * period
    waits = Waits()
    for i in range(frames):
        r.set_gaze(*GAZES[(i // 20) % len(GAZES)])  # the fovea jumps every 20 frames
        r.step(readback=False)
        waits.traced(i, r.last_refresh() == i)
    longest = waits.longest(frames)
    assert longest <= period, f"a pixel waited {longest} frames, the bound is {period}"


@pytest.mark.parametrize("combo", list(COMBOS))
def test_a_still_scene_equals_the_full_render_after_the_longest_period(combo):
    # The eval's Whitted sequence moves for 16 frames, then everything stops; the gaze keeps
    # moving, so the graded rates change with it.
    seq = whitted_sequence(3, moving_frames=16)
    r = make(3, rates="eccentricity", **COMBOS[combo])
    for i in range(16):
        seq.apply(r, i)
        r.set_gaze(20.0 + 8 * i, 40.0)
        r.step(readback=False)
    seq.apply(r, 16)
    for i in range(r.config["max_period"]):
        r.set_gaze(140.0 - 2 * i, 50.0)
        img = r.step()
    assert np.array_equal(img, r.render_full())


def test_bad_values_raise_and_change_nothing():
    r = make(0)
    before = dict(r.config)
    with pytest.raises(ValueError, match="uniform.*eccentricity"):
        r.configure(rates="steep")
    for cap in (0.0, 1.5, float("nan")):
        with pytest.raises(ValueError, match="saccade_cap"):
            r.configure(saccade_refresh=True, saccade_cap=cap)
    for repay in (-0.1, 1.5, float("nan")):
        with pytest.raises(ValueError, match="saccade_repay"):
            r.configure(saccade_refresh=True, saccade_repay=repay)
        with pytest.raises(ValueError, match="saccade_repay"):
            _core.max_period(12, saccade_repay=repay)
    with pytest.raises(ValueError, match="mode 'rrm'"):
        r.configure(mode="degraded", rates="eccentricity")
    with pytest.raises(TypeError):
        r.configure(saccade_refresh="yes")
    with pytest.raises(ValueError, match="uniform.*eccentricity"):
        _core.max_period(12, rates="steep")
    assert r.config == before
    # The baseline's preset drops them, as it drops reprojection.
    r.configure(rates="eccentricity", saccade_refresh=True, saccade_repay=1.0)
    r.configure(preset="degraded")
    assert (r.config["rates"], r.config["saccade_refresh"]) == ("uniform", False)
    assert r.config["saccade_repay"] == 0.0


# ---- the periphery refresh at a saccade's landing --------------------------------------------


def test_a_saccade_refreshes_the_whole_periphery_on_its_landing_frame():
    r = make(0, saccade_refresh=True)
    for _ in range(r.config["n"]):
        r.set_gaze(20.0, 20.0)
        r.step(readback=False)
    assert r.stats()["saccade"] is False and r.stats()["saccade_rays"] == 0
    # The saccade's own frames are plain RRM: the refresh waits for the landing.
    for x in (60.0, 100.0, 140.0):
        r.set_gaze(x, 80.0, saccade=True)
        r.step(readback=False)
        s = r.stats()
        assert s["saccade"] is True and s["saccade_rays"] == 0
        # set_gaze's saccade comes with no sample, so it has no age.
        assert s["saccade_age_ms"] is None
    landing = r.frame
    r.set_gaze(140.0, 80.0)
    r.step(readback=False)
    s = r.stats()
    assert s["saccade"] is False and 0 < s["saccade_rays"] <= cycle_pixels(r)
    # The eye lands on a fresh periphery: every pixel traced in the landing frame.
    assert (r.last_refresh() == landing).all()
    # The next frame is plain RRM again.
    r.set_gaze(140.0, 80.0)
    r.step(readback=False)
    assert r.stats()["saccade_rays"] == 0


@pytest.mark.parametrize("cap", [0.25, 0.5])
def test_the_cap_bounds_what_a_saccade_adds(cap):
    r = make(0, saccade_refresh=True, saccade_cap=cap)
    plain = make(0)
    extra = 0
    # Two saccades of two frames, each with its landing frame.
    for i in range(6):
        for x in (r, plain):
            x.set_gaze(20.0 + 20 * i, 40.0, saccade=i % 3 != 2)
            x.step(readback=False)
        extra += r.stats()["saccade_rays"]
        # What stats() calls the saccade's rays is what the frame traced beyond plain RRM, up to
        # the cells the two planners pick in the groups the fovea covers or the edge cuts
        # (plain RRM one fixed cell of every group, the credits planner its own): 2% of a cycle.
        diff = traced(r) - traced(plain) - r.stats()["saccade_rays"]
        assert abs(diff) <= 0.02 * cycle_pixels(r), diff
    assert 0 < extra <= 2 * cap * cycle_pixels(r), extra
    assert extra >= 2 * 0.5 * cap * cycle_pixels(r), extra


@pytest.mark.parametrize("repay", [0.5, 1.0])
def test_a_repaid_refresh_pauses_the_regular_one_and_keeps_the_bound(repay):
    """With `saccade_repay`, the frames after a landing trace none of the periphery's regular
    blocks for `repay` of the cycle's frames: at repay 1 a run costs no more rays than plain
    RRM's, and every pixel still waits at most config["max_period"] (N plus the pause)."""
    r = make(0, saccade_refresh=True, saccade_repay=repay)
    plain, unpaid = make(0), make(0, saccade_refresh=True)
    n = r.config["n"]
    pause = round(repay * n)
    assert r.config["max_period"] == n + pause == _core.max_period(n, saccade_repay=repay)
    frames, waits = 6 * r.config["max_period"], Waits()
    rays = {id(x): 0 for x in (r, plain, unpaid)}
    for i in range(frames):
        # A two-frame saccade every 17 frames (3.5 a second at 60 Hz), the fovea jumping.
        saccade = i % 17 in (0, 1)
        for x in (r, plain, unpaid):
            x.set_gaze(*GAZES[(i // 17) % len(GAZES)], saccade=saccade)
            x.step(readback=False)
            rays[id(x)] += traced(x)
        waits.traced(i, r.last_refresh() == i)
        if i % 17 in range(3, 3 + pause):
            # The pause, after the landing frame (i % 17 == 2): the foveal rectangle alone.
            x0, y0, x1, y1 = r.stats()["fovea"]
            assert traced(r) == (x1 - x0) * (y1 - y0), i
            assert r.stats()["saccade_rays"] == 0
    assert waits.longest(frames) <= r.config["max_period"]
    got, lo, hi = rays[id(r)], rays[id(plain)], rays[id(unpaid)]
    if repay == 1.0:
        # Repaid in full, the landings' whole cycles cost nothing over the run: the pause
        # skips N frames of regular blocks for the N - 1 the landing frame added (the run may
        # end inside a pause, so it can save less than it spent: 1%).
        assert got <= 1.01 * lo, (got, lo)
    else:
        # Half repaid: between plain RRM and the unpaid refresh.
        assert lo < got < hi, (lo, got, hi)


def test_without_saccade_refresh_a_saccade_costs_nothing():
    r = make(0)
    r.set_gaze(140.0, 80.0, saccade=True)
    r.step(readback=False)
    s = r.stats()
    assert s["saccade"] is True and s["saccade_rays"] == 0


# ---- through the real gaze feed -------------------------------------------------------------


def stream(r, src, trace, fps=60.0):
    """Sends `trace` (tracker pixels, 1000 Hz) to `src` over UDP in frames of 1 / fps, each
    frame stepped once its samples are in; returns per frame (stats, whether the trace marks a
    saccade at the frame's newest sample)."""
    tx = Sender(src.port)
    t_us, x, y, valid = trace["t_us"], trace["x"], trace["y"], trace["valid"]
    marks = trace.get("saccade")
    out = []
    sent = 0
    per_frame = int(1000 / fps)
    seq = 0
    while sent + per_frame <= len(t_us):
        for i in range(sent, sent + per_frame):
            seq += 1
            tx.send(pack(seq, int(t_us[i]), float(x[i]), float(y[i]), flags=int(valid[i])))
        sent += per_frame
        wait_until(lambda n=seq: src.stats()["received"] >= n, f"sample {seq}")
        r.step(readback=False)
        out.append((r.stats(), None if marks is None else bool(marks[sent - 1])))
    tx.close()
    return out


def check_feed(frames, cycle):
    saccades = [s for s, _ in frames if s["saccade"]]
    assert len(saccades) >= 2, "the trace's saccades reached the renderer"
    for s in saccades:
        assert s["saccade_age_ms"] is not None and 0 <= s["saccade_age_ms"] < 500
    pairs = list(zip(frames[:-1], frames[1:], strict=True))
    landings = [b for a, b in pairs if a[0]["saccade"] and not b[0]["saccade"]]
    # The landing frames refresh the periphery, and no other frame adds anything.
    assert landings and all(s["saccade_rays"] > 0 for s, _ in landings)
    others = [b for a, b in pairs if not (a[0]["saccade"] and not b[0]["saccade"])]
    assert all(s["saccade_rays"] == 0 for s, _ in others)
    for s, _ in frames:
        if not s["saccade"]:
            assert s["saccade_age_ms"] is None
    # What the saccades spent: one whole cycle each at most (the cap, 1.0).
    spent = sum(s["saccade_rays"] for s, _ in frames)
    assert 0 < spent <= len(landings) * cycle
    return landings


def test_saccades_of_a_synthetic_trace_through_the_udp_feed():
    tr = G.synthetic_trace(2.0, 1000.0, width=1920, height=1080, seed=11)
    src = G.UdpSource(mapping=G.Mapping(tracker_size=(1920, 1080), render_size=(W, H)),
                      stale_ms=500.0)  # fmt: skip
    r = make(0, saccade_refresh=True)
    r.attach_gaze(src)
    frames = stream(r, src, tr)
    check_feed(frames, cycle_pixels(r))
    # The filter's saccades are the trace's: most frames the renderer took for a saccade fall
    # in or just after one the trace marks (I-VT lags the onset by a few samples).
    marked = [any(m for _, m in frames[max(0, i - 1) : i + 1]) for i, (s, _) in enumerate(frames)]
    in_saccade = [marked[i] for i, (s, _) in enumerate(frames) if s["saccade"]]
    assert np.mean(in_saccade) >= 0.5, in_saccade
    src.close()


def test_saccades_of_the_recorded_trace_through_the_udp_feed():
    tr = G.load_trace(recording())
    keep = slice(0, 3000)  # three seconds of free viewing
    tr = {k: v[keep] for k, v in tr.items()}
    src = G.UdpSource(
        mapping=G.Mapping(tracker_size=REC_SCREEN["src_size_px"], render_size=(W, H)),
        stale_ms=500.0,
        screen_size_m=REC_SCREEN["src_screen_m"],
        viewing_distance_m=REC_SCREEN["src_distance_m"],
    )
    r = make(0, saccade_refresh=True, rates="eccentricity")
    r.attach_gaze(src)
    check_feed(stream(r, src, tr), cycle_pixels(r))
    src.close()


def test_the_viewers_command_line_carries_them():
    # rrm.view(**settings) builds rrm-view's flags (the window itself: tests/test_view.py).
    a = rrm.viewer.args("whitted", "mouse", rates="eccentricity", saccade_refresh=True)
    assert a[-3:] == ["--rates", "eccentricity", "--saccade-refresh"]
    assert "--saccade-refresh" not in rrm.viewer.args(saccade_refresh=False)
    with pytest.raises(TypeError, match="saccade_refresh is True or False"):
        rrm.viewer.args(saccade_refresh="yes")
