"""The RRM schedule, checked from what the GPU wrote (last_refresh), never from the schedule's
own arithmetic."""

import numpy as np
import pytest
import rrm
from conftest import H, W, block_map, fovea_blocks, make

ORDERS = ["horizontal", "serpentine", "scattered"]
# Centre, corners, edges, and foveae partly and wholly off screen.
GAZES = [
    (W / 2, H / 2),
    (0.0, 0.0),
    (W - 1.0, H - 1.0),
    (W - 1.0, 0.0),
    (0.0, H - 1.0),
    (-12.0, H / 2),
    (W + 9.0, -7.0),
    (5 * W, 5 * H),
]


@pytest.mark.parametrize("order", ORDERS)
@pytest.mark.parametrize(
    ("scene", "depth"),
    [
        ("whitted", 0),
        ("whitted", 3),
        ("bunny", 0),
        ("bunny-mirror", 3),
        ("lumpy", 0),
        ("lumpy-mirror", 3),
    ],
)
def test_still_scene_converges_to_full_render(order, scene, depth):
    r = make(depth, group=(3, 4), order=order, scene=scene)
    n = r.config["n"]
    for gx, gy in GAZES:
        r.set_gaze(gx, gy)
        for _ in range(n):
            img = r.step()
        full = r.render_full()
        assert img.shape == (H, W, 4) and img.dtype == np.uint8
        assert np.array_equal(img, full), f"gaze ({gx}, {gy}): RRM differs from full after N frames"


@pytest.mark.parametrize("order", ORDERS)
@pytest.mark.parametrize("group", [(3, 4), (2, 2), (5, 1)])
@pytest.mark.parametrize("scene", ["whitted", "bunny", "lumpy"])
def test_each_frame_refreshes_fovea_plus_one_block_per_group(order, group, scene):
    r = make(0, group=group, order=order, scene=scene)
    gw, gh = group
    n = gw * gh
    seen_cells = set()
    for f in range(2 * n):
        gx, gy = GAZES[f % len(GAZES)]
        r.set_gaze(gx, gy)
        r.step(readback=False)
        refreshed = r.last_refresh() == f
        blocks = block_map(r, refreshed)
        fov = fovea_blocks(r)
        assert blocks[fov].all(), f"frame {f}: a foveal block was not refreshed"
        periph = blocks & ~fov
        by_n, bx_n = blocks.shape
        cells = set()
        for y0 in range(0, by_n, gh):
            for x0 in range(0, bx_n, gw):
                g = periph[y0 : y0 + gh, x0 : x0 + gw]
                assert g.sum() <= 1, f"frame {f}: group at block ({x0}, {y0}) refreshed {g.sum()}"
                ys, xs = np.nonzero(g)
                cells.update(zip(xs.tolist(), ys.tolist(), strict=True))
        assert len(cells) <= 1, f"frame {f}: groups refreshed different cells {cells}"
        # Every group whose cell block is on screen and outside the fovea was refreshed.
        if cells:
            (cx, cy) = cells.pop()
            expect = np.zeros_like(blocks)
            expect[cy::gh, cx::gw] = True
            assert np.array_equal(periph, expect & ~fov), f"frame {f}: missing peripheral blocks"
            seen_cells.add((cx, cy))
        # Nothing else was traced: refreshed pixels are exactly fovea + periphery blocks.
        assert not (
            refreshed & ~np.kron(blocks, np.ones(r.config["block"][::-1], bool))[:H, :W]
        ).any()
        stats = r.stats()
        assert stats["rays"][0] == int(refreshed.sum()), "stats' primary rays != pixels traced"
    assert len(seen_cells) == n or group == (1, 1), f"cells visited over 2N frames: {seen_cells}"


@pytest.mark.parametrize("order", ORDERS)
@pytest.mark.parametrize(
    ("scene", "obj", "center"),
    [
        ("whitted", "glass", (0.85, 0.8, 1.0)),
        ("bunny-mirror", "mirror", (-0.6, 0.55, -0.3)),
        ("lumpy-mirror", "mirror", (-0.6, 0.55, -0.3)),
    ],
)
def test_moving_camera_refreshes_every_pixel_every_n_frames(order, scene, obj, center):
    r = make(3, group=(3, 4), order=order, scene=scene)
    n = r.config["n"]
    # The Whitted scene's view swung round, whatever the scene (as this test always has).
    start = rrm.scenes.whitted().camera
    for f in range(3 * n):
        r.set_camera(eye=rrm.scenes.orbit(start, 0.05 * f)["eye"], target=start["target"])
        r.set_object(obj, center=(center[0] + 0.02 * f, center[1], center[2]))
        r.set_gaze((37 * f) % W, (23 * f) % H)
        r.step(readback=False)
        if f >= n - 1:
            age = f - r.last_refresh()
            assert (r.last_refresh() >= 0).all()
            assert age.max() < n, f"frame {f}: a pixel is {age.max()} frames old (N = {n})"


def test_moving_object_changes_the_image_and_resolves():
    r = make(3)
    before = r.render_full()
    r.set_object("mirror", center=(-0.2, 1.3, -0.5), radius=1.2)
    after = r.render_full()
    assert (before != after).any(axis=-1).mean() > 0.05
    for _ in range(r.config["n"]):
        img = r.step()
    assert np.array_equal(img, after)


def test_render_full_leaves_rrm_state_untouched():
    a, b = make(3), make(3)
    for f in range(7):
        for r in (a, b):
            r.set_gaze(10.0 * f, 5.0 * f)
        ia = a.step()
        if f % 2:
            a.render_full()
        ib = b.step()
        assert np.array_equal(ia, ib), f"frame {f}"
    assert np.array_equal(a.last_refresh(), b.last_refresh())
    assert a.frame == b.frame == 7


def test_first_frames_show_only_what_was_traced():
    r = make(0)
    r.step(readback=False)
    age = r.last_refresh()
    assert (age == 0).any() and (age == -1).any()
    img = r.step()
    never = r.last_refresh() == -1
    assert never.any()  # two frames of twelve: most of the periphery is still untraced
    # Never-traced pixels keep the buffer's initial zeros: nothing is invented.
    assert (img[never] == 0).all()


def test_full_refresh_is_group_1x1():
    r = make(3, group=(1, 1))
    img = r.step()
    assert (r.last_refresh() == 0).all()
    assert np.array_equal(img, r.render_full())


def test_configure_changes_between_frames_without_recreating():
    r = make(3)
    adapter = r.adapter
    r.step(readback=False)
    r.configure(group=(4, 4), order="scattered", fovea_deg=2.5, block=(4, 1))
    c = r.config
    assert c["n"] == 16 and c["order"] == "scattered" and c["block"] == (4, 1)
    for _ in range(16):
        img = r.step()
    assert np.array_equal(img, r.render_full())
    r.configure(order=[3, 1, 2, 0], group=(2, 2))
    assert r.config["n"] == 4 and r.config["order"] == "custom"
    assert r.adapter == adapter
