"""The live loop measured the way issue 22 measured it, for a package that predates
`rrm bench --live` (the eframe viewer): per mode, `rrm view --size WxH --mode M --gaze replay:`
of a constant trace at the image centre `--present immediate --frames 70 --stats-json`, the
median `frame_ms` of the last 50 frames, and `step(readback=False)` at the same gaze on the same
package. Run it under xvfb-run at 2400x1300, like `rrm bench --live`:

    cp -r python/rrm /tmp/ab/rrm_old      # the old package, before rebuilding
    xvfb-run -a -s "-screen 0 2400x1300x24" python benchmarks/live_stats_json.py /tmp/ab

A benchmark, not a test.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

MODES = ("full", "rrm", "reproject", "degraded")
FRAMES, KEPT = 70, 50


def window_ms(parent: str, mode: str, size: tuple[int, int], depth: int, trace: Path) -> float:
    with tempfile.TemporaryDirectory() as d:
        log = Path(d) / "stats.jsonl"
        view = ["view", "--size", f"{size[0]}x{size[1]}", "--depth", str(depth)]
        view += ["--mode", mode, "--gaze", f"replay:{trace}", "--present", "immediate"]
        view += ["--frames", str(FRAMES), "--stats-json", str(log)]
        code = f"import sys; sys.path.insert(0, {parent!r}); import rrm_old.cli as c; "
        code += f"sys.exit(c.main({view!r}))"
        subprocess.run([sys.executable, "-c", code], check=True)
        recs = [json.loads(ln) for ln in log.read_text().splitlines()]
    return statistics.median(r["frame_ms"] for r in recs[-KEPT:])


def step_ms(m, mode: str, size: tuple[int, int], depth: int) -> float:
    r = m.Renderer(m.scenes.whitted(depth), *size)
    cfg = {"degraded": {"mode": "degraded"}, "reproject": {"reproject": True}}
    r.configure(**cfg.get(mode, {}))
    r.set_gaze(size[0] / 2, size[1] / 2)
    # Full refresh: render_full(), as `rrm bench` timed it before the full preset (its
    # readback adds about 1 ms at 1080p).
    frame = r.render_full if mode == "full" else lambda: r.step(readback=False)
    times = []
    for _ in range(FRAMES):
        t = time.perf_counter()
        frame()
        times.append((time.perf_counter() - t) * 1e3)
    return statistics.median(times[-KEPT:])


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("parent", help="the folder holding the old package as rrm_old")
    p.add_argument("--size", default="1920x1080")
    p.add_argument("--depth", type=int, default=3)
    a = p.parse_args()
    size = tuple(int(v) for v in a.size.split("x"))
    sys.path.insert(0, a.parent)
    import rrm_old as m

    with tempfile.TemporaryDirectory() as d:
        trace = Path(d) / "centre.csv"
        rows = [f"{i * 4},{size[0] / 2},{size[1] / 2},1" for i in range(100_000)]
        trace.write_text("t_ms,x,y,valid\n" + "\n".join(rows) + "\n")
        windows = {mode: window_ms(a.parent, mode, size, a.depth, trace) for mode in MODES}
    rows = {mode: (w, step_ms(m, mode, size, a.depth)) for mode, w in windows.items()}
    fw, fs = rows["full"]
    print(f"{m.__file__}: whitted {size[0]}x{size[1]} depth {a.depth}, gaze at the centre")
    print("| mode | window frame ms | step ms | window's share | window speedup | step speedup |")
    print("|---|---|---|---|---|---|")
    for mode, (w, s) in rows.items():
        print(
            f"| {mode} | {w:.1f} | {s:.1f} | {w - s:+.1f} ms ({100 * (w - s) / s:+.0f}%) | "
            f"{fw / w:.2f}x | {fs / s:.2f}x |"
        )


if __name__ == "__main__":
    main()
