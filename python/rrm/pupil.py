"""Pupil Capture (and Pupil Service) over its network API: the reading half of
`rrm.gaze.PupilSource` and of ``rrm gaze relay pupil:HOST:PORT``.

Pupil Remote is a ZMQ REP socket (default port 50020): ``SUB_PORT`` answers the port of the IPC
backbone's PUB socket, ``t`` Pupil's current time in seconds. Data arrive on that PUB socket as
multipart messages: the topic, then a msgpack dict (further frames, raw images, are ignored).
pyzmq and msgpack are optional (``pip install 'rrm[pupil]'``).
"""

from __future__ import annotations

import math
from typing import Any

from ._core import GAZE_MIN_CONFIDENCE
from ._extras import require
from ._reader import Reader

__all__ = ["PupilReader"]

# A sample whose mapped time lies further than this ahead of, or behind, the moment it arrives
# means Pupil's clock was changed (`T` command, a restart): the offset is measured again.
# Pupil's gaze arrives a few tens of milliseconds after its timestamp.
JUMP_AHEAD_S = 0.5
JUMP_BEHIND_S = 2.0
# At most one re-measurement per this many seconds (a steady lag must not flood Pupil Remote).
RESYNC_EVERY_S = 1.0


def _number(v: Any, what: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise TypeError(f"{what} is {type(v).__name__}, not a number")
    return float(v)


def _gaze(d: Any) -> tuple[float, float, float, float]:
    """(x, y, confidence, timestamp) of a gaze datum; raises KeyError/TypeError if malformed."""
    if not isinstance(d, dict):
        raise TypeError(f"the payload is {type(d).__name__}, not a map")
    pos = d["norm_pos"]
    if not isinstance(pos, list | tuple) or len(pos) != 2:
        raise TypeError(f"norm_pos is {pos!r}, not a pair")
    x, y = _number(pos[0], "norm_pos[0]"), _number(pos[1], "norm_pos[1]")
    conf = _number(d["confidence"], "confidence")
    ts = _number(d["timestamp"], "timestamp")
    return x, y, conf, ts


class PupilReader(Reader):
    """Gaze from Pupil Capture at ``host:port`` (Pupil Remote). ``topic``: "gaze." (every
    gaze datum; "gaze.3d.01." for binocular ones only) or "surfaces.NAME" (gaze mapped onto a
    surface tracked with markers, e.g. the screen). Pupil's ``norm_pos`` has its origin at the
    bottom left, y up: it is passed on as ``(x, 1 - y)``, normalised. Samples whose confidence
    is below ``min_confidence`` are not passed on (``low_confidence``); malformed messages are
    counted (``bad_messages``, ``last_error``); surface gaze with ``on_surf`` false is passed on
    and counted (``off_surface``).

    Times: Pupil's clock is read with ``t`` once at start, and again when a sample arrives more
    than 0.5 s ahead or 2 s behind (``resyncs``): offset = our clock at the middle of the
    request minus Pupil's answer, in error by at most half the round trip
    (``stats()['clock_error_us']``)."""

    thread_name = "rrm-gaze-pupil"

    def __init__(
        self,
        host: str = "127.0.0.1",
        port: int = 50020,
        *,
        topic: str = "gaze.",
        min_confidence: float = GAZE_MIN_CONFIDENCE,
        timeout: float = 5.0,
    ) -> None:
        super().__init__()
        zmq = require("zmq", "Pupil Capture gaze")
        self._msgpack = require("msgpack", "Pupil Capture gaze")
        self._zmq = zmq
        if not (topic.startswith("gaze") or (topic.startswith("surfaces.") and topic[9:])):
            raise ValueError(f"topic must be 'gaze...' or 'surfaces.NAME', got '{topic}'")
        if isinstance(port, bool) or not isinstance(port, int) or not 0 < port < 65536:
            raise ValueError(f"port must be in 1..65535, got {port!r}")
        if not (isinstance(timeout, int | float) and timeout > 0):
            raise ValueError(f"timeout must be a positive number of seconds, got {timeout!r}")
        self.host, self.port, self.topic = host, port, topic
        self.surface = topic[9:] if topic.startswith("surfaces.") else None
        self.min_confidence = float(min_confidence)
        self.timeout = float(timeout)
        self.remote = f"tcp://{host}:{port}"
        self.counters.update(
            low_confidence=0, bad_messages=0, off_surface=0, other_topics=0, resyncs=0
        )
        self._ctx = zmq.Context()
        self._req: Any = None
        self._sub: Any = None
        try:
            reply = self._request("SUB_PORT")
            try:
                sub_port = int(reply)
            except ValueError:
                raise ValueError(
                    f"Pupil Remote at {self.remote} answered SUB_PORT with {reply!r}, not a port"
                ) from None
            self.sub_port = sub_port
            sub = self._ctx.socket(zmq.SUB)
            sub.setsockopt(zmq.LINGER, 0)
            sub.connect(f"tcp://{host}:{sub_port}")
            sub.setsockopt_string(zmq.SUBSCRIBE, topic)
            self._sub = sub
        except BaseException:
            self._close()
            raise
        self._offset_us = 0.0
        self.clock_error_us = math.inf
        self._last_resync_s = -math.inf

    def _request(self, cmd: str) -> str:
        """One request to Pupil Remote; TimeoutError without an answer within the timeout."""
        zmq = self._zmq
        if self._req is None:
            req = self._ctx.socket(zmq.REQ)
            req.setsockopt(zmq.LINGER, 0)
            req.setsockopt(zmq.RCVTIMEO, max(1, round(self.timeout * 1000)))
            req.setsockopt(zmq.SNDTIMEO, max(1, round(self.timeout * 1000)))
            req.connect(self.remote)
            self._req = req
        try:
            self._req.send_string(cmd)
            return str(self._req.recv_string())
        except zmq.Again:
            # A REQ socket left waiting for its answer cannot send again: start afresh.
            self._req.close()
            self._req = None
            raise TimeoutError(
                f"Pupil Remote at {self.remote} did not answer '{cmd}' within {self.timeout:g} s"
            ) from None

    def _sync(self) -> None:
        """Measures Pupil's clock against ours: the tightest of three ``t`` requests."""
        best = None
        for _ in range(3):
            a = self._clock_us()
            reply = self._request("t")
            b = self._clock_us()
            pupil_us = float(reply) * 1e6
            cand = ((a + b) / 2.0 - pupil_us, (b - a) / 2.0)
            if best is None or cand[1] < best[1]:
                best = cand
        assert best is not None
        self._offset_us, self.clock_error_us = best

    def _prepare(self) -> None:
        self._sync()

    def _loop(self) -> None:
        zmq = self._zmq
        while not self._stop.is_set():
            try:
                if not self._sub.poll(50):  # 50 ms: close() is noticed promptly
                    continue
                while not self._stop.is_set():
                    try:
                        frames = self._sub.recv_multipart(zmq.NOBLOCK)
                    except zmq.Again:
                        break
                    self._message(frames)
            except zmq.ZMQError as e:
                self._error("reading Pupil's data", e)
                self._stop.wait(0.01)

    def _bad(self, why: str) -> None:
        self.counters["bad_messages"] += 1
        self.last_error = why

    def _message(self, frames: list[bytes]) -> None:
        if len(frames) < 2:
            self._bad(f"a message of {len(frames)} frame(s), not topic and payload")
            return
        topic = frames[0].decode("utf-8", "replace")
        try:
            d = self._msgpack.unpackb(frames[1], raw=False)
        except Exception as e:  # msgpack raises several kinds for garbage
            self._bad(f"{topic}: undecodable payload ({type(e).__name__}: {e})")
            return
        try:
            if self.surface is None:
                self._sample(*_gaze(d), on_surf=True)
                return
            if topic != self.topic:  # the prefix also matches longer surface names
                self.counters["other_topics"] += 1
                return
            if not isinstance(d, dict):
                raise TypeError(f"the payload is {type(d).__name__}, not a map")
            items = d["gaze_on_surfaces"]
            if not isinstance(items, list | tuple):
                raise TypeError(f"gaze_on_surfaces is {type(items).__name__}, not a list")
        except (KeyError, TypeError) as e:
            self._bad(f"{topic}: {type(e).__name__}: {e}")
            return
        for g in items:
            try:
                x, y, conf, ts = _gaze(g)
                on = g.get("on_surf", True)
            except (KeyError, TypeError) as e:
                self._bad(f"{topic}: gaze_on_surfaces item: {type(e).__name__}: {e}")
                continue
            self._sample(x, y, conf, ts, on_surf=bool(on))

    def _sample(self, x: float, y: float, conf: float, ts: float, *, on_surf: bool) -> None:
        if not conf >= self.min_confidence:  # NaN confidence too
            self.counters["low_confidence"] += 1
            return
        if not on_surf:
            self.counters["off_surface"] += 1
        t = ts * 1e6 + self._offset_us
        now = self._clock_us()
        lead = (t - now) / 1e6
        if (lead > JUMP_AHEAD_S or lead < -JUMP_BEHIND_S) and (
            now / 1e6 - self._last_resync_s >= RESYNC_EVERY_S
        ):
            self._last_resync_s = now / 1e6
            try:
                self._sync()
                self.counters["resyncs"] += 1
            except (TimeoutError, ValueError) as e:
                self._error("re-reading Pupil's clock", e)
            t = ts * 1e6 + self._offset_us
        self._emit_sample(x, 1.0 - y, t, True, True)

    def _close(self) -> None:
        for s in (self._sub, self._req):
            if s is not None:
                s.close()
        self._sub = self._req = None
        self._ctx.term()

    def stats(self) -> dict[str, Any]:
        s = super().stats()
        s["clock_error_us"] = self.clock_error_us
        return s
