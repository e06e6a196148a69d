"""The soak run (python/rrm/soak.py): its junk is refused by the real gaze receiver for the
reason it is labelled with, its report's arithmetic, and a short soak of the real viewer on
Xvfb in which every datagram sent is accounted for. The ten-minute run is a benchmark
(`make soak`, BENCHMARKS.md), not a test."""

from __future__ import annotations

import os

import numpy as np
import pytest
from gaze_helpers import Sender, received
from rrm import _core, gaze, soak
from view_helpers import missing_tools


def test_every_junk_kind_is_dropped_for_the_reason_it_is_labelled_with():
    """Through a real UDP source on 127.0.0.1. stale_ms is an hour so that duplicates and
    out-of-order datagrams are judged against the sample before them however the machine
    schedules the receiver (after a stale gap any sample is taken as a fresh start)."""
    src = _core.UdpSource(0, stale_ms=3.6e6)
    tx = Sender(src.port)
    rng = np.random.default_rng(1)
    try:
        last = gaze.native_datagram(1, 1_000_000, 100.0, 100.0)
        tx.send(last)
        received(src, 1)
        per_kind = 3
        for kind in soak.JUNK:
            for _ in range(per_kind):
                tx.send(soak.junk(kind, last, rng))
        received(src, 1 + per_kind * len(soak.JUNK))
        st = src.stats()
    finally:
        tx.close()
        src.close()
    assert st["accepted"] == 1 and st["ignored"] == 0
    want = {reason: 0 for reason in st["dropped"]}
    for reason in soak.JUNK.values():
        want[reason] += per_kind
    assert st["dropped"] == want


def test_an_unknown_junk_kind_is_a_value_error():
    with pytest.raises(ValueError, match="unknown junk kind"):
        soak.junk("polite", gaze.native_datagram(1, 1, 0.0, 0.0), np.random.default_rng(0))


def _sent(gaze: int, junk_each: int) -> dict:
    return {
        "sent": {"gaze": gaze, **{k: junk_each for k in soak.JUNK}},
        "send_errors": 0,
        "seconds": 10.0,
    }


def _summary(received: int, accepted: int, dropped: dict) -> dict:
    return {
        "gaze": {"received": received, "accepted": accepted, "ignored": 0, "dropped": dropped},
        "error": None,
    }


def test_the_report_judges_growth_after_the_warm_up_and_the_accounts():
    """Growth is the largest RSS after the warm-up less the RSS at its end; a datagram missing
    from every count breaks the accounts."""

    def frame(ms):
        return {"frame_ms": ms, "physics_ms": 0.5, "coarse_bodies": 3}

    # 10 s of 10 ms frames; a 40 ms hitch in the warm-up and one after it.
    frames = [frame(10.0)] * 1000
    frames[100] = frames[900] = frame(40.0)
    flat = [(float(t), 300.0 + (50.0 if t < 5 else 0.0)) for t in range(20)]
    growing = [(float(t), 300.0 + max(0.0, t - 5.0)) for t in range(20)]
    dropped = {reason: 2 for reason in soak.JUNK.values()}
    n = 10 + 2 * len(soak.JUNK)
    good = _summary(n, 10, dropped)
    r = soak.summarise(flat, frames, good, _sent(10, 2), {"drops": 0}, 0, [], 5.0)
    assert r["memory"]["growth_mb"] == 0.0 and all(r["bounds"].values()), r["bounds"]
    assert r["frames"]["median_ms"] == 10.0 and r["frames"]["max_ms"] == 40.0
    assert 490 <= r["frames"]["kept"] <= 510
    # One frame in 20 at four medians puts the 99th percentile outside three.
    hitchy = [frame(40.0 if i % 20 == 0 else 10.0) for i in range(1000)]
    r = soak.summarise(flat, hitchy, good, _sent(10, 2), {"drops": 0}, 0, [], 5.0)
    assert not r["bounds"]["p99_over_median"]
    r = soak.summarise(growing, frames, good, _sent(10, 2), {"drops": 0}, 0, [], 5.0)
    assert r["memory"]["growth_mb"] == 14.0 and not r["bounds"]["rss_growth"]
    # One datagram neither received nor counted by the kernel.
    r = soak.summarise(flat, frames, good, _sent(11, 2), {"drops": 0}, 0, [], 5.0)
    assert r["gaze"]["sent_minus_received_and_kernel_drops"] == 1
    assert not r["bounds"]["all_accounted"]
    # ... unless the kernel's socket buffer dropped it.
    r = soak.summarise(flat, frames, good, _sent(11, 2), {"drops": 1}, 0, [], 5.0)
    assert r["bounds"]["all_accounted"]
    r = soak.summarise(flat, frames, None, _sent(10, 2), {"drops": 0}, 1, ["boom"], 5.0)
    assert not r["bounds"]["no_error"] and r["errors"]["stderr"] == ["boom"]


@pytest.mark.skipif(
    bool(missing_tools()) and not os.environ.get("RRM_REQUIRE_XVFB"),
    reason=f"needs {', '.join(missing_tools())} (make x11)",
)
def test_a_short_soak_accounts_for_every_datagram_and_ends_cleanly(tmp_path, monkeypatch):
    """18 s of the viewer (bunny-rain, perceptual physics) under 1 kHz gaze and 5,000 junk
    datagrams a second. Every datagram sent is received or dropped by the kernel, every one
    received is accepted, ignored or dropped for a reason; with no kernel drop (the socket
    buffer never full at this rate unless the machine stalls) each junk kind is counted under
    its own reason. The viewer ends by itself (--seconds) with status 0 and its summary's
    frames are its log's."""
    monkeypatch.delenv("DISPLAY", raising=False)  # its own Xvfb, as on a bare machine
    r = soak.run(tmp_path, minutes=0.3, junk_hz=5000, warmup_s=3.0, quiet=True)
    assert r["errors"]["status"] == 0, r["errors"]
    assert r["bounds"]["no_error"] and r["bounds"]["all_accounted"], r["gaze"]
    g = r["gaze"]
    assert g["sent"]["gaze"] > 1000 and g["received"] > 0
    if g["kernel_drops"] == 0:
        # Judged by their bytes alone: exactly.
        seq = ("duplicate", "out_of_order")
        want, got = g["expected_by_reason"], g["dropped"]
        assert {k: v for k, v in got.items() if k not in seq} == {
            k: v for k, v in want.items() if k not in seq
        }
        # Judged against the sample before: refused, or (after a gap longer than the feed's
        # 100 ms staleness, if the receiver was kept off the CPU that long) taken as a fresh
        # start; each is one or the other.
        extra = g["accepted"] - g["sent"]["gaze"]
        assert extra >= 0 and got["duplicate"] + got["out_of_order"] + extra == sum(
            want[k] for k in seq
        )
    summary = (tmp_path / "summary.json").read_text()
    assert f'"frames":{r["frames"]["frames"]},' in summary
    assert len(r["memory"]["samples"]) >= 5
