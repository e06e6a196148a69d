"""Failure paths of the Python layer: the GIL is released while the GPU works, one Renderer
shared by two threads, a lost device, and optional dependencies that are not installed."""

import os
import subprocess
import sys
import threading

import numpy as np
import pytest
import rrm
from conftest import make
from rrm.cli import main

# ---- the GIL ------------------------------------------------------------------------------


def progress_during(call) -> int:
    """How far another Python thread gets while `call` runs on this one.

    With the switch interval raised far beyond the test's length, a thread holding the GIL
    keeps it until it blocks or releases it: the other thread, released by `go` just before
    `call`, can then only run inside `call` if `call` releases the GIL. It does a fixed amount
    of Python work (which needs the GIL throughout) and ends; this thread reads how much of it
    happened before `call` returned: all of it, or none."""
    go = threading.Event()
    done: list[int] = []

    def other():
        go.wait()
        for i in range(1000):
            done.append(i)

    t = threading.Thread(target=other)
    old = sys.getswitchinterval()
    sys.setswitchinterval(1000.0)
    try:
        t.start()
        go.set()
        call()
        seen = len(done)
    finally:
        sys.setswitchinterval(old)
        t.join()
    return seen


def test_the_probe_sees_a_call_that_holds_the_gil():
    # The control: pure Python work holds the GIL, so the other thread makes no progress.
    assert progress_during(lambda: sum(i * i for i in range(300_000))) == 0


def test_the_gil_is_released_while_a_1080p_frame_renders():
    r = make(3, 1920, 1080)
    assert progress_during(r.render_full) == 1000
    assert progress_during(r.step) == 1000


def test_the_gil_is_released_during_trace():
    m = rrm.Mesh.lumpy_torus(64, 32)
    m.build()
    n = 1_000_000
    o = np.zeros((n, 3), np.float32)
    o[:, 2] = 3.0
    d = np.zeros((n, 3), np.float32)
    d[:, 0] = np.linspace(-0.5, 0.5, n)
    d[:, 2] = -1.0
    assert progress_during(lambda: rrm.trace(m, o, d)) == 1000


# ---- one renderer, two threads -------------------------------------------------------------


def test_one_renderer_used_from_two_threads_equals_serial_use():
    def fresh():
        r = make(3, group=(3, 4))
        r.set_gaze(60.0, 40.0)
        return r

    serial = fresh()
    for _ in range(24):
        serial.step(readback=False)
    want_full = serial.render_full()
    want_next = serial.step()

    shared = fresh()
    errors, fulls = [], []

    def worker():
        try:
            for _ in range(12):
                shared.step(readback=False)
                fulls.append(shared.render_full())
                shared.stats()
        except Exception as e:  # noqa: BLE001 - reported below
            errors.append(e)

    threads = [threading.Thread(target=worker) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
    # Each call ran whole, one at a time: 24 frames, and the same images as serial use.
    assert shared.frame == 24 and len(fulls) == 24
    for f in fulls:
        np.testing.assert_array_equal(f, want_full)
    np.testing.assert_array_equal(shared.step(), want_next)


# ---- a lost device -------------------------------------------------------------------------


def test_a_lost_device_raises_device_error_and_a_new_renderer_works():
    r = make(2)
    before = r.render_full()
    r._lose_device()
    for call in (r.step, r.render_full, r.last_refresh, r.stats):
        with pytest.raises(rrm.DeviceError, match="lost"):
            call()
    # Values that need no GPU still answer; a new renderer opens its own device.
    assert r.width == 160
    np.testing.assert_array_equal(make(2).render_full(), before)


# ---- optional dependencies -----------------------------------------------------------------


def hide(monkeypatch, *modules):
    """Makes `import m` fail for each module, as if it were not installed."""
    for m in modules:
        for name in [k for k in sys.modules if k == m or k.startswith(m + ".")]:
            monkeypatch.delitem(sys.modules, name)
        monkeypatch.setitem(sys.modules, m, None)


@pytest.mark.parametrize(
    ("module", "argv", "extra"),
    [
        ("flip_evaluator", ["eval", "--quick"], "eval"),
        ("matplotlib", ["eval", "--quick"], "eval"),
        ("embreex", ["bench-mesh", "--triangles", "1000", "--size", "32x24"], "bench"),
        ("pybullet", ["bench-physics", "--steps", "2", "--triangles", "5000"], "bench"),
        ("pylsl", ["gaze", "relay", "lsl:x", "--to", "udp:9"], "lsl"),
        ("zmq", ["gaze", "relay", "pupil:", "--to", "udp:9"], "pupil"),
        ("msgpack", ["gaze", "relay", "pupil:", "--to", "udp:9"], "pupil"),
    ],
)
def test_a_missing_extra_is_one_line_and_status_2(
    monkeypatch, capsys, tmp_path, module, argv, extra
):
    hide(monkeypatch, module)
    if argv[0] == "eval":
        argv = [*argv, "--out", str(tmp_path / "eval")]
    assert main(argv) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert f"pip install 'rrm[{extra}]'" in lines[0] and "Traceback" not in captured.err
    assert captured.out == ""  # it failed before doing any work
    assert not (tmp_path / "eval").exists()


def test_a_missing_extra_from_the_api_is_an_exception(monkeypatch, tmp_path):
    hide(monkeypatch, "hid", "hidraw")
    with pytest.raises(rrm.MissingExtra, match=r"pip install 'rrm\[hid\]'"):
        rrm.gaze.HidSource("/dev/hidraw-none")
    hide(monkeypatch, "flip_evaluator")
    with pytest.raises(ImportError, match=r"pip install 'rrm\[eval\]'"):
        rrm.eval.run(tmp_path / "eval", quick=True, log=None)


# ---- debug options -------------------------------------------------------------------------


def test_a_tiny_queue_drops_and_counts_rays_through_the_python_api():
    scene = rrm.scenes.whitted(1)
    truth = rrm.Renderer(scene, 160, 96).render_full()
    r = rrm.Renderer(scene, 160, 96, debug={"queue_capacity": 64})
    img = r.render_full()
    s = r.stats()
    assert s["queue_capacity"] == 64 and s["rays"][1] == 64 and s["dropped_rays"] > 0
    # Dropped rays only take light away from their own pixels (crates/rrm-core/tests/
    # failure_paths.rs checks the exact counts).
    assert (img <= truth).all() and (img != truth).any(axis=-1).sum() <= s["dropped_rays"]


@pytest.mark.parametrize(
    ("debug", "error"),
    [
        ({"queue_capacity": 0}, ValueError),
        ({"max_binding_bytes": 0}, ValueError),
        ({"queue_capacity": 2**40}, ValueError),
        ({"queue_size": 4}, ValueError),
        ({"queue_capacity": "many"}, TypeError),
    ],
)
def test_bad_debug_options_raise(debug, error):
    with pytest.raises(error):
        rrm.Renderer(rrm.scenes.whitted(1), 16, 16, debug=debug)


LAYER_MANIFEST = "/usr/share/vulkan/explicit_layer.d/VkLayer_khronos_validation.json"


def _validated(env: dict[str, str], tmp_path) -> subprocess.CompletedProcess[str]:
    """A renderer made and one frame read back in a child process (the validation setting is
    read once per process), under RRM_VALIDATION with `env`."""
    code = "import rrm; r = rrm.Renderer(rrm.scenes.whitted(1), 16, 16); r.step(); print('ok')"
    return subprocess.run(
        [sys.executable, "-c", code],
        env={**os.environ, **env},
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
    )


def test_validation_without_the_layer_is_an_error_not_silence(tmp_path):
    """RRM_VALIDATION=1 where the layer cannot be found (looked for in an empty folder): the
    renderer fails with the install hint instead of validating nothing."""
    p = _validated({"RRM_VALIDATION": "1", "VK_LAYER_PATH": str(tmp_path)}, tmp_path)
    assert p.returncode != 0 and "ok" not in p.stdout, p.stdout
    assert "DeviceError" in p.stderr and "vulkan-validationlayers" in p.stderr, p.stderr


def test_the_layers_messages_reach_rrm(tmp_path):
    """With the layer installed (make test installs it), its own start-up message arrives
    through wgpu's messenger, so an error of the layer would too; the frame has none."""
    if not os.path.exists(LAYER_MANIFEST):
        pytest.skip(f"needs the Vulkan validation layer ({LAYER_MANIFEST}; make test installs it)")
    p = _validated({"RRM_VALIDATION": "verbose"}, tmp_path)
    assert p.returncode == 0 and "ok" in p.stdout, p.stderr
    assert "khronos-validation-createinstance-status-message" in p.stderr, p.stderr
