"""The live view from Python: `rrm.view()` opens the Rust viewer (crates/rrm-view) in a child
process, because winit allows one window event loop per process; `rrm view` runs it in place."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import IO, Any

from . import scenes
from ._core import Scene

# Settings that are pairs on the command line (AxB).
_PAIRS = {"size", "window", "group", "block", "screen_size_m", "tracker_size"}
# Flags without a value: True passes the flag, False leaves it out.
_SWITCHES = {"saccade_refresh"}


class ViewError(RuntimeError):
    """The viewer could not start or ended with an error; the message is the viewer's own, and
    ``status`` its exit status where it ran (STATUS_CONFIG, STATUS_DISPLAY or STATUS_RUN)."""

    def __init__(self, message: str, status: int | None = None) -> None:
        super().__init__(message)
        self.status = status


def _flag(name: str, value: object) -> list[str]:
    flag = "--" + name.replace("_", "-")
    if name in _PAIRS:
        if not (isinstance(value, (tuple, list)) and len(value) == 2):
            raise TypeError(f"{name} must be a pair (a, b), got {value!r}")
        return [flag, f"{value[0]}x{value[1]}"]
    if name in _SWITCHES:
        if not isinstance(value, bool):
            raise TypeError(f"{name} is True or False, got {value!r}")
        return [flag] if value else []
    if name == "overlays" and isinstance(value, (tuple, list)):
        return [flag, ",".join(value) or "none"]
    if isinstance(value, bool) or value is None:
        raise TypeError(f"{name} takes a value, got {value!r}")
    return [flag, str(value)]


def args(
    scene: str | os.PathLike = "whitted", gaze: str = "mouse", **settings: object
) -> list[str]:
    """The viewer's command line for these settings (see `rrm view --help`)."""
    if not isinstance(scene, (str, os.PathLike)):
        names = ", ".join(f"'{n}'" for n in scenes.NAMES)
        raise TypeError(
            f"scene must be an rrm.Scene, a name ({names}), an OBJ file path or a .rrmscene "
            f"file, got {type(scene).__name__}"
        )
    out = ["--scene", os.fspath(scene), "--gaze", str(gaze)]
    for name, value in settings.items():
        out += _flag(name, value)
    return out


def view(
    scene: Scene | str | os.PathLike = "whitted", gaze: str = "mouse", **settings: object
) -> None:
    """Opens the live view of ``scene`` (an ``rrm.Scene``, or what ``rrm view --scene`` takes)
    and blocks until its window closes.

    ``gaze``: "mouse", "udp:PORT", "smi:PORT", "hid[:PATH]", "replay:FILE[@SPEED]" (a CSV,
    EyeLink ASC or Pupil Player export),
    "synthetic[:SEED]", or, through ``rrm gaze relay`` in a child process (which `rrm view`
    starts on a free UDP port and stops with the window), "lsl:NAME[,OPTION=VALUE...]" (an LSL
    stream; its pixels are mapped with ``tracker_size``) and "pupil:[HOST[:PORT]][,...]"
    (Pupil Capture; options in `rrm.gaze_relay`).

    ``settings``: size=(w, h), group=(gw, gh), block=(bw, bh), order, fovea_deg, mode ("rrm",
    "reproject", "adaptive", "full", "degraded"), rates ("uniform", "eccentricity"),
    saccade_refresh (bool), depth, physics ("off", "exact",
    "perceptual": the scene's spheres fall onto its mesh), screen_size_m=(w, h),
    tracker_size=(w, h), viewing_distance_m, overlays=("fovea", "cursor", "age", "phase"),
    present ("vsync", "immediate"), device, frames, seconds, screenshot, stats_json,
    summary_json, lsl_markers (an LSL stream of the frames shown: `rrm.lsl`). Raises ViewError
    with the viewer's message when it fails (unknown scene, port in use, no display, ...).
    """
    with tempfile.TemporaryDirectory(prefix="rrm-view-") as tmp:
        if isinstance(scene, Scene):
            # The child process gets the scene as a file of its bytes (meshes included).
            path = Path(tmp) / "scene.rrmscene"
            path.write_bytes(scene.to_bytes())
            scene = path
        argv = [sys.executable, "-m", "rrm", "view", *args(scene, gaze, **settings)]
        p = subprocess.run(argv, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        msg = p.stderr.strip().splitlines()
        raise ViewError(
            msg[-1] if msg else f"the viewer exited with status {p.returncode}", p.returncode
        )


def _start_relay(cmd: list[str], err: IO[str]) -> subprocess.Popen[str]:
    """Starts the relay and waits for its line saying it is connected (it gives up by itself
    after its source's timeout); ViewError with its message when it exits instead."""
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=err, text=True)
    assert p.stdout is not None
    line = p.stdout.readline()
    if line.startswith("relaying"):
        return p
    p.wait()
    err.seek(0)
    msg = [m for m in err.read().splitlines() if m.startswith("rrm ")]
    raise ViewError(msg[-1] if msg else f"the gaze relay exited with status {p.returncode}")


def _stop_relay(p: subprocess.Popen[str]) -> None:
    p.terminate()
    try:
        p.wait(5)
    except subprocess.TimeoutExpired:
        p.kill()
        p.wait()


# `rrm view`'s exit statuses, as rrm-view's (crates/rrm-view/src/failure.rs): a bad
# configuration, reported before any window opens; no display or Vulkan driver, or the device
# lost; any other failure of a run.
STATUS_CONFIG, STATUS_DISPLAY, STATUS_RUN = 2, 3, 1


def _failed(e: Exception, status: int) -> int:
    print(f"rrm view: {e}", file=sys.stderr)
    return status


def run_view(argv: list[str]) -> int:
    """`rrm view ARGS`: the viewer in this process. ``--gaze lsl:...`` and ``pupil:...`` start
    ``rrm gaze relay`` in a child process on a free UDP port and give the viewer
    ``udp:PORT``; the relay stops when the viewer ends. ``--lsl-markers NAME`` publishes the
    frames shown as an LSL stream (`rrm.lsl.ViewerFrames`)."""
    from ._core import DeviceError, view_main
    from .gaze_relay import relay_view_args

    try:
        argv, relay_cmd = relay_view_args(argv)
        argv, markers = _lsl_markers(argv)
    except (ValueError, ImportError) as e:  # ImportError: the extra the markers need
        return _failed(e, STATUS_CONFIG)
    relay = None
    try:
        with tempfile.TemporaryFile("w+") as err:
            relay = _start_relay(relay_cmd, err) if relay_cmd else None
            view_main(argv)
    except (ValueError, ViewError) as e:  # the configuration, or a relay it names
        return _failed(e, STATUS_CONFIG)
    except DeviceError as e:
        return _failed(e, STATUS_DISPLAY)
    except RuntimeError as e:
        return _failed(e, STATUS_RUN)
    finally:
        if relay is not None:
            _stop_relay(relay)
        if markers is not None:
            markers.close()
    return 0


def _option(argv: list[str], flag: str) -> tuple[list[str], str | None]:
    """argv without ``flag VALUE`` (or ``flag=VALUE``), and the value (None if absent)."""
    for i, a in enumerate(argv):
        if a == flag:
            if i + 1 >= len(argv):
                raise ValueError(f"{flag} needs a value")
            return argv[:i] + argv[i + 2 :], argv[i + 1]
        if a.startswith(flag + "="):
            return argv[:i] + argv[i + 1 :], a[len(flag) + 1 :]
    return argv, None


def _lsl_markers(argv: list[str]) -> tuple[list[str], Any]:
    """``--lsl-markers NAME``: the viewer's per-frame log goes through a pipe to an LSL outlet
    (`rrm.lsl.ViewerFrames`), and on to the ``--stats-json`` file where one is asked for."""
    argv, name = _option(argv, "--lsl-markers")
    if name is None:
        return argv, None
    from .lsl import ViewerFrames

    argv, tee = _option(argv, "--stats-json")
    frames = ViewerFrames(name, tee)
    return [*argv, "--stats-json", frames.path], frames
