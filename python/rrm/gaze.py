"""Gaze input: live sources (UDP, HID, LSL, Pupil Capture, replay), the filter stage, mapping,
and traces.

Sources run a receiver on a background thread; ``src.latest()`` returns the newest filtered
sample (render pixels) without blocking, ``src.stats()`` counts what arrived and what was dropped
and why. ``Renderer.attach_gaze(src)`` makes every ``step()`` follow it.

    import rrm, rrm.gaze
    m = rrm.gaze.Mapping(tracker_size=(1920, 1080), render_size=(960, 540))
    src = rrm.gaze.UdpSource(port=0, format="native", mapping=m)
    r = rrm.Renderer(rrm.scenes.whitted(3), 960, 540)
    r.attach_gaze(src)        # then: rrm gaze send --port <src.port> --synthetic
    r.step()

An LSL stream or Pupil Capture in the same way (``pip install 'rrm[lsl]'`` / ``'rrm[pupil]'``):

    src = rrm.gaze.LslSource("Tobii", coords="normalised")        # resolves by name
    src = rrm.gaze.PupilSource("127.0.0.1", 50020, topic="surfaces.Screen")

The native datagram is 32 bytes, little-endian:

    offset size field
         0    4 magic b"RRMG"
         4    2 version u16 = 1
         6    2 flags u16: bit 0 valid, bit 1 coordinates normalised to [0, 1]; others zero
         8    4 sequence u32, +1 per datagram (wraps; older or equal ones are dropped)
        12    4 reserved u32 (send 0)
        16    8 timestamp u64, microseconds on the tracker's clock
        24    4 x f32, tracker pixels (or a fraction of the screen width if normalised)
        28    4 y f32, likewise; top-left origin, y down

i.e. ``struct.pack("<4sHHIIQff", b"RRMG", 1, flags, seq, 0, t_us, x, y)``.

A trace is a dict of equal-length numpy arrays: ``t_us`` (int64 microseconds), ``x`` and ``y``
(float64 pixels, top-left origin, y down) and ``valid`` (bool).

    tr = rrm.gaze.synthetic_trace(2.0, 1000.0, width=1920, height=1080)
    rec = rrm.gaze.load_trace("../shared/gaze/freeview-1000hz-576x304.csv")
    rec = rrm.gaze.map_trace(rec, src_size_px=(576, 304), src_screen_m=(0.475, 0.2506),
                             src_distance_m=0.753, width=1920, height=1080)
"""

from __future__ import annotations

import operator
import os
import threading
import weakref
from collections.abc import Sequence
from typing import Any

import numpy as np

from . import _core
from ._core import (
    FilterConfig,
    Mapping,
    OneEuroFilter,
    PushSource,
    ReplaySource,
    Sample,
    Source,
    UdpSource,
)
from ._extras import require

# The renderer's default display, defined once in Rust (schedule::Display::DEFAULT): a 24-inch
# 16:9 screen viewed from 0.6 m.
DEFAULT_SCREEN_M: tuple[float, float] = _core.DEFAULT_SCREEN_SIZE_M
DEFAULT_DISTANCE_M: float = _core.DEFAULT_VIEWING_DISTANCE_M

# HID usage page "Eye and Head Trackers" (HUTRR74) and its Eye Tracker usage, as the core's
# report parser knows them (rrm_core::gaze::hid).
HID_USAGE_PAGE: int = _core.HID_USAGE_PAGE
HID_USAGE_EYE_TRACKER: int = _core.HID_USAGE_EYE_TRACKER

__all__ = [
    "FilterConfig",
    "HidSource",
    "LslSource",
    "MIN_CONFIDENCE",
    "Mapping",
    "OneEuroFilter",
    "PupilSource",
    "PushSource",
    "ReplaySource",
    "Sample",
    "Source",
    "TRACE_FORMATS",
    "UdpSource",
    "clock_ns",
    "hid_devices",
    "load_recording",
    "load_trace",
    "map_trace",
    "native_datagram",
    "parse_hid_report",
    "synthetic_trace",
]

clock_ns = _core.gaze_clock_ns
native_datagram = _core.gaze_native_datagram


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


# Recorded gaze files ReplaySource and load_trace read (rrm_core::gaze::recorded).
TRACE_FORMATS: tuple[str, ...] = tuple(_core.GAZE_TRACE_FORMATS)
# Pupil's samples below this confidence are invalid (Pupil's own default for its views).
MIN_CONFIDENCE: float = _core.GAZE_MIN_CONFIDENCE


def load_recording(
    path: str | os.PathLike[str],
    *,
    format: str | None = None,
    min_confidence: float = MIN_CONFIDENCE,
    block: int | None = None,
) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """A recorded gaze file: its trace in the file's own units, and what the file says about
    them. ``format`` (None: detected from the file):

    - ``"csv"``: rrm's trace, a header naming time as ``t_ms``, ``t_us`` or ``t_s``, then ``x``,
      ``y`` and optionally ``valid``; a row with an empty or non-finite x or y is invalid;
    - ``"eyelink"``: an EyeLink ASC file as edf2asc writes it: the samples of its recording
      blocks (``START`` ... ``END``) in screen pixels (two eyes averaged), lost samples and those
      inside a blink invalid, the screen from ``GAZE_COORDS`` or ``DISPLAY_COORDS``. ``block``
      (from 0) reads one block; by default all are read, with one invalid sample at each
      block's ``END`` marking the gap to the next. ``SAMPLES HREF`` or ``PUPIL`` data (not
      screen pixels) is refused;
    - ``"pupil"`` / ``"pupil-surface"``: Pupil Player's ``gaze_positions.csv`` or
      ``gaze_positions_on_surface_NAME.csv``: normalised positions turned to y down, samples
      below ``min_confidence`` (or off the surface) invalid, rows sorted by time;
    - ``"tobii"``: Tobii Pro Lab's tab-separated data export: ``Recording timestamp``,
      ``Gaze point X``/``Y`` (display pixels), a sample valid when one eye's ``Validity`` is
      ``Valid``, the screen from ``Recording resolution width``/``height``.

    Returns the trace (``t_us``, ``x``, ``y``, ``valid``) and an info dict:

    - ``"format"``; ``"normalised"`` (x and y are fractions of the screen); ``"screen_px"``
      (the file's screen in pixels, or None);
    - ``"events"``: the tracker's own events, sorted by start, where the file has them (an
      ASC file's ``EFIX``, ``ESACC`` and ``EBLINK``; Pupil Player's ``fixations.csv`` and
      ``blinks.csv`` beside its gaze export, whose blinks make samples invalid too), else None:
      a dict of equal-length arrays ``kind`` (``"fixation"``, ``"saccade"`` or ``"blink"``),
      ``eye`` (``"left"``, ``"right"``, or ``"both"`` for Pupil's, of the binocular gaze),
      ``start_us`` and ``end_us`` (int64, the first and last sample's time on the trace's
      clock) and ``block`` (the recording block, from 0);
    - ``"blocks"``: how many recording blocks the file has (1 outside ASC files);
    - ``"skipped"``: ``{"count", "first_lines"}``, the lines read as none of the file's samples
      (an ASC line the reader does not know, a sample line outside a block; Tobii rows of
      another sensor or of events only) and the first few of their line numbers.

    A malformed file raises ValueError naming the line."""
    blk = None if block is None else operator.index(block)
    if blk is not None and blk < 0:
        raise ValueError(f"block must be a recording block's index from 0, got {blk}")
    d = _core.gaze_load_trace(os.fspath(path), format, float(min_confidence), blk)
    info = {k: d.pop(k) for k in ("format", "normalised", "screen_px", "blocks", "skipped")}
    ev = d.pop("events")
    if ev is not None:
        ev["kind"] = np.asarray(ev["kind"], dtype=str)
        ev["eye"] = np.asarray(ev["eye"], dtype=str)
    info["events"] = ev
    return d, info


def load_trace(
    path: str | os.PathLike[str],
    *,
    format: str | None = None,
    min_confidence: float = MIN_CONFIDENCE,
    block: int | None = None,
) -> dict[str, np.ndarray]:
    """The trace of a recorded gaze file (``load_recording`` without what describes it): rrm's
    CSV, an EyeLink ASC, a Pupil Player export, whose positions are fractions of the screen, or
    a Tobii Pro Lab export."""
    return load_recording(path, format=format, min_confidence=min_confidence, block=block)[0]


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


def parse_hid_report(descriptor: bytes, report: bytes) -> dict[str, Any]:
    """Parses a HID Tracking Data input report by the device's report descriptor (usage page
    0x12). Returns ``timestamp_us``, ``gaze_x``, ``gaze_y`` (device units: micrometres from the
    screen's top-left), ``timestamp`` (raw), ``report_id`` and ``valid`` (values within their
    logical range). Raises ValueError for a descriptor without such a report, another report id,
    or a short report."""
    return _core.gaze_parse_hid_report(bytes(descriptor), bytes(report))


def _hidapi() -> Any:
    """The hidapi module, hidraw backend first (it sees every hidraw node, virtual ones too)."""
    try:
        import hidraw as hid  # type: ignore[import-not-found]
    except ImportError:
        hid = require("hid", "HID eye trackers")
    return hid


def hid_devices() -> list[dict[str, Any]]:
    """HID devices on usage page 0x12 (Eye and Head Trackers), as hidapi describes them
    (``path``, ``vendor_id``, ``product_id``, ``product_string``, ``usage_page``, ``usage``...)."""
    hid = _hidapi()
    return [d for d in hid.enumerate() if d.get("usage_page") == HID_USAGE_PAGE]


class HidSource(PushSource):
    """A HID eye tracker read with hidapi on a background thread. Reports are parsed in Rust by
    the device's report descriptor (read from the device unless ``descriptor`` is given) and go
    through the same checks and filter as every source: it is a :class:`PushSource` that its
    reader thread pushes reports into. Gaze is in micrometres on the tracker's screen, so the
    default mapping takes ``screen_size_m`` as the tracker screen and renders it at
    ``render_size`` pixels."""

    def __new__(
        cls,
        path: bytes | str,
        *,
        descriptor: bytes | None = None,
        mapping: Mapping | None = None,
        render_size: Sequence[int] = (1920, 1080),
        filter: FilterConfig | None = None,
        stale_ms: float = 100.0,
        screen_size_m: Sequence[float] = DEFAULT_SCREEN_M,
        viewing_distance_m: float = DEFAULT_DISTANCE_M,
    ) -> HidSource:
        hid = _hidapi()
        dev_path = path.encode() if isinstance(path, str) else bytes(path)
        dev = hid.device()
        try:
            dev.open_path(dev_path)
        except OSError as e:
            raise ValueError(f"cannot open HID device {dev_path!r}: {e}") from None
        try:
            if descriptor is None:
                descriptor = bytes(dev.get_report_descriptor())
            sw, sh = _pair("screen_size_m", screen_size_m)
            if mapping is None:
                mapping = Mapping(tracker_size=(sw * 1e6, sh * 1e6), render_size=tuple(render_size))
            self = super().__new__(
                cls,
                descriptor=bytes(descriptor),
                mapping=mapping,
                filter=filter,
                stale_ms=stale_ms,
                screen_size_m=(sw, sh),
                viewing_distance_m=viewing_distance_m,
            )
        except BaseException:
            dev.close()
            raise
        self.path = dev_path
        self._dev = dev
        self._stop = threading.Event()
        self.read_errors = 0
        self._thread = threading.Thread(target=self._run, name="rrm-gaze-hid", daemon=True)
        self._thread.start()
        return self

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                data = self._dev.read(4096, 50)  # 50 ms timeout: close() is noticed promptly
            except (OSError, ValueError):
                self.read_errors += 1
                if self._stop.wait(0.01):  # back off; a device that went away keeps failing
                    return
                continue
            if data:
                self.push_report(bytes(data))

    def stats(self) -> dict[str, Any]:
        s = super().stats()
        s["read_errors"] = self.read_errors
        return s

    @property
    def running(self) -> bool:
        return super().running and self._thread.is_alive()

    def close(self) -> None:
        if not self._stop.is_set():
            self._stop.set()
            self._thread.join()
            self._dev.close()
        super().close()

    def __del__(self) -> None:
        if getattr(self, "_stop", None) is not None:
            self.close()


def _source_clock_us() -> int:
    """The clock samples are checked and stamped on (`clock_ns`: Rust's Instant, i.e.
    CLOCK_MONOTONIC on Linux, counted from its first use in this process), microseconds."""
    return _core.gaze_clock_ns() // 1000


class _ReaderSource(PushSource):
    """A PushSource fed by a reader thread of `rrm._reader` (the LSL and Pupil sources): the
    reader's samples go through the core's checks and filter, its counters join `stats()`."""

    _reader: Any = None

    def _start(self, reader: Any) -> None:
        self._reader = reader
        # The thread holds the source weakly: a source nobody holds is closed by __del__.
        ref = weakref.ref(self)

        def emit(x: float, y: float, t_us: int, valid: bool, normalised: bool) -> None:
            src = ref()
            if src is not None:
                src.push(x, y, t_us, valid, normalised=normalised)

        reader.start(emit, _source_clock_us)

    def stats(self) -> dict[str, Any]:
        s = super().stats()
        if self._reader is not None:
            s.update(self._reader.stats())
        return s

    @property
    def running(self) -> bool:
        return super().running and self._reader is not None and self._reader.running

    def close(self) -> None:
        if self._reader is not None:
            self._reader.close()
        super().close()

    def __del__(self) -> None:
        if getattr(self, "_reader", None) is not None:
            self.close()


def _make(
    cls: type,
    reader: Any,
    mapping: Mapping | None,
    tracker_size: Sequence[float],
    render_size: Sequence[float] | None,
    **kw: Any,
) -> Any:
    try:
        if mapping is None:
            t = _pair("tracker_size", tracker_size)
            rs = t if render_size is None else _pair("render_size", render_size)
            mapping = Mapping(tracker_size=t, render_size=rs)
        self = PushSource.__new__(cls, mapping=mapping, **kw)
        self._start(reader)
    except BaseException:
        reader.close()
        raise
    return self


class LslSource(_ReaderSource):
    """Gaze from a Lab Streaming Layer stream, found by ``name`` (or, without one, by its
    ``type``) within ``timeout`` seconds (TimeoutError if none). ``channels`` are the x and y
    channels (indices or labels of the stream's ``desc/channels``); ``coords`` "pixels"
    (tracker pixels on a ``tracker_size`` screen) or "normalised" (fractions of it), origin
    top-left, or bottom-left with ``y_up=True`` (Pupil's LSL relay). NaN in x or y, or
    ``confidence_channel`` NaN or below ``min_confidence``, makes a sample invalid (a blink).

    Timestamps are the stream's own, moved onto this machine's LSL clock with the inlet's
    ``time_correction()`` and then onto the source's clock (`clock_ns`); a stream that goes
    away and comes back is picked up again. ``stats()`` adds ``lsl_lost``, ``lsl_reconnects``,
    ``read_errors``, ``unmappable`` (stamped before the source's clock began),
    ``time_correction_s``, ``clock_error_us`` and ``last_error``; ``stream`` describes the
    stream found."""

    def __new__(
        cls,
        name: str | None = None,
        *,
        type: str = "Gaze",
        channels: Sequence[int | str] = (0, 1),
        coords: str = "pixels",
        y_up: bool = False,
        confidence_channel: int | str | None = None,
        min_confidence: float = MIN_CONFIDENCE,
        timeout: float = 5.0,
        mapping: Mapping | None = None,
        tracker_size: Sequence[float] = (1920, 1080),
        render_size: Sequence[float] | None = None,
        filter: FilterConfig | None = None,
        stale_ms: float = 100.0,
        screen_size_m: Sequence[float] = DEFAULT_SCREEN_M,
        viewing_distance_m: float = DEFAULT_DISTANCE_M,
    ) -> LslSource:
        from .lsl import LslReader

        reader = LslReader(
            name,
            type=type,
            channels=channels,
            coords=coords,
            y_up=y_up,
            confidence_channel=confidence_channel,
            min_confidence=min_confidence,
            timeout=timeout,
        )
        self = _make(
            cls,
            reader,
            mapping,
            tracker_size,
            render_size,
            filter=filter,
            stale_ms=stale_ms,
            screen_size_m=_pair("screen_size_m", screen_size_m),
            viewing_distance_m=viewing_distance_m,
        )
        self.stream = reader.stream
        return self


class PupilSource(_ReaderSource):
    """Gaze from Pupil Capture (or Pupil Service): asks Pupil Remote at ``host:port`` for the
    data port and subscribes to ``topic``: "gaze." (every gaze datum; "gaze.3d.01." binocular
    only) or "surfaces.NAME" (gaze on a marker-tracked surface: make the screen a surface and
    its ``norm_pos`` is a fraction of the screen). ``norm_pos`` has its origin bottom-left, so
    the sample is ``(x, 1 - y)``, normalised, on a ``tracker_size`` screen.

    Samples below ``min_confidence`` are not pushed (``stats()['low_confidence']``); malformed
    messages are counted (``bad_messages``, ``last_error``), as are surface gaze off the
    surface (``off_surface``, still pushed) and clock re-reads (``resyncs``). Pupil's clock is
    read with Remote's ``t`` at start and after a jump; the offset's error bound, half the
    request's round trip, is ``clock_error_us``. TimeoutError when Pupil Remote does not
    answer within ``timeout`` seconds."""

    def __new__(
        cls,
        host: str = "127.0.0.1",
        port: int = 50020,
        *,
        topic: str = "gaze.",
        min_confidence: float = MIN_CONFIDENCE,
        timeout: float = 5.0,
        mapping: Mapping | None = None,
        tracker_size: Sequence[float] = (1920, 1080),
        render_size: Sequence[float] | None = None,
        filter: FilterConfig | None = None,
        stale_ms: float = 100.0,
        screen_size_m: Sequence[float] = DEFAULT_SCREEN_M,
        viewing_distance_m: float = DEFAULT_DISTANCE_M,
    ) -> PupilSource:
        from .pupil import PupilReader

        reader = PupilReader(
            host, port, topic=topic, min_confidence=min_confidence, timeout=timeout
        )
        return _make(
            cls,
            reader,
            mapping,
            tracker_size,
            render_size,
            filter=filter,
            stale_ms=stale_ms,
            screen_size_m=_pair("screen_size_m", screen_size_m),
            viewing_distance_m=viewing_distance_m,
        )
