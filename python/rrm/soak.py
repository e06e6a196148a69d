"""A soak run (`python -m rrm.soak`, `make soak`): the viewer for a long while (10 minutes by
default) at 640x360 on `bunny-rain` with perceptual physics, fed a 1 kHz gaze stream and
50,000 junk datagrams a second on the same UDP port, both from a sender process. It reports
the viewer's resident memory over time (and its growth after the warm-up), frame-time
percentiles, every datagram sent and what became of it (dropped by the kernel's socket
buffer, or received and then accepted, ignored or dropped by reason) and any error. A
benchmark, not a test: nothing here fails a build; ``--check`` makes the exit status say
whether the issue's bounds held.

The junk is every way a native datagram can be wrong (`JUNK`, each with the drop reason the
viewer must count it under); duplicates and out-of-order datagrams repeat or precede the
gaze sample just sent, so they are refused for what they are, not for their bytes."""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing as mp
import os
import socket
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from . import gaze, gaze_relay
from .xvfb import Xvfb

SIZE = (640, 360)
SCENE = "bunny-rain"
MINUTES = 10.0
GAZE_HZ = 1000
JUNK_HZ = 50_000
# The first minute is the warm-up (pipelines, caches, the balls' first fall): memory growth
# and frame times are judged after it.
WARMUP_S = 60.0
# The bounds: resident memory grows at most this much after the warm-up, and the 99th
# percentile frame is at most this many medians.
RSS_GROWTH_MB = 5.0
P99_OVER_MEDIAN = 3.0
# How often memory and the socket's kernel counters are read, and progress printed.
SAMPLE_S = 1.0
PROGRESS_S = 30.0
# Bounded waits: the viewer's first frame (pipelines on lavapipe), its exit after --seconds.
FIRST_FRAME_S = 180.0
# The sender stops this long before the viewer's end, so everything it sent is read first.
SENDER_MARGIN_S = 5.0
EXIT_S = 120.0

# The native datagram's fields as the junk reads them from the sample just sent (the layout of
# rrm_core::gaze::native; the samples themselves come from its encoder, gaze.native_datagram).
NATIVE = struct.Struct("<4sHHIIQff")  # magic, version, flags, seq, reserved, t_us, x, y

# Junk kind -> the drop reason the viewer counts it under (rrm_core::gaze::DropReason).
JUNK = {
    "empty": "empty",
    "random": "bad_magic",
    "truncated": "truncated",
    "oversized": "oversized",
    "bad_version": "bad_version",
    "bad_flags": "bad_flags",
    "non_finite": "non_finite",
    "out_of_range": "out_of_range",
    "bad_timestamp": "bad_timestamp",
    "duplicate": "duplicate",
    "out_of_order": "out_of_order",
}


def junk(kind: str, last: bytes, rng: np.random.Generator) -> bytes:
    """One datagram of `kind` (a key of JUNK), made from `last`, the gaze datagram just sent."""
    _, _, flags, seq, _, t_us, x, y = NATIVE.unpack(last)

    def sample(seq: int, t_us: int, x: float) -> bytes:
        return gaze.native_datagram(seq & 0xFFFFFFFF, t_us, x, y)

    if kind == "empty":
        return b""
    if kind == "random":
        n = int(rng.integers(4, 200))
        b = bytearray(rng.integers(0, 256, n, dtype=np.uint8).tobytes())
        if b[:4] == b"RRMG":
            b[0] ^= 0xFF
        return bytes(b)
    if kind == "truncated":
        return last[: int(rng.integers(4, NATIVE.size))]
    if kind == "oversized":
        return last + bytes(int(rng.integers(1, 100)))
    if kind == "bad_version":
        return last[:4] + struct.pack("<H", 2) + last[6:]
    if kind == "bad_flags":
        return last[:6] + struct.pack("<H", flags | 0x80) + last[8:]
    if kind == "non_finite":
        return sample(seq + 1, t_us, math.nan)
    if kind == "out_of_range":
        return sample(seq + 1, t_us, 1e7)
    if kind == "bad_timestamp":
        return sample(seq + 1, 1 << 63, x)
    if kind == "duplicate":
        return last
    if kind == "out_of_order":
        return sample(seq - 1, t_us, x)
    raise ValueError(f"unknown junk kind '{kind}'; one of {', '.join(JUNK)}")


def send(
    port: int,
    until: float,
    gaze_hz: int,
    junk_hz: int,
    size: tuple[int, int],
    seed: int,
    out: mp.Queue,
) -> None:
    """The sender process: per gaze tick one gaze sample (a looped synthetic trace in tracker
    pixels) and junk_hz / gaze_hz junk datagrams of the kinds in turn, until `until` on
    time.monotonic() (CLOCK_MONOTONIC, the same clock in every process); puts what it sent."""
    rng = np.random.default_rng(seed)
    tr = gaze.synthetic_trace(60.0, gaze_hz, width=size[0], height=size[1], seed=seed)
    xs, ys = tr["x"].astype(np.float32), tr["y"].astype(np.float32)
    kinds = list(JUNK)
    per_tick = junk_hz / gaze_hz
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    addr = ("127.0.0.1", port)
    sent = {"gaze": 0, **{k: 0 for k in kinds}}
    errors = 0
    junk_due = 0.0
    k = 0
    # A deadline rather than a duration: the process may take seconds to start on a loaded
    # machine, and it must still stop before the viewer does.
    seconds = until - time.monotonic()
    start = time.perf_counter()
    tick = 0
    while True:
        now = time.perf_counter() - start
        if now >= seconds:
            break
        due = int(now * gaze_hz) + 1
        while tick < due:
            i = tick % len(xs)
            t_us = time.monotonic_ns() // 1000
            last = gaze.native_datagram(tick + 1, t_us, float(xs[i]), float(ys[i]))
            try:
                sock.sendto(last, addr)
                sent["gaze"] += 1
            except OSError:
                errors += 1
            junk_due += per_tick
            while junk_due >= 1.0:
                kind = kinds[k % len(kinds)]
                k += 1
                junk_due -= 1.0
                try:
                    sock.sendto(junk(kind, last, rng), addr)
                    sent[kind] += 1
                except OSError:
                    errors += 1
            tick += 1
        # Pacing to the gaze clock (not synchronisation): sleep to the next tick.
        delay = (tick / gaze_hz) - (time.perf_counter() - start)
        if delay > 0:
            time.sleep(delay)
    sock.close()
    out.put({"sent": sent, "send_errors": errors, "seconds": time.perf_counter() - start})


def rss_mb(pid: int) -> float | None:
    """Resident memory of `pid` (VmRSS), MB; None once it has gone."""
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        return None
    return None


def udp_socket_counters(port: int) -> dict[str, int] | None:
    """The kernel's receive queue (bytes) and drop count of the UDP socket bound to `port`
    (/proc/net/udp): datagrams the socket buffer had no room for never reach the viewer."""
    want = f":{port:04X}"
    try:
        with open("/proc/net/udp") as f:
            next(f)
            for line in f:
                cols = line.split()
                if cols[1].endswith(want):
                    rx_queue = int(cols[4].split(":")[1], 16)
                    return {"rx_queue": rx_queue, "drops": int(cols[-1])}
    except OSError:
        return None
    return None


class Display:
    """DISPLAY if there is one, else a private Xvfb."""

    def __init__(self) -> None:
        self.xvfb = None
        self.env = dict(os.environ)
        if os.environ.get("DISPLAY"):
            return
        try:
            self.xvfb = Xvfb()
        except RuntimeError as e:
            raise RuntimeError(f"the soak needs a display: {e}") from None
        self.env = self.xvfb.env()

    def close(self) -> None:
        if self.xvfb is not None:
            self.xvfb.close()
            self.xvfb = None


def _records(path: Path) -> list[dict]:
    out = []
    if not path.exists():
        return out
    for line in path.read_text().splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            break  # a line being written
    return out


def _wait(pred, what: str, timeout_s: float, viewer: subprocess.Popen) -> None:
    deadline = time.monotonic() + timeout_s
    while not pred():
        if viewer.poll() is not None:
            raise RuntimeError(f"the viewer exited with {viewer.returncode} waiting for {what}")
        if time.monotonic() > deadline:
            raise RuntimeError(f"timed out after {timeout_s} s waiting for {what}")
        time.sleep(0.05)  # polling, not synchronisation: the condition decides


def run(
    out: Path,
    minutes: float = MINUTES,
    size: tuple[int, int] = SIZE,
    scene: str = SCENE,
    gaze_hz: int = GAZE_HZ,
    junk_hz: int = JUNK_HZ,
    warmup_s: float = WARMUP_S,
    seed: int = 0,
    quiet: bool = False,
) -> dict:
    """Runs the soak and returns its report (also written to out/soak.json)."""
    if minutes <= 0 or gaze_hz <= 0 or junk_hz < 0:
        raise ValueError("minutes and the gaze rate must be positive, the junk rate not negative")
    seconds = minutes * 60.0
    if warmup_s >= seconds:
        raise ValueError(f"the warm-up ({warmup_s} s) must be shorter than the run ({seconds} s)")
    out.mkdir(parents=True, exist_ok=True)
    log, summary_path = out / "frames.jsonl", out / "summary.json"
    for p in (log, summary_path):
        p.unlink(missing_ok=True)
    port = gaze_relay.free_udp_port()
    say = (lambda *a: None) if quiet else (lambda *a: print(*a, flush=True))
    cmd = [sys.executable, "-m", "rrm", "view", "--scene", scene, "--physics", "perceptual"]
    cmd += ["--size", f"{size[0]}x{size[1]}", "--gaze", f"udp:{port}", "--present", "immediate"]
    cmd += ["--seconds", str(seconds), "--stats-json", str(log)]
    cmd += ["--summary-json", str(summary_path)]
    display = Display()
    err = tempfile.TemporaryFile("w+")
    started = time.monotonic()
    viewer = subprocess.Popen(cmd, env=display.env, stdout=subprocess.DEVNULL, stderr=err)
    sender = None
    try:
        say(f"soak: {' '.join(cmd[1:])}")
        first = lambda: log.exists() and log.stat().st_size > 0  # noqa: E731
        _wait(first, "the first frame", FIRST_FRAME_S, viewer)
        t0 = time.monotonic()
        q: mp.Queue = mp.get_context("spawn").Queue()
        # The sender stops a little before the viewer, so everything it sent is read before
        # the socket closes. The viewer's --seconds run from its start, and its first frame can
        # take seconds (pipelines, a mesh's physics levels built on a cold cache).
        send_s = seconds - SENDER_MARGIN_S - (t0 - started)
        if send_s < 1.0:
            raise RuntimeError(
                f"soak: the viewer took {t0 - started:.1f} s to its first frame, which leaves "
                f"no time to send in a {seconds:g} s run: make the run longer"
            )
        sender = mp.get_context("spawn").Process(
            target=send, args=(port, t0 + send_s, gaze_hz, junk_hz, size, seed, q), daemon=True
        )
        sender.start()
        say(f"soak: {gaze_hz} gaze + {junk_hz} junk datagrams/s to udp:{port} for {send_s:.0f} s")
        rss: list[tuple[float, float]] = []
        kernel = udp_socket_counters(port)
        next_progress = PROGRESS_S
        while sender.is_alive() and viewer.poll() is None:
            t = time.monotonic() - t0
            m = rss_mb(viewer.pid)
            if m is not None:
                rss.append((t, m))
            kernel = udp_socket_counters(port) or kernel
            if t >= next_progress:
                next_progress += PROGRESS_S
                say(f"soak: {t / 60:5.1f} / {minutes:g} min, RSS {m or 0:.1f} MB")
            time.sleep(SAMPLE_S)  # sampling interval, not synchronisation
        if sender.is_alive():  # the viewer ended first: what the sender sent is unknown
            sender.terminate()
            sent = {"sent": {"gaze": 0, **{k: 0 for k in JUNK}}, "send_errors": 0, "seconds": 0}
        else:
            sent = q.get(timeout=30.0)
        sender.join(10.0)
        # Once the sender is done, the socket's queue drains; then its drop count is final.
        if viewer.poll() is None:
            _wait(
                lambda: (udp_socket_counters(port) or {"rx_queue": 0})["rx_queue"] == 0,
                "the socket's queue to drain",
                EXIT_S,
                viewer,
            )
            kernel = udp_socket_counters(port) or kernel
        status = viewer.wait(timeout=seconds + EXIT_S)
    finally:
        if sender is not None and sender.is_alive():
            sender.terminate()
        if viewer.poll() is None:
            viewer.kill()
            viewer.wait()
        display.close()
    err.seek(0)
    stderr = [ln for ln in err.read().splitlines() if ln.strip()]
    err.close()
    summary = json.loads(summary_path.read_text()) if summary_path.exists() else None
    report = summarise(rss, _records(log), summary, sent, kernel, status, stderr, warmup_s)
    report["config"] = {
        "minutes": minutes,
        "size": list(size),
        "scene": scene,
        "gaze_hz": gaze_hz,
        "junk_hz": junk_hz,
        "warmup_s": warmup_s,
        "command": cmd[1:],
    }
    (out / "soak.json").write_text(json.dumps(report, indent=1) + "\n")
    if not quiet:
        print(table(report))
    return report


def _pct(v: np.ndarray, q: float) -> float:
    return float(np.percentile(v, q)) if len(v) else float("nan")


def summarise(
    rss: list[tuple[float, float]],
    frames: list[dict],
    summary: dict | None,
    sent: dict,
    kernel: dict | None,
    status: int,
    stderr: list[str],
    warmup_s: float,
) -> dict:
    """The report from what was measured: memory after the warm-up, frame times after it, the
    datagrams' accounts, errors; `bounds` says which of the issue's held."""
    after = [m for t, m in rss if t >= warmup_s]
    at_warmup = after[0] if after else float("nan")
    memory = {
        "samples": [[round(t, 1), round(m, 2)] for t, m in rss],
        "warmup_mb": at_warmup,
        "end_mb": after[-1] if after else float("nan"),
        "max_after_warmup_mb": max(after) if after else float("nan"),
        "growth_mb": (max(after) - at_warmup) if after else float("nan"),
    }
    # Frames: skip those of the warm-up by their own clock (the sum of frame times).
    ft = np.array([r["frame_ms"] for r in frames], dtype=float)
    elapsed = np.cumsum(ft) / 1e3
    kept = ft[elapsed >= warmup_s]
    late = [r for r, e in zip(frames, elapsed, strict=True) if e >= warmup_s]
    phys = np.array([r["physics_ms"] for r in late if r["physics_ms"]], dtype=float)
    times = {
        "frames": len(frames),
        "kept": len(kept),
        "median_ms": _pct(kept, 50),
        "p90_ms": _pct(kept, 90),
        "p99_ms": _pct(kept, 99),
        "p999_ms": _pct(kept, 99.9),
        "max_ms": float(kept.max()) if len(kept) else float("nan"),
        "physics_median_ms": _pct(phys, 50),
        "coarse_bodies_median": _pct(
            np.array([r["coarse_bodies"] or 0 for r in frames], dtype=float), 50
        ),
    }
    times["p99_over_median"] = times["p99_ms"] / times["median_ms"] if len(kept) else math.nan
    g = (summary or {}).get("gaze", {})
    sent_total = sum(sent["sent"].values())
    kernel_drops = (kernel or {}).get("drops", 0)
    dropped = g.get("dropped", {})
    expected = {reason: 0 for reason in dropped}
    for kind, reason in JUNK.items():
        expected[reason] = expected.get(reason, 0) + sent["sent"][kind]
    accounts = {
        "sent": sent["sent"],
        "sent_total": sent_total,
        "send_errors": sent["send_errors"],
        "send_seconds": sent["seconds"] or math.nan,
        "kernel_drops": kernel_drops,
        "received": g.get("received", 0),
        "accepted": g.get("accepted", 0),
        "ignored": g.get("ignored", 0),
        "invalid": g.get("invalid", 0),
        "lost": g.get("lost", 0),
        "saccades": g.get("saccades", 0),
        "dropped": dropped,
        "expected_by_reason": expected,
        "counters": g.get("counters", {}),
        # Every datagram sent is either dropped by the kernel or received by the viewer, and
        # every one received is accepted, ignored or dropped for a reason.
        "sent_minus_received_and_kernel_drops": sent_total - g.get("received", 0) - kernel_drops,
        "received_minus_outcomes": g.get("received", 0)
        - g.get("accepted", 0)
        - g.get("ignored", 0)
        - sum(dropped.values()),
    }
    errors = {
        "status": status,
        "summary_error": (summary or {}).get("error"),
        "summary_missing": summary is None,
        "stderr": stderr[-20:],
    }
    bounds = {
        "rss_growth": memory["growth_mb"] <= RSS_GROWTH_MB,
        "p99_over_median": times["p99_over_median"] <= P99_OVER_MEDIAN,
        "all_accounted": accounts["sent_minus_received_and_kernel_drops"] == 0
        and accounts["received_minus_outcomes"] == 0,
        "no_error": status == 0 and summary is not None and not errors["summary_error"],
    }
    return {"memory": memory, "frames": times, "gaze": accounts, "errors": errors, "bounds": bounds}


def table(r: dict) -> str:
    m, f, g, e, b = r["memory"], r["frames"], r["gaze"], r["errors"], r["bounds"]
    ok = {True: "within", False: "OUTSIDE"}
    lines = [
        "",
        "memory (RSS, MB): after warm-up {:.1f}, max {:.1f}, end {:.1f}: growth {:.2f} MB "
        "({} the {:g} MB bound)".format(
            m["warmup_mb"],
            m["max_after_warmup_mb"],
            m["end_mb"],
            m["growth_mb"],
            ok[b["rss_growth"]],
            RSS_GROWTH_MB,
        ),
    ]
    per_min: dict[int, float] = {}
    for t, mb in m["samples"]:
        per_min[int(t // 60)] = mb
    lines.append("  by minute: " + ", ".join(f"{k + 1}: {v:.1f}" for k, v in per_min.items()))
    lines.append(
        "frames: {} ({} after warm-up); frame ms median {:.2f}, p90 {:.2f}, p99 {:.2f}, "
        "p99.9 {:.2f}, max {:.2f}; p99/median {:.2f} ({} the {:g}x bound); physics median "
        "{:.3f} ms".format(
            f["frames"],
            f["kept"],
            f["median_ms"],
            f["p90_ms"],
            f["p99_ms"],
            f["p999_ms"],
            f["max_ms"],
            f["p99_over_median"],
            ok[b["p99_over_median"]],
            P99_OVER_MEDIAN,
            f["physics_median_ms"],
        )
    )
    secs = g["send_seconds"]
    lines.append(
        "gaze: sent {:,} in {:.0f} s ({:,.0f}/s: {:,} samples, {:,} junk), {:,} dropped by the "
        "kernel (socket buffer full), {:,} received".format(
            g["sent_total"],
            secs,
            g["sent_total"] / secs,
            g["sent"]["gaze"],
            g["sent_total"] - g["sent"]["gaze"],
            g["kernel_drops"],
            g["received"],
        )
    )
    lines.append(
        "  received: {:,} accepted ({:,} samples lost on the way by sequence), {:,} ignored, "
        "{:,} dropped".format(g["accepted"], g["lost"], g["ignored"], sum(g["dropped"].values()))
    )
    lines.append("  dropped by reason (sent as that kind):")
    for reason, n in g["dropped"].items():
        lines.append(f"    {reason:14s} {n:>10,}  ({g['expected_by_reason'].get(reason, 0):,})")
    lines.append(
        "  accounted: sent - received - kernel drops = {}, received - outcomes = {} ({})".format(
            g["sent_minus_received_and_kernel_drops"],
            g["received_minus_outcomes"],
            "all accounted for" if b["all_accounted"] else "NOT all accounted for",
        )
    )
    lines.append(
        "errors: exit status {}, summary error {}, stderr lines {}".format(
            e["status"], e["summary_error"], len(e["stderr"])
        )
    )
    lines.extend(f"  {ln}" for ln in e["stderr"])
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rrm.soak", description=__doc__.split("\n\n")[0])
    ap.add_argument("--minutes", type=float, default=MINUTES)
    ap.add_argument("--size", default=f"{SIZE[0]}x{SIZE[1]}", help="render size WxH")
    ap.add_argument("--scene", default=SCENE)
    ap.add_argument("--gaze-hz", type=int, default=GAZE_HZ)
    ap.add_argument("--junk-hz", type=int, default=JUNK_HZ)
    ap.add_argument("--warmup-s", type=float, default=WARMUP_S)
    ap.add_argument("--out", type=Path, default=Path("soak-out"), help="folder for the logs")
    ap.add_argument(
        "--check", action="store_true", help="exit 1 when a bound of the issue did not hold"
    )
    a = ap.parse_args(argv)
    try:
        w, h = (int(v) for v in a.size.lower().split("x"))
        r = run(a.out, a.minutes, (w, h), a.scene, a.gaze_hz, a.junk_hz, a.warmup_s)
    except (ValueError, RuntimeError) as e:
        print(f"rrm.soak: {e}", file=sys.stderr)
        return 2
    print(f"report: {a.out / 'soak.json'}")
    return 1 if a.check and not all(r["bounds"].values()) else 0


if __name__ == "__main__":
    sys.exit(main())
