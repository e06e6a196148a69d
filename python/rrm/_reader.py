"""The reading half of the LSL and Pupil sources: a background thread that turns a tracker's
messages into samples and hands each to a callback. `rrm.gaze.LslSource` and `PupilSource`
push them into the core's feed; `rrm gaze relay` sends them on as native datagrams, so both read
with the same code."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

# emit(x, y, t_us, valid, normalised): x, y in tracker pixels (or fractions of the tracker
# screen when normalised), origin top-left, y down; t_us on the consumer's clock.
Emit = Callable[[float, float, int, bool, bool], object]
# The consumer's clock, microseconds.
Clock = Callable[[], int]


def monotonic_us() -> int:
    """CLOCK_MONOTONIC in microseconds (time.monotonic_ns on Linux), the relay's clock."""
    return time.monotonic_ns() // 1000


def clock_offset_us(
    foreign_us: Callable[[], float], clock_us: Clock, tries: int = 5
) -> tuple[float, float]:
    """(offset, error): a reading of `foreign_us` minus `clock_us` at the same instant, from the
    tightest of `tries` reads of the foreign clock bracketed by two of ours; the error bound is
    half that bracket (both clocks must tick at the same rate: two steady clocks of one
    machine)."""
    best: tuple[float, float] | None = None
    for _ in range(tries):
        a = clock_us()
        f = foreign_us()
        b = clock_us()
        cand = (f - (a + b) / 2.0, (b - a) / 2.0)
        if best is None or cand[1] < best[1]:
            best = cand
    assert best is not None
    return best


class Reader:
    """A background reader. Subclasses implement `_loop()` (run until `self._stop` is set,
    waking at least every 50 ms so that close() is prompt) and `_close()` (release the
    connection); `_emit_sample` hands a sample on. Counters are plain ints in `self.counters`,
    reported by `stats()` beside the feed's."""

    thread_name = "rrm-gaze-reader"

    def __init__(self) -> None:
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._emit: Emit | None = None
        self._clock_us: Clock = monotonic_us
        self.counters: dict[str, int] = {"read_errors": 0, "unmappable": 0}
        self.last_error: str | None = None
        self._closed = False

    def start(self, emit: Emit, clock_us: Clock) -> None:
        """Starts the thread: samples go to `emit`, stamped on `clock_us`."""
        self._emit = emit
        self._clock_us = clock_us
        self._prepare()
        self._thread = threading.Thread(target=self._run, name=self.thread_name, daemon=True)
        self._thread.start()

    def _prepare(self) -> None:
        """Called once the consumer's clock is known, before the thread starts."""

    def _run(self) -> None:
        try:
            self._loop()
        except Exception as e:  # the thread must end quietly; stats() says why
            self.counters["read_errors"] += 1
            self.last_error = f"reader stopped: {type(e).__name__}: {e}"

    def _loop(self) -> None:
        raise NotImplementedError

    def _close(self) -> None:
        pass

    def _error(self, what: str, e: BaseException) -> None:
        self.counters["read_errors"] += 1
        self.last_error = f"{what}: {type(e).__name__}: {e}"

    def _emit_sample(self, x: float, y: float, t_us: float, valid: bool, normalised: bool) -> None:
        t = round(t_us)
        if t < 0:
            # Stamped before the consumer's clock began (the source's clock starts at zero
            # with the process): not representable, so not passed on.
            self.counters["unmappable"] += 1
            return
        assert self._emit is not None
        try:
            self._emit(x, y, t, valid, normalised)
        except Exception as e:  # the consumer's trouble must not end the reader
            self._error("passing a sample on", e)

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def stats(self) -> dict[str, Any]:
        s: dict[str, Any] = dict(self.counters)
        s["last_error"] = self.last_error
        return s

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self._stop.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join()
        self._close()
