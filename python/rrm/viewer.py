"""The live view from Python: `rrm.view()` opens the Rust viewer (crates/rrm-view) in a child
process, because winit allows one window event loop per process; `rrm view` runs it in place."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

from . import scenes
from ._core import Scene

# Settings that are pairs on the command line (AxB).
_PAIRS = {"size", "window", "group", "block", "screen_size_m", "tracker_size"}


class ViewError(RuntimeError):
    """The viewer could not start or ended with an error; the message is the viewer's own."""


def _flag(name: str, value: object) -> list[str]:
    flag = "--" + name.replace("_", "-")
    if name in _PAIRS:
        if not (isinstance(value, (tuple, list)) and len(value) == 2):
            raise TypeError(f"{name} must be a pair (a, b), got {value!r}")
        return [flag, f"{value[0]}x{value[1]}"]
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
    "synthetic[:SEED]". ``settings``: size=(w, h), group=(gw, gh), block=(bw, bh), order,
    fovea_deg, mode ("rrm", "reproject", "adaptive", "full", "degraded"), depth, physics ("off",
    "exact", "perceptual": the scene's spheres fall onto its mesh), screen_size_m=(w, h),
    viewing_distance_m, overlays=("fovea", "cursor", "age", "phase"), present ("vsync",
    "immediate"), device, frames, screenshot, stats_json. Raises ViewError with the viewer's
    message when it fails (unknown scene, port in use, no display, ...).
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
        raise ViewError(msg[-1] if msg else f"the viewer exited with status {p.returncode}")


def run_view(argv: list[str]) -> int:
    """`rrm view ARGS`: the viewer in this process."""
    from ._core import view_main

    try:
        view_main(argv)
    except RuntimeError as e:
        print(f"rrm view: {e}", file=sys.stderr)
        return 2
    return 0
