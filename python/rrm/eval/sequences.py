"""Evaluation sequences: a scene, its motion frame by frame, and a gaze trace sampled per frame.

Frames 0 .. moving_frames - 1 move (frame i shows time i / fps); from frame moving_frames on the
scene holds one final state (the camera and objects still, the gaze still moving), so RRM must
resolve to the full render of that state N frames later, at frame moving_frames + N - 1.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import scenes
from .._core import Renderer, Scene
from .metrics import Display

FPS = 60.0
MOVING_FRAMES = 120

# The recorded trace in shared/ (see its README): 576x304 video pixels, shown 0.475 x 0.2506 m at
# 0.753 m. Read from there, never copied into the repository.
RECORDED_TRACE = scenes.shared_dir() / "gaze" / "freeview-1000hz-576x304.csv"
RECORDED_GEOMETRY = {
    "src_size_px": (576, 304),
    "src_screen_m": (0.475, 0.2506),
    "src_distance_m": 0.753,
}


@dataclass
class Sequence:
    name: str
    scene: Callable[[], Scene]
    # Sets the camera and objects of frame i (i >= moving_frames: the final, still state).
    apply: Callable[[Renderer, int], None]
    moving_frames: int = MOVING_FRAMES
    fps: float = FPS

    def state_frame(self, i: int) -> int:
        """The frame whose scene state frame i shows (every still frame shows the same state)."""
        return min(i, self.moving_frames)


def _set_view(r: Renderer, camera: dict) -> None:
    # Eye and target only: the field of view is set_camera's default, as it always was here.
    r.set_camera(eye=camera["eye"], target=camera["target"])


def _whitted_apply(r: Renderer, i: int, moving: int, start: dict) -> None:
    t = min(i, moving) / FPS  # time stops at frame `moving`
    # The camera swings +-11.5 degrees about the scene every 4 s (at most 18 degrees/s) and bobs.
    a = 0.20 * math.sin(2 * math.pi * t / 4.0)
    _set_view(r, scenes.orbit(start, a, rise=0.15 * math.sin(2 * math.pi * t / 2.0)))
    # The glass sphere circles in front of the mirror sphere, once every 3 s.
    w = 2 * math.pi * t / 3.0
    r.set_object("glass", center=(0.85 + 0.7 * math.sin(w), 0.8, 1.0 + 0.5 * math.cos(w)))


def whitted_sequence(depth: int = 3, moving_frames: int = MOVING_FRAMES) -> Sequence:
    """The Whitted scene: camera swinging and bobbing, the glass sphere circling, then still."""
    start = scenes.whitted(depth).camera
    return Sequence(
        name=f"whitted{depth}",
        scene=lambda: scenes.whitted(depth),
        apply=lambda r, i: _whitted_apply(r, i, moving_frames, start),
        moving_frames=moving_frames,
    )


def _pan_apply(r: Renderer, i: int, moving: int, start: dict) -> None:
    t = min(i, moving) / FPS
    # The camera turns on the spot, 20 degrees left to right over the moving frames (10
    # degrees/s at 2 s), looking at the scene's centre half way: every pixel moves, nothing else.
    yaw = math.radians(20.0 * (t / (moving / FPS) - 0.5))
    eye, to = start["eye"], start["target"]
    dx, dy, dz = to[0] - eye[0], to[1] - eye[1], to[2] - eye[2]  # towards the scene's own target
    c, s = math.cos(yaw), math.sin(yaw)
    target = (eye[0] + c * dx + s * dz, eye[1] + dy, eye[2] - s * dx + c * dz)
    _set_view(r, {"eye": eye, "target": target})


def pan_sequence(depth: int = 3, moving_frames: int = MOVING_FRAMES) -> Sequence:
    """The Whitted scene under a pure camera pan (a turn on the spot), then still."""
    start = scenes.whitted(depth).camera
    return Sequence(
        name=f"pan{depth}",
        scene=lambda: scenes.whitted(depth),
        apply=lambda r, i: _pan_apply(r, i, moving_frames, start),
        moving_frames=moving_frames,
    )


def has_bunny() -> bool:
    """Whether the 5k bunny model can be found (``rrm.scenes.models_dir()``)."""
    return (scenes.models_dir() / scenes.BUNNY_FILES[5000]).is_file()


def mesh_orbit_sequence(
    name: str, scene: Callable[[], Scene], moving_frames: int = MOVING_FRAMES
) -> Sequence:
    """A mesh scene (``Scene.mesh_floor``) with the camera orbiting it (a quarter turn over the
    moving frames)."""

    @functools.cache
    def start() -> dict:
        return scene().camera

    def apply(r: Renderer, i: int) -> None:
        t = min(i, moving_frames) / FPS
        a = 0.5 * math.pi * t / (moving_frames / FPS)
        _set_view(r, scenes.orbit(start(), a))  # the scene's own view, swung round

    return Sequence(name=name, scene=scene, apply=apply, moving_frames=moving_frames)


def bunny_sequence(moving_frames: int = MOVING_FRAMES) -> Sequence:
    """The bunny scene with the camera orbiting it."""
    if not has_bunny():
        raise FileNotFoundError(f"the bunny model is not in {scenes.models_dir()}; set $RRM_MODELS")
    return mesh_orbit_sequence("bunny", scenes.bunny, moving_frames)


def default_sequences(moving_frames: int = MOVING_FRAMES) -> list[Sequence]:
    """The Whitted sequence, the bunny orbit and a camera pan over the Whitted scene; without the
    bunny model (the shared data), the orbit of a procedural mesh (``rrm.scenes.lumpy``) instead,
    so the eval covers a mesh anyway."""
    mesh = (
        bunny_sequence(moving_frames)
        if has_bunny()
        else mesh_orbit_sequence("lumpy", scenes.lumpy, moving_frames)
    )
    return [whitted_sequence(3, moving_frames), mesh, pan_sequence(3, moving_frames)]


def gaze_per_frame(
    kind: str, frames: int, display: Display, fps: float = FPS, seed: int = 0
) -> np.ndarray:
    """(frames, 2) gaze in render pixels at frame i's instant i / fps: the newest valid sample of
    a 1000 Hz trace at or before it (a sample held through invalid stretches), as a renderer
    reading the newest sample would see it. `kind`: "synthetic" (rrm.gaze.synthetic_trace, seeded),
    "recorded" (the shared 1000 Hz recording mapped onto the render by visual angle), or a gaze
    file (`file_on_render`)."""
    return sample_trace(gaze_trace(kind, frames, display, fps, seed), frames, fps)


def saccade_per_frame(
    kind: str, frames: int, display: Display, fps: float = FPS, seed: int = 0
) -> np.ndarray:
    """(frames,) bool: whether frame i's newest valid sample (as `gaze_per_frame` takes it) is
    inside a saccade by I-VT on the 1000 Hz trace (`ivt`), the gaze filter's rule."""
    return saccade_marks(gaze_trace(kind, frames, display, fps, seed), display, frames, fps)


def saccade_marks(
    tr: dict[str, np.ndarray], display: Display, frames: int, fps: float = FPS
) -> np.ndarray:
    """`saccade_per_frame` of a trace already loaded (`gaze_trace`)."""
    m = ivt(tr, display).astype(np.float64)
    return sample_trace({**tr, "x": m, "y": m}, frames, fps)[:, 0] > 0


# I-VT's threshold and its velocity's span: the gaze filter's defaults (FilterConfig's
# saccade_deg_s; its velocity is low-passed at 40 Hz, about what a +-2 sample central
# difference at 1000 Hz passes).
SACCADE_DEG_S = 100.0
IVT_HALF_SPAN = 2


def ivt(tr: dict[str, np.ndarray], display: Display) -> np.ndarray:
    """Per sample: whether the eye moves faster than SACCADE_DEG_S (degrees at the screen
    centre's scale), from a central difference over IVT_HALF_SPAN samples each side; invalid
    samples and differences across them are never saccades."""
    t = np.asarray(tr["t_us"], dtype=np.float64) / 1e6
    x, y = np.asarray(tr["x"], np.float64), np.asarray(tr["y"], np.float64)
    valid = np.asarray(tr.get("valid", np.ones(len(t), bool)), bool) & np.isfinite(x + y)
    k = IVT_HALF_SPAN
    out = np.zeros(len(t), bool)
    if len(t) <= 2 * k:
        return out
    dx, dy = x[2 * k :] - x[: -2 * k], y[2 * k :] - y[: -2 * k]
    dt = np.maximum(t[2 * k :] - t[: -2 * k], 1e-6)
    v = np.hypot(dx, dy) / display.pixels_per_degree / dt
    ok = valid[2 * k :] & valid[: -2 * k]
    with np.errstate(invalid="ignore"):
        out[k:-k] = ok & (v > SACCADE_DEG_S)
    return out


def gaze_trace(
    kind: str, frames: int, display: Display, fps: float = FPS, seed: int = 0
) -> dict[str, np.ndarray]:
    """The 1000 Hz trace `gaze_per_frame` samples, in render pixels."""
    from .. import gaze

    geom = {
        "width": display.width_px,
        "height": display.height_px,
        "screen_size_m": display.screen_size_m,
        "viewing_distance_m": display.viewing_distance_m,
    }
    duration = frames / fps + 0.01
    if kind == "synthetic":
        tr = gaze.synthetic_trace(duration, 1000.0, seed=seed, **geom)
    elif kind == "recorded":
        if not RECORDED_TRACE.exists():
            raise ValueError(f"the recorded gaze trace is not at {RECORDED_TRACE}")
        tr = gaze.map_trace(gaze.load_trace(RECORDED_TRACE), **RECORDED_GEOMETRY, **geom)
    else:
        tr = file_on_render(kind, display)
    t_end = (tr["t_us"][-1] - tr["t_us"][0]) / 1e6
    if t_end < frames / fps:
        raise ValueError(f"the gaze trace lasts {t_end:.1f} s, {frames} frames need more")
    return tr


def file_on_render(path: str, display: Display) -> dict[str, np.ndarray]:
    """A recorded gaze file (any format rrm.gaze.load_trace reads, detected) on the render:
    normalised positions (Pupil's) as fractions of it; pixels scaled from the file's screen
    (an EyeLink ASC's DISPLAY_COORDS) to the render, or, where the file names none (rrm's CSV),
    taken as render pixels. The recording is assumed shown full screen on the eval's display."""
    from .. import gaze

    p = Path(path)
    if not p.is_file():
        raise ValueError(
            f"gaze must be 'synthetic', 'recorded' or a gaze file; there is no file {path!r}"
        )
    tr, info = gaze.load_recording(p)
    size = np.array([display.width_px, display.height_px], float)
    scale = size if info["normalised"] else size / (info["screen_px"] or size)
    tr["x"], tr["y"] = tr["x"] * scale[0], tr["y"] * scale[1]
    return tr


def sample_trace(tr: dict[str, np.ndarray], frames: int, fps: float = FPS) -> np.ndarray:
    t = np.asarray(tr["t_us"], dtype=np.int64)
    t = t - t[0]
    valid = np.asarray(tr.get("valid", np.ones(len(t), bool)), dtype=bool)
    valid &= np.isfinite(tr["x"]) & np.isfinite(tr["y"])
    if not valid.any():
        raise ValueError("the gaze trace has no valid sample")
    tv, xv, yv = t[valid], np.asarray(tr["x"])[valid], np.asarray(tr["y"])[valid]
    at = np.round(np.arange(frames) * 1e6 / fps).astype(np.int64)
    idx = np.clip(np.searchsorted(tv, at, side="right") - 1, 0, len(tv) - 1)
    return np.stack([xv[idx], yv[idx]], axis=1)
