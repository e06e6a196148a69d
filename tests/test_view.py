"""The live view against a real window on Xvfb: gaze over real UDP, the pointer moved by
xdotool, keys, screenshots compared with render_full(), exits and errors.

`make test` installs Xvfb and xdotool when they are missing and sets RRM_REQUIRE_XVFB=1, so
there these tests never skip."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import time

import numpy as np
import pytest
import rrm
from gaze_helpers import Sender, pack, wait_until
from rrm.gaze_relay import free_udp_port
from rrm.png import read_png
from view_helpers import (
    CONDITION_S,
    FIRST_FRAME_S,
    SCREEN,
    Viewer,
    Xvfb,
    close_window,
    cpu_seconds,
    missing_tools,
    near,
    viewer_cmd,
    wait_file,
)

W, H = 320, 240
BLOCK = 2
# The fovea's outline colour (shaders/view.wgsl) as 8-bit sRGB: (1.0, 0.85, 0.0).
OUTLINE = np.array([255, 217, 0])
OUTLINE_PX = 2
# The marks (outline, cursor) are drawn: exact on a UNORM surface, one rounding on an sRGB one.
PIXEL_TOL = 1


def image_tol(rec: dict) -> int:
    """Window pixels against a readback of the frame. Copies ("copy") move the buffer's bytes
    as they are, into a UNORM and an sRGB surface alike: equal. The fragment pass ("draw", for
    a surface that takes no copies, or with the full-image overlays on) decodes in the shader
    and an sRGB target encodes on write, one rounding each way: 1."""
    return 0 if rec["blit"] == "copy" else 1


@pytest.fixture(scope="module")
def xvfb():
    missing = missing_tools()
    if missing:
        if os.environ.get("RRM_REQUIRE_XVFB"):
            pytest.fail(f"RRM_REQUIRE_XVFB is set but {', '.join(missing)} is missing")
        pytest.skip(f"needs {' and '.join(missing)} (make test installs them)")
    x = Xvfb()
    yield x
    x.close()


@pytest.fixture
def xvfb_wm(tmp_path):
    """An X server of its own with a window manager (openbox) on it."""
    missing = missing_tools("openbox")
    if missing:
        if os.environ.get("RRM_REQUIRE_XVFB"):
            pytest.fail(f"RRM_REQUIRE_XVFB is set but {', '.join(missing)} is missing")
        pytest.skip(f"needs {' and '.join(missing)} (make test installs them)")
    x = Xvfb()
    try:
        x.start_wm(tmp_path)
        yield x
    finally:
        x.close()


def first_record(v: Viewer) -> dict:
    return v.wait_record(lambda r: True, "the first frame", FIRST_FRAME_S)


def test_udp_gaze_moves_the_traced_fovea_to_three_positions(xvfb, tmp_path):
    port = free_udp_port()
    v = Viewer(xvfb, tmp_path, "--gaze", f"udp:{port}", "--size", f"{W}x{H}")
    try:
        first_record(v)
        tx = Sender(port)
        seq = 0
        for target in [(80.0, 60.0), (240.0, 90.0), (160.0, 180.0)]:

            def arrived(r, target=target):
                nonlocal seq
                # One datagram per frame seen: the sender runs at the frame rate.
                seq += 1
                tx.send(pack(seq, time.monotonic_ns() // 1000, *target))
                return near(r, target, BLOCK) and not r["gaze_stale"]

            r = v.wait_record(arrived, f"the fovea at {target}")
            assert r["gaze_age_ms"] is not None and r["gaze_age_ms"] >= 0
            assert r["gaze_drops"] == 0
        tx.close()
        # Silence: the source goes stale and the fovea holds where it was.
        held = v.wait_record(lambda r: r["gaze_stale"], "the source to go stale")
        assert near(held, (160.0, 180.0), BLOCK)
        close_window(xvfb.display, int(v.window()))
        code, err = v.wait_exit()
        assert code == 0, err
        assert "panicked" not in err
    finally:
        v.kill()


def replay_trace(path, x, y, seconds=30.0, hz=100):
    n = int(seconds * hz)
    rows = [f"{i * 1000 // hz * 1000},{x},{y}" for i in range(n)]
    path.write_text("t_us,x,y\n" + "\n".join(rows) + "\n")


def test_screenshot_shows_the_fovea_outline_and_the_exact_frame_inside_it(xvfb, tmp_path):
    gx, gy = 200.0, 100.0
    trace = tmp_path / "still.csv"
    replay_trace(trace, gx, gy)
    shot = tmp_path / "shot.png"
    frames = 24
    v = Viewer(
        xvfb,
        tmp_path,
        *("--gaze", f"replay:{trace}", "--size", f"{W}x{H}", "--overlays", "fovea"),
        *("--frames", str(frames), "--screenshot", str(shot)),
    )
    recs = v.run_to_end()
    assert len(recs) == frames
    last = recs[-1]
    assert near(last, (gx, gy), BLOCK)
    img = read_png(shot)[..., :3].astype(int)
    x, y, w, h = last["image"]
    assert (w, h) == (W, H)
    view = img[y : y + h, x : x + w]
    x0, y0, x1, y1 = last["fovea"]
    ring = np.zeros((H, W), dtype=bool)
    ring[y0:y1, x0:x1] = True
    ring[y0 + OUTLINE_PX : y1 - OUTLINE_PX, x0 + OUTLINE_PX : x1 - OUTLINE_PX] = False
    assert np.abs(view[ring] - OUTLINE).max() <= PIXEL_TOL, "the outline is not at the fovea"
    # Away from the fovea there is no outline colour.
    assert not (np.abs(view[~ring] - OUTLINE).max(axis=-1) <= PIXEL_TOL).any()
    # Inside the outline the window shows exactly the frame: render_full() of the same state.
    r = rrm.Renderer(rrm.scenes.whitted(3), W, H, device="cpu")
    ref = r.render_full()[..., :3].astype(int)
    inner = (slice(y0 + OUTLINE_PX, y1 - OUTLINE_PX), slice(x0 + OUTLINE_PX, x1 - OUTLINE_PX))
    assert np.abs(view[inner] - ref[inner]).max() <= image_tol(last)


@pytest.mark.parametrize("mode", ["reproject", "adaptive"])
def test_reprojecting_modes_show_the_newest_of_the_two_targets(xvfb, tmp_path, mode):
    """With reprojection the renderer alternates between two targets every frame: the window
    draws the newest. The scene is still, so after a cycle it is render_full() exactly."""
    shot = tmp_path / f"{mode}.png"
    frames = 27  # more than adaptive refresh's longest period, 2N + 1
    v = Viewer(
        xvfb,
        tmp_path,
        *("--gaze", "synthetic:1", "--size", f"{W}x{H}", "--overlays", "none"),
        *("--mode", mode, "--frames", str(frames), "--screenshot", str(shot)),
    )
    recs = v.run_to_end()
    assert len(recs) == frames
    x, y, w, h = recs[-1]["image"]
    view = read_png(shot)[y : y + h, x : x + w, :3].astype(int)
    r = rrm.Renderer(rrm.scenes.whitted(3), W, H, device="cpu")
    assert np.abs(view - r.render_full()[..., :3].astype(int)).max() <= image_tol(recs[-1])


def landings(recs: list[dict]) -> list[int]:
    """Where in `recs` a saccade lands: the first frame without the source's saccade flag
    after one with it."""
    return [i for i in range(1, len(recs)) if recs[i - 1]["saccade"] and not recs[i]["saccade"]]


def test_graded_rates_converge_to_the_full_image_in_the_window(xvfb, tmp_path):
    """`--rates eccentricity --saccade-refresh` under the synthetic tracker: the still scene is
    render_full() exactly after the graded rates' longest period, and a frame adds saccade
    rays only where a saccade lands (the landings themselves: the next test)."""
    shot = tmp_path / "rates.png"
    frames = rrm._core.max_period(12, rates="eccentricity") + 1
    v = Viewer(
        xvfb,
        tmp_path,
        *("--gaze", "synthetic:2", "--size", f"{W}x{H}", "--overlays", "none"),
        *("--rates", "eccentricity", "--saccade-refresh"),
        *("--frames", str(frames), "--screenshot", str(shot)),
    )
    recs = v.run_to_end()
    assert len(recs) == frames and all(r["rates"] == "eccentricity" for r in recs)
    landed = set(landings(recs))
    assert all(i in landed for i, r in enumerate(recs) if r["saccade_rays"] > 0)
    x, y, w, h = recs[-1]["image"]
    view = read_png(shot)[y : y + h, x : x + w, :3].astype(int)
    r = rrm.Renderer(rrm.scenes.whitted(3), W, H, device="cpu")
    assert np.abs(view - r.render_full()[..., :3].astype(int)).max() <= image_tol(recs[-1])


def test_the_saccade_refresh_adds_rays_on_the_landing_frames_in_the_window(xvfb, tmp_path):
    """The synthetic tracker's saccades, which the gaze filter reports: each landing frame adds
    rays, no other frame does. The trace plays in wall time, so the run lasts until three
    saccades have landed, however many frames that takes."""
    v = Viewer(
        xvfb,
        tmp_path,
        *("--gaze", "synthetic:2", "--size", f"{W}x{H}", "--overlays", "none"),
        *("--rates", "eccentricity", "--saccade-refresh"),
    )
    try:
        recs = v.wait_log(lambda rs: rs if len(landings(rs)) >= 3 else None, "3 saccade landings")
    finally:
        v.kill()
    landed = landings(recs)
    assert all(recs[i]["saccade_rays"] > 0 for i in landed), "a landing refreshed nothing"
    assert sum(r["saccade_rays"] > 0 for r in recs) == len(landed)


def test_the_saccade_repay_pauses_the_periphery_in_the_window(xvfb, tmp_path):
    """`--saccade-refresh --saccade-repay 1`: the frame after a landing traces the foveal
    rectangle alone (the regular refresh pauses to pay for the landing's cycle). The run lasts
    until two landings have had a quiet frame after them."""
    v = Viewer(
        xvfb,
        tmp_path,
        *("--gaze", "synthetic:2", "--size", f"{W}x{H}", "--overlays", "none"),
        # Depth 0: no secondary rays, so a frame's rays are its traced pixels.
        *("--depth", "0", "--saccade-refresh", "--saccade-repay", "1"),
    )

    def quiet_after_landing(rs):
        return [rs[i + 1] for i in landings(rs[:-1]) if not rs[i + 1]["saccade"]]

    try:
        after = v.wait_log(
            lambda rs: a if len(a := quiet_after_landing(rs)) >= 2 else None,
            "2 saccade landings with a quiet frame after each",
        )
    finally:
        v.kill()
    for c in after:
        x0, y0, x1, y1 = c["fovea"]
        assert c["rays"] == (x1 - x0) * (y1 - y0), c
        assert c["saccade_rays"] == 0


def test_degraded_mode_shows_the_upsampled_frame(xvfb, tmp_path):
    """The baseline's frame is its samples; the window composes them (Renderer::compose) and
    shows what step() reads back for the same gaze, periphery included."""
    shot = tmp_path / "degraded.png"
    v = Viewer(
        xvfb,
        tmp_path,
        *("--gaze", "synthetic:1", "--size", f"{W}x{H}", "--overlays", "none"),
        *("--mode", "degraded", "--frames", "3", "--screenshot", str(shot)),
    )
    recs = v.run_to_end()
    x, y, w, h = recs[-1]["image"]
    view = read_png(shot)[y : y + h, x : x + w, :3].astype(int)
    r = rrm.Renderer(rrm.scenes.whitted(3), W, H, device="cpu")
    r.configure(mode="degraded")
    r.set_gaze(*recs[-1]["gaze"])
    want = r.step()[..., :3].astype(int)
    assert not np.array_equal(want, r.render_full()[..., :3].astype(int))  # a degraded image
    assert np.abs(view - want).max() <= image_tol(recs[-1])


@pytest.mark.parametrize("size", [(320, 240), (200, 120)])
def test_the_frame_reaches_the_screen_by_copy_with_its_bytes_unchanged(xvfb, tmp_path, size):
    """Lavapipe's X11 surface is BGRA8 and takes copies: the renderer writes that order, and
    the image's rows are copied into the window's frame, then the frame into the surface, at
    any width (rows of 1280 bytes, a multiple of 256, and of 800, which is not). The
    screenshot's image is the readback byte for byte, and the letterbox around it is black."""
    shot = tmp_path / "copy.png"
    v = Viewer(
        xvfb,
        tmp_path,
        *("--gaze", "synthetic:1", "--size", f"{size[0]}x{size[1]}", "--overlays", "none"),
        *("--mode", "full", "--window", "700x400", "--frames", "2", "--screenshot", str(shot)),
    )
    recs = v.run_to_end()
    assert recs[-1]["blit"] == "copy"
    x, y, w, h = recs[-1]["image"]
    img = read_png(shot)[..., :3].astype(int)
    ref = rrm.Renderer(rrm.scenes.whitted(3), *size, device="cpu").render_full()[..., :3]
    assert np.array_equal(img[y : y + h, x : x + w], ref)
    # The letterbox: the window right of the side panel (PANEL_W, 300 pixels), less the image.
    box = np.zeros(img.shape[:2], dtype=bool)
    box[:, 300:] = True
    box[y : y + h, x : x + w] = False
    assert img.shape[:2] == (400, 700) and img[box].max() == 0, "the letterbox is not black"


def test_pointer_and_keys_drive_the_view(xvfb, tmp_path):
    shot = tmp_path / "keys.png"
    v = Viewer(
        xvfb,
        tmp_path,
        *("--gaze", "mouse", "--size", f"{W}x{H}", "--screenshot", str(shot)),
    )
    try:
        first = first_record(v)
        wid = v.window()
        ox, oy = v.window_origin(wid)
        ix, iy = first["image"][:2]
        v.xdotool("windowfocus", "--sync", wid)
        for target in [(70, 70), (250, 170)]:
            v.xdotool("mousemove", "--sync", str(ox + ix + target[0]), str(oy + iy + target[1]))
            v.wait_record(
                lambda r, t=target: near(r, t, BLOCK), f"the fovea at the pointer {target}"
            )
        # S: a screenshot with the outline where the pointer is.
        v.xdotool("key", "s")
        img = read_png(wait_file(shot, "the screenshot"))[..., :3].astype(int)
        r = v.wait_record(lambda r: near(r, (250, 170), BLOCK), "a frame after S")
        x0, y0, x1, y1 = r["fovea"]
        top = img[iy + y0, ix + x0 + 4 : ix + x1 - 4]
        assert (np.abs(top - OUTLINE).max(axis=-1) <= PIXEL_TOL).all()
        # O hides the overlays: in the log and in the next screenshot.
        v.xdotool("key", "o")
        v.wait_record(lambda r: r["overlays"] == [], "overlays off after O")
        shot.unlink()
        v.xdotool("key", "s")
        img = read_png(wait_file(shot, "the second screenshot"))[..., :3].astype(int)
        top = img[iy + y0, ix + x0 + 4 : ix + x1 - 4]
        assert not (np.abs(top - OUTLINE).max(axis=-1) <= PIXEL_TOL).all()
        # 3 turns the refresh-age map on (it shows once the overlays are back, with O).
        v.xdotool("key", "3", "o")
        v.wait_record(lambda r: "age" in r["overlays"], "the age map after 3 and O")
        # F: full refresh (no fovea, every pixel traced), and back.
        v.xdotool("key", "f")
        full = v.wait_record(lambda r: r["mode"] == "full", "full refresh after F")
        assert full["fovea"] is None and full["rays"] >= W * H
        v.xdotool("key", "f")
        v.wait_record(lambda r: r["mode"] == "rrm" and r["fovea"] is not None, "RRM after F")
        # Esc quits with status 0.
        v.xdotool("key", "Escape")
        code, err = v.wait_exit()
        assert code == 0, err
    finally:
        v.kill()


def run_fail(xvfb, *args, status, **env):
    """The viewer's one-line error for `args`, checking its exit status: 2 a bad configuration,
    3 no display or Vulkan driver or a lost device (rrm.viewer.STATUS_*)."""
    p = subprocess.run(
        viewer_cmd(*args, "--frames", "1") if "--frames" not in args else viewer_cmd(*args),
        env=xvfb.env(**env),
        capture_output=True,
        text=True,
        timeout=FIRST_FRAME_S,
    )
    assert p.returncode == status, p.stderr
    assert "panicked" not in p.stderr and "Traceback" not in p.stderr, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rrm view: "), p.stderr
    return lines[0]


CONFIG, DISPLAY = rrm.viewer.STATUS_CONFIG, rrm.viewer.STATUS_DISPLAY


def test_bad_input_is_a_clear_error_and_status_2(xvfb, tmp_path):
    assert "unknown scene 'cornell'" in run_fail(xvfb, "--scene", "cornell", status=CONFIG)
    assert "unknown gaze source 'tobii'" in run_fail(xvfb, "--gaze", "tobii", status=CONFIG)
    bad = tmp_path / "broken.obj"
    bad.write_text("v 0 0 zero\n")
    assert "cannot read the mesh file" in run_fail(xvfb, "--scene", str(bad), status=CONFIG)
    missing = str(tmp_path / "missing.obj")
    assert "no such file" in run_fail(xvfb, "--scene", missing, status=CONFIG)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as held:
        held.bind(("0.0.0.0", 0))
        port = held.getsockname()[1]
        assert "cannot bind" in run_fail(xvfb, "--gaze", f"udp:{port}", status=CONFIG)


@pytest.mark.parametrize(
    "args, flag",
    [
        (("--group", "0x4"), "--group: group must be at least 1 x 1 blocks"),
        (("--group", "100x100"), "--group: N = gw * gh must be <= 4096"),
        (("--block", "9x9"), "--block: block must be"),
        (("--fovea-deg", "nan"), "--fovea-deg: fovea_deg must be in [0, 60)"),
        (("--order", "zigzag"), "--order: "),
        (("--viewing-distance-m", "0"), "--screen-size-m / --viewing-distance-m: "),
        (("--stats-json", "/no/such/folder/log.jsonl"), "--stats-json: cannot write"),
        (("--summary-json", "/no/such/folder/s.json"), "--summary-json: cannot write"),
        (("--seconds", "0"), "--seconds must be a positive number"),
        (("--screenshot", "/no/such/folder/shot.png"), "--screenshot: the folder"),
        (("--physics", "exact", "--scene", "whitted"), "--physics: "),
        (("--rates", "steep"), "--rates: "),
        (("--mode", "full", "--rates", "eccentricity"), "--rates / --saccade-refresh apply"),
        (("--saccade-repay", "1"), "--saccade-repay repays the saccade refresh"),
        (
            ("--saccade-refresh", "--saccade-repay", "1.5"),
            "--rates / --saccade-refresh / --saccade-repay: saccade_repay",
        ),
    ],
)
def test_a_bad_configuration_names_its_flag_before_any_window(xvfb, args, flag):
    """Reported as what it is, not as a display failure: with no display at all the message and
    the status are the same, so nothing reached the window."""
    assert run_fail(xvfb, *args, status=CONFIG).startswith(f"rrm view: {flag}")
    no_display = run_fail(xvfb, *args, status=CONFIG, DISPLAY="")
    assert no_display.startswith(f"rrm view: {flag}")


def test_no_display_or_vulkan_driver_is_status_3(xvfb, tmp_path):
    err = run_fail(xvfb, status=DISPLAY, VK_ICD_FILENAMES=str(tmp_path / "no-driver.json"))
    assert "Vulkan adapter" in err or "cannot open the window" in err, err
    err = run_fail(xvfb, status=DISPLAY, DISPLAY="")
    assert "cannot open the window" in err and "DISPLAY" in err, err


def test_a_lost_device_ends_the_run_with_one_line_and_status_3(xvfb, tmp_path):
    """The debug hook loses the device between frames 3 and 4 as a driver reset would; the
    stats log holds the three frames shown before it, and the summary says how it ended."""
    log, summary = tmp_path / "lost.jsonl", tmp_path / "summary.json"
    args = ("--size", "64x48", "--device", "cpu", "--frames", "50", "--stats-json", str(log))
    args += ("--summary-json", str(summary))
    err = run_fail(xvfb, *args, "--lose-device-after", "3", status=DISPLAY)
    assert "the GPU device was lost" in err, err
    assert len(log.read_text().splitlines()) == 3
    s = json.loads(summary.read_text())
    assert s["status"] == DISPLAY and "the GPU device was lost" in s["error"]
    assert s["frames"] == 3 and s["gaze"]["source"] == "mouse"


def test_python_view_errors_carry_the_viewer_status(xvfb, monkeypatch):
    for k, val in xvfb.env().items():
        monkeypatch.setenv(k, val)
    with pytest.raises(rrm.ViewError, match="--group") as e:
        rrm.view("whitted", group=(0, 4), frames=1)
    assert e.value.status == CONFIG


def test_rrm_view_returns_and_can_be_called_again(xvfb, tmp_path, monkeypatch):
    for k, val in xvfb.env().items():
        monkeypatch.setenv(k, val)
    for i in range(2):
        log = tmp_path / f"run{i}.jsonl"
        rrm.view("whitted", size=(64, 48), frames=2, stats_json=str(log), device="cpu")
        assert len(log.read_text().splitlines()) == 2
    with pytest.raises(rrm.ViewError, match="unknown scene"):
        rrm.view("cornell", frames=1)


def test_rrm_view_shows_a_scene_object(xvfb, tmp_path, monkeypatch):
    """An rrm.Scene of a generated mesh, passed to the child process as its bytes: the window
    shows exactly its render_full() (full refresh, no overlays)."""
    for k, val in xvfb.env().items():
        monkeypatch.setenv(k, val)
    scene = rrm.scenes.mesh(rrm.Mesh.lumpy_torus(48, 16))
    log, shot = tmp_path / "scene.jsonl", tmp_path / "scene.png"
    rrm.view(
        scene,
        gaze="synthetic:1",
        size=(W, H),
        mode="full",
        overlays=(),
        frames=2,
        stats_json=str(log),
        screenshot=str(shot),
        device="cpu",
    )
    x, y, w, h = json.loads(log.read_text().splitlines()[-1])["image"]
    view = read_png(shot)[y : y + h, x : x + w, :3].astype(int)
    ref = rrm.Renderer(scene, W, H, device="cpu").render_full()[..., :3].astype(int)
    rec = json.loads(log.read_text().splitlines()[-1])
    assert np.abs(view - ref).max() <= image_tol(rec)
    with pytest.raises(TypeError, match="rrm.Scene"):
        rrm.view(42)


def test_a_resized_window_re_creates_the_render_at_the_new_size(xvfb, tmp_path):
    v = Viewer(xvfb, tmp_path, "--gaze", "mouse", "--window", "800x600")
    try:
        first = first_record(v)
        # The render follows the window: the window less the side panel, 1:1.
        w0, h0 = first["image"][2:]
        assert h0 == 600 and 0 < w0 < 800
        wid = v.window()
        v.xdotool("windowsize", "--sync", wid, "1000", "700")
        grown = v.wait_record(lambda r: r["image"][3] == 700, "a frame at the new size")
        assert grown["image"][2] == w0 + 200
        v.xdotool("windowsize", "--sync", wid, "640", "480")
        v.wait_record(lambda r: r["image"][2:] == [w0 - 160, 480], "a frame after shrinking")
        close_window(xvfb.display, int(wid))
        code, err = v.wait_exit()
        assert code == 0, err
    finally:
        v.kill()


def test_physics_in_the_window_is_the_core_world_stepped_once_per_frame(xvfb, tmp_path):
    """Balls falling on a generated mesh (a scene file of Scene.mesh_rain): with exact
    collisions and full refresh, the last frame is render_full() of an rrm.physics.World
    stepped as many times; with perceptual collisions some balls use the coarse cut."""
    scene = rrm.Scene.mesh_rain(rrm.Mesh.lumpy_torus(48, 16), bodies=12, seed=3)
    path = tmp_path / "rain.rrmscene"
    path.write_bytes(scene.to_bytes())
    frames = 40
    common = ("--scene", str(path), "--size", f"{W}x{H}", "--gaze", "synthetic:1")
    shot = tmp_path / "rain.png"
    v = Viewer(
        xvfb,
        tmp_path,
        *common,
        *("--physics", "exact", "--mode", "full", "--overlays", "none"),
        *("--frames", str(frames), "--screenshot", str(shot)),
    )
    recs = v.run_to_end()
    assert len(recs) == frames
    assert all(r["physics_ms"] > 0 and r["coarse_bodies"] == 0 for r in recs)
    world = rrm.physics.World(scene, mode="exact", width=W, height=H)
    start = world.positions.copy()
    for _ in range(frames):
        world.step((W / 2, H / 2))  # exact collisions do not depend on the gaze
    assert np.abs(world.positions - start).max() > 0.1, "the balls did not fall"
    r = rrm.Renderer(scene, W, H, device="cpu")
    rrm.physics.sync(world, r)
    ref = r.render_full()[..., :3].astype(int)
    x, y, w, h = recs[-1]["image"]
    view = read_png(shot)[y : y + h, x : x + w, :3].astype(int)
    assert np.abs(view - ref).max() <= image_tol(recs[-1])
    # Perceptual: the balls away from the gaze collide with a coarse stand-in.
    v = Viewer(xvfb, tmp_path, *common, "--physics", "perceptual", "--frames", "10")
    assert max(r["coarse_bodies"] for r in v.run_to_end()) > 0


def test_bunny_rain_drops_its_balls_with_perceptual_physics_by_default(xvfb, tmp_path):
    v = Viewer(xvfb, tmp_path, "--scene", "bunny-rain", "--size", f"{W}x{H}", "--frames", "5")
    recs = v.run_to_end()
    assert len(recs) == 5 and all(r["coarse_bodies"] is not None for r in recs)


# Minimised, the viewer runs no UI pass and renders nothing (a frame already under way
# may finish); a spinning loop would use a whole core. Measured over IDLE_S, it may use at most
# IDLE_CPU of one core: far below a render loop's, far above an idle process's.
IDLE_S = 2.0
IDLE_CPU = 0.15


def test_f11_fullscreen_and_a_minimised_window_that_does_not_spin(xvfb_wm, tmp_path):
    v = Viewer(xvfb_wm, tmp_path, "--gaze", "mouse", "--window", "800x600")
    try:
        first = first_record(v)
        windowed = first["image"][2:]
        wid = v.window()
        v.xdotool("windowfocus", "--sync", wid)
        # F11: the window fills the screen and the render follows it at 1:1.
        v.xdotool("key", "F11")
        sw, sh = (int(n) for n in SCREEN.split("x")[:2])
        full = v.wait_record(lambda r: r["image"][3] == sh, "a fullscreen frame after F11")
        assert full["image"][2] == windowed[0] + (sw - 800)
        v.xdotool("key", "F11")
        v.wait_record(lambda r: r["image"][2:] == windowed, "the window size back after F11")
        # Minimised: no frames and no spinning; restored: frames again.
        # --sync: xdotool returns once the window manager has iconified (unmapped) the window.
        v.xdotool("windowminimize", "--sync", wid)
        n0, c0 = len(v.records()), cpu_seconds(v.proc.pid)
        t0 = time.monotonic()
        time.sleep(IDLE_S)  # the measurement interval itself, not a synchronisation
        cpu = (cpu_seconds(v.proc.pid) - c0) / (time.monotonic() - t0)
        assert len(v.records()) <= n0 + 1, "frames were rendered while minimised"
        assert cpu <= IDLE_CPU, f"minimised, the viewer used {cpu:.0%} of a core"
        # Restored: new frames. The one pending at the minimise is written first, so wait for
        # a frame past it.
        last = v.records()[-1]["frame"]
        v.xdotool("windowactivate", "--sync", wid)
        wait_until(
            lambda: v.records()[-1]["frame"] >= last + 2, "a frame after restoring", CONDITION_S
        )
        close_window(xvfb_wm.display, int(wid))
        code, err = v.wait_exit()
        assert code == 0, err
    finally:
        v.kill()


def test_help_lists_the_flags_and_survives_a_closed_pipe():
    p = subprocess.run(viewer_cmd("--help"), capture_output=True, text=True, timeout=60)
    assert p.returncode == 0 and "--gaze SPEC" in p.stdout and "--stats-json" in p.stdout
    # `rrm view --help | head -1`: the reader goes away before the text is written.
    r, w = os.pipe()
    os.close(r)
    p = subprocess.run(viewer_cmd("--help"), stdout=w, stderr=subprocess.PIPE, timeout=60)
    os.close(w)
    assert "panicked" not in p.stderr.decode()


def test_the_live_bench_runs_every_mode_in_the_window_and_in_step_at_one_gaze(xvfb, tmp_path):
    """`--bench-live` (what `rrm bench --live` runs): one window cycles through the modes, in
    blocks interleaved with step() alone on the same renderer; then the overlays, a still frame
    and a bare one. The gaze is the image centre in every frame; the table has every mode."""
    from rrm import view_bench

    out, log = tmp_path / "bench.json", tmp_path / "bench.jsonl"
    p = subprocess.run(
        viewer_cmd(
            *("--size", "64x48", "--depth", "1", "--device", "cpu", "--present", "immediate"),
            *("--bench-live", str(out), "--stats-json", str(log)),
        ),
        env=xvfb.env(),
        capture_output=True,
        text=True,
        timeout=FIRST_FRAME_S + 4 * CONDITION_S,
    )
    assert p.returncode == 0, p.stderr
    report = json.loads(out.read_text())
    modes = ["full", "rrm", "reproject", "degraded"]
    want = [(k, m, False) for m in modes for k in ("window", "step")]
    want += [(k, m, True) for m in ("rrm", "reproject") for k in ("window", "step")]
    want += [("overlays", "rrm", False), ("still", "rrm", False), ("bare", "rrm", False)]
    assert [(q["phase"], q["mode"], q["swing"]) for q in report["phases"]] == want
    for q in report["phases"]:
        s = q["samples"]
        assert len(s) == report["frames"] > report["kept"]
        stepped = q["phase"] not in ("still", "bare")
        assert all((x["step_ms"] > 0) == stepped for x in s), q["phase"]
        assert all((x["present_ms"] > 0) == (q["phase"] != "step") for x in s), q["phase"]
        if stepped:
            assert all("primary" in x["passes"] for x in s), q["phase"]
        if q["mode"] == "reproject" and stepped:
            # A still camera skips reprojection (nothing moved); a swinging one warps each
            # frame after the first of a phase.
            warped = [any("reproject" in n for n in x["passes"]) for x in s[1:]]
            assert warped == [x["reprojected"] for x in s[1:]] == [q["swing"]] * (len(s) - 1)
    compose = [x["compose_ms"] for x in report["phases"][6]["samples"]]
    assert min(compose) > 0, "the degraded window composes its periphery every frame"
    # Every shown frame had the gaze at the centre; the modes in the log follow the phases.
    recs = [json.loads(ln) for ln in log.read_text().splitlines()]
    assert {tuple(r["gaze"]) for r in recs} == {(32.0, 24.0)}
    # (the swinging rrm and reproject, then the overlays' rrm)
    assert [r["mode"] for r in recs[:: report["frames"]]] == [*modes, "rrm", "reproject", "rrm"]
    text = view_bench.table(report)
    for m in modes:
        assert f"| {m} |" in text
    assert "present floor" in text and "reprojection beyond the rays" in text


def test_lsl_markers_publish_each_presented_frame_stamped_at_its_present(xvfb, tmp_path):
    # rrm view --lsl-markers: an inlet here reads the viewer's frames; each sample is the
    # frame the log (the --stats-json the user asked for, teed) reports, stamped with its
    # present time on CLOCK_MONOTONIC, which is LSL's local_clock on Linux.
    pylsl = pytest.importorskip("pylsl", reason="needs pylsl: pip install 'rrm[lsl]'")
    import rrm.lsl

    name = f"rrm-view-frames-{os.getpid()}-{time.monotonic_ns()}"
    t0 = pylsl.local_clock()
    v = Viewer(xvfb, tmp_path, "--scene", "whitted", "--size", f"{W}x{H}", "--frames", "150",
               "--gaze", "synthetic:2", "--lsl-markers", name)  # fmt: skip
    found = pylsl.resolve_byprop("name", name, 1, CONDITION_S)
    assert found, "the viewer's frame stream was not found"
    inlet = pylsl.StreamInlet(found[0])
    inlet.open_stream(CONDITION_S)
    got = []
    while v.proc.poll() is None or inlet.samples_available():
        s, ts = inlet.pull_sample(timeout=0.2)
        if s is not None:
            got.append((s, ts))
    recs = {r["frame"]: r for r in v.run_to_end()}
    assert len(recs) == 150, "the log is teed whole"
    assert len(got) >= 10, f"only {len(got)} frames arrived while the viewer ran"
    for s, ts in got:
        r = recs[int(s[0])]
        assert ts == r["present_clock_us"] / 1e6 and t0 <= ts <= pylsl.local_clock()
        assert s[1:3] == pytest.approx(r["gaze"], abs=1e-3)  # the log's 4 decimals
        assert s[3:7] == [float(c) for c in r["fovea"]] and s[7] == r["n"]
        assert rrm.lsl.MODES[int(s[8])] == r["mode"]
    stamps = [ts for _, ts in got]
    assert all(b > a for a, b in zip(stamps, stamps[1:], strict=False))
