"""The live loop in one command (`rrm bench --live`, `make bench-view`): the viewer's
`--bench-live` run (crates/rrm-view/src/bench_live.rs) shows full, rrm, reproject and degraded
in one window and times `step(readback=False)` for the same configurations on the same
renderer, the gaze at the image centre for both; this prints, per mode, the window frame, the
step, the window's own share and where it goes, each pass's GPU ms in the window and in the
step, and the speedups against full refresh. The camera holds still there, so reprojection
skips; rrm and reproject run again with the camera swinging (the eval's Whitted swing), with
what reprojection costs beyond the rays it adds. Then the costs apart: the full-image overlays,
a still frame (the window alone) and a bare one (nothing drawn: the present floor). A
benchmark, not a test."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

W, H, DEPTH, GROUP = 1920, 1080, 3, (3, 4)
# The X server's screen when this runs one itself (xvfb-run): room for the 2220x1080 window.
SCREEN = "2400x1300x24"
MODES = ("full", "rrm", "reproject", "degraded")
SWUNG = ("rrm", "reproject")


def command(out: Path, size: tuple[int, int], depth: int, group: tuple[int, int], device: str):
    """The viewer's command line for the bench, under xvfb-run when there is no display."""
    cmd = [sys.executable, "-m", "rrm", "view", "--size", f"{size[0]}x{size[1]}"]
    cmd += ["--depth", str(depth), "--group", f"{group[0]}x{group[1]}", "--device", device]
    cmd += ["--present", "immediate", "--bench-live", str(out)]
    if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        return cmd
    if shutil.which("xvfb-run") is None:
        raise RuntimeError(
            "rrm bench --live needs a display: set DISPLAY, or install Xvfb (make x11) so it "
            "can run one (xvfb-run)"
        )
    return ["xvfb-run", "-a", "-s", f"-screen 0 {SCREEN}", *cmd]


def _median(samples: list[dict], key: str) -> float:
    return float(np.median([s[key] for s in samples]))


def _passes(samples: list[dict]) -> dict[str, float]:
    names = [n for s in samples for n in s["passes"]]
    keys = list(dict.fromkeys(names))
    return {k: float(np.median([s["passes"].get(k, 0.0) for s in samples])) for k in keys}


def summarise(report: dict) -> dict:
    """Medians of the last `kept` frames of every phase, by phase kind, mode and whether the
    camera swung."""
    kept = report["kept"]
    out: dict = {}
    for p in report["phases"]:
        s = p["samples"][-kept:]
        flags = ("ui_ran", "reprojected")
        row = {k: _median(s, k) for k in s[0] if k not in ("passes", *flags)}
        for f in flags:
            row[f] = float(np.mean([x[f] for x in s]))
        row["passes"] = _passes(s)
        out[(p["phase"], p["mode"], p["swing"])] = row
    return out


def beyond_rays(plain: dict, reproject: dict, key: str) -> float:
    """What reprojection costs beyond the rays it adds, as a share of the plain frame: the
    reprojected frame's time less the plain frame's cost per ray times its rays."""
    priced = plain[key] * reproject["rays"] / plain["rays"]
    return (reproject[key] - priced) / plain[key]


def _row(w: dict, s: dict) -> dict:
    """Where a mode's window frame goes beyond its step alone, milliseconds (medians)."""
    parts = {
        "step slower": w["step_ms"] - s["step_ms"],
        "window GPU": w["gpu_ms"],
        "present": w["present_ms"] + w["acquire_ms"],
        "UI": w["ui_ms"],
        "compose": w["compose_ms"],
        "X11 poll": w["poll_ms"],
    }
    share = w["frame_ms"] - s["step_ms"]
    parts["rest"] = share - sum(parts.values())
    return {"share": share, **parts}


def table(report: dict) -> str:
    every = summarise(report)
    m = {(k, mode): v for (k, mode, swing), v in every.items() if not swing}
    names = list(_row(m[("window", "rrm")], m[("step", "rrm")]))[1:]
    lines = [
        "| mode | window frame ms | step ms | window's share ms (% of step) | of which: "
        + ", ".join(names)
        + " | window speedup | step speedup |",
        "|---|---|---|---|---|---|---|",
    ]
    full_w, full_s = m[("window", "full")]["frame_ms"], m[("step", "full")]["step_ms"]
    for mode in MODES:
        w, s = m[("window", mode)], m[("step", mode)]
        r = _row(w, s)
        lines.append(
            f"| {mode} | {w['frame_ms']:.1f} | {s['step_ms']:.1f} | {r['share']:.1f} "
            f"({100 * r['share'] / s['step_ms']:+.0f}%) | "
            + ", ".join(f"{r[n]:.1f}" for n in names)
            + f" | {full_w / w['frame_ms']:.2f}x | {full_s / s['step_ms']:.2f}x |"
        )
    sw = {(k, mode): v for (k, mode, swing), v in every.items() if swing}
    lines += [
        "",
        "Camera swinging (the eval's Whitted swing), so that reproject warps every frame:",
        "",
        "| mode | window frame ms | step ms | window's share ms | rays | reprojected frames |",
        "|---|---|---|---|---|---|",
    ]
    for mode in SWUNG:
        w, s = sw[("window", mode)], sw[("step", mode)]
        lines.append(
            f"| {mode} | {w['frame_ms']:.1f} | {s['step_ms']:.1f} | "
            f"{w['frame_ms'] - s['step_ms']:.1f} | {s['rays']:.0f} | "
            f"{100 * s['reprojected']:.0f}% |"
        )
    steps = [sw[("step", mode)] for mode in SWUNG]
    windows = [sw[("window", mode)] for mode in SWUNG]
    lines += [
        "",
        "reprojection beyond the rays it adds (priced at the plain frame's cost per ray): "
        f"step {100 * beyond_rays(*steps, 'step_ms'):+.0f}%, "
        f"window {100 * beyond_rays(*windows, 'frame_ms'):+.0f}%",
    ]
    lines += ["", "GPU ms per pass (median), window / step:", ""]
    lines += ["| mode | pass | window | step |", "|---|---|---|---|"]
    rows = [(mode, m[("window", mode)], m[("step", mode)]) for mode in MODES]
    rows += [(f"{mode}, swinging", sw[("window", mode)], sw[("step", mode)]) for mode in SWUNG]
    for mode, w, s in rows:
        pw, ps = w["passes"], s["passes"]
        for name in dict.fromkeys([*ps, *pw]):
            lines.append(f"| {mode} | {name} | {pw.get(name, 0.0):.2f} | {ps.get(name, 0.0):.2f} |")
        lines.append(f"| {mode} | sum | {sum(pw.values()):.2f} | {sum(ps.values()):.2f} |")
    rrm, ov = m[("window", "rrm")], m[("overlays", "rrm")]
    still, bare = m[("still", "rrm")], m[("bare", "rrm")]
    lines += [
        "",
        f"UI pass (side panel) in {100 * rrm['ui_ran']:.0f}% of the rrm window's frames",
        f"full-image overlays (age, phase) on, rrm: window frame {ov['frame_ms']:.1f} ms "
        f"({ov['frame_ms'] - rrm['frame_ms']:+.1f} ms against the plain rrm window)",
        f"still frame (renderer paused: the window alone): {still['frame_ms']:.1f} ms, of which "
        f"the window's GPU work {still['gpu_ms']:.1f}, present {still['present_ms']:.2f}, "
        f"acquire {still['acquire_ms']:.2f}, X11 poll {still['poll_ms']:.2f}",
        f"bare frame (nothing drawn, the surface presented as it is): {bare['frame_ms']:.1f} ms: "
        "the present floor",
    ]
    return "\n".join(lines)


def run_live(
    out_dir: str = "out",
    size: tuple[int, int] = (W, H),
    depth: int = DEPTH,
    group: tuple[int, int] = GROUP,
    device: str = "auto",
) -> dict:
    """Runs the viewer's live bench, prints the table, returns the raw report."""
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    out = Path(out_dir) / "view-bench.json"
    out.unlink(missing_ok=True)
    p = subprocess.run(command(out, size, depth, group, device), stderr=subprocess.PIPE, text=True)
    if p.returncode != 0 or not out.exists():
        msg = p.stderr.strip().splitlines()
        raise RuntimeError(msg[-1] if msg else f"the viewer exited with status {p.returncode}")
    report = json.loads(out.read_text())
    n = group[0] * group[1]
    (la0, la1) = report["loadavg"]
    print(
        f"rrm bench --live: whitted {size[0]}x{size[1]}, depth {depth}, N={n}, window "
        f"{report['window'][0]}x{report['window'][1]}, {report['surface']}, frame by "
        f"{report['blit']}; median of the last {report['kept']} of {report['frames']} frames "
        f"per mode; gaze at the image centre\nadapter: {report['adapter']} "
        f"({report['driver']}); load average {la0} at the start, {la1} at the end\n"
    )
    print(table(report))
    return report


def main(argv: list[str] | None = None) -> int:
    run_live()
    return 0


if __name__ == "__main__":
    sys.exit(main())
