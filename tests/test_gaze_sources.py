"""Replay of a recording (the real one, and a generated one in its format), the renderer
following a source, the filter stage, and `rrm gaze send` driving a receiver from another
process. The `trace_file` fixture (conftest.py) gives both recordings."""

import subprocess
import sys
import time

import numpy as np
import pytest
import rrm
import rrm.gaze
from conftest import H, W, generated_recording
from gaze_helpers import Sender, pack, wait_until

G = rrm.gaze
REC_MAP = G.Mapping(tracker_size=(576, 304))
REC_GEOMETRY = dict(screen_size_m=(0.475, 0.2506), viewing_distance_m=0.753)


def reference_saccades(tr, size_px, screen_size_m, viewing_distance_m, threshold=100.0):
    """Saccade onsets by a plain I-VT: speed from a 4 ms central difference in degrees above
    `threshold` deg/s, onsets within 20 ms merged (the oracle for the filter's detector)."""
    mx = (tr["x"] / size_px[0] - 0.5) * screen_size_m[0]
    my = (tr["y"] / size_px[1] - 0.5) * screen_size_m[1]
    ax = np.degrees(np.arctan(mx / viewing_distance_m))
    ay = np.degrees(np.arctan(my / viewing_distance_m))
    sp = np.zeros_like(ax)
    sp[2:-2] = np.hypot(ax[4:] - ax[:-4], ay[4:] - ay[:-4]) / 0.004
    ok = tr["valid"].copy()
    ok[2:-2] &= tr["valid"][4:] & tr["valid"][:-4]
    on = np.flatnonzero(np.diff(((sp > threshold) & ok).astype(np.int8)) == 1)
    merged = [on[0]]
    for o in on[1:]:
        if o - merged[-1] > 20:
            merged.append(o)
    return len(merged)


def test_replay_of_a_recording(trace_file):
    tr = G.load_trace(trace_file)
    n = len(tr["t_us"])
    t0 = time.monotonic()
    src = G.ReplaySource(trace_file, speed=20.0, mapping=REC_MAP, **REC_GEOMETRY)
    assert src.samples == n
    seen = []
    while not src.done:
        s = src.latest()
        if s is not None:
            seen.append(s.t_us)
        assert time.monotonic() - t0 < 60, "replay did not finish"
        time.sleep(0.001)  # sampling the replay as a renderer would, not synchronising
    took = time.monotonic() - t0
    st = src.stats()
    assert (st["received"], st["accepted"]) == (n, n)
    assert st["invalid"] == int((~tr["valid"]).sum())
    # Polled about every millisecond over the replay's half a second: many distinct samples, or
    # the order check below would compare nothing.
    assert len(set(seen)) > 10, f"only {len(set(seen))} distinct samples seen during the replay"
    assert np.all(np.diff(seen) >= 0), "latest() went back in time"
    last = src.latest()
    rel = tr["t_us"] - tr["t_us"][0]
    assert last.t_us == rel[-1]
    i = np.flatnonzero(tr["valid"])[-1]
    assert (last.raw_x, last.raw_y) == (tr["x"][i], tr["y"][i])
    # Paced by the file's clock: T s of trace cannot play in less than T / 20 s.
    assert took >= rel[-1] / 1e6 / 20 * 0.99
    # Saccades: against an independent velocity-threshold count on the raw trace.
    n_ref = reference_saccades(tr, (576, 304), **REC_GEOMETRY)
    assert abs(st["saccades"] - n_ref) <= 0.2 * n_ref + 2, (st["saccades"], n_ref)
    src.close()


def test_replay_loops_and_closes(trace_file):
    src = G.ReplaySource(trace_file, speed=50.0, loop=True, mapping=REC_MAP)
    n = src.samples
    wait_until(lambda: src.stats()["accepted"] > n + 10, "the second lap", 60)
    assert not src.done
    # Timestamps keep increasing across laps (both recordings last more than 8 s).
    assert src.latest().t_us > 8_000_000
    src.close()
    assert not src.running


def test_replay_bad_arguments(tmp_path):
    with pytest.raises(ValueError, match="speed"):
        G.ReplaySource(generated_recording(tmp_path / "ok.csv"), speed=0.0)
    with pytest.raises(ValueError, match="cannot read"):
        G.ReplaySource(tmp_path / "none.csv")
    p = tmp_path / "empty.csv"
    p.write_text("t_ms,x,y\n")
    with pytest.raises(ValueError, match="empty.csv: no gaze samples in this csv file"):
        G.ReplaySource(p)


def small_source(**kw):
    m = G.Mapping(tracker_size=(1920, 1080), render_size=(W, H))
    return G.UdpSource(mapping=m, **kw)


def test_renderer_follows_the_source_and_holds_when_stale(device):
    r = rrm.Renderer(rrm.scenes.whitted(0), W, H, device=device)
    src = small_source(stale_ms=500.0)  # long enough that a stalled test is not stale
    tx = Sender(src.port)
    r.attach_gaze(src)
    r.set_gaze(3.0, 4.0)
    r.step(readback=False)
    assert r.gaze == (3.0, 4.0)  # nothing received yet: the gaze is left alone
    tx.send(pack(1, 1_000_000, 960.0, 540.0))
    wait_until(src.latest, "a sample")
    r.step(readback=False)
    gx, gy = r.gaze
    assert gx == pytest.approx(W / 2, abs=1e-3) and gy == pytest.approx(H / 2, abs=1e-3)
    # The fovea was traced there: every pixel within the fovea's rectangle was refreshed.
    age = r.last_refresh()
    assert (age[H // 2 - 2 : H // 2 + 2, W // 2 - 2 : W // 2 + 2] == r.frame - 1).all()
    # A blink (invalid sample) holds the position.
    tx.send(pack(2, 1_001_000, 0.0, 0.0, flags=0))
    wait_until(lambda: src.latest().seq == 2, "the invalid sample")
    r.step(readback=False)
    assert r.gaze == (gx, gy)
    # Stale: the renderer stops applying the source, so the fovea holds (or follows set_gaze).
    wait_until(lambda: src.stale, "staleness")
    r.set_gaze(10.0, 20.0)
    r.step(readback=False)
    assert r.gaze == (10.0, 20.0)
    # A jump (a saccade) is followed at once, unfiltered.
    tx.send(pack(3, 1_200_000, 1920.0 * 0.25, 1080.0 * 0.75))
    wait_until(lambda: src.latest().seq == 3, "the jump")
    r.step(readback=False)
    assert r.gaze == pytest.approx((W * 0.25, H * 0.75), abs=1e-3)
    r.attach_gaze(None)
    r.set_gaze(1.0, 1.0)
    r.step(readback=False)
    assert r.gaze == (1.0, 1.0)
    tx.close()
    src.close()


def test_attach_gaze_rejects_mismatches(device):
    r = rrm.Renderer(rrm.scenes.whitted(0), W, H, device=device)
    with G.UdpSource() as src:  # maps to 1920x1080
        with pytest.raises(ValueError, match="render_size"):
            r.attach_gaze(src)
    with pytest.raises(TypeError, match="gaze source"):
        r.attach_gaze("not a source")


def test_filter_smooths_fixations_and_detects_saccades():
    tr = G.synthetic_trace(20.0, 1000.0, seed=5)
    truth = tr["saccade"].astype(np.int8)
    n_true = int((np.diff(truth) == 1).sum())
    filtered = {}
    for name, cfg in [("on", G.FilterConfig()), ("off", G.FilterConfig(enabled=False))]:
        src = G.PushSource(filter=cfg, check_clock=False)
        xs = []
        for t, x, y in zip(tr["t_us"], tr["x"], tr["y"], strict=True):
            assert src.push(float(x), float(y), int(t))
            xs.append(src.latest().x)
        filtered[name] = np.array(xs)
        if name == "on":
            st = src.stats()
            # Every true saccade found, and few false alarms (tolerance for drift bursts).
            assert n_true * 0.9 <= st["saccades"] <= n_true * 1.1, (st["saccades"], n_true)
    fix = truth == 0
    # Jitter: sample-to-sample motion during fixations, filtered against raw.
    d_on = np.abs(np.diff(filtered["on"]))[fix[1:] & fix[:-1]]
    d_off = np.abs(np.diff(filtered["off"]))[fix[1:] & fix[:-1]]
    assert np.median(d_on) < 0.25 * np.median(d_off), (np.median(d_on), np.median(d_off))
    np.testing.assert_allclose(filtered["off"], tr["x"], atol=1e-6)


def test_one_euro_filter_object(rng):
    f = G.OneEuroFilter(min_cutoff=1.0, beta=0.0, d_cutoff=1.0)
    t = np.arange(2000) / 1000.0
    x = rng.normal(0.0, 1.0, len(t))
    y = f.filter(t, x)
    # At 1 Hz and 1 kHz a first-order low-pass keeps ~sqrt(2 pi fc dt / 2) = 0.056 of the sd.
    assert np.std(y[500:]) < 0.1 * np.std(x[500:])
    f.reset()
    assert f(0.0, 5.0) == 5.0  # restarts from the first value
    with pytest.raises(ValueError, match="min_cutoff"):
        G.OneEuroFilter(min_cutoff=0.0)
    with pytest.raises(ValueError, match="beta"):
        G.FilterConfig(beta=-1.0)
    with pytest.raises(ValueError, match="finite"):
        f(float("nan"), 1.0)
    assert G.FilterConfig(beta=0.5).as_dict()["beta"] == 0.5


def test_push_source_drops_like_the_wire():
    src = G.PushSource()
    assert src.push(10.0, 10.0, 1000, seq=1)
    assert not src.push(float("nan"), 10.0, 2000, seq=2)
    assert not src.push(10.0, 10.0, 3000, seq=1)
    st = src.stats()
    assert st["dropped"]["non_finite"] == 1 and st["dropped"]["duplicate"] == 1
    with pytest.raises(TypeError, match="descriptor"):
        src.push_report(b"\x10\x00")


def run_cli(*args, timeout=60):
    return subprocess.run(
        [sys.executable, "-m", "rrm", "gaze", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


@pytest.mark.parametrize("fmt", ["native", "smi"])
def test_cli_send_synthetic_drives_a_receiver(fmt):
    with G.UdpSource(format=fmt) as src:
        p = run_cli(
            "send",
            "--format",
            fmt,
            "--port",
            str(src.port),
            "--synthetic",
            "--rate",
            "500",
            "--duration",
            "0.4",
        )
        assert p.returncode == 0, p.stderr
        assert "sent 200" in p.stdout
        st = wait_until(lambda: (s := src.stats())["accepted"] >= 200 and s, "200 samples")
        assert st["dropped_total"] == 0, st
        assert 0 <= src.latest().raw_x < 1920


def test_cli_send_recording(trace_file):
    with G.UdpSource(format="native", mapping=REC_MAP) as src:
        p = run_cli(
            "send", "--port", str(src.port), "--trace", str(trace_file), "--duration", "0.3"
        )
        assert p.returncode == 0, p.stderr
        wait_until(lambda: src.stats()["accepted"] >= 300, "300 samples")
        assert src.stats()["dropped_total"] == 0


def test_cli_send_bad_arguments():
    p = run_cli("send", "--port", "0", "--synthetic")
    assert p.returncode == 2 and "port" in p.stderr
    p = run_cli("send", "--port", "5000", "--trace", "/no/such.csv")
    assert p.returncode == 2 and "cannot read" in p.stderr
