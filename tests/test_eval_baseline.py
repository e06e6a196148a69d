"""The spatial-degradation baseline on the GPU (`configure(mode="degraded")`) against a numpy
oracle of its sampling and upsampling."""

import numpy as np
import pytest
import rrm
from conftest import fovea_blocks, gpu_ms

W, H = 161, 97  # odd sizes: the last cells and groups overhang the image


def renderer(group, upsample, fovea_deg=5.0):
    r = rrm.Renderer(rrm.scenes.whitted(3), W, H, device="auto")
    r.configure(group=group, mode="degraded", upsample=upsample, fovea_deg=fovea_deg)
    return r


def sample_positions(size, g):
    """The pixel each gw x gh cell traces: its centre offset g // 2, clamped into the image."""
    cells = -(-size // g)
    return np.minimum(np.arange(cells) * g + g // 2, size - 1)


def oracle(img, fovea, group, upsample):
    """What the upsample pass must write, from the traced samples of `img` (float64)."""
    gw, gh = group
    sx, sy = sample_positions(W, gw), sample_positions(H, gh)
    x, y = np.arange(W), np.arange(H)
    cx, cy = x // gw, y // gh
    src = img.astype(np.float64)
    if upsample == "nearest":
        out = src[sy[cy]][:, sx[cx]]
    else:

        def bracket(p, c, s):
            c0 = np.where((p < s[c]) & (c > 0), c - 1, c)
            c1 = np.minimum(c0 + 1, len(s) - 1)
            p0, p1 = s[c0], s[c1]
            t = np.where(p1 > p0, (p - p0) / np.maximum(p1 - p0, 1), 0.0)
            return p0, p1, np.clip(t, 0.0, 1.0)

        x0, x1, tx = bracket(x, cx, sx)
        y0, y1, ty = bracket(y, cy, sy)
        tx, ty = tx[None, :, None], ty[:, None, None]
        top = src[y0][:, x0] * (1 - tx) + src[y0][:, x1] * tx
        bottom = src[y1][:, x0] * (1 - tx) + src[y1][:, x1] * tx
        out = top * (1 - ty) + bottom * ty
    samples = np.zeros((H, W), bool)
    samples[np.ix_(sy, sx)] = True
    return out, samples


@pytest.mark.parametrize("upsample", ["nearest", "blur"])
@pytest.mark.parametrize("group", [(3, 4), (2, 2), (11, 12), (1, 2)])
@pytest.mark.parametrize("gaze", [(60.0, 40.0), (0.0, 96.0), (-300.0, 40.0)])
def test_degraded_frame_matches_the_oracle(group, upsample, gaze):
    r = renderer(group, upsample)
    r.set_gaze(*gaze)
    f = r.frame
    img = r.step()
    full = r.render_full()
    bw, bh = r.config["block"]
    fovea = np.kron(fovea_blocks(r), np.ones((bh, bw), bool))[:H, :W]
    exact, samples = oracle(img, fovea, group, upsample)
    want = np.floor(exact + 0.5)  # pack4x8unorm rounds half up
    traced = r.last_refresh() == f
    # Exactly the fovea and one sample per cell are traced, and the stats count them.
    assert np.array_equal(traced, fovea | samples)
    r.step(readback=False)
    assert r.stats()["rays"][0] == traced.sum()
    # A traced pixel is the same ray as in the full render: byte-identical.
    assert np.array_equal(img[traced], full[traced])
    fill = ~traced
    got = img[fill].astype(np.float64)
    if upsample == "nearest":
        assert np.array_equal(got, want[fill])  # a copy: exact
    else:
        # The GPU interpolates in f32 and packs with round-half-up; the oracle in f64. Weights
        # like 1/2 and 1/4 make exact halves common, and f32 can land either side of them: so
        # one level of difference, and only where the exact value is a tie to within 1e-3.
        diff = got != want[fill]
        assert np.abs(got - want[fill]).max() <= 1
        frac = exact[fill][diff] % 1.0
        assert (np.abs(frac - 0.5) < 1e-3).all()
    assert (img[..., 3] == 255).all()


def test_degraded_never_converges_and_rrm_does_after_switching_back():
    r = renderer((3, 4), "nearest")
    full = r.render_full()
    a = r.step()
    for _ in range(12):
        b = r.step()
    assert np.array_equal(a, b)  # the phase never advances: the same image every frame
    assert not np.array_equal(b, full)
    r.configure(mode="rrm")
    for _ in range(12):
        c = r.step()
    assert np.array_equal(c, full)


def test_n1_degraded_is_the_full_render():
    r = renderer((1, 1), "blur")
    assert np.array_equal(r.step(), r.render_full())


def test_upsample_runs_only_where_the_image_is_wanted():
    """A degraded frame is its rays, into the compact target of samples; the upsample pass
    follows only where the image is read back (the window composes its own)."""
    r = renderer((3, 4), "nearest")
    r.step(readback=False)
    traced_only = list(gpu_ms(r))
    r.step()
    shown = list(gpu_ms(r))
    r.configure(mode="rrm")
    r.step()
    rrm_names = list(gpu_ms(r))
    assert "upsample" not in traced_only and shown == [*traced_only, "upsample"]
    assert "upsample" not in rrm_names


@pytest.mark.parametrize("upsample", ["nearest", "blur"])
def test_the_image_is_the_newest_samples_whatever_the_frames_before_read_back(upsample):
    """The upsample reads only the samples and the fovea of the newest frame: frames that were
    not read back, with the fovea elsewhere, leave nothing behind in the image."""
    a = renderer((3, 4), upsample)
    b = renderer((3, 4), upsample)
    for gaze in [(20.0, 20.0), (140.0, 80.0)]:
        a.set_gaze(*gaze)
        a.step(readback=False)
    a.set_gaze(80.0, 50.0)
    b.set_gaze(80.0, 50.0)
    assert np.array_equal(a.step(), b.step())


def test_bad_modes_raise_and_change_nothing():
    r = renderer((3, 4), "blur")
    before = r.config
    with pytest.raises(ValueError, match="mode"):
        r.configure(mode="fast")
    with pytest.raises(ValueError, match="upsample"):
        r.configure(upsample="cubic")
    with pytest.raises(TypeError):
        r.configure(mode=3)
    assert r.config == before
    assert before["mode"] == "degraded" and before["upsample"] == "blur"
