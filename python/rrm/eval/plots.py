"""The report's figures: speed against error (Pareto), error against eccentricity, error once the
scene stops, and the side-by-side frames of the last moving frame."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .._extras import require
from ..png import write_png
from .baseline import (
    BASELINE_FAMILIES,
    COMPARED_FAMILIES,
    HEADLINE_FOVEA_DEG,
    HEADLINE_N,
    RRM_FAMILY,
    SACCADE_HALF_FAMILY,
    SACCADE_REPAID_FAMILY,
)
from .metrics import ECC_BINS_DEG
from .sweep import ErrorResult

FAMILY_COLORS = {
    "RRM serpentine": "tab:blue",
    "RRM serpentine + reprojection": "tab:green",
    "RRM serpentine + reprojection + adaptive": "tab:olive",
    "RRM serpentine + eccentricity rates": "tab:brown",
    "RRM serpentine + reprojection + eccentricity rates": "tab:pink",
    "RRM serpentine + saccade refresh": "tab:gray",
    SACCADE_HALF_FAMILY: "black",
    SACCADE_REPAID_FAMILY: "darkgoldenrod",
    "RRM horizontal": "tab:cyan",
    "RRM scattered": "tab:purple",
    "baseline nearest": "tab:red",
    "baseline blur": "tab:orange",
}
FOVEA_MARKERS = {2.5: "v", 5.0: "o", 10.0: "s"}
# The Pareto plot labels these families' headline-fovea points with their N.
ANNOTATED_FAMILIES = (RRM_FAMILY, BASELINE_FAMILIES[0])
# The headline fovea's points drawn larger than the others.
MARKER_SIZE, HEADLINE_MARKER_SIZE = 22, 36
SCATTER_ALPHA = 0.85
FRONT_ALPHA = 0.6
GRID_ALPHA = 0.3
# Curves of the other N in the still plot, behind those of the headline N.
FADED_ALPHA = 0.4
SMALL_FONT, LEGEND_FONT = 7, 8
PARETO_FIGSIZE = (8, 5.5)
LINE_FIGSIZE = (7, 4.5)
DPI = 110
SNAPSHOT_GAP_PX = 4  # white columns between the frames
# Where each eccentricity bin is drawn: its middle (the bins are of equal width).
ECC_BIN_MIDDLES_DEG = ECC_BINS_DEG + (ECC_BINS_DEG[1] - ECC_BINS_DEG[0]) / 2


def _pyplot():
    matplotlib = require("matplotlib", "the report's plots (rrm eval)")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(plt, fig, ax, out: Path, name: str, **legend) -> str:
    """Grid (minor lines too on a log axis), legend, and the PNG `name` in `out`."""
    ax.grid(True, which="both" if ax.get_xscale() == "log" else "major", alpha=GRID_ALPHA)
    ax.legend(**legend)
    fig.tight_layout()
    # "tight": a legend placed beside the axes (the JOD plot's) is kept in the picture.
    fig.savefig(out / name, dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return name


def _pareto_front(points: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """The (speedup, error) points no other point beats on both, sorted by speedup."""
    front, best = [], math.inf
    # Fastest first, keeping each new best error; sorted before, so that among equal speedups
    # the lowest error comes first.
    for sp, e in sorted(sorted(points), key=lambda t: -t[0]):
        if e < best:
            front.append((sp, e))
            best = e
    return sorted(front)


def pareto_plot(out: Path, rs: list[dict], seq: str) -> str:
    """Speedup against peripheral FLIP for every configuration of `seq`."""
    plt = _pyplot()
    sub = [r for r in rs if r["sequence"] == seq]
    fig, ax = plt.subplots(figsize=PARETO_FIGSIZE)
    for fam, col in FAMILY_COLORS.items():
        for fov, mk in FOVEA_MARKERS.items():
            pts = [r for r in sub if r["family"] == fam and r["fovea_deg"] == fov]
            if pts:
                ax.scatter(
                    [p["speedup"] for p in pts],
                    [p["moving_flip_periphery"] for p in pts],
                    c=col,
                    marker=mk,
                    s=HEADLINE_MARKER_SIZE if fov == HEADLINE_FOVEA_DEG else MARKER_SIZE,
                    alpha=SCATTER_ALPHA,
                    label=f"{fam}, {fov:g} deg",
                )
    for fam, style in (("RRM", "-"), ("baseline", "--")):
        pts = [
            (p["speedup"], p["moving_flip_periphery"])
            for p in sub
            if p["family"].startswith(fam) and math.isfinite(p["moving_flip_periphery"])
        ]
        front = _pareto_front(pts)
        if front:
            fx, fy = zip(*front, strict=True)
            ax.plot(fx, fy, style, color="k", lw=1, alpha=FRONT_ALPHA, label=f"{fam} Pareto front")
    for p in sub:
        if p["fovea_deg"] == HEADLINE_FOVEA_DEG and p["family"] in ANNOTATED_FAMILIES:
            ax.annotate(
                f"N={p['n']}",
                (p["speedup"], p["moving_flip_periphery"]),
                fontsize=SMALL_FONT,
                xytext=(3, 3),
                textcoords="offset points",
            )
    ax.set_xscale("log")
    ax.set_xlabel("measured speedup over full refresh (paper's method, log scale)")
    ax.set_ylabel("peripheral FLIP, moving frames (lower is better)")
    ax.set_title(f"Speed against error: {seq}")
    return _save(plt, fig, ax, out, f"pareto-{seq}.png", fontsize=SMALL_FONT, ncol=2)


def _by_config(results: list[ErrorResult], seq: str) -> tuple[dict, list[int], int]:
    """`seq`'s results by (family, N, fovea), its Ns, and the N shown: the headline N or the
    largest measured below it."""
    byc = {
        (r.config.family, r.config.n, r.config.fovea_deg): r for r in results if r.sequence == seq
    }
    ns = sorted({r.config.n for r in results if r.sequence == seq})
    return byc, ns, max([n for n in ns if n <= HEADLINE_N], default=ns[-1])


def eccentricity_plot(out: Path, results: list[ErrorResult], seq: str) -> str:
    """Moving-frame FLIP per eccentricity bin, at the N shown and the largest N."""
    plt = _pyplot()
    byc, ns, n_show = _by_config(results, seq)
    fig, ax = plt.subplots(figsize=LINE_FIGSIZE)
    for fam in COMPARED_FAMILIES:
        for n, ls in ((n_show, "-"), (max(ns), ":")):
            r = byc.get((fam, n, HEADLINE_FOVEA_DEG))
            if r is not None:
                ax.plot(
                    ECC_BIN_MIDDLES_DEG,
                    r.moving_ecc_flip(),
                    ls,
                    marker=".",
                    color=FAMILY_COLORS[fam],
                    label=f"{fam}, N={n}",
                )
    ax.set_xlabel("eccentricity from the gaze (degrees, 2-degree bins)")
    ax.set_ylabel("mean FLIP, moving frames")
    ax.set_title(f"Error against eccentricity ({seq}, {HEADLINE_FOVEA_DEG:g} degree fovea)")
    return _save(plt, fig, ax, out, f"eccentricity-{seq}.png", fontsize=LEGEND_FONT)


def still_plot(out: Path, results: list[ErrorResult], seq: str) -> str:
    """Peripheral RMSE over the frames after the motion stops: RRM at every N > 1, the
    baselines at the N shown."""
    plt = _pyplot()
    byc, ns, n_show = _by_config(results, seq)
    fig, ax = plt.subplots(figsize=LINE_FIGSIZE)
    curves = [(RRM_FAMILY, n) for n in ns if n > 1]
    curves += [(fam, n_show) for fam in BASELINE_FAMILIES]
    for fam, n in curves:
        r = byc.get((fam, n, HEADLINE_FOVEA_DEG))
        if r is None:
            continue
        m = r.mse["periphery"][r.moving :]
        k = np.arange(1, len(m) + 1)
        alpha = 1.0 if n == n_show else FADED_ALPHA
        ax.plot(k, np.sqrt(m), color=FAMILY_COLORS[fam], alpha=alpha, label=f"{fam}, N={n}")
    ax.set_xscale("log")
    ax.set_xlabel("frames since the motion stopped (1 = first still frame, log scale)")
    ax.set_ylabel("peripheral RMSE (8-bit)")
    ax.set_title(f"Error once the scene stops ({seq}, {HEADLINE_FOVEA_DEG:g} degree fovea)")
    return _save(plt, fig, ax, out, f"still-{seq}.png", fontsize=SMALL_FONT)


def snapshots(out: Path, results: list[ErrorResult], refs: dict, seq: str) -> str | None:
    """The last moving frame: reference, RRM and the two baselines at the headline N (or the
    largest below it), side by side; None without a reference or a snapshot."""
    pick: dict[str, ErrorResult] = {}
    for r in results:
        c = r.config
        if r.sequence != seq or c.fovea_deg != HEADLINE_FOVEA_DEG or r.snapshot is None:
            continue
        if c.family in COMPARED_FAMILIES and c.n <= HEADLINE_N:
            if c.family not in pick or c.n > pick[c.family].config.n:
                pick[c.family] = r
    ref = refs.get(seq)
    if ref is None or not pick:
        return None
    tiles = [ref] + [pick[f].snapshot for f in COMPARED_FAMILIES if f in pick]
    gap = np.full((ref.shape[0], SNAPSHOT_GAP_PX, 3), 255, np.uint8)
    row = np.concatenate([x for t in tiles for x in (t, gap)][:-1], axis=1)
    name = f"frames-{seq}.png"
    write_png(out / name, row)
    return name


def jod_plot(out: Path, rs: list[dict], noticeable_above_n: int, noticeable_loss: float) -> str:
    """FovVideoVDP (JOD) against N at the headline fovea, each sequence and family with a JOD,
    beside the paper's user study (noticeable, above 5 of 10, for N larger than
    `noticeable_above_n`)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=LINE_FIGSIZE)
    seqs = list(dict.fromkeys(r["sequence"] for r in rs))
    styles = ("-", "--", ":", "-.")
    for si, seq in enumerate(seqs):
        fams = dict.fromkeys(
            r["family"] for r in rs if r["sequence"] == seq and r["moving_jod"] is not None
        )
        for fam in fams:
            pts = sorted(
                (r["n"], r["moving_jod"])
                for r in rs
                if r["sequence"] == seq
                and r["family"] == fam
                and r["fovea_deg"] == HEADLINE_FOVEA_DEG
                and r["moving_jod"] is not None
            )
            if not pts:
                continue
            x, y = zip(*pts, strict=True)
            ax.plot(
                x,
                y,
                styles[si % len(styles)],
                marker="o" if fam == RRM_FAMILY else ".",
                lw=2 if fam == RRM_FAMILY else 1,
                color=FAMILY_COLORS.get(fam),
                label=f"{seq}: {fam}",
            )
    ax.axhline(10.0 - noticeable_loss, color="k", lw=0.8, ls=":", label="1 JOD below reference")
    ax.axvline(
        noticeable_above_n,
        color="tab:green",
        lw=1.5,
        alpha=FRONT_ALPHA,
        label=f"paper's study: noticeable (> 5 of 10) for N > {noticeable_above_n}",
    )
    ax.set_xscale("log")
    ax.set_xlabel("N, frames per peripheral refresh (log scale)")
    ax.set_ylabel("FovVideoVDP, JOD (10 = the full render)")
    ax.set_title(f"Quality against N (moving frames, {HEADLINE_FOVEA_DEG:g} degree fovea)")
    # Beside the axes, not over the curves it names.
    legend = {"loc": "upper left", "bbox_to_anchor": (1.02, 1.0), "borderaxespad": 0.0}
    return _save(plt, fig, ax, out, "jod-vs-n.png", fontsize=SMALL_FONT, **legend)
