"""Reprojection (`configure(reproject=True)`): stale pixels move to where their surface is now,
checked against `render_full()` of the same state and from what the GPU wrote (`last_refresh`).
Both ways of finding a pixel's source are tested: the backward warp (the default) and the
reference scatter and gather (`debug={"scatter_reprojection": 1}`)."""

import math

import numpy as np
import pytest
import rrm
from conftest import H, W, Waits, make
from rrm.eval.sequences import whitted_sequence

# The Whitted scene's own view.
EYE, TARGET = rrm.scenes.whitted().camera["eye"], rrm.scenes.whitted().camera["target"]
# A sideways step of the camera, eye and target together (a pure translation): about 10 pixels
# at the spheres, more on the near floor, at 160 x 96 (plain RRM then matches only 82%).
STEP = 0.4
# A reprojected pixel carries the colour of a surface point up to half a pixel (a full pixel
# where a gap took its neighbour's) from the one the full render samples there, so it is
# compared with the full render's 3 x 3 neighbourhood; this many levels (of 255) allow for the
# sRGB rounding and the smooth diffuse shading across one pixel.
NEIGHBOUR_LEVELS = 6
# How each method is asked for.
METHODS = {"warp": {}, "scatter": {"scatter_reprojection": 1}}
methods = pytest.mark.parametrize("method", list(METHODS))


def converged(depth: int, reproject: bool = True, method: str = "warp", **cfg):
    """A renderer whose buffer equals the full render at the scene's own view."""
    r = make(depth, debug=METHODS[method], reproject=reproject, **cfg)
    assert r.stats()["reprojection"] == method
    for _ in range(r.config["n"] + 1):
        r.step(readback=False)
    return r


def neighbour_match(img: np.ndarray, full: np.ndarray) -> np.ndarray:
    """Per pixel: whether some pixel of full's 3 x 3 neighbourhood is within NEIGHBOUR_LEVELS."""
    a = img[..., :3].astype(np.int16)
    f = np.pad(full[..., :3].astype(np.int16), ((1, 1), (1, 1), (0, 0)), mode="edge")
    best = np.full(a.shape[:2], 255, np.int16)
    for dy in range(3):
        for dx in range(3):
            d = np.abs(a - f[dy : dy + H, dx : dx + W]).max(axis=2)
            best = np.minimum(best, d)
    return best <= NEIGHBOUR_LEVELS


def translate(r, dx: float) -> None:
    r.set_camera(eye=(EYE[0] + dx, *EYE[1:]), target=(TARGET[0] + dx, *TARGET[1:]))


@methods
def test_a_camera_translation_moves_the_stale_pixels_to_the_full_render(method):
    # Depth 0: no mirror or glass, whose view-dependent shading would drift (measured by
    # python -m rrm.bench_reproject instead).
    got = {}
    for rp in (False, True):
        r = converged(0, reproject=rp, method=method)
        translate(r, STEP)
        img = r.step()
        frame = r.frame - 1
        stale = r.last_refresh() != frame
        full = r.render_full()
        got[rp] = neighbour_match(img, full)[stale].mean()
        if rp:
            # Everything traced this frame, holes included, is the full render exactly.
            fresh = ~stale
            assert np.array_equal(img[fresh], full[fresh])
    assert got[True] >= 0.99, f"reprojected pixels matching the full render: {got[True]:.4f}"
    # The same check fails without reprojection: the test can tell the two apart.
    assert got[False] < 0.9, f"plain RRM matched {got[False]:.4f}: the step is too small"


@methods
def test_disocclusions_are_traced_in_the_same_frame(method):
    r = converged(0, method=method)
    translate(r, STEP)
    img = r.step()
    s = r.stats()
    frame = r.frame - 1
    traced = r.last_refresh() == frame
    full = r.render_full()
    # The camera moved right: the scene moves left on screen and the right edge shows what no
    # pixel saw before, so it is traced now; only the sky (at infinity, so a translation does
    # not move it) is reprojected there, and exactly.
    edge = traced[:, -1]
    assert edge.sum() >= H // 4, "the newly exposed screen edge was not traced"
    assert np.array_equal(img[~edge, -1], full[~edge, -1])
    assert s["holes"] > 0
    # Every traced pixel is counted, holes included in the ray count.
    assert traced.sum() == s["rays"][0]


@methods
def test_a_moving_spheres_stale_pixels_follow_it(method):
    wrong = {}
    for rp in (False, True):
        r = converged(0, reproject=rp, method=method)
        before = r.render_full()
        r.set_object("glass", center=(1.05, 0.8, 1.0))  # 0.2 to the right of its place
        img = r.step()
        full = r.render_full()
        moved = np.abs(before[..., :3].astype(np.int16) - full[..., :3]).max(axis=2) > 8
        assert moved.sum() > 100, "the sphere did not move on screen"
        wrong[rp] = (~neighbour_match(img, full))[moved].mean()
    # Without reprojection much of the region the sphere swept shows it where it was.
    assert wrong[False] > 0.25, wrong
    assert wrong[True] < 0.1 * wrong[False], wrong


@methods
@pytest.mark.parametrize("depth", [0, 3])
def test_a_still_scene_stays_byte_identical_to_the_full_render(depth, method):
    # The eval's Whitted sequence: the camera swings and bobs and the glass sphere circles, so
    # surfaces spread out (gaps), pile up and uncover each other; then everything stops.
    seq = whitted_sequence(depth, moving_frames=16)
    r = make(depth, debug=METHODS[method], reproject=True)
    n = r.config["n"]
    filled = 0
    for i in range(16):
        seq.apply(r, i)
        r.set_gaze(20.0 + 8 * i, 40.0)
        r.step(readback=False)
        filled += r.stats()["filled"]
    assert filled > 0, "no gap was filled: the motion is too small to test them"
    seq.apply(r, 16)
    for i in range(n):  # still for one cycle, the gaze still moving
        r.set_gaze(140.0 - 8 * i, 50.0)
        img = r.step()
    assert np.array_equal(img, r.render_full())


@pytest.mark.parametrize("adaptive", [False, True])
def test_the_one_pass_scatter_gives_the_two_pass_scatters_frames(adaptive):
    # Devices with 64-bit atomic max scatter in one pass (depth and source in one u64), the
    # others in two (the nearest depth, then the sources at it claim): the same nearest depth
    # and the same tie-break (the highest source), so the same frames, byte for byte, holes,
    # gaps and adaptive refresh's scores included. The eval's moving sequence: surfaces spread
    # out, pile up and uncover each other.
    rs = [
        make(3, debug={"scatter_reprojection": 1, **debug}, reproject=True, adaptive=adaptive)
        for debug in ({}, {"two_pass_scatter": 1})
    ]
    if rs[0].stats()["scatter"] != "atomic64":
        pytest.skip(f"'{rs[0].adapter}' has no 64-bit atomic max: both would scatter in two passes")
    assert rs[1].stats()["scatter"] == "two-pass"
    seq = whitted_sequence(3, moving_frames=24)
    filled = 0
    for i in range(24):
        imgs = []
        for r in rs:
            seq.apply(r, i)
            imgs.append(r.step())
        assert np.array_equal(imgs[0], imgs[1]), f"frame {i}"
        assert np.array_equal(rs[0].last_refresh(), rs[1].last_refresh()), f"frame {i}"
        a, b = (r.stats() for r in rs)
        assert (a["holes"], a["filled"], a["rays"]) == (b["holes"], b["filled"], b["rays"])
        filled += a["filled"]
    assert filled > 0, "no gap was filled: the motion is too small to test them"


@methods
def test_reprojection_is_deterministic(method):
    imgs = []
    for _ in range(2):
        r = converged(3, method=method)
        for i in range(3):
            translate(r, 0.1 * (i + 1))
            img = r.step()
        imgs.append(img)
    assert np.array_equal(imgs[0], imgs[1])


@methods
def test_turning_it_on_traces_what_nothing_recorded_and_off_keeps_rrm(method):
    r = converged(0, reproject=False, method=method)
    r.configure(reproject=True)
    r.step(readback=False)
    # Nothing was recorded while it was off: every pixel is traced in the first frame.
    assert (r.last_refresh() == r.frame - 1).all()
    r.configure(reproject=False)
    r.step(readback=False)
    assert r.stats()["holes"] == 0
    r.configure(reproject=True)
    r.step(readback=False)
    assert (r.last_refresh() == r.frame - 1).all(), "records kept while off were trusted"
    for _ in range(r.config["n"]):
        img = r.step()
    assert np.array_equal(img, r.render_full())


def test_bad_values_raise_and_change_nothing():
    r = make(0)
    before = dict(r.config)
    with pytest.raises(TypeError):
        r.configure(reproject="yes")
    with pytest.raises(ValueError, match="reproject applies to mode 'rrm'"):
        r.configure(reproject=True, mode="degraded")
    assert r.config == before
    r.configure(reproject=True)
    with pytest.raises(ValueError, match="reproject applies to mode 'rrm'"):
        r.configure(mode="degraded")
    assert r.config["reproject"] is True and r.config["mode"] == "rrm"
    r.step(readback=False)


# Adaptive refresh (`configure(adaptive=True)`, with reprojection): each cycle group's share of
# the blocks follows how much its pixels move, within plain RRM's budget.


def scheduled_bound(r, fovea) -> int:
    """What plain RRM may schedule in a frame: the on-screen fovea plus one block per group."""
    bw, bh = r.config["block"]
    gw, gh = r.config["group"]
    groups = math.ceil(math.ceil(W / bw) / gw) * math.ceil(math.ceil(H / bh) / gh)
    f = 0 if fovea is None else (fovea[2] - fovea[0]) * (fovea[3] - fovea[1])
    return f + groups * bw * bh


def test_adaptive_refresh_keeps_the_budget_and_the_maximum_period():
    seq = whitted_sequence(0, moving_frames=10_000)
    r = make(0, reproject=True, adaptive=True)
    period = r.config["max_period"]
    assert period > r.config["n"]
    frames = 3 * period
    waits = Waits()
    for i in range(frames):
        seq.apply(r, i)  # the camera swings and the glass sphere circles all along
        r.set_gaze(40.0 + i % 80, 48.0)
        r.step(readback=False)
        s = r.stats()
        assert s["rays"][0] - s["holes"] <= scheduled_bound(r, s["fovea"]), f"frame {i}"
        waits.traced(i, r.last_refresh() == i)
    # Every pixel traced within the period, counting the wait since its last trace too.
    longest = waits.longest(frames)
    assert longest <= period, f"a pixel waited {longest} frames, the bound is {period}"


def test_adaptive_refresh_spends_the_rays_where_things_move():
    # The camera holds still and only the glass sphere moves: adaptive refresh traces the cycle
    # groups the sphere moves through more often than plain RRM does, and the still ones less.
    bw, bh = 2, 2  # the default block, and the default 3 x 4 group: 6 x 8 pixels
    gw, gh = 3 * bw, 4 * bh
    per_group = {}
    for adaptive in (False, True):
        r = converged(0, adaptive=adaptive)
        traced = np.zeros((H, W))
        moved = np.zeros((H, W))
        before = r.render_full()
        for i in range(24):
            r.set_object("glass", center=(0.85 + 0.06 * i, 0.8, 1.0))
            r.set_gaze(20.0, 20.0)  # the fovea in the corner, away from the sphere
            r.step(readback=False)
            traced += r.last_refresh() == r.frame - 1
            full = r.render_full()
            moved += np.abs(before[..., :3].astype(np.int16) - full[..., :3]).max(axis=2) > 8
            before = full

        def groups(a):  # the whole groups (the last column overhangs the image)
            a = a[: H // gh * gh, : W // gw * gw]
            return a.reshape(H // gh, gh, W // gw, gw).sum(axis=(1, 3))

        per_group[adaptive] = (groups(traced), groups(moved))
    _, moved = per_group[False]
    far = np.ones_like(moved, bool)
    far[: 64 // gh, : 64 // gw] = False  # the fovea's corner
    hot = far & (moved >= np.percentile(moved[far], 90)) & (moved > 0)
    cold = far & (moved == 0)
    assert hot.sum() >= 5 and cold.sum() >= 50
    plain, adapt = per_group[False][0], per_group[True][0]
    assert adapt[hot].mean() > 1.5 * plain[hot].mean(), (adapt[hot].mean(), plain[hot].mean())
    assert adapt[cold].mean() < plain[cold].mean(), (adapt[cold].mean(), plain[cold].mean())


def test_adaptive_refresh_needs_reprojection():
    r = make(0)
    before = dict(r.config)
    with pytest.raises(ValueError, match="adaptive refresh needs reproject=True"):
        r.configure(adaptive=True)
    with pytest.raises(TypeError):
        r.configure(reproject=True, adaptive=2.5)
    assert r.config == before


# The backward warp (the default method) only.


def test_a_frame_where_nothing_moved_skips_the_warp():
    r = converged(0)
    img = r.step()
    s = r.stats()
    # Nothing moved since the frames that converged it: no reprojection pass ran, no hole, and
    # the image is still the full render's.
    assert s["reprojected"] is False and s["holes"] == 0
    assert not [p for p in s["gpu_ms"] if p.startswith("reproject_")]
    assert np.array_equal(img, r.render_full())
    translate(r, 0.05)
    r.step(readback=False)
    s = r.stats()
    assert s["reprojected"] is True
    assert {"reproject_seed", "reproject_warp"} <= set(s["gpu_ms"])
    # The camera stays where it went: nothing moves since that frame.
    r.step(readback=False)
    assert r.stats()["reprojected"] is False
    # The gaze alone moving is no motion either.
    r.set_gaze(30.0, 30.0)
    r.step(readback=False)
    assert r.stats()["reprojected"] is False


def test_the_warp_fills_a_surface_that_spreads_out():
    # The camera moves towards the scene: every surface grows on screen, so a destination pixel's
    # source is shared with a neighbour's. The warp finds one for each where one surface moves as
    # one, so the image stays the full render's, pixel for neighbourhood, and it traces no more
    # holes (the zoom's new screen edge, and what no source covers around the spheres) than the
    # reference scatter does for the same step.
    holes = {}
    for method in METHODS:
        r = converged(0, method=method)
        r.set_camera(eye=(EYE[0], EYE[1], EYE[2] - 0.5), target=TARGET)
        img = r.step()
        s = r.stats()
        stale = r.last_refresh() != r.frame - 1
        assert s["filled"] > 0, f"{method}: no pixel filled: the surface did not grow"
        full = r.render_full()
        assert neighbour_match(img, full)[stale].mean() >= 0.99, method
        holes[method] = s["holes"]
    assert 0 < holes["warp"] <= holes["scatter"], holes


def test_the_warp_is_as_accurate_as_the_scatter_on_the_moving_sequence():
    # The eval's Whitted swing at depth 0 (no view-dependent shading to drift): both methods
    # against the full render of the same frame, every frame. The warp's wrong pixels are at
    # most the scatter's plus a quarter (and a tenth of a percent): what the eval's 5% on FLIP
    # allows for at this size, where a few edge pixels are a large share.
    seq = whitted_sequence(0, moving_frames=24)
    wrong = {}
    for method in METHODS:
        r = make(0, debug=METHODS[method], reproject=True)
        bad = []
        for i in range(24):
            seq.apply(r, i)
            img = r.step()
            if i >= r.config["n"]:
                full = r.render_full()
                bad.append((~neighbour_match(img, full)).mean())
        wrong[method] = float(np.mean(bad))
    assert wrong["warp"] <= 1.25 * wrong["scatter"] + 0.001, wrong


def test_the_copy_floor_moves_every_stale_pixel_and_changes_nothing():
    # debug reproject_copy, the floor bench_reproject measures reprojection against: with the
    # camera moving its frames, refresh ages and rays equal plain RRM's byte for byte (it moves
    # each stale pixel's state through the other target, where it was), and it runs its one
    # pass on every moving frame.
    rs = {
        k: make(3, debug=d, reproject=k == "copy")
        for k, d in (("plain", {}), ("copy", {"reproject_copy": 1}))
    }
    assert rs["copy"].stats()["reprojection"] == "copy"
    seq = whitted_sequence(3, moving_frames=10_000)
    for i in range(rs["plain"].config["n"] + 4):
        got = {}
        for k, r in rs.items():
            seq.apply(r, i)
            got[k] = (r.step(), r.last_refresh(), r.stats())
        assert np.array_equal(got["copy"][0], got["plain"][0]), i
        assert np.array_equal(got["copy"][1], got["plain"][1]), i
        assert got["copy"][2]["rays"] == got["plain"][2]["rays"], i
        assert got["copy"][2]["reprojected"], i
        if got["copy"][2]["gpu_ms"]:  # the adapter has timestamps
            assert "reproject_copy" in got["copy"][2]["gpu_ms"], i


def test_bench_reproject_runs_every_method_side_by_side():
    # python -m rrm.bench_reproject, tiny: every configuration timed and scored on the same
    # moving frames; reprojection of either kind is closer to the full render than plain RRM.
    from rrm import bench_reproject

    r = bench_reproject.run(W, H, 0, frames=6, every=3, device="auto")
    for k in bench_reproject.CONFIGS:
        assert r[k + "_ms"] > 0 and r[k + "_rays"] > 0, k
    assert r["reproject_wrong"] < r["plain_wrong"], r
    assert r["scatter_wrong"] < r["plain_wrong"], r
    if r["pass_ms"]["reproject"]:  # the adapter has timestamps
        assert set(r["pass_ms"]["reproject"]) == {
            "reproject_seed",
            "reproject_tiles",
            "reproject_warp",
        }
        assert "reproject_gather" in r["pass_ms"]["scatter"]
        assert set(r["pass_ms"]["copy"]) == {"reproject_copy"}
    # The floor reprojects nothing: plain RRM's rays and error.
    assert r["copy_rays"] == r["plain_rays"] and r["copy_wrong"] == r["plain_wrong"], r
