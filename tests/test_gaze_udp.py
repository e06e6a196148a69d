"""UDP gaze sources on real sockets on 127.0.0.1: the native datagram, SMI ET_SPL lines, every
class of bad input, floods, sequence numbers, staleness and clean shutdown."""

import math
import os
import socket

import numpy as np
import pytest
import rrm.gaze
from conftest import seeded_rng
from gaze_helpers import Sender, pack, received, wait_until

G = rrm.gaze


# A long staleness timeout: a stalled test process must not make the feed treat the next datagram
# as the start of a new stream (which skips the order checks).
LONG = 10_000.0


@pytest.fixture
def native():
    src = G.UdpSource(port=0, format="native", stale_ms=LONG)
    tx = Sender(src.port)
    yield src, tx
    tx.close()
    src.close()


def first(src, tx, seq=10, t_us=1_000_000, x=100.0, y=200.0):
    tx.send(pack(seq, t_us, x, y))
    return wait_until(lambda: src.latest(), "the first sample")


def test_binds_loopback_and_reports_the_port(native):
    src, _ = native
    assert src.host == "127.0.0.1" and 0 < src.port < 65536
    assert src.latest() is None
    assert src.stale  # nothing valid yet
    st = src.stats()
    assert st["received"] == 0 and st["last_seq"] is None


def test_native_sample_arrives_in_render_pixels(native):
    src, tx = native
    s = first(src, tx)
    assert (s.raw_x, s.raw_y) == (100.0, 200.0)
    # The first sample passes the filter unchanged, up to the degree round trip (atan, tan).
    assert s.x == pytest.approx(100.0, abs=1e-9) and s.y == pytest.approx(200.0, abs=1e-9)
    assert s.t_us == 1_000_000 and s.seq == 10 and s.valid
    assert s.available_ns >= s.arrival_ns > 0
    st = src.stats()
    assert (st["received"], st["accepted"], st["last_seq"]) == (1, 1, 10)


def test_normalised_coordinates_and_window_mapping():
    m = G.Mapping(
        tracker_size=(1920, 1080),
        window_offset=(100, 50),
        window_size=(800, 600),
        render_size=(400, 300),
    )
    with G.UdpSource(mapping=m) as src:
        tx = Sender(src.port)
        tx.send(pack(1, 1000, 500.0, 350.0))
        s = wait_until(src.latest, "a sample")
        assert (s.raw_x, s.raw_y) == (200.0, 150.0)
        # Normalised: (0.5, 0.5) of the screen is tracker (960, 540).
        tx.send(pack(2, 2000, 0.5, 0.5, flags=3))
        wait_until(lambda: src.latest().seq == 2, "the normalised sample")
        s = src.latest()
        assert s.raw_x == pytest.approx((960 - 100) / 2) and s.raw_y == pytest.approx(
            (540 - 50) / 2
        )
        tx.close()


GOOD = pack(11, 1_001_000, 300.0, 400.0)

BAD = {
    "empty": b"",
    "truncated": GOOD[:20],
    "oversized": GOOD + b"\x00",
    "bad_magic": pack(11, 1_001_000, 300.0, 400.0, magic=b"XXXX"),
    "bad_version": pack(11, 1_001_000, 300.0, 400.0, version=2),
    "bad_flags": pack(11, 1_001_000, 300.0, 400.0, flags=0x81),
    "non_finite": pack(11, 1_001_000, math.nan, 400.0),
    "non_finite_inf": pack(11, 1_001_000, 300.0, math.inf),
    "out_of_range": pack(11, 1_001_000, 1e9, 400.0),
    "bad_timestamp": pack(11, 2**63 + 5, 300.0, 400.0),
    "bad_timestamp_jump": pack(11, 1_000_000 + 3_600_000_000, 300.0, 400.0),
    "bad_timestamp_backwards": pack(11, 999_000, 300.0, 400.0),
    "duplicate": pack(10, 1_001_000, 300.0, 400.0),
    "out_of_order": pack(9, 1_001_000, 300.0, 400.0),
    # A fixed table entry (parametrize needs it before fixtures exist), so its own seed.
    "garbage": seeded_rng(3).integers(0, 256, 32, dtype=np.uint8).tobytes(),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_native_datagrams_are_counted_and_never_reach_latest(native, case):
    src, tx = native
    before = first(src, tx)
    tx.send(BAD[case])
    received(src, 2)
    reason = {"garbage": "bad_magic"}.get(case, case.split("_inf")[0])
    reason = "bad_timestamp" if reason.startswith("bad_timestamp") else reason
    st = src.stats()
    assert st["dropped"][reason] == 1, st
    assert st["dropped_total"] == 1 and st["accepted"] == 1
    assert st["last_drop"].startswith(reason)
    after = src.latest()
    assert (after.x, after.y, after.seq, after.t_us) == (before.x, before.y, 10, 1_000_000)
    # The source still takes good input afterwards.
    tx.send(GOOD)
    wait_until(lambda: src.latest().seq == 11, "the next good sample")
    assert src.latest().raw_x == 300.0


def test_sequence_numbers_gaps_and_wrap(native):
    src, tx = native
    first(src, tx, seq=1)
    tx.send(pack(5, 1_002_000, 1.0, 1.0))  # 2, 3, 4 lost
    tx.send(pack(5, 1_003_000, 2.0, 2.0))  # duplicate
    tx.send(pack(3, 1_004_000, 3.0, 3.0))  # out of order
    tx.send(pack(0xFFFFFFFF, 1_005_000, 4.0, 4.0))  # far ahead: in modular order, behind 5
    received(src, 5)
    st = src.stats()
    assert st["lost"] == 3 and st["last_seq"] == 5
    assert st["dropped"]["duplicate"] == 1 and st["dropped"]["out_of_order"] == 2
    assert src.latest().raw_x == 1.0


def test_sequence_wraps_around(native):
    src, tx = native
    first(src, tx, seq=0xFFFFFFFE)
    tx.send(pack(0xFFFFFFFF, 1_001_000, 1.0, 1.0))
    tx.send(pack(0, 1_002_000, 2.0, 2.0))
    received(src, 3)
    assert src.stats()["accepted"] == 3 and src.latest().seq == 0


def test_invalid_samples_hold_the_position(native):
    src, tx = native
    before = first(src, tx)
    tx.send(pack(11, 1_001_000, math.nan, math.nan, flags=0))  # eye lost: NaN allowed
    wait_until(lambda: src.latest().seq == 11, "the invalid sample")
    s = src.latest()
    assert not s.valid and (s.x, s.y) == (before.x, before.y)
    assert src.stats()["invalid"] == 1


def test_staleness_and_restart():
    with G.UdpSource(stale_ms=300.0) as src:
        tx = Sender(src.port)
        seq = iter(range(100, 10**6))

        def fresh():  # keeps the stream alive until a poll sees it fresh
            k = next(seq)
            tx.send(pack(k, 10_000 * k, 50.0, 60.0))
            s = src.latest()
            return s is not None and not s.stale

        wait_until(fresh, "a fresh sample")
        s = wait_until(lambda: (s := src.latest()) and s.stale and s, "staleness")
        assert (s.raw_x, s.raw_y) == (50.0, 60.0)  # the position is held
        assert s.x == pytest.approx(50.0, abs=1e-9)
        # After the silence a restarted tracker may start again from seq 0 and t = 0.
        tx.send(pack(0, 0, 70.0, 80.0))
        wait_until(lambda: src.latest().seq == 0, "the restarted stream")
        assert src.latest().raw_x == 70.0
        tx.close()


# Datagrams in the flood: three seconds of a 100 kHz tracker. A fixed count, sent as fast as
# the machine can (85,000 to 140,000 a second on this 2-core one), so what is tested does not
# depend on how fast the sender happens to run.
FLOOD = 300_000


def test_flood_is_bounded_and_responsive():
    """FLOOD datagrams back to back, a quarter of them bad: memory stays flat, nothing bad
    reaches latest(), and the source still answers at once after."""
    src = G.UdpSource()
    tx = Sender(src.port)

    def rss_kib():
        with open(f"/proc/{os.getpid()}/status") as f:
            return next(int(line.split()[1]) for line in f if line.startswith("VmRSS"))

    bad = pack(0, 0, 5e3, 5e3, magic=b"BAD!")
    rss0 = rss_kib()
    for n in range(0, FLOOD, 1000):
        for i in range(n, n + 1000):
            # Tracker time advances 10 us per datagram: a 100 kHz tracker.
            tx.send(pack(i, 10 * i, 100.0 + i % 100, 200.0) if i % 4 else bad)
        s = src.latest()
        assert s is None or 100.0 <= s.raw_x < 200.0, s
    sent = n = FLOOD
    # The socket buffer may still be full of flood, and UDP drops what does not fit: resend the
    # marker until it is seen (the copies after the first are counted as duplicates).
    marker = pack(n + 10, 10 * n + 100, 150.5, 250.5)
    markers = 0

    def marker_seen():
        nonlocal markers
        s = src.latest()
        if s is not None and s.seq == n + 10:
            return True
        tx.send(marker)
        markers += 1
        return False

    wait_until(marker_seen, "the marker after the flood", 20)
    assert src.latest().raw_x == 150.5
    st = src.stats()
    grown = rss_kib() - rss0
    tx.close()
    src.close()
    assert grown < 20_000, f"RSS grew by {grown} KiB during the flood"
    assert st["received"] <= sent + markers
    assert st["received"] == st["accepted"] + st["ignored"] + st["dropped_total"]
    assert st["dropped"]["bad_magic"] > 0 and st["accepted"] > 1000, st


def test_close_is_prompt_and_frees_the_port():
    src = G.UdpSource()
    port = src.port
    assert src.running
    src.close()
    assert not src.running
    src.close()  # idempotent
    # The socket is gone: the port can be bound again.
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", port))
    s.close()


def test_bad_constructor_arguments():
    with pytest.raises(ValueError, match="format"):
        G.UdpSource(format="json")
    with pytest.raises(ValueError, match="port"):
        G.UdpSource(port=70000)
    with pytest.raises(ValueError, match="IP address"):
        G.UdpSource(host="no.such.host.invalid")
    with pytest.raises(ValueError, match="smi"):
        G.UdpSource(format="native", tracker=("127.0.0.1", 4444))
    with pytest.raises(ValueError, match="stale_ms"):
        G.UdpSource(stale_ms=0)
    with pytest.raises(ValueError, match="render_size"):
        G.UdpSource(mapping=G.Mapping(render_size=(0, 10)))
    with pytest.raises(ValueError, match="cannot bind"):
        a = G.UdpSource()
        try:
            G.UdpSource(port=a.port)
        finally:
            a.close()


# ---- SMI iView X ------------------------------------------------------------------------


@pytest.fixture
def smi():
    src = G.UdpSource(port=0, format="smi", stale_ms=LONG)
    tx = Sender(src.port)
    yield src, tx
    tx.close()
    src.close()


def test_smi_monocular_binocular_and_other_lines(smi):
    src, tx = smi
    tx.send(b"ET_SPL 1000000 l 420.5 380.0 11.0\n")
    s = wait_until(src.latest, "a sample")
    assert (s.raw_x, s.raw_y, s.t_us, s.seq) == (420.5, 380.0, 1_000_000, None)
    # Binocular: the eyes are averaged; two lines and an ET_ command in one datagram.
    tx.send(b'ET_SPL 1004000 b 400 420 380 390 11 11\r\nET_FRM "%TS %SX %SY"\nET_CAL 9\n')
    received(src, 4)
    s = src.latest()
    assert (s.raw_x, s.raw_y) == (410.0, 385.0)
    st = src.stats()
    assert st["ignored"] == 2 and st["accepted"] == 2


SMI_BAD = {
    "garbage": b"hello tracker\n",
    "garbage_bytes": b"\xff\xfe\xfd\n",
    "garbage_eye": b"ET_SPL 2000000 q 1 2\n",
    "truncated": b"ET_SPL 2000000 b 1 2 3\n",
    "non_finite": b"ET_SPL 2000000 l nan 5\n",
    "bad_timestamp": b"ET_SPL -4 l 1 2\n",
    "duplicate": b"ET_SPL 1000000 l 9 9\n",
    "out_of_order": b"ET_SPL 999999 l 9 9\n",
    "out_of_range": b"ET_SPL 2000000 l 1e9 5\n",
    "oversized": b"ET_SPL 2000000 l 1 2 " + b"7" * 2000 + b"\n",
    "empty": b"",
}


@pytest.mark.parametrize("case", sorted(SMI_BAD))
def test_bad_smi_lines_are_counted(smi, case):
    src, tx = smi
    tx.send(b"ET_SPL 1000000 l 100 200\n")
    wait_until(src.latest, "the first sample")
    tx.send(SMI_BAD[case])
    received(src, 2)
    reason = case if not case.startswith("garbage") else "garbage"
    st = src.stats()
    assert st["dropped"][reason] == 1, st
    s = src.latest()
    assert (s.raw_x, s.raw_y, s.t_us) == (100.0, 200.0, 1_000_000)


def test_smi_start_and_stop_commands_reach_the_tracker():
    tracker = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    tracker.bind(("127.0.0.1", 0))
    tracker.settimeout(10.0)  # a deadline for each command, not a sleep
    src = G.UdpSource(format="smi", tracker=("127.0.0.1", tracker.getsockname()[1]))
    cmd, addr = tracker.recvfrom(1024)
    assert cmd == b"ET_STR\n"
    assert addr[1] == src.port  # sent from the receiving socket
    # The tracker streams to the address the command came from.
    tracker.sendto(b"ET_SPL 123456 r 640 360\n", addr)
    s = wait_until(src.latest, "a streamed sample")
    assert (s.raw_x, s.raw_y, s.t_us) == (640.0, 360.0, 123456)
    src.close()
    cmd, _ = tracker.recvfrom(1024)
    assert cmd == b"ET_EST\n"
    tracker.close()
