"""Lab Streaming Layer: gaze from an LSL stream (read here, pushed by `rrm.gaze.LslSource` and
sent on by `rrm gaze relay`), and the renderer's timeline as an LSL stream of its own.

pylsl is optional (``pip install 'rrm[lsl]'``); it is imported when one of these is made.

    import rrm, rrm.lsl
    r = rrm.Renderer(rrm.scenes.whitted(3), 960, 540)
    pub = rrm.lsl.publish(r, "rrm-frames")   # an outlet; LabRecorder records it beside the EEG
    for _ in range(100):
        pub.step()                            # renderer.step(), then one sample per frame

The frame stream (type ``RRMFrames``, irregular rate, float64) has one sample per frame,
stamped on the LSL clock, with the channels of `FRAME_CHANNELS`: the frame index, the gaze the
frame was scheduled with (image pixels, origin top-left, y down), the traced foveal rectangle
``[x0, x1) x [y0, y1)`` (NaN when the fovea is empty or off screen), N (blocks per cycle group:
a pixel is refreshed at least every N frames; 1 for full refresh) and the mode as a code, an
index into `MODES` (the core's presets: 0 rrm, 1 reproject, 2 adaptive, 3 full, 4 degraded).
Both lists are written into the stream's description (``desc/channels/channel/label``,
``desc/modes/mode/{code,label}``), so a recording says what its numbers mean.
"""

from __future__ import annotations

import json
import math
import os
import threading
from collections.abc import Sequence
from typing import Any

from ._core import GAZE_MIN_CONFIDENCE, PRESETS
from ._extras import require
from ._reader import Reader, clock_offset_us

__all__ = [
    "FRAME_CHANNELS",
    "FRAME_STREAM_TYPE",
    "MODES",
    "FrameOutlet",
    "LslReader",
    "Published",
    "ViewerFrames",
    "local_clock",
    "local_only_config",
    "mode_of",
    "publish",
]

FRAME_STREAM_TYPE = "RRMFrames"
# (label, unit) of each channel of the frame stream, in order.
FRAME_CHANNELS: tuple[tuple[str, str], ...] = (
    ("frame", "index"),
    ("gaze_x", "pixels"),
    ("gaze_y", "pixels"),
    ("fovea_x0", "pixels"),
    ("fovea_y0", "pixels"),
    ("fovea_x1", "pixels"),
    ("fovea_y1", "pixels"),
    ("n", "frames"),
    ("mode", "code"),
)
# The mode code is the index in this tuple: the core's presets (schedule::Preset::ALL).
MODES: tuple[str, ...] = tuple(PRESETS)


def _pylsl(purpose: str) -> Any:
    return require("pylsl", purpose)


# liblsl's configuration for streams on this machine only: resolved over the loopback, served
# on 127.0.0.1 (the relay bench uses it; the tests have their own copy, tests/lsl_api.cfg).
LOCAL_ONLY_CONFIG = """[ports]
IPv6 = disable

[multicast]
ResolveScope = machine
ListenAddress = 127.0.0.1
"""


def local_only_config() -> str:
    """A file of `LOCAL_ONLY_CONFIG` (in the temporary folder), for ``LSLAPICFG``: liblsl reads
    it when it first starts in a process, so set the variable before any stream is made."""
    import tempfile
    from pathlib import Path

    path = Path(tempfile.gettempdir()) / "rrm-lsl-local-only.cfg"
    if not path.is_file() or path.read_text() != LOCAL_ONLY_CONFIG:
        path.write_text(LOCAL_ONLY_CONFIG)
    return str(path)


def local_clock() -> float:
    """The LSL clock, seconds (liblsl's steady clock: CLOCK_MONOTONIC on Linux)."""
    return float(_pylsl("the LSL clock").local_clock())


def mode_of(config: dict[str, Any], kind: str = "rrm") -> str:
    """The preset a renderer's configuration is in (the inverse of ``configure(preset=...)``,
    as the core's ``Preset::of``); a frame of ``render_full()`` (stats' kind "full") is
    "full"."""
    if kind == "full":
        return "full"
    if config.get("mode") == "degraded":
        return "degraded"
    if config.get("reproject"):
        return "adaptive" if config.get("adaptive") else "reproject"
    if tuple(config.get("group", ())) == (1, 1) and config.get("fovea_deg") == 0:
        return "full"
    return "rrm"


def _mode_code(mode: int | str) -> int:
    if isinstance(mode, str):
        try:
            return MODES.index(mode)
        except ValueError:
            raise ValueError(f"unknown mode '{mode}'; use one of {', '.join(MODES)}") from None
    code = int(mode)
    if not 0 <= code < len(MODES):
        raise ValueError(f"mode code must be in 0..{len(MODES) - 1}, got {mode}")
    return code


class FrameOutlet:
    """An LSL outlet carrying the renderer's timeline: one sample per frame (see the module's
    docstring for the channels). ``push(renderer)`` after each ``step()``, or, from code that
    has the numbers, ``push_frame(index, t_s, gx, gy, x0, y0, x1, y1, n, mode)``.

    ``source_id`` defaults to ``rrm-frames:NAME``, so a recorder that lost the stream (the
    renderer restarted) picks it up again."""

    def __init__(self, name: str = "rrm-frames", *, source_id: str | None = None) -> None:
        pylsl = _pylsl("the LSL frame stream")
        if not isinstance(name, str) or not name:
            raise ValueError(f"the stream needs a name, got {name!r}")
        self._pylsl = pylsl
        info = pylsl.StreamInfo(
            name,
            FRAME_STREAM_TYPE,
            len(FRAME_CHANNELS),
            pylsl.IRREGULAR_RATE,
            pylsl.cf_double64,
            source_id or f"rrm-frames:{name}",
        )
        desc = info.desc()
        desc.append_child_value("manufacturer", "rrm")
        desc.append_child_value(
            "coordinates",
            "image pixels, origin top-left, y down; fovea [x0, x1) x [y0, y1), NaN when empty",
        )
        chans = desc.append_child("channels")
        for label, unit in FRAME_CHANNELS:
            ch = chans.append_child("channel")
            ch.append_child_value("label", label)
            ch.append_child_value("unit", unit)
            ch.append_child_value("type", "RRM")
        modes = desc.append_child("modes")
        for code, label in enumerate(MODES):
            m = modes.append_child("mode")
            m.append_child_value("code", str(code))
            m.append_child_value("label", label)
        self.name = name
        self.source_id = info.source_id()
        self._outlet: Any = pylsl.StreamOutlet(info)
        self.pushed = 0

    def push_frame(
        self,
        index: int,
        t_s: float | None,
        gx: float,
        gy: float,
        x0: float,
        y0: float,
        x1: float,
        y1: float,
        n: int,
        mode: int | str,
    ) -> None:
        """One frame: its index, its time in seconds on the LSL clock (`local_clock()`; None
        stamps it now), the gaze it used, its foveal rectangle (NaN for none), N and the mode
        (a code, or a name of `MODES`)."""
        if self._outlet is None:
            raise RuntimeError(f"the frame outlet '{self.name}' is closed")
        t = self._pylsl.local_clock() if t_s is None else float(t_s)
        sample = [float(index), gx, gy, x0, y0, x1, y1, float(n), float(_mode_code(mode))]
        self._outlet.push_sample([float(v) for v in sample], t)
        self.pushed += 1

    def push(self, renderer: Any, t_s: float | None = None) -> None:
        """The last frame of ``renderer`` (after ``step()`` or ``render_full()``), read from its
        ``stats()`` and ``config``; stamped now unless ``t_s`` is given."""
        st = renderer.stats()
        cfg = renderer.config
        kind = st.get("kind", "rrm")
        fov = st.get("fovea")
        x0, y0, x1, y1 = (float(v) for v in fov) if fov is not None else (math.nan,) * 4
        gx, gy = st["gaze"]
        n = 1 if kind == "full" else int(cfg["n"])
        self.push_frame(st["frame"], t_s, gx, gy, x0, y0, x1, y1, n, mode_of(cfg, kind))

    def have_consumers(self) -> bool:
        """Whether an inlet (a recorder) is connected."""
        return self._outlet is not None and bool(self._outlet.have_consumers())

    def close(self) -> None:
        """Withdraws the stream (inlets see it lost)."""
        self._outlet = None

    def __enter__(self) -> FrameOutlet:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class ViewerFrames:
    """``rrm view --lsl-markers NAME``: the viewer's per-frame log (the ``--stats-json`` lines),
    read from a pipe on a thread, becomes a `FrameOutlet`'s samples, each stamped with the
    frame's present time (the log's ``present_clock_us``: CLOCK_MONOTONIC, LSL's clock on
    Linux; elsewhere stamped as it arrives). ``path`` is what the viewer writes to; the lines go
    on to ``tee`` where the user asked for a log file too. ``close()`` after the viewer ends."""

    def __init__(self, name: str, tee: str | None = None) -> None:
        self.outlet = FrameOutlet(name)
        r, self._w = os.pipe()
        self.path = f"/dev/fd/{self._w}"
        self._lines = os.fdopen(r, "r")
        self._tee = open(tee, "w") if tee else None  # noqa: SIM115 - closed in close()
        self.bad_lines = 0
        self._thread = threading.Thread(target=self._run, name="rrm-lsl-frames", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        for line in self._lines:
            if self._tee is not None:
                self._tee.write(line)
                self._tee.flush()
            try:
                rec = json.loads(line)
                x0, y0, x1, y1 = rec["fovea"] or (math.nan,) * 4
                t_us = rec.get("present_clock_us")
                gx, gy = rec["gaze"]
                t_s = None if t_us is None else t_us / 1e6
                self.outlet.push_frame(
                    rec["frame"], t_s, gx, gy, x0, y0, x1, y1, rec["n"], rec["mode"]
                )
            except (ValueError, KeyError, TypeError):
                self.bad_lines += 1  # a viewer of another version: counted, not fatal

    def close(self) -> None:
        # The viewer has closed its end; closing ours ends the reader at the pipe's end.
        os.close(self._w)
        self._thread.join()
        self._lines.close()
        if self._tee is not None:
            self._tee.close()
        self.outlet.close()


class Published:
    """A renderer whose frames go to a `FrameOutlet`: ``step()`` is ``renderer.step()``
    followed by ``outlet.push(renderer)``."""

    def __init__(self, renderer: Any, outlet: FrameOutlet) -> None:
        self.renderer = renderer
        self.outlet = outlet

    def step(self, *args: Any, **kwargs: Any) -> Any:
        out = self.renderer.step(*args, **kwargs)
        self.outlet.push(self.renderer)
        return out

    def render_full(self) -> Any:
        out = self.renderer.render_full()
        self.outlet.push(self.renderer)
        return out

    def close(self) -> None:
        self.outlet.close()

    def __enter__(self) -> Published:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def publish(renderer: Any, name: str = "rrm-frames", **outlet_args: Any) -> Published:
    """``renderer`` with its timeline on an LSL stream named ``name``: call the returned
    object's ``step()`` in place of ``renderer.step()``."""
    return Published(renderer, FrameOutlet(name, **outlet_args))


# ---- gaze from an LSL stream --------------------------------------------------------------


def _labels(info: Any) -> list[str]:
    """Channel labels from a full stream info's ``desc/channels/channel/label`` ('' if none)."""
    out = []
    ch = info.desc().child("channels").child("channel")
    while not ch.empty():
        out.append(ch.child_value("label"))
        ch = ch.next_sibling("channel")
    return out


def _channel(c: int | str, labels: Sequence[str], count: int, what: str) -> int:
    if isinstance(c, str):
        if c not in labels:
            raise ValueError(
                f"the stream has no channel labelled '{c}' for {what}; its labels: "
                f"{', '.join(label for label in labels if label) or 'none'}"
            )
        return labels.index(c)
    if isinstance(c, bool) or not isinstance(c, int) or not 0 <= c < count:
        raise ValueError(f"{what} must be a channel index in 0..{count - 1}, got {c!r}")
    return c


class LslReader(Reader):
    """Gaze samples from an LSL stream, found by ``name`` (or, without one, by ``type``).

    ``channels``: the x and y channels (indices or labels); ``coords``: "pixels" (tracker
    pixels) or "normalised" (fractions of the tracker screen), origin top-left unless ``y_up``
    (origin bottom-left, y up, as Pupil's LSL relay sends: only with "normalised"). A sample is
    invalid (a blink) when x or y is NaN, or when ``confidence_channel`` is given and its value
    is NaN or below ``min_confidence`` (a 0/1 validity flag works with the default 0.5).

    Times: each sample's LSL timestamp plus the inlet's ``time_correction()`` (the remote
    clock's offset, refreshed every second) is on this machine's LSL clock; the offset of that
    clock from the consumer's is measured at start (bracketed reads, error in
    ``stats()['clock_error_us']``). A stream with a ``source_id`` that goes away and comes back
    is picked up again by liblsl (``recover=True``); one without a source_id cannot be
    recovered: its loss is counted (``lsl_lost``) and the stream is resolved again by name or
    type (``lsl_reconnects``)."""

    thread_name = "rrm-gaze-lsl"

    def __init__(
        self,
        name: str | None = None,
        *,
        type: str = "Gaze",
        channels: Sequence[int | str] = (0, 1),
        coords: str = "pixels",
        y_up: bool = False,
        confidence_channel: int | str | None = None,
        min_confidence: float = GAZE_MIN_CONFIDENCE,
        timeout: float = 5.0,
    ) -> None:
        super().__init__()
        pylsl = _pylsl("LSL gaze streams")
        self._pylsl = pylsl
        self._lost_error = pylsl.util.LostError
        if coords not in ("pixels", "normalised"):
            raise ValueError(f"coords must be 'pixels' or 'normalised', got '{coords}'")
        if y_up and coords != "normalised":
            raise ValueError("y_up needs coords='normalised' (a flip needs the screen's height)")
        try:
            cx, cy = channels
        except (TypeError, ValueError):
            raise ValueError(f"channels must be a pair (x, y), got {channels!r}") from None
        if not (isinstance(timeout, int | float) and timeout > 0):
            raise ValueError(f"timeout must be a positive number of seconds, got {timeout!r}")
        self.normalised = coords == "normalised"
        self.y_up = bool(y_up)
        self.min_confidence = float(min_confidence)
        self.timeout = float(timeout)
        self._prop = ("name", name) if name is not None else ("type", type)
        info = self._resolve(self.timeout)
        if info is None:
            raise TimeoutError(
                f"no LSL stream with {self._prop[0]} '{self._prop[1]}' found within "
                f"{self.timeout:g} s"
            )
        if info.channel_format() in (pylsl.cf_string, pylsl.cf_undefined):
            raise ValueError(
                f"the LSL stream '{info.name()}' carries strings; gaze needs numeric channels"
            )
        self.counters.update(lsl_lost=0, lsl_reconnects=0)
        self._inlet: Any = None
        try:
            self._open(info)
        except pylsl.util.TimeoutError:
            raise TimeoutError(
                f"the LSL stream '{info.name()}' did not open within {self.timeout:g} s"
            ) from None
        full = self._inlet.info(self.timeout)
        labels, count = _labels(full), full.channel_count()
        self._cx = _channel(cx, labels, count, "the x channel")
        self._cy = _channel(cy, labels, count, "the y channel")
        self._cc = (
            None
            if confidence_channel is None
            else _channel(confidence_channel, labels, count, "the confidence channel")
        )
        self.stream = {
            "name": full.name(),
            "type": full.type(),
            "source_id": full.source_id(),
            "hostname": full.hostname(),
            "channel_count": count,
            "nominal_srate": full.nominal_srate(),
        }
        self._offset_us = 0.0
        self.clock_error_us = 0.0

    def _resolve(self, timeout: float) -> Any:
        found = self._pylsl.resolve_byprop(self._prop[0], self._prop[1], 1, timeout)
        return found[0] if found else None

    def _open(self, info: Any) -> None:
        inlet = self._pylsl.StreamInlet(info, max_buflen=10, recover=True)
        inlet.open_stream(self.timeout)
        # The first estimate takes liblsl about half a second (a few probes of the outlet).
        self._tc = float(inlet.time_correction(self.timeout))
        self._inlet = inlet

    def _prepare(self) -> None:
        pylsl = self._pylsl
        self._offset_us, self.clock_error_us = clock_offset_us(
            lambda: pylsl.local_clock() * 1e6, self._clock_us
        )

    def _reconnect(self) -> bool:
        """After a loss that liblsl could not recover: resolve and open the stream again."""
        self._inlet = None
        while not self._stop.is_set():
            try:
                info = self._resolve(0.2)  # short: close() must not wait long
                if info is not None:
                    self._open(info)
                    self.counters["lsl_reconnects"] += 1
                    return True
            except Exception as e:  # the stream vanished again while opening: try again
                self._error("reconnecting", e)
                self._stop.wait(0.05)
        return False

    def _loop(self) -> None:
        next_tc = 0.0
        while not self._stop.is_set():
            inlet = self._inlet
            try:
                # pull_sample returns at the first sample; pull_chunk(0.0) takes what else is
                # there (pull_chunk with a timeout would wait for a full chunk).
                first, ts = inlet.pull_sample(timeout=0.05)
                if first is None:
                    continue
                rest, rest_ts = inlet.pull_chunk(timeout=0.0)
                now = self._pylsl.local_clock()
                if now >= next_tc:  # liblsl keeps the estimate fresh; read it once a second
                    next_tc = now + 1.0
                    try:
                        self._tc = float(inlet.time_correction(0.1))
                    except self._pylsl.util.TimeoutError:
                        pass
            except self._lost_error:
                self.counters["lsl_lost"] += 1
                if not self._reconnect():
                    return
                continue
            except Exception as e:
                self._error("reading the LSL stream", e)
                self._stop.wait(0.01)
                continue
            self._samples([first, *rest], [ts, *rest_ts])

    def _samples(self, samples: list[list[float]], stamps: list[float]) -> None:
        tc, off = self._tc, self._offset_us
        for s, ts in zip(samples, stamps, strict=True):
            x, y = float(s[self._cx]), float(s[self._cy])
            valid = math.isfinite(x) and math.isfinite(y)
            if self._cc is not None:
                c = float(s[self._cc])
                valid = valid and math.isfinite(c) and c >= self.min_confidence
            if not valid:
                x = y = 0.0
            elif self.y_up:
                y = 1.0 - y
            self._emit_sample(x, y, (ts + tc) * 1e6 - off, valid, self.normalised)

    def _close(self) -> None:
        if self._inlet is not None:
            try:
                self._inlet.close_stream()
            except Exception:  # already gone
                pass
            self._inlet = None

    def stats(self) -> dict[str, Any]:
        s = super().stats()
        s["time_correction_s"] = self._tc
        s["clock_error_us"] = self.clock_error_us
        return s
