"""The evaluation metrics on image pairs with known answers, and the masks they average over."""

import math

import numpy as np
import pytest
from conftest import fovea_blocks, make
from rrm.eval import metrics as m


def image(rng, h=48, w=64, lo=0, hi=256):
    return rng.integers(lo, hi, size=(h, w, 3), dtype=np.uint8)


def test_identical_images_have_the_perfect_scores(rng):
    a = image(rng)
    assert m.psnr(a, a) == math.inf
    assert m.ssim(a, a) == 1.0  # numerator and denominator are the same float expression
    assert m.flip(a, a, ppd=30.0) == 0.0
    fe = m.frame_errors(a, a, np.zeros(a.shape[:2], bool), m.Display(64, 48), (32, 24))
    assert fe.psnr["overall"] == math.inf and fe.flip["overall"] == 0.0
    assert math.isnan(fe.flip["fovea"])  # an empty mask has no mean


@pytest.mark.parametrize("d", [1, 5, 20])
def test_uniform_offset_gives_the_known_psnr(rng, d):
    a = image(rng, hi=256 - d)  # no clipping, so every channel differs by exactly d
    b = a + np.uint8(d)
    assert m.psnr(a, b) == pytest.approx(20 * math.log10(255 / d), abs=1e-9)


def test_psnr_over_masks(rng):
    a = image(rng)
    b = a.copy()
    b[:16, :32] = np.clip(a[:16, :32].astype(int) + 0, 0, 255)
    b[:16, :32, 0] ^= 4  # flips one bit: an error of exactly 4 in one channel of three
    fovea = np.zeros(a.shape[:2], bool)
    fovea[:16, :32] = True
    masks = m.region_masks(fovea)
    assert m.psnr(a, b, masks["periphery"]) == math.inf
    assert m.psnr(a, b, masks["fovea"]) == pytest.approx(10 * math.log10(255**2 / (16 / 3)))
    # overall: the same squared error spread over 4x the pixels (16x32 of 48x64 is 1/6)
    assert m.psnr(a, b, masks["overall"]) == pytest.approx(10 * math.log10(255**2 / (16 / 18)))


def test_ssim_of_constant_images_is_the_luminance_term():
    # Constant images have zero variance, so SSIM = (2ab + C1) / (a^2 + b^2 + C1) exactly.
    a = np.full((32, 32, 3), 100, np.uint8)
    b = np.full((32, 32, 3), 140, np.uint8)
    c1 = (0.01 * 255) ** 2
    want = (2 * 100 * 140 + c1) / (100**2 + 140**2 + c1)
    assert m.ssim(a, b) == pytest.approx(want, abs=1e-9)


def test_ssim_window_and_noise(rng):
    g = m.gaussian_window()
    assert len(g) == 11 and g.sum() == pytest.approx(1.0)
    assert g[5] / g[4] == pytest.approx(math.exp(1 / (2 * 1.5**2)))  # sigma 1.5
    a = image(rng)
    noisy = np.clip(a.astype(int) + rng.integers(-40, 41, a.shape), 0, 255).astype(np.uint8)
    s = m.ssim(a, noisy)
    assert 0.0 < s < 0.99
    assert m.ssim(noisy, a) == pytest.approx(s)  # symmetric


def test_flip_grows_with_the_error_and_black_white_is_near_one(rng):
    a = image(rng, lo=60, hi=190)
    e = [m.flip(a, a + np.uint8(d), ppd=30.0) for d in (2, 10, 40)]
    assert 0 < e[0] < e[1] < e[2]
    black = np.zeros((32, 32, 3), np.uint8)
    assert m.flip(black, black + 255, ppd=30.0) > 0.9


def test_pixels_per_degree_matches_flips_own_viewing_conditions():
    import flip_evaluator

    d = m.Display(1920, 1080, (0.5313, 0.2989), 0.6)
    a = np.zeros((8, 8, 3), np.float32)
    _, _, p = flip_evaluator.evaluate(
        a, a, "LDR", applyMagma=False, parameters={"vc": [0.6, 1920, 0.5313]}
    )
    assert d.pixels_per_degree == pytest.approx(p["ppd"], rel=1e-6)


def test_eccentricity_from_the_display_geometry():
    d = m.Display(1920, 1080, (0.5313, 0.2989), 0.6)
    px, py = 0.5313 / 1920, 0.2989 / 1080  # pixel pitch in metres
    ecc = d.eccentricity_deg((960.0, 540.0))  # gaze at the screen centre, on the view axis

    def deg(dx, dy):  # a pixel centre (dx, dy) pixels from the centre
        return math.degrees(math.atan(math.hypot(dx * px, dy * py) / 0.6))

    # The core computes in f32: a pixel's place on the screen is rounded to about 2^-25 of its
    # width (1e-6 degree here), and the angle from it to a relative 1e-6 or so.
    tol = {"abs": 1e-5, "rel": 1e-5}
    assert ecc.shape == (1080, 1920) and ecc.dtype == np.float32
    assert ecc[539, 959] == pytest.approx(deg(0.5, 0.5), **tol)
    assert ecc[540, 1359] == pytest.approx(deg(399.5, 0.5), **tol)
    # Off the axis too: the angle between the two view rays, not a distance on the screen.
    off = d.eccentricity_deg((100.0, 80.0))
    a = np.array([(1359.5 - 960) * px, (540.5 - 540) * py, 0.6])
    b = np.array([(100.0 - 960) * px, (80.0 - 540) * py, 0.6])
    want = math.degrees(math.acos(a @ b / np.linalg.norm(a) / np.linalg.norm(b)))
    assert off[540, 1359] == pytest.approx(want, **tol)


def test_eccentricity_rejects_bad_displays_and_gazes():
    with pytest.raises(ValueError, match="viewing distance"):
        m.Display(64, 48, (0.5, 0.3), 0.0).eccentricity_deg((1.0, 1.0))
    with pytest.raises(ValueError, match="gaze"):
        m.Display(64, 48).eccentricity_deg((math.nan, 1.0))
    with pytest.raises(ValueError, match="width"):
        m.Display(0, 48).eccentricity_deg((1.0, 1.0))


def test_bad_inputs_raise(rng):
    a = image(rng)
    with pytest.raises(ValueError):
        m.psnr(a, image(rng, h=10))
    with pytest.raises(ValueError):
        m.psnr(a.astype(np.float32), a)
    with pytest.raises(ValueError):
        m.flip(a, a, ppd=0.0)
    with pytest.raises(ValueError):
        m.masked_mean(np.zeros((4, 4)), np.zeros((4, 5), bool))


# Where each gaze puts the fovea on the 160x96 image: wholly inside, partly off screen (at each
# edge and a corner: clipped), or wholly off screen (no fovea).
FOVEA_GAZES = [
    ((80.0, 48.0), "inside"),
    ((3.0, 90.0), "clipped"),
    ((-5.0, 48.0), "clipped"),
    ((159.0, 0.0), "clipped"),
    ((80.0, 100.0), "clipped"),
    ((169.0, -7.0), "clipped"),
    ((-40.0, 20.0), "off"),
    ((80.0, -30.0), "off"),
    ((800.0, 480.0), "off"),
]


@pytest.mark.parametrize(("gaze", "where"), FOVEA_GAZES, ids=lambda v: str(v))
def test_the_renderers_foveal_rectangle_is_the_oracles(gaze, where):
    """stats()["fovea"], which the eval masks with, against conftest.fovea_blocks (the fovea
    computed here from the configuration) and against what the GPU traced."""
    r = make(3, group=(3, 4), fovea_deg=5.0)
    r.set_gaze(*gaze)
    f = r.frame
    r.step(readback=False)
    st = r.stats()
    assert st["gaze"] == r.gaze
    c = r.config
    bw, bh = c["block"]
    want = np.kron(fovea_blocks(r), np.ones((bh, bw), bool))[: r.height, : r.width]
    rect = st["fovea"]
    mask = m.rect_mask(r.width, r.height, rect)
    assert np.array_equal(mask, want)
    assert (r.last_refresh()[mask] == f).all()  # the fovea is traced every frame
    # Clipped to the image and end exclusive: the whole fovea inside, less of it at an edge.
    full = (c["fovea_blocks"][0] * bw, c["fovea_blocks"][1] * bh)
    if where == "off":
        assert rect is None
    else:
        x0, y0, x1, y1 = rect
        assert 0 <= x0 < x1 <= r.width and 0 <= y0 < y1 <= r.height, rect
        assert ((x1 - x0, y1 - y0) == full) == (where == "inside"), (rect, full)
    regions = m.region_masks(mask)
    assert np.array_equal(regions["fovea"] | regions["periphery"], regions["overall"])
    assert not (regions["fovea"] & regions["periphery"]).any()


def test_no_fovea_without_a_foveal_angle():
    r = make(0, fovea_deg=0.0)
    r.set_gaze(80.0, 48.0)
    r.step(readback=False)
    assert r.stats()["fovea"] is None
    assert not m.rect_mask(r.width, r.height, None).any()
