"""A private X server for the viewer where there is no display: Xvfb on a free display number
(it picks one and reports it through -displayfd). Used by the soak run (`rrm.soak`) and the
viewer's tests."""

from __future__ import annotations

import os
import select
import shutil
import subprocess

# Bounded wait for Xvfb to report its display.
START_S = 20.0


class Xvfb:
    """Xvfb with one screen of `screen` ("WxHxDEPTH"); `env()` is this environment with its
    DISPLAY. RuntimeError when Xvfb is missing or does not start."""

    def __init__(self, screen: str = "1280x800x24") -> None:
        if shutil.which("Xvfb") is None:
            raise RuntimeError("no Xvfb here: install it (make x11) or set DISPLAY")
        r, w = os.pipe()
        self.proc = subprocess.Popen(
            ["Xvfb", "-displayfd", str(w), "-screen", "0", screen, "-nolisten", "tcp"],
            pass_fds=(w,),
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        os.close(w)
        # The pipe stays open while Xvfb runs: it writes the number and the newline separately
        # and treats a failed write as fatal.
        self._fd = r
        num = b""
        while not num.endswith(b"\n"):
            ready, _, _ = select.select([r], [], [], START_S)
            chunk = os.read(r, 64) if ready else b""
            if not chunk:
                self._kill()
                raise RuntimeError(f"Xvfb did not report a display within {START_S} s")
            num += chunk
        text = num.decode().strip()
        if not text.isdigit():
            self._kill()
            raise RuntimeError(f"Xvfb failed to start (displayfd gave {text!r})")
        self.display = f":{text}"

    def env(self, **extra: str) -> dict[str, str]:
        e = dict(os.environ)
        e.pop("WAYLAND_DISPLAY", None)
        e["DISPLAY"] = self.display
        e.setdefault("XDG_RUNTIME_DIR", "/tmp")
        e.update(extra)
        return e

    def _kill(self) -> None:
        self.proc.kill()
        self.proc.wait()
        os.close(self._fd)

    def close(self) -> None:
        self.proc.terminate()
        self.proc.wait(timeout=10)
        os.close(self._fd)
