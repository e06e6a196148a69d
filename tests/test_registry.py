"""The core's registry as Python sees it: scenes by name with their defaults and cameras, the
shared-data lookup, the presets, the schedule's defaults and the numbers the Python side reads
from the core instead of keeping copies (max_period, the HID usage page)."""

import gzip
import inspect
from pathlib import Path

import numpy as np
import pytest
import rrm
import rrm.gaze
from conftest import BUNNY_5K, H, W, make, shared_file
from rrm import _core


def test_every_registered_scene_builds_at_its_defaults():
    names = [s["name"] for s in rrm.scenes.registry()]
    assert names == list(rrm.scenes.NAMES)
    assert names[:4] == ["whitted", "bunny", "bunny-mirror", "bunny-rain"]
    for info in rrm.scenes.registry():
        name = info["name"]
        s = rrm.scenes.build(name)
        assert s.depth == info["depth"], name
        assert s.camera == info["camera"], name
        assert (s.mesh is None) == (info["mesh"] is None), name
        assert (len(s.spheres) > 2) == info["rain"], name


def test_the_scene_functions_are_the_registrys_scenes():
    w = rrm.scenes.whitted()
    assert w.depth == rrm.scenes.default_depth("whitted")
    assert w.to_bytes() == rrm.scenes.build("whitted").to_bytes()
    assert rrm.scenes.lumpy().to_bytes() == rrm.scenes.build("lumpy").to_bytes()
    assert rrm.scenes.lumpy_mirror().to_bytes() == rrm.scenes.build("lumpy-mirror").to_bytes()
    # The defaults the functions show are the registry's.
    sig = inspect.signature(rrm.scenes.lumpy_mirror).parameters
    assert sig["depth"].default == rrm.scenes.default_depth("lumpy-mirror")
    assert (sig["nu"].default, sig["nv"].default) == _core.LUMPY_SIZE
    r = inspect.signature(rrm.scenes.bunny_rain).parameters
    assert (r["bodies"].default, r["seed"].default) == (_core.RAIN_BODIES, _core.RAIN_SEED)


def test_a_mesh_scene_is_on_the_floor_at_depth_0_and_beside_the_mirror_above():
    floor = rrm.scenes.build("lumpy-mirror", 0)
    assert floor.depth == 0 and floor.spheres == []
    assert floor.to_bytes() == rrm.scenes.lumpy().to_bytes()
    mirror = rrm.scenes.build("lumpy", 3)
    assert mirror.depth == 3 and [s[0] for s in mirror.spheres] == ["mirror"]
    assert mirror.to_bytes() == rrm.scenes.lumpy_mirror(depth=3).to_bytes()
    assert mirror.camera != floor.camera


def test_bad_names_and_depths_are_errors():
    with pytest.raises(ValueError, match="unknown scene 'cornell'; choose from whitted"):
        rrm.scenes.build("cornell")
    with pytest.raises(ValueError, match="unknown scene 'cornell'; use whitted"):
        rrm.Scene.builtin("cornell")
    with pytest.raises(ValueError, match="depth must be in 0..=15"):
        rrm.scenes.build("whitted", 16)
    with pytest.raises(ValueError, match="depth"):
        rrm.Scene.builtin("whitted", -1)


def test_the_core_reads_the_bunny_itself_where_no_mesh_is_given():
    own = rrm.Scene.builtin("bunny")
    assert own.triangles == rrm.scenes.bunny().triangles
    assert own.camera == rrm.scenes.bunny().camera


def test_the_packaged_bunny_stands_in_for_a_missing_model_file(monkeypatch, tmp_path):
    # An empty models folder: the 5k bunny comes from the package (as on a plain wheel install),
    # read by trimesh in Python and by the core's own OBJ reader alike; the 69k one is not
    # packaged, and its error names the file and what the wheel has.
    monkeypatch.setenv("RRM_MODELS", str(tmp_path))
    assert rrm.scenes.bunny().triangles == 5000
    own = rrm.Scene.builtin("bunny")
    assert own.triangles == 5000 and own.camera == rrm.scenes.bunny().camera
    with pytest.raises(FileNotFoundError, match="stanford-bunny.obj .the wheel carries only"):
        rrm.scenes.bunny(triangles=69451)


def test_the_packaged_bunny_is_the_shared_one():
    # The package's copy is the shared model, gzip-compressed: the same bytes once unpacked.
    packaged = rrm.scenes.PACKAGE_DATA / "stanford-bunny-5k.obj.gz"
    assert gzip.decompress(packaged.read_bytes()) == shared_file(BUNNY_5K).read_bytes()


def test_the_shared_folder_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv("RRM_SHARED", str(tmp_path))
    monkeypatch.delenv("RRM_MODELS", raising=False)
    assert rrm.scenes.shared_dir() == tmp_path
    assert rrm.scenes.models_dir() == tmp_path / "models"
    monkeypatch.setenv("RRM_MODELS", str(tmp_path / "elsewhere"))
    assert rrm.scenes.models_dir() == tmp_path / "elsewhere"
    # Unset (or empty, as a shell's), ../shared beside the first base that has one.
    monkeypatch.setenv("RRM_SHARED", "")
    monkeypatch.delenv("RRM_MODELS")
    (tmp_path / "b" / "shared").mkdir(parents=True)
    a, b = tmp_path / "a" / "repo", tmp_path / "b" / "repo"
    a.mkdir(parents=True)
    b.mkdir()
    assert Path(_core.shared_dir([a, b])).resolve() == (tmp_path / "b" / "shared").resolve()


def test_the_camera_reads_back_as_set_camera_takes_it():
    r = make(0)
    start = r.camera
    assert start == rrm.scenes.whitted().camera
    assert start == {"eye": (0.0, 1.6, 5.5), "target": (0.0, 0.9, 0.0), "up": (0.0, 1.0, 0.0),
                     "fov_deg": 45.0}  # fmt: skip
    before = r.render_full()
    r.set_camera(**rrm.scenes.orbit(start, 0.3, rise=0.2))
    assert r.camera["eye"][1] == pytest.approx(1.8) and r.camera != start
    assert not np.array_equal(r.render_full(), before)
    r.set_camera(**start)
    assert np.array_equal(r.render_full(), before)


def test_orbit_keeps_the_distance_to_the_target():
    cam = rrm.scenes.build("lumpy-mirror").camera
    for yaw in (0.0, 0.5, -2.0):
        o = rrm.scenes.orbit(cam, yaw)
        d = np.subtract(o["eye"], o["target"])
        d0 = np.subtract(cam["eye"], cam["target"])
        assert np.hypot(d[0], d[2]) == pytest.approx(np.hypot(d0[0], d0[2]), rel=1e-12)
        assert o["target"] == cam["target"] and o["fov_deg"] == cam["fov_deg"]
    assert rrm.scenes.orbit(cam, 0.0)["eye"] == pytest.approx(cam["eye"], rel=1e-12)


def test_presets_put_the_configuration_in_their_mode():
    assert _core.PRESETS == ["rrm", "reproject", "adaptive", "full", "degraded"]
    r = make(0, group=(2, 3), fovea_deg=3.0, order="scattered")
    want = {
        "reproject": {"mode": "rrm", "reproject": True, "adaptive": False, "n": 6},
        "adaptive": {"mode": "rrm", "reproject": True, "adaptive": True, "n": 6},
        "degraded": {"mode": "degraded", "reproject": False, "adaptive": False, "n": 6},
        "rrm": {"mode": "rrm", "reproject": False, "adaptive": False, "fovea_deg": 3.0},
        "full": {"n": 1, "fovea_deg": 0.0, "order": "horizontal", "block": (2, 2)},
    }
    for preset, keys in want.items():
        r.configure(preset=preset)
        c = r.config
        assert {k: c[k] for k in keys} == keys, preset
    # The other keywords then change what they name.
    r.configure(preset="rrm", group=(3, 4), fovea_deg=5.0)
    assert (r.config["n"], r.config["fovea_deg"]) == (12, 5.0)
    before = r.config
    with pytest.raises(ValueError, match="unknown mode 'fast'; use 'rrm', "):
        r.configure(preset="fast", group=(1, 1))
    assert r.config == before, "a rejected call changes nothing"


def test_full_refresh_by_preset_is_the_full_render():
    r = make(3, preset="full")
    assert np.array_equal(r.step(), r.render_full())


def test_schedule_defaults_are_the_renderers():
    c = rrm.Renderer(rrm.scenes.whitted(0), W, H).config
    for k, v in _core.SCHEDULE_DEFAULTS.items():
        assert c[k] == v, k
    assert set(c) - set(_core.SCHEDULE_DEFAULTS) == {"fovea_radius_px", "fovea_blocks"}
    sig = inspect.signature(rrm.Renderer).parameters
    assert (sig["width"].default, sig["height"].default) == _core.DEFAULT_SIZE


@pytest.mark.parametrize("adaptive", [False, True])
def test_max_period_is_the_renderers(adaptive):
    r = make(0, group=(3, 4), reproject=adaptive, adaptive=adaptive)
    assert _core.max_period(12, adaptive) == r.config["max_period"]
    assert _core.max_period(12, adaptive) == (25 if adaptive else 12)
    with pytest.raises(ValueError, match="n must be"):
        _core.max_period(0)


def test_the_hid_usage_page_is_the_parsers():
    # HUTRR74's Eye and Head Trackers page; the example descriptor the parser reads opens with it.
    assert rrm.gaze.HID_USAGE_PAGE == _core.HID_USAGE_PAGE == 0x12
    desc, _ = _core.gaze_hid_example(0, 0, 0)
    assert desc[:2] == bytes([0x05, rrm.gaze.HID_USAGE_PAGE])
    assert rrm.gaze.HID_USAGE_EYE_TRACKER == 0x01
