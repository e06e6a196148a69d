"""Helpers for the live-view tests: a private Xvfb display, the viewer as a child process, its
stats log, and X11 input (xdotool, and a WM_DELETE_WINDOW close sent through Xlib)."""

from __future__ import annotations

import ctypes
import ctypes.util
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import rrm.xvfb
from gaze_helpers import wait_until

# Xvfb's screen: room for the test windows (panel + image) and the README screenshot.
SCREEN = "1600x1000x24"
# Bounded waits: a window manager's start, the viewer's first frame (window, Vulkan device,
# pipelines on lavapipe with two other builds on the machine), a condition in the log.
WM_START_S = 20.0
FIRST_FRAME_S = 120.0
CONDITION_S = 60.0


def missing_tools(*extra: str) -> list[str]:
    return [t for t in ("Xvfb", "xdotool", *extra) if shutil.which(t) is None]


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of process `pid` so far (/proc/PID/stat fields 14 and 15)."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


class Xvfb(rrm.xvfb.Xvfb):
    """An X server on a free display number, with room for the test windows; a window manager
    on request."""

    def __init__(self) -> None:
        super().__init__(SCREEN)
        self._wm: list[subprocess.Popen] = []

    def close(self) -> None:
        for wm in self._wm:
            wm.terminate()
            wm.wait(timeout=10)
        super().close()

    def start_wm(self, tmp: Path) -> None:
        """Openbox on this display: fullscreen and minimising are requests to a window manager
        (EWMH), which bare Xvfb has none of. Returns once openbox has started (it runs its
        --startup command after taking the screen)."""
        ready = tmp / "openbox-ready"
        self._wm.append(
            subprocess.Popen(
                ["openbox", "--startup", f"touch {ready}"],
                env=self.env(),
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        )
        wait_until(lambda: ready.exists(), "openbox to start", WM_START_S)


def viewer_cmd(*args: str) -> list[str]:
    """The pip-installed viewer: `rrm view`, the Rust viewer inside the extension."""
    return [sys.executable, "-m", "rrm", "view", *args]


class Viewer:
    """The viewer on `xvfb`, with its stats log in `tmp`."""

    def __init__(self, xvfb: Xvfb, tmp: Path, *args: str, **env: str) -> None:
        self.xvfb = xvfb
        self.log = tmp / "stats.jsonl"
        self.cmd = viewer_cmd(*args, "--stats-json", str(self.log), "--device", "cpu")
        self.proc = subprocess.Popen(
            self.cmd, env=xvfb.env(**env), stdout=subprocess.PIPE, stderr=subprocess.PIPE
        )
        self._seen = 0

    def records(self) -> list[dict]:
        if not self.log.exists():
            return []
        lines = self.log.read_text().splitlines()
        # The viewer flushes whole lines; a line being written may be cut, so ignore a partial tail.
        out = []
        for ln in lines:
            try:
                out.append(json.loads(ln))
            except json.JSONDecodeError:
                break
        return out

    def wait_record(self, pred, what: str, timeout_s: float = CONDITION_S) -> dict:
        """The first new record for which `pred` holds; each record is offered to `pred` once."""

        def check():
            self.assert_running()
            rs = self.records()
            while self._seen < len(rs):
                r = rs[self._seen]
                self._seen += 1
                if pred(r):
                    return r
            return None

        return wait_until(check, what, timeout_s)

    def wait_log(self, find, what: str, timeout_s: float = FIRST_FRAME_S + CONDITION_S):
        """For a run without --frames: polls the whole log until `find(records)` returns
        something truthy, and returns it. Wall-clock events (a replayed trace's saccades) come
        after however many frames they take, not within a fixed count."""

        def check():
            self.assert_running()
            return find(self.records())

        return wait_until(check, what, timeout_s)

    def assert_running(self) -> None:
        if self.proc.poll() is not None:
            _, err = self.proc.communicate()
            raise AssertionError(f"the viewer exited with {self.proc.returncode}: {err.decode()}")

    def window(self) -> str:
        out = subprocess.run(
            ["xdotool", "search", "--sync", "--onlyvisible", "--name", "^rrm$"],
            env=self.xvfb.env(),
            capture_output=True,
            text=True,
            timeout=FIRST_FRAME_S,
        )
        ids = out.stdout.split()
        assert ids, f"no rrm window: {out.stderr}"
        return ids[0]

    def window_origin(self, wid: str) -> tuple[int, int]:
        out = subprocess.run(
            ["xdotool", "getwindowgeometry", "--shell", wid],
            env=self.xvfb.env(),
            capture_output=True,
            text=True,
            check=True,
        ).stdout
        kv = dict(line.split("=", 1) for line in out.split())
        return int(kv["X"]), int(kv["Y"])

    def xdotool(self, *args: str) -> None:
        subprocess.run(["xdotool", *args], env=self.xvfb.env(), check=True, timeout=30)

    def wait_exit(self, timeout_s: float = CONDITION_S) -> tuple[int, str]:
        try:
            _, err = self.proc.communicate(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            raise
        return self.proc.returncode, err.decode()

    def run_to_end(self) -> list[dict]:
        """For a run with --frames: waits for it to end, asserts status 0, returns its log."""
        try:
            code, err = self.wait_exit(FIRST_FRAME_S + CONDITION_S)
        finally:
            self.kill()
        assert code == 0, err
        return self.records()

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()


def close_window(display: str, wid: int) -> None:
    """What a window manager's close button does: a WM_DELETE_WINDOW client message."""

    class XClientMessageEvent(ctypes.Structure):
        _fields_ = [
            ("type", ctypes.c_int),
            ("serial", ctypes.c_ulong),
            ("send_event", ctypes.c_int),
            ("display", ctypes.c_void_p),
            ("window", ctypes.c_ulong),
            ("message_type", ctypes.c_ulong),
            ("format", ctypes.c_int),
            ("data", ctypes.c_long * 5),
        ]

    class XEvent(ctypes.Union):
        _fields_ = [("xclient", XClientMessageEvent), ("pad", ctypes.c_long * 24)]

    x = ctypes.CDLL(ctypes.util.find_library("X11") or "libX11.so.6")
    x.XOpenDisplay.restype = ctypes.c_void_p
    x.XOpenDisplay.argtypes = [ctypes.c_char_p]
    x.XInternAtom.restype = ctypes.c_ulong
    x.XInternAtom.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int]
    x.XSendEvent.argtypes = [
        ctypes.c_void_p,
        ctypes.c_ulong,
        ctypes.c_int,
        ctypes.c_long,
        ctypes.POINTER(XEvent),
    ]
    x.XFlush.argtypes = [ctypes.c_void_p]
    x.XCloseDisplay.argtypes = [ctypes.c_void_p]
    d = x.XOpenDisplay(display.encode())
    assert d, f"cannot open X display {display}"
    ev = XEvent()
    ev.xclient.type = 33  # ClientMessage
    ev.xclient.window = wid
    ev.xclient.message_type = x.XInternAtom(d, b"WM_PROTOCOLS", 0)
    ev.xclient.format = 32
    ev.xclient.data[0] = x.XInternAtom(d, b"WM_DELETE_WINDOW", 0)
    ev.xclient.data[1] = 0  # CurrentTime
    assert x.XSendEvent(d, wid, 0, 0, ctypes.byref(ev)) != 0
    x.XFlush(d)
    x.XCloseDisplay(d)


def fovea_centre(r: dict) -> tuple[float, float]:
    x0, y0, x1, y1 = r["fovea"]
    return (x0 + x1) / 2, (y0 + y1) / 2


def near(r: dict, target: tuple[float, float], block: int) -> bool:
    """The traced fovea is centred on `target` within one block: the rectangle starts at the
    block holding gaze - radius and spans one block more than the diameter, so its centre lies
    in (gaze - block/2, gaze + block] on each axis."""
    if r["fovea"] is None:
        return False
    cx, cy = fovea_centre(r)
    return abs(cx - target[0]) <= block and abs(cy - target[1]) <= block


def wait_file(path: Path, what: str, timeout_s: float = CONDITION_S) -> Path:
    return wait_until(lambda: path.exists() and path, what, timeout_s)


__all__ = [
    "Viewer",
    "Xvfb",
    "close_window",
    "cpu_seconds",
    "fovea_centre",
    "missing_tools",
    "near",
    "viewer_cmd",
    "wait_file",
]
