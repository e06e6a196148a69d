"""The report: a Markdown file with tables, PNG plots, and the numbers as JSON and CSV."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from .._extras import require
from ..png import write_png
from .baseline import Config, at_equal_speedup
from .metrics import ECC_BINS_DEG
from .speed import Speed
from .sweep import ErrorResult

HEADLINE_N = 12


def _f(v: float, digits: int = 3) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    if isinstance(v, float) and math.isinf(v):
        return "inf"
    return f"{v:.{digits}f}"


def rows(results: list[ErrorResult], speeds: dict[Config, Speed]) -> list[dict]:
    out = []
    for res in results:
        c, s = res.config, speeds[(res.sequence, res.config)]
        n = c.n
        za = res.zero_after()
        out.append(
            {
                "sequence": res.sequence,
                "family": c.family,
                "mode": c.mode,
                "order": c.order if c.mode == "rrm" else "",
                "upsample": c.upsample if c.mode == "degraded" else "",
                "n": n,
                "group": f"{c.group[0]}x{c.group[1]}",
                "fovea_deg": c.fovea_deg,
                "speedup": s.speedup,
                "ideal": s.ideal,
                "efficiency": s.speedup / s.ideal,
                "full_ms": s.full_ms,
                "ms": s.ms,
                "rays_per_frame_speed": s.rays,
                "rays_per_frame_eval": res.rays,
                "moving_flip_periphery": res.moving_mean("flip"),
                "moving_flip_fovea": res.moving_mean("flip", "fovea"),
                "moving_flip_overall": res.moving_mean("flip", "overall"),
                "moving_psnr_periphery": res.moving_mean("psnr"),
                "moving_psnr_overall": res.moving_mean("psnr", "overall"),
                "moving_ssim_periphery": res.moving_mean("ssim"),
                "moving_ssim_overall": res.moving_mean("ssim", "overall"),
                "still_flip_periphery_at_n": res.still("flip", n - 1),
                "still_psnr_periphery_at_n": res.still("psnr", n - 1),
                "still_zero_after": za if za is not None else -1,
            }
        )
    return out


def _table(header: list[str], body: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in body]
    return "\n".join(lines)


def parse_tables(markdown: str) -> list[list[dict[str, str]]]:
    """Every pipe table of a Markdown text as a list of row dicts (used by the tests)."""
    tables, cur, header = [], None, None
    for line in markdown.splitlines() + [""]:
        if line.startswith("|"):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if header is None:
                header, cur = cells, []
            elif set("".join(cells)) <= set("-: "):
                continue
            else:
                if len(cells) != len(header):
                    raise ValueError(f"table row has {len(cells)} cells, header {len(header)}")
                cur.append(dict(zip(header, cells, strict=True)))
        elif header is not None:
            tables.append(cur)
            header, cur = None, None
    return tables


def _plots(out: Path, results: list[ErrorResult], rs: list[dict], seq: str) -> dict[str, str]:
    matplotlib = require("matplotlib", "the report's plots (rrm eval)")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    files = {}
    colors = {
        "RRM serpentine": "tab:blue",
        "RRM horizontal": "tab:cyan",
        "RRM scattered": "tab:purple",
        "baseline nearest": "tab:red",
        "baseline blur": "tab:orange",
    }
    markers = {2.5: "v", 5.0: "o", 10.0: "s"}
    sub = [r for r in rs if r["sequence"] == seq]
    # Pareto: speedup against peripheral FLIP for every configuration.
    fig, ax = plt.subplots(figsize=(8, 5.5))
    for fam, col in colors.items():
        for fov, mk in markers.items():
            pts = [r for r in sub if r["family"] == fam and r["fovea_deg"] == fov]
            if pts:
                ax.scatter(
                    [p["speedup"] for p in pts],
                    [p["moving_flip_periphery"] for p in pts],
                    c=col,
                    marker=mk,
                    s=36 if fov == 5.0 else 22,
                    alpha=0.85,
                    label=f"{fam}, {fov:g} deg",
                )
    for fam, style in (("RRM", "-"), ("baseline", "--")):
        pts = sorted(
            (p["speedup"], p["moving_flip_periphery"])
            for p in sub
            if p["family"].startswith(fam) and math.isfinite(p["moving_flip_periphery"])
        )
        front, best = [], math.inf
        for sp, e in sorted(pts, key=lambda t: -t[0]):  # fastest first: keep each new best error
            if e < best:
                front.append((sp, e))
                best = e
        if front:
            fx, fy = zip(*sorted(front), strict=True)
            ax.plot(fx, fy, style, color="k", lw=1, alpha=0.6, label=f"{fam} Pareto front")
    for p in sub:
        if p["fovea_deg"] == 5.0 and p["family"] in ("RRM serpentine", "baseline nearest"):
            ax.annotate(
                f"N={p['n']}",
                (p["speedup"], p["moving_flip_periphery"]),
                fontsize=7,
                xytext=(3, 3),
                textcoords="offset points",
            )
    ax.set_xscale("log")
    ax.set_xlabel("measured speedup over full refresh (paper's method, log scale)")
    ax.set_ylabel("peripheral FLIP, moving frames (lower is better)")
    ax.set_title(f"Speed against error: {seq}")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    files["pareto"] = f"pareto-{seq}.png"
    fig.savefig(out / files["pareto"], dpi=110)
    plt.close(fig)

    # Error against eccentricity, at N = 12 (or the largest N measured below it), 5 degrees.
    byc = {
        (r.config.family, r.config.n, r.config.fovea_deg): r for r in results if r.sequence == seq
    }
    ns = sorted({r.config.n for r in results if r.sequence == seq})
    n_show = max([n for n in ns if n <= HEADLINE_N], default=ns[-1])
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for fam in ("RRM serpentine", "baseline nearest", "baseline blur"):
        for n, ls in ((n_show, "-"), (max(ns), ":")):
            r = byc.get((fam, n, 5.0))
            if r is not None:
                ax.plot(
                    ECC_BINS_DEG + 1.0,
                    r.moving_ecc_flip(),
                    ls,
                    marker=".",
                    color=colors[fam],
                    label=f"{fam}, N={n}",
                )
    ax.set_xlabel("eccentricity from the gaze (degrees, 2-degree bins)")
    ax.set_ylabel("mean FLIP, moving frames")
    ax.set_title(f"Error against eccentricity ({seq}, 5 degree fovea)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    files["eccentricity"] = f"eccentricity-{seq}.png"
    fig.savefig(out / files["eccentricity"], dpi=110)
    plt.close(fig)

    # Error over time once the motion stops.
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for fam, n in [("RRM serpentine", n) for n in ns if n > 1] + [
        ("baseline nearest", n_show),
        ("baseline blur", n_show),
    ]:
        r = byc.get((fam, n, 5.0))
        if r is None:
            continue
        m = r.mse["periphery"][r.moving :]
        k = np.arange(1, len(m) + 1)
        ax.plot(
            k, np.sqrt(m), color=colors[fam], alpha=0.4 + 0.6 * (n == n_show), label=f"{fam}, N={n}"
        )
    ax.set_xscale("log")
    ax.set_xlabel("frames since the motion stopped (1 = first still frame, log scale)")
    ax.set_ylabel("peripheral RMSE (8-bit)")
    ax.set_title(f"Error once the scene stops ({seq}, 5 degree fovea)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    files["still"] = f"still-{seq}.png"
    fig.savefig(out / files["still"], dpi=110)
    plt.close(fig)
    return files


def _snapshots(out: Path, results: list[ErrorResult], refs: dict, seq: str) -> str | None:
    """The last moving frame: reference, RRM and the two baselines at N = 12, side by side."""
    want = ["RRM serpentine", "baseline nearest", "baseline blur"]
    pick = {}
    for r in results:
        if r.sequence == seq and r.config.fovea_deg == 5.0 and r.snapshot is not None:
            if r.config.family in want and r.config.n <= HEADLINE_N:
                if r.config.family not in pick or r.config.n > pick[r.config.family].config.n:
                    pick[r.config.family] = r
    ref = refs.get(seq)
    if ref is None or not pick:
        return None
    tiles = [ref] + [pick[f].snapshot for f in want if f in pick]
    gap = np.full((ref.shape[0], 4, 3), 255, np.uint8)
    row = np.concatenate([x for t in tiles for x in (t, gap)][:-1], axis=1)
    name = f"frames-{seq}.png"
    write_png(out / name, row)
    return name


def write_report(
    out: Path,
    results: list[ErrorResult],
    speeds: dict[tuple[str, Config], Speed],
    refs: dict[str, np.ndarray],
    meta: dict,
) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    rs = rows(results, speeds)
    (out / "results.json").write_text(json.dumps({"meta": meta, "rows": rs}, indent=1))
    with open(out / "results.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rs[0]))
        w.writeheader()
        w.writerows(rs)
    md = [f"# rrm eval: speed against error{' (quick)' if meta.get('quick') else ''}", ""]
    md += [
        f"Adapter: {meta['adapter']}. Total time {meta['elapsed_s']:.0f} s. "
        f"Command: `{meta['command']}`.",
        "",
        "**Method.** Errors: each configuration renders the sequence at "
        f"{meta['size'][0]}x{meta['size'][1]} on a {meta['screen_size_m'][0]:.3f} x "
        f"{meta['screen_size_m'][1]:.3f} m screen viewed from {meta['viewing_distance_m']} m "
        f"({meta['ppd']:.1f} pixels per degree; the same field of view as 1080p on that screen, "
        "at lower pixel density, so the eval fits its time budget), after N frames of the "
        "first state so the persistent buffer is complete; every frame is compared with the full "
        f"render of the same instant. {meta['moving_frames']} moving frames at 60 Hz, then N + "
        f"{meta['still_tail']} still frames. PSNR and MSE on every frame; SSIM (luma, 11x11 "
        f"Gaussian, sigma 1.5) and FLIP (flip-evaluator, LDR, {meta['ppd']:.1f} ppd) on every "
        f"{meta['stride']}th moving frame and on still frames 1, N and the last. Gaze: "
        f"{meta['gaze']}. Fovea = the block-aligned rectangle the renderer traces every frame "
        "(its error is zero by construction); periphery = the rest. "
        f"Speed: the paper's method at {meta['speed_size'][0]}x{meta['speed_size'][1]}: frame "
        f"time averaged over a {meta['speed_grid'][0]}x{meta['speed_grid'][1]} grid of foveal "
        f"positions, at each 2 full-refresh frames then {meta['speed_frames']} frames of every "
        "configuration, interleaved. Ideal speedup = rays of a full frame / rays of a frame. "
        "The baseline traces one ray per gw x gh pixel cell (its centre) in the periphery, the "
        "same rays as RRM with that group, then upsamples on the GPU (nearest, or blur = tent "
        "filter). FovVideoVDP: "
        + ("used." if meta.get("fovvdp") else "not installed (pyfvvdp), so not reported."),
        "",
    ]
    if any(r["efficiency"] > 1.05 for r in rs):
        md += [
            "*Some efficiencies (measured / ideal speedup) exceed 1: that is timing noise, "
            "typically a loaded machine. Re-measure the speedups on a quiet one.*",
            "",
        ]
    if meta.get("under_load"):
        md += ["*Timings measured on a shared, loaded machine; re-measure on a quiet one.*", ""]
    for seq in dict.fromkeys(r["sequence"] for r in rs):
        sub = [r for r in rs if r["sequence"] == seq]
        files = _plots(out, results, rs, seq)
        snap = _snapshots(out, results, refs, seq)
        md += [f"## Sequence {seq}", "", f"![Pareto]({files['pareto']})", ""]
        md += _headline(sub)
        md += ["### Equal ray budget (5 degree fovea)", ""]
        ns = sorted({r["n"] for r in sub})
        body = []
        for n in ns:
            cell = {r["family"]: r for r in sub if r["n"] == n and r["fovea_deg"] == 5.0}
            line = [str(n)]
            for fam in ("RRM serpentine", "baseline nearest", "baseline blur"):
                r = cell.get(fam)
                line += [_f(r["moving_flip_periphery"]), _f(r["speedup"], 2)] if r else ["-", "-"]
            r0 = cell.get("RRM serpentine") or next(iter(cell.values()), None)
            line.append(_f(r0["ideal"], 2) if r0 else "-")
            body.append(line)
        md += [
            _table(
                [
                    "N",
                    "RRM FLIP",
                    "RRM speedup",
                    "nearest FLIP",
                    "nearest speedup",
                    "blur FLIP",
                    "blur speedup",
                    "ideal",
                ],
                body,
            ),
            "",
        ]
        md += [
            "### Equal measured speedup (5 degree fovea)",
            "",
            "The baseline's peripheral FLIP at RRM's measured speedup, linear in log speedup "
            "between the two baseline points around it.",
            "",
        ]
        body = []
        for r in sorted(sub, key=lambda r: r["n"]):
            if r["family"] != "RRM serpentine" or r["fovea_deg"] != 5.0:
                continue
            line = [str(r["n"]), _f(r["speedup"], 2), _f(r["moving_flip_periphery"])]
            for fam in ("baseline nearest", "baseline blur"):
                b, got = _family_at(sub, fam, r["speedup"])
                line += [_f(got[0]), got[1]] if got else ["-", _out_of_range(b)]
            body.append(line)
        md += [
            _table(
                [
                    "N",
                    "RRM speedup",
                    "RRM FLIP",
                    "nearest FLIP",
                    "nearest at",
                    "blur FLIP",
                    "blur at",
                ],
                body,
            ),
            "",
        ]
        md += [
            "And the other way round: RRM's peripheral FLIP at each baseline configuration's "
            "measured speedup (RRM serpentine, 5 degrees, interpolated the same way).",
            "",
        ]
        rrm5 = [x for x in sub if x["family"] == "RRM serpentine" and x["fovea_deg"] == 5.0]
        body = []
        for b in sorted(sub, key=lambda r: (r["family"], r["n"])):
            if b["mode"] != "degraded" or b["fovea_deg"] != 5.0 or not rrm5:
                continue
            got = at_equal_speedup(
                np.array([x["speedup"] for x in rrm5]),
                np.array([x["moving_flip_periphery"] for x in rrm5]),
                b["speedup"],
            )
            line = [b["family"], str(b["n"]), _f(b["speedup"], 2), _f(b["moving_flip_periphery"])]
            line += [_f(got[0]), got[1]] if got else ["-", _out_of_range(rrm5, "RRM's")]
            body.append(line)
        md += [_table(["baseline", "N", "speedup", "FLIP", "RRM FLIP", "RRM at"], body), ""]
        md += [
            f"![Error against eccentricity]({files['eccentricity']})",
            "",
            "### Still phase",
            "",
            f"![Error once the scene stops]({files['still']})",
            "",
        ]
        if snap:
            md += [
                "The last moving frame: full render, RRM serpentine, baseline nearest, "
                f"baseline blur (N = {HEADLINE_N} or the nearest below, 5 degrees).",
                "",
                f"![frames]({snap})",
                "",
            ]
        md += ["### Every configuration", ""]
        body = [
            [
                r["family"],
                str(r["n"]),
                r["group"],
                f"{r['fovea_deg']:g}",
                _f(r["speedup"], 2),
                _f(r["ideal"], 2),
                _f(r["efficiency"], 2),
                _f(r["moving_flip_periphery"]),
                _f(r["moving_flip_fovea"]),
                _f(r["moving_psnr_periphery"], 2),
                _f(r["moving_ssim_periphery"]),
                _f(r["still_flip_periphery_at_n"]),
                str(r["still_zero_after"]) if r["still_zero_after"] > 0 else "never",
            ]
            for r in sub
        ]
        md += [
            _table(
                [
                    "family",
                    "N",
                    "group",
                    "fovea deg",
                    "speedup",
                    "ideal",
                    "efficiency",
                    "FLIP periphery",
                    "FLIP fovea",
                    "PSNR periphery",
                    "SSIM periphery",
                    "still FLIP at N",
                    "exact after (frames)",
                ],
                body,
            ),
            "",
        ]
    md += ["Numbers: `results.json`, `results.csv` beside this file."]
    path = out / "report.md"
    path.write_text("\n".join(md) + "\n")
    return path


def _family_at(sub: list[dict], fam: str, speedup: float):
    """A family's 5 degree rows and its peripheral FLIP at `speedup` (None outside its range)."""
    b = [x for x in sub if x["family"] == fam and x["fovea_deg"] == 5.0]
    if not b:
        return b, None
    flips = np.array([x["moving_flip_periphery"] for x in b])
    return b, at_equal_speedup(np.array([x["speedup"] for x in b]), flips, speedup)


def _out_of_range(b: list[dict], who: str = "the baseline's") -> str:
    if not b:
        return "not measured"
    return (
        f"outside {who} measured {min(x['speedup'] for x in b):.2f}x-"
        f"{max(x['speedup'] for x in b):.2f}x"
    )


def _headline(sub: list[dict]) -> list[str]:
    """The issue's target: RRM at N = 12, 5 degrees, against the baseline at its speedup."""
    r = [x for x in sub if x["family"] == "RRM serpentine" and x["fovea_deg"] == 5.0]
    r = [x for x in r if x["n"] == HEADLINE_N] or r[-1:]
    if not r:
        return []
    r = r[0]
    out = [
        f"**Headline (N = {r['n']}, 5 degrees, moving):** RRM measured {r['speedup']:.2f}x "
        f"(ideal {r['ideal']:.2f}x), peripheral FLIP {r['moving_flip_periphery']:.3f}."
    ]
    for fam in ("baseline nearest", "baseline blur"):
        b, got = _family_at(sub, fam, r["speedup"])
        if got:
            verdict = "RRM wins" if r["moving_flip_periphery"] < got[0] else "the baseline wins"
            out.append(
                f"The {fam} baseline at the same speedup: FLIP {got[0]:.3f} ({got[1]}): "
                f"{verdict} while moving."
            )
        elif b:
            out.append(f"The {fam} baseline never reaches that speedup ({_out_of_range(b)}).")
    still = r["still_zero_after"]
    out.append(
        f"Once the scene stops RRM is exact after {still} frames;"
        if still > 0
        else "Once the scene stops RRM did not reach zero error;"
    )
    b = [x for x in sub if x["mode"] == "degraded" and x["n"] > 1]
    exact = [x for x in b if x["still_zero_after"] > 0]
    out.append(f"{len(exact)} of the {len(b)} baseline configurations with N > 1 ever are.")
    return [" ".join(out), ""]
