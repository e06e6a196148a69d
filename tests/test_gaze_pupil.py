"""Gaze from Pupil Capture's network API, against a small Pupil Remote made here with real ZMQ
sockets on 127.0.0.1: a REP socket answering SUB_PORT and t, a PUB socket for the data."""

import math
import subprocess
import sys
import threading
import time

import pytest
import rrm.gaze
from gaze_helpers import wait_until

zmq = pytest.importorskip("zmq", reason="needs pyzmq: pip install 'rrm[pupil]'")
msgpack = pytest.importorskip("msgpack", reason="needs msgpack: pip install 'rrm[pupil]'")

G = rrm.gaze
W, H = 960, 540
NOFILTER = G.FilterConfig(enabled=False)
STALE_MS = 10_000.0  # a test stalled on a busy 2-core machine is not stale between samples


class FakePupil:
    """Pupil Remote (REQ/REP) and the IPC backbone's publisher. Pupil's clock is
    time.monotonic() plus `offset` seconds (Pupil's epoch is its own)."""

    def __init__(self, sub_port_reply=None):
        self.ctx = zmq.Context()
        self.rep = self.ctx.socket(zmq.REP)
        self.port = self.rep.bind_to_random_port("tcp://127.0.0.1")
        self.pub = self.ctx.socket(zmq.XPUB)  # XPUB: it hears subscriptions arrive
        self.subscriptions = []
        self.pub_port = self.pub.bind_to_random_port("tcp://127.0.0.1")
        self.offset = -1234.5
        self.requests = []
        self.sub_port_reply = sub_port_reply
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

    def now(self):
        return time.monotonic() + self.offset

    def _serve(self):
        while not self._stop.is_set():
            if not self.rep.poll(20):
                continue
            cmd = self.rep.recv_string()
            self.requests.append(cmd)
            if cmd == "SUB_PORT":
                reply = self.sub_port_reply or str(self.pub_port)
            elif cmd == "t":
                reply = repr(self.now())
            else:
                reply = "Unknown command."
            self.rep.send_string(reply)

    def send(self, topic, payload, raw=None):
        self.pub.send_multipart(
            [topic.encode(), raw if raw is not None else msgpack.packb(payload)]
        )

    def gaze(self, x, y, conf=0.95, ts=None, topic="gaze.3d.01."):
        ts = self.now() if ts is None else ts
        d = {"topic": topic, "norm_pos": [x, y], "confidence": conf, "timestamp": ts}
        self.send(topic, d)

    def close(self):
        self._stop.set()
        self._thread.join()
        self.rep.close(0)
        self.pub.close(0)
        self.ctx.term()


@pytest.fixture
def pupil():
    p = FakePupil()
    yield p
    p.close()


def source(p, **kw):
    kw.setdefault("render_size", (W, H))
    kw.setdefault("filter", NOFILTER)
    kw.setdefault("stale_ms", STALE_MS)
    return G.PupilSource("127.0.0.1", p.port, **kw)


def joined(p, src=None, topic="gaze."):
    """Waits until the subscription has reached the publisher (an XPUB socket sees it: ZMQ
    delivers only what is published after that), then returns the source's stats."""
    want = b"\x01" + topic.encode()
    deadline = time.monotonic() + 10.0
    while want not in p.subscriptions:
        left = deadline - time.monotonic()
        assert left > 0, f"no subscription to {topic!r} within 10 s: {p.subscriptions}"
        if p.pub.poll(max(1, int(left * 1000))):
            p.subscriptions.append(p.pub.recv())
    return None if src is None else src.stats()


def test_gaze_is_normalised_flipped_and_on_the_source_clock(pupil):
    with source(pupil) as src:
        assert pupil.requests[:2] == ["SUB_PORT", "t"]
        base = joined(pupil, src)["accepted"]
        assert base == 0
        sent_at = G.clock_ns() // 1000
        pupil.gaze(0.25, 0.75)  # bottom-left origin: a quarter up from the bottom
        st = wait_until(lambda: (s := src.stats())["accepted"] > base and s, "the sample")
        s = src.latest()
        assert (s.raw_x, s.raw_y) == pytest.approx((0.25 * W, 0.25 * H))
        # Pupil's timestamp on the source's clock: the error bound is half the round trip of
        # the `t` request (clock_error_us), plus 5 ms between reading our clock before the
        # send and Pupil reading its own inside gaze() on a loaded machine.
        assert st["clock_error_us"] < 10_000
        assert abs(s.t_us - sent_at) < st["clock_error_us"] + 5_000, (s.t_us, sent_at)
        assert st["bad_messages"] == 0 and st["low_confidence"] == 0 and st["resyncs"] == 0


def test_low_confidence_is_dropped_and_counted(pupil):
    with source(pupil, min_confidence=0.6) as src:
        base = joined(pupil, src)["accepted"]
        for conf in (0.1, 0.59, math.nan):
            pupil.gaze(0.1, 0.1, conf=conf)
        pupil.gaze(0.75, 0.5, conf=0.6)  # at the threshold: kept
        st = wait_until(
            lambda: (s := src.stats())["low_confidence"] == 3 and s["accepted"] == base + 1 and s,
            "three low-confidence drops and one sample",
        )
        assert st["dropped_total"] == 0
        assert src.latest().raw_x == pytest.approx(0.75 * W)


def test_surface_gaze(pupil):
    topic = "surfaces.Screen"
    with source(pupil, topic=topic) as src:
        base = joined(pupil, src, topic)["accepted"]
        assert base == 0
        t = pupil.now()
        items = [
            {"norm_pos": [0.1, 0.9], "confidence": 0.9, "on_surf": True, "timestamp": t},
            {"norm_pos": [1.2, 0.5], "confidence": 0.9, "on_surf": False, "timestamp": t + 0.001},
            {"norm_pos": [0.5, 0.5], "confidence": 0.1, "on_surf": True, "timestamp": t + 0.002},
            {"norm_pos": [0.2, 0.8], "confidence": 0.8, "on_surf": True, "timestamp": t + 0.003},
        ]
        pupil.send(topic, {"name": "Screen", "gaze_on_surfaces": items, "timestamp": t})
        # A longer surface name matches the subscription's prefix: not this surface's.
        pupil.send("surfaces.ScreenB", {"name": "ScreenB", "gaze_on_surfaces": items})
        st = wait_until(
            lambda: (s := src.stats())["accepted"] == base + 3 and s["other_topics"] == 1 and s,
            "three surface samples and the other surface's message",
        )
        assert st["off_surface"] == 1 and st["low_confidence"] == 1
        s = src.latest()
        assert (s.raw_x, s.raw_y) == pytest.approx((0.2 * W, 0.2 * H))


def test_bad_messages_are_counted_and_the_reader_goes_on(pupil):
    with source(pupil) as src:
        base = joined(pupil, src)["accepted"]
        pupil.send("gaze.3d.01.", None, raw=b"\xc1 not msgpack")  # 0xc1 is never used
        pupil.send("gaze.3d.01.", None, raw=msgpack.packb([1, 2, 3]))  # not a map
        pupil.send("gaze.3d.01.", {"norm_pos": [0.5, 0.5], "timestamp": 1.0})  # no confidence
        pupil.send("gaze.3d.01.", {"norm_pos": "centre", "confidence": 1.0, "timestamp": 1.0})
        pupil.send("gaze.3d.01.", {"norm_pos": [0.5, None], "confidence": 1.0, "timestamp": 1.0})
        pupil.pub.send(b"gaze.3d.01.")  # a topic alone
        pupil.send("gaze.3d.01.", None, raw=msgpack.packb({"a": 1}) + b"\x00")  # extra data
        pupil.gaze(0.5, 0.25)
        st = wait_until(
            lambda: (s := src.stats())["bad_messages"] == 7 and s["accepted"] == base + 1 and s,
            "seven bad messages and the good one after them",
        )
        assert st["read_errors"] == 0 and src.running
        assert st["last_error"] is not None and st["last_error"].startswith("gaze.3d.01.")
        assert src.latest().raw_y == pytest.approx(0.75 * H)


def test_a_jump_of_pupils_clock_is_measured_again(pupil):
    with source(pupil) as src:
        base = joined(pupil, src)["accepted"]
        pupil.offset += 100.0  # `T`: Pupil's clock set 100 s on
        pupil.gaze(0.5, 0.5)
        st = wait_until(
            lambda: (s := src.stats())["accepted"] > base and s, "the sample after the jump"
        )
        assert st["resyncs"] == 1
        assert pupil.requests.count("t") == 6  # three at start, three after the jump
        assert abs(src.latest().t_us - G.clock_ns() // 1000) < 1_000_000


def test_no_pupil_remote_is_a_timeout_and_a_bad_reply_a_value_error():
    ctx = zmq.Context()
    s = ctx.socket(zmq.REP)
    port = s.bind_to_random_port("tcp://127.0.0.1")  # bound, and never answering
    try:
        t0 = time.monotonic()
        with pytest.raises(TimeoutError, match=f"127.0.0.1:{port} did not answer 'SUB_PORT'"):
            G.PupilSource("127.0.0.1", port, timeout=0.3)
        assert time.monotonic() - t0 < 3.0  # the 0.3 s timeout, on a loaded machine
    finally:
        s.close(0)
        ctx.term()
    p = FakePupil(sub_port_reply="Unknown command.")
    try:
        with pytest.raises(ValueError, match="not a port"):
            source(p)
    finally:
        p.close()
    with pytest.raises(ValueError, match="topic"):
        G.PupilSource(topic="pupil.0")
    with pytest.raises(ValueError, match="port"):
        G.PupilSource(port=0)


def test_close_is_prompt(pupil):
    src = source(pupil)
    t0 = time.monotonic()
    src.close()
    # The reader polls every 50 ms; 0.5 s allows a loaded 2-core machine.
    assert time.monotonic() - t0 < 0.5
    assert not src.running


@pytest.mark.parametrize("module", ["zmq", "msgpack"])
def test_without_pyzmq_or_msgpack_the_message_names_the_extra(module):
    code = (
        f"import sys; sys.modules[{module!r}] = None\n"
        "import rrm.gaze\n"
        "try:\n    rrm.gaze.PupilSource()\nexcept ImportError as e:\n    print(e)\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    lines = p.stdout.splitlines()
    assert len(lines) == 1 and "pip install 'rrm[pupil]'" in lines[0], p.stdout + p.stderr
