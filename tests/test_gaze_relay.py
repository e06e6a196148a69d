"""`rrm gaze relay`: LSL and Pupil gaze sent on as native datagrams, received here on a real
UDP socket and decoded from the documented layout; and `rrm view`'s use of it (the viewer
itself needs an X server: tests/test_view.py runs it; here, the argument translation and the
relay's start and stop around it)."""

import io
import math
import os
import socket
import subprocess
import sys
import threading
import time
import uuid

import pytest
import rrm.gaze
import rrm.viewer
from gaze_helpers import NATIVE, wait_until
from rrm import gaze_relay
from rrm.cli import main

FLAG_VALID, FLAG_NORMALISED = 1, 2


def receiver():
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.bind(("127.0.0.1", 0))
    rx.settimeout(10.0)  # a datagram that does not come within 10 s fails the test
    return rx


def decode(d):
    magic, version, flags, seq, reserved, t_us, x, y = NATIVE.unpack(d)
    assert (magic, version, reserved, len(d)) == (b"RRMG", 1, 0, 32)
    return {"flags": flags, "seq": seq, "t_us": t_us, "x": x, "y": y}


# ---- specs and the viewer's arguments ------------------------------------------------------


def test_specs():
    P = gaze_relay.parse_spec
    assert P("lsl:Tobii") == ("lsl", {"name": "Tobii"})
    assert P("lsl:") == ("lsl", {"name": None})
    kind, kw = P("lsl:pupil_capture,coords=normalised,y_up=1,channels=1:2,confidence=0")
    assert kw == {
        "name": "pupil_capture",
        "coords": "normalised",
        "y_up": True,
        "channels": (1, 2),
        "confidence_channel": 0,
    }
    assert P("lsl:,type=Gaze,channels=gx:gy")[1] == {
        "name": None,
        "type": "Gaze",
        "channels": ("gx", "gy"),
    }
    assert P("pupil:") == ("pupil", {"host": "127.0.0.1", "port": 50020})
    assert P("pupil:10.0.0.5:50021,topic=surfaces.Screen,min_confidence=0.8") == (
        "pupil",
        {"host": "10.0.0.5", "port": 50021, "topic": "surfaces.Screen", "min_confidence": 0.8},
    )
    for bad, match in [
        ("udp:5", "lsl:NAME"),
        ("lsl", "lsl:NAME"),
        ("lsl:x,colour=red", "unknown lsl option 'colour=red'"),
        ("lsl:x,y_up=maybe", "y_up: expected 0 or 1"),
        ("pupil:host:port", "needs a port number"),
        ("pupil:h:1,min_confidence=high", "min_confidence"),
    ]:
        with pytest.raises(ValueError, match=match):
            P(bad)
    assert gaze_relay.parse_target("udp:5555") == ("127.0.0.1", 5555)
    assert gaze_relay.parse_target("udp:10.1.2.3:9") == ("10.1.2.3", 9)
    for bad in ("udp:0", "tcp:5", "udp:x", "udp:70000"):
        with pytest.raises(ValueError, match="--to takes"):
            gaze_relay.parse_target(bad)


def test_the_viewer_gets_udp_on_a_free_port_for_lsl_and_pupil():
    argv = ["--scene", "whitted", "--gaze", "lsl:Tobii,coords=normalised", "--frames", "5"]
    out, relay = gaze_relay.relay_view_args(argv)
    port = int(out[3].removeprefix("udp:"))
    assert out[:3] == argv[:3] and out[4:] == argv[4:] and out[3] == f"udp:{port}"
    assert relay == [
        sys.executable,
        *("-m", "rrm", "gaze", "relay", "lsl:Tobii,coords=normalised"),
        *("--to", f"udp:127.0.0.1:{port}", "--parent", str(os.getpid())),
    ]
    # The port was free: the viewer binds it on every address.
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("0.0.0.0", port))
    out, relay = gaze_relay.relay_view_args(["--gaze=pupil:127.0.0.1:50020"])
    assert out[0].startswith("--gaze=udp:") and relay[5] == "pupil:127.0.0.1:50020"
    assert relay[7] == "udp:127.0.0.1:" + out[0].removeprefix("--gaze=udp:")
    for kept in (["--gaze", "mouse"], ["--gaze", "udp:5555"], ["--scene", "whitted"], []):
        assert gaze_relay.relay_view_args(kept) == (kept, None)
    with pytest.raises(ValueError, match="port number"):
        gaze_relay.relay_view_args(["--gaze", "pupil:h:p"])


def test_rrm_view_reports_a_relay_that_cannot_start(capsys):
    """No such stream: the relay gives up after its timeout and `rrm view` says why, before
    any window is opened (so this needs no X server)."""
    pytest.importorskip("pylsl", reason="needs pylsl: pip install 'rrm[lsl]'")
    name = f"rrm-none-{uuid.uuid4().hex[:8]}"
    assert main(["view", "--gaze", f"lsl:{name},timeout=0.3"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("rrm view: rrm gaze: error: no LSL stream"), err
    assert main(["view", "--gaze", "lsl:x,colour=red"]) == 2
    assert "unknown lsl option" in capsys.readouterr().err


def test_rrm_view_stops_the_relay_when_the_viewer_ends(monkeypatch, capsys):
    pylsl = pytest.importorskip("pylsl", reason="needs pylsl: pip install 'rrm[lsl]'")
    name = f"rrm-test-{uuid.uuid4().hex[:8]}"
    _keep = pylsl.StreamOutlet(pylsl.StreamInfo(name, "Gaze", 2, 0, pylsl.cf_float32, name))
    started, seen = [], []
    real_start = rrm.viewer._start_relay

    def start(cmd, err):
        p = real_start(cmd, err)
        started.append(p)
        return p

    def view_main(argv):  # stands in for the window: checks what it was given, then fails
        seen.append(list(argv))
        assert started and started[0].poll() is None, "the relay runs while the viewer does"
        raise rrm.DeviceError("no display")  # what the viewer raises without one

    monkeypatch.setattr(rrm.viewer, "_start_relay", start)
    monkeypatch.setattr(rrm._core, "view_main", view_main)
    status = rrm.viewer.run_view(["--scene", "whitted", "--gaze", f"lsl:{name}"])
    assert status == rrm.viewer.STATUS_DISPLAY
    assert "rrm view: no display" in capsys.readouterr().err
    (argv,) = seen
    port = int(argv[3].removeprefix("udp:"))
    assert started[0].args[7] == f"udp:127.0.0.1:{port}"
    assert started[0].poll() is not None, "the relay was stopped"


# ---- LSL through the relay -------------------------------------------------------------


def test_lsl_relay_sends_native_datagrams():
    pylsl = pytest.importorskip("pylsl", reason="needs pylsl: pip install 'rrm[lsl]'")
    name = f"rrm-test-{uuid.uuid4().hex[:8]}"
    out = pylsl.StreamOutlet(pylsl.StreamInfo(name, "Gaze", 2, 0, pylsl.cf_float32, name))
    rx = receiver()
    port = rx.getsockname()[1]
    relay = subprocess.Popen(
        [sys.executable, "-m", "rrm", "gaze", "relay", f"lsl:{name}", "--to", f"udp:{port}"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        # The relay's one line says its inlet is open: from then on every sample reaches it.
        assert relay.stdout.readline().strip() == f"relaying lsl:{name} -> udp:127.0.0.1:{port}"
        rows = [(100.0, 200.0), (101.5, 201.0), (math.nan, 0.0), (640.0, 360.0)]
        pushed = []
        for x, y in rows:
            t = pylsl.local_clock()
            out.push_sample([x, y], t)
            pushed.append(t)
        got = [decode(rx.recv(64)) for _ in rows]
    finally:
        relay.terminate()
        _, err = relay.communicate(timeout=30)
        rx.close()
    assert [g["seq"] for g in got] == [0, 1, 2, 3]
    assert [g["flags"] for g in got] == [FLAG_VALID, FLAG_VALID, 0, FLAG_VALID]
    assert [(g["x"], g["y"]) for g in got if g["flags"]] == [r for r in rows if r[0] == r[0]]
    # Stamps: the LSL timestamp on the relay's CLOCK_MONOTONIC, which on Linux is the LSL
    # clock the samples were stamped on: equal to within 1 ms (the time correction between
    # two processes of one machine, tens of microseconds, and float rounding).
    if sys.platform.startswith("linux"):
        for g, t in zip(got, pushed, strict=True):
            assert abs(g["t_us"] - t * 1e6) < 1_000, (g["t_us"], t)
    assert relay.returncode == 0, err
    assert "sent 4" in err.splitlines()[-1], err


def test_the_relayed_datagrams_drive_a_udp_source():
    """What the viewer does with them: a UdpSource (the viewer's receiver) accepts every one."""
    pylsl = pytest.importorskip("pylsl", reason="needs pylsl: pip install 'rrm[lsl]'")
    name = f"rrm-test-{uuid.uuid4().hex[:8]}"
    out = pylsl.StreamOutlet(pylsl.StreamInfo(name, "Gaze", 2, 0, pylsl.cf_float32, name))
    m = rrm.gaze.Mapping(tracker_size=(1920, 1080), render_size=(960, 540))
    stop, text = threading.Event(), io.StringIO()
    with rrm.gaze.UdpSource(port=0, mapping=m, stale_ms=10_000.0) as src:
        th = threading.Thread(
            target=gaze_relay.run_relay,
            args=(f"lsl:{name}", f"udp:{src.port}"),
            kwargs={"out": text, "stop": stop},
            daemon=True,
        )
        th.start()
        try:
            wait_until(lambda: text.getvalue().startswith("relaying"), "the relay to connect")
            t = pylsl.local_clock()
            for k in range(50):
                out.push_sample([960.0, 540.0 + k], t + k * 1e-3)
            st = wait_until(lambda: (s := src.stats())["accepted"] >= 50 and s, "50 samples")
        finally:
            stop.set()
            th.join()
    assert st["dropped_total"] == 0 and st["lost"] == 0, st
    assert (src.latest().raw_x, src.latest().raw_y) == pytest.approx((480.0, (540 + 49) / 2))


# ---- Pupil through the relay -------------------------------------------------------------


def test_pupil_relay_sends_normalised_datagrams():
    pytest.importorskip("zmq", reason="needs pyzmq: pip install 'rrm[pupil]'")
    pytest.importorskip("msgpack", reason="needs msgpack: pip install 'rrm[pupil]'")
    from test_gaze_pupil import FakePupil, joined

    p = FakePupil()
    rx = receiver()
    stop, text = threading.Event(), io.StringIO()
    result = {}

    def relay():
        result.update(
            gaze_relay.run_relay(
                f"pupil:127.0.0.1:{p.port},min_confidence=0.5",
                f"udp:{rx.getsockname()[1]}",
                out=text,
                stop=stop,
            )
        )

    th = threading.Thread(target=relay, daemon=True)
    th.start()
    try:
        wait_until(lambda: text.getvalue().startswith("relaying"), "the relay to connect")
        joined(p)
        p.gaze(0.25, 0.75)
        p.gaze(0.5, 0.5, conf=0.1)  # dropped: below 0.5
        p.send("gaze.3d.01.", None, raw=b"\xc1")  # counted, not sent
        p.gaze(0.75, 0.25)
        got = [decode(rx.recv(64)) for _ in range(2)]
    finally:
        stop.set()
        th.join()
        p.close()
        rx.close()
    assert [g["flags"] for g in got] == [FLAG_VALID | FLAG_NORMALISED] * 2
    assert [(g["x"], g["y"]) for g in got] == [(0.25, 0.25), (0.75, 0.75)]
    assert [g["seq"] for g in got] == [0, 1]
    assert result["sent"] == 2 and result["low_confidence"] == 1
    assert result["bad_messages"] == 1


def test_relay_cli_errors_are_one_line(capsys):
    pytest.importorskip("pylsl", reason="needs pylsl: pip install 'rrm[lsl]'")
    t0 = time.monotonic()
    name = f"rrm-none-{uuid.uuid4().hex[:8]}"
    assert main(["gaze", "relay", f"lsl:{name},timeout=0.2", "--to", "udp:9"]) == 2
    assert time.monotonic() - t0 < 5.0  # the 0.2 s timeout, on a loaded machine
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"rrm gaze: error: no LSL stream with name '{name}' found within 0.2 s"]
    assert main(["gaze", "relay", "lsl:x", "--to", "tcp:9"]) == 2
    assert "--to takes" in capsys.readouterr().err


def _ended(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] in ("Z", "X")  # a zombie has ended
    except FileNotFoundError:
        return True


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_a_relay_ends_with_the_process_that_started_it():
    """`rrm view` passes --parent: killed or not, a viewer leaves no relay behind."""
    pylsl = pytest.importorskip("pylsl", reason="needs pylsl: pip install 'rrm[lsl]'")
    name = f"rrm-test-{uuid.uuid4().hex[:8]}"
    _keep = pylsl.StreamOutlet(pylsl.StreamInfo(name, "Gaze", 2, 0, pylsl.cf_float32, name))
    code = (
        "import os, subprocess, sys\n"
        f"cmd = {gaze_relay.relay_command(f'lsl:{name}', 9)[:-2]!r}\n"
        "p = subprocess.Popen([*cmd, '--parent', str(os.getpid())], stdout=subprocess.PIPE,\n"
        "                     stderr=subprocess.DEVNULL, text=True)\n"
        "print(p.pid, p.stdout.readline().strip(), flush=True)\n"
    )  # ... and exits, leaving the relay running
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    pid, ready = p.stdout.split(" ", 1)
    assert ready.startswith("relaying"), p.stdout + p.stderr
    # The relay looks for its parent every 0.1 s.
    wait_until(lambda: _ended(int(pid)), "the relay to end with its parent")
