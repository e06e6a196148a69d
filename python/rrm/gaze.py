"""Gaze input: traces, mapping between screens, and (later in this module) live sources.

A trace is a dict of equal-length numpy arrays: ``t_us`` (int64 microseconds), ``x`` and ``y``
(float64 pixels, top-left origin, y down) and ``valid`` (bool).

    import rrm.gaze
    tr = rrm.gaze.synthetic_trace(2.0, 1000.0, width=1920, height=1080)
    rec = rrm.gaze.load_trace("../shared/gaze/freeview-1000hz-576x304.csv")
    rec = rrm.gaze.map_trace(rec, src_size_px=(576, 304), src_screen_m=(0.475, 0.2506),
                             src_distance_m=0.753, width=1920, height=1080)
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

from . import _core

# The renderer's default display: a 24-inch 16:9 screen viewed from 0.6 m (rrm.rrm.Display).
DEFAULT_SCREEN_M = (0.5313, 0.2989)
DEFAULT_DISTANCE_M = 0.6

__all__ = ["load_trace", "map_trace", "synthetic_trace"]


def _pair(what: str, v: Sequence[float]) -> tuple[float, float]:
    try:
        a, b = v
        return float(a), float(b)
    except (TypeError, ValueError):
        raise TypeError(f"{what} must be a pair of numbers, got {v!r}") from None


def synthetic_trace(
    duration_s: float,
    rate_hz: float = 1000.0,
    *,
    width: int = 1920,
    height: int = 1080,
    screen_size_m: Sequence[float] = DEFAULT_SCREEN_M,
    viewing_distance_m: float = DEFAULT_DISTANCE_M,
    seed: int = 0,
    blinks_per_min: float = 0.0,
) -> dict[str, np.ndarray]:
    """Seeded fixations and saccades in render pixels of a ``width`` x ``height`` image shown
    full screen on ``screen_size_m`` at ``viewing_distance_m``, starting at the centre.

    Fixations last 250 ms at the median (log-normal, 100-800 ms) with drift and 0.02 degree
    tracker noise; saccades of 1.5-15 degrees (median 5) follow the main sequence (duration
    2.2 ms/deg x A + 21 ms, peak velocity 2A/D). Besides the trace keys, ``saccade`` (bool)
    marks the samples inside saccades. ``blinks_per_min`` > 0 adds blinks (invalid samples).
    """
    if not isinstance(seed, int | np.integer) or isinstance(seed, bool) or not 0 <= seed < 2**64:
        raise ValueError(f"seed must be an integer in [0, 2**64), got {seed!r}")
    return _core.gaze_synthetic_trace(
        float(duration_s),
        float(rate_hz),
        _pair("(width, height)", (width, height)),
        _pair("screen_size_m", screen_size_m),
        float(viewing_distance_m),
        int(seed),
        float(blinks_per_min),
    )


def load_trace(csv_path: str | os.PathLike[str]) -> dict[str, np.ndarray]:
    """A recorded trace from CSV, in the file's own units. The header names the columns: time as
    ``t_ms``, ``t_us`` or ``t_s``, then ``x``, ``y`` and optionally ``valid``. A row with an empty
    or non-finite x or y is invalid. A malformed file raises ValueError naming the line."""
    return _core.gaze_load_trace(os.fspath(csv_path))


def map_trace(
    trace: dict[str, np.ndarray],
    *,
    src_size_px: Sequence[float],
    src_screen_m: Sequence[float],
    src_distance_m: float,
    width: int,
    height: int,
    screen_size_m: Sequence[float] = DEFAULT_SCREEN_M,
    viewing_distance_m: float = DEFAULT_DISTANCE_M,
) -> dict[str, np.ndarray]:
    """A trace recorded on one screen, moved onto a ``width`` x ``height`` render shown on another
    along the same lines of sight: each sample keeps its visual angle from the screen centre, so
    eccentricities (and saccade amplitudes) are preserved. Both screens are viewed on the
    perpendicular through their centre. Other keys are copied."""
    try:
        x = np.ascontiguousarray(trace["x"], dtype=np.float64)
        y = np.ascontiguousarray(trace["y"], dtype=np.float64)
    except KeyError as e:
        raise ValueError(f"a trace needs 'x' and 'y' arrays; missing {e}") from None
    if x.ndim != 1 or y.ndim != 1:
        raise ValueError(f"x and y must be 1-D, got shapes {x.shape} and {y.shape}")
    u, v = _core.gaze_remap(
        x,
        y,
        _pair("src_size_px", src_size_px),
        _pair("src_screen_m", src_screen_m),
        float(src_distance_m),
        _pair("(width, height)", (width, height)),
        _pair("screen_size_m", screen_size_m),
        float(viewing_distance_m),
    )
    out = {k: np.array(a, copy=True) for k, a in trace.items()}
    out["x"], out["y"] = u, v
    return out
