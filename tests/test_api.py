"""The Python API: shapes, stats, pipeline specialisation, and clear errors on bad input."""

import numpy as np
import pytest
import rrm
from conftest import H, W, gpu_ms, make


def test_step_returns_rgba_and_none_without_readback():
    r = make(3)
    img = r.step()
    assert img.shape == (H, W, 4) and img.dtype == np.uint8
    assert r.step(readback=False) is None
    assert r.frame == 2
    assert (r.render_full()[..., 3] == 255).all()


def test_stats_report_adapter_rays_and_cpu_times():
    r = make(3)
    r.render_full()
    s = r.stats()
    assert s["adapter"] == r.adapter and s["kind"] == "full"
    assert len(s["rays"]) == 4 and s["rays"][0] == W * H
    assert s["rays"][1] > 0 and s["dropped_rays"] == 0
    assert s["cpu_ms"] > 0 and s["frame_ms"] >= s["cpu_ms"]


def test_stats_time_every_pass():
    r = make(3)
    r.render_full()
    assert set(gpu_ms(r)) == {"primary", "secondary1", "secondary2", "secondary3", "resolve"}


def test_depth_zero_times_only_the_primary_pass():
    r = make(0)
    r.step(readback=False)
    assert set(gpu_ms(r)) == {"primary"}


def test_depth_zero_pipeline_has_no_secondary_passes():
    r = make(0)
    r.step(readback=False)
    s = r.stats()
    assert s["rays"] == [s["rays"][0]]
    f = dict(rrm.scenes.whitted(0).features)
    assert f["MAX_DEPTH"] == 0 and f["HAS_REFRACTION"] == 0 and f["HAS_REFLECTION"] == 0
    f3 = dict(rrm.scenes.whitted(3).features)
    assert f3["MAX_DEPTH"] == 3 and f3["HAS_REFRACTION"] == 1


def test_depth_changes_the_image():
    a, b = make(0).render_full(), make(3).render_full()
    assert (a != b).any(axis=-1).mean() > 0.05  # the spheres show reflections only at depth 3


def test_adapters_lists_at_least_one():
    ads = rrm.adapters()
    assert ads and all({"name", "backend", "device_type"} <= set(a) for a in ads)


def test_cpu_device_is_lavapipe():
    r = rrm.Renderer(rrm.scenes.whitted(0), 32, 16, device="cpu")
    assert "llvmpipe" in r.adapter.lower()


@pytest.mark.parametrize(
    "call, exc, match",
    [
        (lambda r: r.set_gaze(float("nan"), 1.0), ValueError, "finite"),
        (lambda r: r.set_gaze(1.0, float("inf")), ValueError, "finite"),
        (lambda r: r.configure(group=(0, 4)), ValueError, "group"),
        (lambda r: r.configure(group=(3,)), TypeError, "group"),
        (lambda r: r.configure(group="3x4"), TypeError, "group"),
        (lambda r: r.configure(block=(0, 1)), ValueError, "block"),
        (lambda r: r.configure(order="zigzag"), ValueError, "order"),
        (lambda r: r.configure(order=[0, 0, 1]), ValueError, "permutation"),
        (lambda r: r.configure(order=3.5), TypeError, "order"),
        (lambda r: r.configure(fovea_deg=float("nan")), ValueError, "fovea_deg"),
        (lambda r: r.configure(fovea_deg=-1.0), ValueError, "fovea_deg"),
        (lambda r: r.configure(viewing_distance_m=0.0), ValueError, "distance"),
        (lambda r: r.configure(screen_size_m=(0.5,)), ValueError, "screen_size_m"),
        (lambda r: r.set_camera(eye=(0, 1), target=(0, 0, 0)), ValueError, "eye"),
        (lambda r: r.set_camera(eye=np.zeros((3, 3)), target=(0, 0, 0)), TypeError, "eye"),
        (lambda r: r.set_camera(eye=np.array(["a", "b", "c"]), target=(0, 0, 0)), TypeError, "eye"),
        (lambda r: r.set_camera(eye="abc", target=(0, 0, 0)), TypeError, "eye"),
        (lambda r: r.set_camera(eye=(0, 1, np.nan), target=(0, 0, 0)), ValueError, "finite"),
        (lambda r: r.set_camera(eye=(0, 1, 5), target=(0, 1, 5)), ValueError, "differ"),
        (lambda r: r.set_camera(eye=(0, 1, 5), target=(0, 0, 0), fov_deg=0), ValueError, "fov"),
        (lambda r: r.set_camera(eye=(0, 5, 0), target=(0, 0, 0), up=(0, 1, 0)), ValueError, "up"),
        (lambda r: r.set_object("nope", center=(0, 0, 0)), ValueError, "no object"),
        (lambda r: r.set_object("glass", radius=-1.0), ValueError, "radius"),
        (lambda r: r.set_object("glass", center=np.ones(4, np.float32)), ValueError, "center"),
        (lambda r: r.set_object("floor", radius=1.0), ValueError, "plane"),
    ],
)
def test_bad_input_raises_and_changes_nothing(call, exc, match):
    r = make(3)
    r.set_gaze(40.0, 30.0)
    r.step(readback=False)
    before_cfg, before_gaze = r.config, r.gaze
    with pytest.raises(exc, match=match):
        call(r)
    assert r.config == before_cfg and r.gaze == before_gaze
    img = r.step()
    assert img.shape == (H, W, 4)
    for _ in range(r.config["n"]):
        img = r.step()
    assert np.array_equal(img, r.render_full()), "a rejected call corrupted the frame"


def test_numpy_inputs_are_accepted():
    r = make(0)
    cam = r.camera
    r.set_camera(eye=np.array(cam["eye"], np.float32), target=np.array(cam["target"]))
    r.set_object("glass", center=np.array([0.5, 0.8, 1.0]))
    r.set_gaze(np.float32(10.0), np.float64(20.0))
    assert r.step().shape == (H, W, 4)


@pytest.mark.parametrize("w, h", [(0, 10), (10, 0), (-5, 10), (100000, 10)])
def test_bad_size(w, h):
    with pytest.raises(ValueError, match="width|height"):
        rrm.Renderer(rrm.scenes.whitted(0), w, h)


def test_unknown_device():
    with pytest.raises(rrm.DeviceError, match="no adapter matches 'no-such-gpu'"):
        rrm.Renderer(rrm.scenes.whitted(0), 32, 16, device="no-such-gpu")


def test_bad_depth():
    with pytest.raises(ValueError, match="depth"):
        rrm.scenes.whitted(-1)
    with pytest.raises(ValueError, match="depth"):
        rrm.scenes.whitted(99)


def test_scenes_pickle_and_round_trip_through_bytes():
    """A scene survives pickling (its bytes, meshes included) and renders the same image: what
    `rrm.view(scene)` and multiprocessing rely on."""
    import pickle

    mesh = rrm.Mesh.lumpy_torus(24, 8)
    scene = rrm.scenes.mesh(mesh).with_mesh_options(traversal="stackless", leaf_size=2)
    for s in [rrm.scenes.whitted(2), scene]:
        back = pickle.loads(pickle.dumps(s))
        assert back.to_bytes() == s.to_bytes()
        assert (back.depth, back.triangles, back.objects) == (s.depth, s.triangles, s.objects)
        a = rrm.Renderer(s, W, H, device="cpu").render_full()
        b = rrm.Renderer(back, W, H, device="cpu").render_full()
        assert np.array_equal(a, b)


@pytest.mark.parametrize(
    "data, match",
    [
        (b"", "not an rrm scene"),
        (b"PK\x03\x04 not a scene", "not an rrm scene"),
        (rrm.scenes.whitted(1).to_bytes()[:-3], "not a complete rrm scene"),
        (rrm.scenes.whitted(1).to_bytes() + b"\0", "past its end"),
    ],
)
def test_bad_scene_bytes_raise_value_error(data, match):
    with pytest.raises(ValueError, match=match):
        rrm.Scene.from_bytes(data)
