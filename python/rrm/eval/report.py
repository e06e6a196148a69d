"""The report: a Markdown file with tables, PNG plots (plots.py), and the numbers as JSON and CSV.

`write_report` assembles sections, each built by one function from the rows (`rows`)."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from ..speed import Speed
from .baseline import (
    ADAPTIVE_FAMILY,
    BASELINE_FAMILIES,
    BRACKET_NS,
    COMPARED_FAMILIES,
    ECCENTRIC_FAMILY,
    ECCENTRIC_REPROJECT_FAMILY,
    HEADLINE_FOVEA_DEG,
    HEADLINE_N,
    ORDERS,
    REPROJECT_FAMILY,
    RRM_FAMILIES,
    RRM_FAMILY,
    SACCADE_FAMILY,
    SACCADE_HALF_CAP,
    SACCADE_HALF_FAMILY,
    SACCADE_REPAID_FAMILY,
    SCHEDULE_FAMILIES,
    Config,
    at_equal_speedup,
)
from .plots import eccentricity_plot, jod_plot, pareto_plot, snapshots, still_plot
from .sweep import POST_LANDING_FRAMES, ErrorResult

# What two runs of one sweep differ in, on one machine and whatever their workers (`rrm eval
# --workers`), besides the measured frame times and what follows from them (speedups, the
# comparisons at equal speedup, the Pareto plot): these meta keys, wall-clock seconds and where
# the error pass ran, in report.md `run_sentence` and the FovVideoVDP seconds of `_vdp_method`.
# Every other byte is the sweep's (tests/test_eval_workers.py).
RUN_META = ("elapsed_s", "vdp_s", "execution")
# Decimals: errors (FLIP, SSIM) and ratios (speedups, efficiency; PSNR in dB).
DIGITS = 3
RATIO_DIGITS = 2
# Measured over ideal speedup above this is flagged as timing noise: a frame cannot beat its
# ray count, and the 5% margin keeps ordinary jitter of the means from flagging every run.
EFFICIENCY_NOISE = 1.05
FOVEA = f"{HEADLINE_FOVEA_DEG:g} degree"  # as the headings name the headline fovea
# The paper's user study (Smith, Booth & Bailey 2014, Sec. 4 and Fig. 10): noticeability on a
# scale of 1 to 10 rises with N, 1.13 at the default N = 12, above 5 for N larger than 20.
PAPER_DEFAULT_N, PAPER_DEFAULT_RATING, PAPER_NOTICEABLE_ABOVE_N = 12, 1.13, 20
# A JOD loss this large or more is read as "noticeable": 1 JOD = 75% of observers would pick the
# reference in a side-by-side comparison (FovVideoVDP's scale; 10 JOD = the reference).
JOD_NOTICEABLE_LOSS = 1.0
JOD_MAX = 10.0

EQUAL_BUDGET_COLUMNS = [
    "N",
    "RRM FLIP",
    "RRM JOD",
    "RRM speedup",
    "reprojection FLIP",
    "reprojection JOD",
    "reprojection speedup",
    "adaptive FLIP",
    "adaptive JOD",
    "adaptive speedup",
    "nearest FLIP",
    "nearest JOD",
    "nearest speedup",
    "blur FLIP",
    "blur JOD",
    "blur speedup",
    "ideal",
]
EQUAL_SPEEDUP_COLUMNS = [
    "RRM",
    "N",
    "speedup",
    "FLIP",
    "JOD",
    "nearest FLIP",
    "nearest JOD",
    "nearest at",
    "blur FLIP",
    "blur JOD",
    "blur at",
]
SCHEDULE_COLUMNS = [
    "schedule",
    "rays vs RRM",
    "speedup",
    "FLIP periphery",
    "JOD",
    "JOD vs uniform",
    "FLIP after landing",
    "FLIP rest",
    "after / rest",
    "landings",
]
# Each schedule's short name in the tables, and the uniform schedule its JOD is set against.
SHORT_NAMES = {
    RRM_FAMILY: "plain",
    REPROJECT_FAMILY: "reprojected",
    ADAPTIVE_FAMILY: "adaptive",
    ECCENTRIC_FAMILY: "eccentricity rates",
    ECCENTRIC_REPROJECT_FAMILY: "eccentricity rates, reprojected",
    SACCADE_FAMILY: "saccade refresh",
    SACCADE_HALF_FAMILY: f"saccade refresh, cap {SACCADE_HALF_CAP:g}",
    SACCADE_REPAID_FAMILY: "saccade refresh, repaid",
}
UNIFORM_OF = {
    ECCENTRIC_FAMILY: RRM_FAMILY,
    ECCENTRIC_REPROJECT_FAMILY: REPROJECT_FAMILY,
    SACCADE_FAMILY: RRM_FAMILY,
    SACCADE_HALF_FAMILY: RRM_FAMILY,
    SACCADE_REPAID_FAMILY: RRM_FAMILY,
}
RRM_AT_BASELINE_COLUMNS = ["baseline", "N", "speedup", "FLIP", "RRM FLIP", "RRM at"]
EVERY_CONFIG_COLUMNS = [
    "family",
    "N",
    "group",
    "fovea deg",
    "speedup",
    "ideal",
    "efficiency",
    "FLIP periphery",
    "JOD",
    "FLIP fovea",
    "PSNR periphery",
    "SSIM periphery",
    "still FLIP at N",
    "exact after (frames)",
]


def _f(v: float, digits: int = DIGITS) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    if isinstance(v, float) and math.isinf(v):
        return "inf"
    return f"{v:.{digits}f}"


def rows(results: list[ErrorResult], speeds: dict[tuple[str, Config], Speed]) -> list[dict]:
    out = []
    for res in results:
        c, s = res.config, speeds[(res.sequence, res.config)]
        n = c.n
        za = res.zero_after()
        post, rest = res.landing_flip()
        out.append(
            {
                "sequence": res.sequence,
                "family": c.family,
                "mode": c.mode,
                "order": c.order if c.mode == "rrm" else "",
                "upsample": c.upsample if c.mode == "degraded" else "",
                "reproject": c.reproject,
                "adaptive": c.adaptive,
                "rates": c.rates,
                "saccade_refresh": c.saccade_refresh,
                "saccade_cap": c.saccade_cap,
                "saccade_repay": c.saccade_repay,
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
                # FovVideoVDP (JOD) of the moving frames jod_frames = [start, stop); None where
                # it did not run (pyfvvdp missing, or a configuration outside its subset).
                "moving_jod": res.jod if res.jod_frames is not None else None,
                "jod_frames": list(res.jod_frames) if res.jod_frames is not None else None,
                "still_flip_periphery_at_n": res.still("flip", n - 1),
                "still_psnr_periphery_at_n": res.still("psnr", n - 1),
                "still_zero_after": za if za is not None else -1,
                # Peripheral FLIP in the POST_LANDING_FRAMES after each saccade's landing, and
                # on the other moving frames where FLIP ran; the saccade refresh's rays.
                "post_landing_flip_periphery": post,
                "rest_flip_periphery": rest,
                "landings": res.landings(),
                "saccade_rays_per_frame": res.extra.get("saccade_rays", 0.0)
                / max(1, len(res.mse["overall"])),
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


def _write_numbers(out: Path, rs: list[dict], meta: dict) -> None:
    """results.json (with the run's settings) and results.csv: every row, every column."""
    (out / "results.json").write_text(json.dumps({"meta": meta, "rows": rs}, indent=1))
    with open(out / "results.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rs[0]))
        w.writeheader()
        w.writerows(rs)


def _method_section(meta: dict) -> list[str]:
    """The title and how the numbers were made."""
    md = [f"# rrm eval: speed against error{' (quick)' if meta.get('quick') else ''}", ""]
    return md + [
        f"Adapter: {meta['adapter']}. {run_sentence(meta)} Command: `{meta['command']}`.",
        "",
        "**Method.** Errors: each configuration renders the sequence at "
        f"{meta['size'][0]}x{meta['size'][1]} on a {meta['screen_size_m'][0]:.3f} x "
        f"{meta['screen_size_m'][1]:.3f} m screen viewed from {meta['viewing_distance_m']:g} m "
        f"({meta['ppd']:.1f} pixels per degree; the same field of view as 1080p on that screen, "
        "at lower pixel density, so the eval fits its time budget), after N frames of the "
        "first state so the persistent buffer is complete; every frame is compared with the full "
        f"render of the same instant. {meta['moving_frames']} moving frames at 60 Hz, then N "
        "(with graded rates their longest period: 2N + 1 adaptive, 4N + 1 by eccentricity, "
        f"8N + 1 both) + {meta['still_tail']} still "
        "frames. PSNR and MSE on every frame; SSIM (luma, 11x11 Gaussian, sigma 1.5) and FLIP "
        f"(flip-evaluator, LDR, {meta['ppd']:.1f} ppd) on every {meta['stride']}th moving "
        f"frame, on the {POST_LANDING_FRAMES} frames from each saccade's landing, and on still "
        "frames 1, N, the longest period and the last. Gaze: "
        f"{meta['gaze']}. Fovea = the block-aligned rectangle the renderer traces every frame "
        "(its error is zero by construction); periphery = the rest. "
        f"Speed: the paper's method at {meta['speed_size'][0]}x{meta['speed_size'][1]}: frame "
        f"time averaged over a {meta['speed_grid'][0]}x{meta['speed_grid'][1]} grid of foveal "
        f"positions, at each 2 full-refresh frames then {meta['speed_frames']} frames of every "
        "configuration, interleaved. Ideal speedup = rays of a full frame / rays of a frame "
        "(every level). The baseline traces one ray per gw x gh pixel cell (its centre) in the "
        "periphery into a compact target, the same rays as RRM with that group, then "
        "upsamples on the GPU (nearest, or blur = tent filter) where the image is wanted: in "
        "this report each frame read back; in its speed, as in RRM's, no display step is "
        "counted. " + _vdp_method(meta),
        "",
    ]


def run_sentence(meta: dict) -> str:
    """The run's wall-clock time and where its error pass ran (the report's one sentence that
    depends on the run, not on the sweep)."""
    where = meta.get("execution")
    return f"Total time {meta['elapsed_s']:.0f} s" + (
        f", the error pass {where}." if where else "."
    )


def _vdp_method(meta: dict) -> str:
    """How FovVideoVDP ran, or why it did not."""
    if not meta.get("fovvdp"):
        return (
            "FovVideoVDP: not run (pyfvvdp is not installed: pip install 'rrm[vdp]'), so there "
            "is no JOD."
        )
    a, b = meta["vdp_window"]
    ns = ", ".join(str(n) for n in meta["vdp_ns"])
    bracket = ", ".join(str(n) for n in BRACKET_NS)
    return (
        f"FovVideoVDP (pyfvvdp {meta.get('vdp_version', '?')}, foveated, in JOD: 10 = "
        "indistinguishable from the full render): the moving frames "
        f"{a}-{b - 1} ({b - a} frames, {(b - a) / 60:.2f} s at 60 Hz) of each configuration "
        "against their full renders, as one video, with the gaze the renderer used on every "
        f"frame, on this display's geometry ({meta['size'][0]}x{meta['size'][1]}, "
        f"{meta['screen_size_m'][0]:.3f} m wide at {meta['viewing_distance_m']:g} m) and a 24-inch "
        "SDR monitor's photometry (pyfvvdp's standard_fhd: 200 cd/m^2, 1000:1, 250 lux). "
        f"It costs about 0.2 s a frame at 640x360 on 2 CPU cores, so it ran on a subset: "
        f"{HEADLINE_FOVEA_DEG:g} degree fovea, N in {{{ns}}} (the baselines also at "
        f"{{{bracket}}}, around reprojection's speedup), every family but RRM's "
        f"{' and '.join(ORDERS[1:])} orders, on each sequence ({meta['vdp_configs']} "
        f"configurations, {meta['vdp_s']:.0f} s of the total); a video identical to its "
        "reference scores 10 without running the metric."
    )


def _timing_notes(rs: list[dict], meta: dict) -> list[str]:
    """Warnings about timings that cannot be trusted."""
    md = []
    if any(r["efficiency"] > EFFICIENCY_NOISE for r in rs):
        md += [
            "*Some efficiencies (measured / ideal speedup) exceed 1: that is timing noise, "
            "typically a loaded machine. Re-measure the speedups on a quiet one.*",
            "",
        ]
    if meta.get("under_load"):
        md += ["*Timings measured on a shared, loaded machine; re-measure on a quiet one.*", ""]
    return md


def _headline_rows(sub: list[dict], fam: str) -> list[dict]:
    return [x for x in sub if x["family"] == fam and x["fovea_deg"] == HEADLINE_FOVEA_DEG]


def _equal_budget_table(sub: list[dict]) -> list[str]:
    """RRM and both baselines at each N (the same rays per frame), headline fovea."""
    body = []
    for n in sorted({r["n"] for r in sub}):
        cell = {r["family"]: r for r in sub if r["n"] == n and r["fovea_deg"] == HEADLINE_FOVEA_DEG}
        line = [str(n)]
        for fam in COMPARED_FAMILIES:
            r = cell.get(fam)
            line += (
                [_f(r["moving_flip_periphery"]), _jod(r), _f(r["speedup"], RATIO_DIGITS)]
                if r
                else ["-", "-", "-"]
            )
        r0 = cell.get(RRM_FAMILY) or next(iter(cell.values()), None)
        line.append(_f(r0["ideal"], RATIO_DIGITS) if r0 else "-")
        body.append(line)
    header, body = _drop_jod(EQUAL_BUDGET_COLUMNS, body, _has_jod(sub))
    return [
        f"### Equal ray budget ({FOVEA} fovea)",
        "",
        _table(header, body),
        "",
    ]


def _equal_speedup_table(sub: list[dict]) -> list[str]:
    """Each baseline's FLIP (and JOD) at the measured speedup of RRM, plain and reprojected."""
    body = []
    for fam in (*RRM_FAMILIES, *SCHEDULE_FAMILIES):
        for r in sorted(_headline_rows(sub, fam), key=lambda r: r["n"]):
            line = [
                SHORT_NAMES[fam],
                str(r["n"]),
                _f(r["speedup"], RATIO_DIGITS),
                _f(r["moving_flip_periphery"]),
                _jod(r),
            ]
            for b_fam in BASELINE_FAMILIES:
                b, got = _family_at(sub, b_fam, r["speedup"])
                _, jod = _family_at(sub, b_fam, r["speedup"], "moving_jod")
                line += (
                    [_f(got[0]), _f(jod[0], RATIO_DIGITS) if jod else "-", got[1]]
                    if got
                    else ["-", "-", _out_of_range(b)]
                )
            body.append(line)
    header, body = _drop_jod(EQUAL_SPEEDUP_COLUMNS, body, _has_jod(sub))
    return [
        f"### Equal measured speedup ({FOVEA} fovea)",
        "",
        "The baseline's peripheral FLIP (and JOD) at RRM's measured speedup (plain, with "
        "reprojection, with adaptive refresh on top, and the perceptual schedules), linear in "
        "log speedup between the two baseline points around it.",
        "",
        _table(header, body),
        "",
    ]


def _schedule_table(sub: list[dict]) -> list[str]:
    """The perceptual schedules (issue 27) beside uniform RRM at the headline N and fovea: their
    rays and speed, their JOD against the uniform schedule's, and the error in the frames
    after each saccade's landing against the rest."""
    cell = {
        r["family"]: r for r in sub if r["n"] == HEADLINE_N and r["fovea_deg"] == HEADLINE_FOVEA_DEG
    }
    base = cell.get(RRM_FAMILY)
    body = []
    for fam in (RRM_FAMILY, REPROJECT_FAMILY, *SCHEDULE_FAMILIES):
        r = cell.get(fam)
        if r is None:
            continue
        u = cell.get(UNIFORM_OF.get(fam, ""))
        dj = (
            _f(r["moving_jod"] - u["moving_jod"], RATIO_DIGITS)
            if u and r["moving_jod"] is not None and u["moving_jod"] is not None
            else "-"
        )
        post, rest = r["post_landing_flip_periphery"], r["rest_flip_periphery"]
        body.append(
            [
                SHORT_NAMES[fam],
                _f(r["rays_per_frame_eval"] / base["rays_per_frame_eval"], 3) if base else "-",
                _f(r["speedup"], RATIO_DIGITS),
                _f(r["moving_flip_periphery"]),
                _jod(r),
                dj,
                _f(post),
                _f(rest),
                _f(post / rest, RATIO_DIGITS) if rest and math.isfinite(rest) else "-",
                str(r["landings"]),
            ]
        )
    if len(body) < 2:
        return []
    header, body = _drop_jod(SCHEDULE_COLUMNS, body, _has_jod(sub))
    return [
        f"### Perceptual schedules (N = {HEADLINE_N}, {FOVEA} fovea)",
        "",
        "Rays per frame against uniform RRM's (the eval's count, fovea included); FLIP after "
        f"landing: peripheral FLIP on the {POST_LANDING_FRAMES} frames (100 ms) from each "
        "saccade's landing (I-VT on the 1000 Hz trace, the gaze filter's threshold), against "
        "the other moving frames where FLIP ran. The speed runs hold the gaze still on a grid: "
        "the saccade refresh's speedup is that of its frames outside saccades, and its cost "
        "inside them is in the rays column.",
        "",
        _table(header, body),
        "",
    ]


def _rrm_at_baseline_table(sub: list[dict]) -> list[str]:
    """RRM's FLIP at each baseline configuration's measured speedup."""
    rrm = _headline_rows(sub, RRM_FAMILY)
    body = []
    for b in sorted(sub, key=lambda r: (r["family"], r["n"])):
        if b["mode"] != "degraded" or b["fovea_deg"] != HEADLINE_FOVEA_DEG or not rrm:
            continue
        got = at_equal_speedup(
            np.array([x["speedup"] for x in rrm]),
            np.array([x["moving_flip_periphery"] for x in rrm]),
            b["speedup"],
        )
        line = [
            b["family"],
            str(b["n"]),
            _f(b["speedup"], RATIO_DIGITS),
            _f(b["moving_flip_periphery"]),
        ]
        line += [_f(got[0]), got[1]] if got else ["-", _out_of_range(rrm, "RRM's")]
        body.append(line)
    return [
        "And the other way round: RRM's peripheral FLIP at each baseline configuration's "
        f"measured speedup (RRM serpentine, {HEADLINE_FOVEA_DEG:g} degrees, interpolated the "
        "same way).",
        "",
        _table(RRM_AT_BASELINE_COLUMNS, body),
        "",
    ]


def _figures_section(files: dict[str, str], snap: str | None) -> list[str]:
    """The eccentricity and still-phase plots, and the frames side by side where there are."""
    md = [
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
            f"baseline blur (N = {HEADLINE_N} or the nearest below, {HEADLINE_FOVEA_DEG:g} "
            "degrees).",
            "",
            f"![frames]({snap})",
            "",
        ]
    return md


def _jod(r: dict | None) -> str:
    return _f(r["moving_jod"], RATIO_DIGITS) if r and r["moving_jod"] is not None else "-"


def _has_jod(rs: list[dict]) -> bool:
    return any(r["moving_jod"] is not None for r in rs)


def _drop_jod(header: list[str], body: list[list[str]], keep: bool):
    """The table without its JOD columns where FovVideoVDP did not run."""
    if keep:
        return header, body
    idx = [i for i, h in enumerate(header) if "JOD" not in h]
    return [header[i] for i in idx], [[row[i] for i in idx] for row in body]


def _every_config_table(sub: list[dict]) -> list[str]:
    """One row per configuration, every metric."""
    body = [
        [
            r["family"],
            str(r["n"]),
            r["group"],
            f"{r['fovea_deg']:g}",
            _f(r["speedup"], RATIO_DIGITS),
            _f(r["ideal"], RATIO_DIGITS),
            _f(r["efficiency"], RATIO_DIGITS),
            _f(r["moving_flip_periphery"]),
            _jod(r),
            _f(r["moving_flip_fovea"]),
            _f(r["moving_psnr_periphery"], RATIO_DIGITS),
            _f(r["moving_ssim_periphery"]),
            _f(r["still_flip_periphery_at_n"]),
            str(r["still_zero_after"]) if r["still_zero_after"] > 0 else "never",
        ]
        for r in sub
    ]
    header, body = _drop_jod(EVERY_CONFIG_COLUMNS, body, _has_jod(sub))
    return ["### Every configuration", "", _table(header, body), ""]


def _sequence_section(
    out: Path, results: list[ErrorResult], rs: list[dict], refs: dict, seq: str
) -> list[str]:
    """One sequence: its plots and every table."""
    sub = [r for r in rs if r["sequence"] == seq]
    files = {
        "pareto": pareto_plot(out, rs, seq),
        "eccentricity": eccentricity_plot(out, results, seq),
        "still": still_plot(out, results, seq),
    }
    snap = snapshots(out, results, refs, seq)
    return [
        f"## Sequence {seq}",
        "",
        f"![Pareto]({files['pareto']})",
        "",
        *_headline(sub),
        *_equal_budget_table(sub),
        *_equal_speedup_table(sub),
        *_schedule_table(sub),
        *_rrm_at_baseline_table(sub),
        *_figures_section(files, snap),
        *_every_config_table(sub),
    ]


def _jod_section(out: Path, rs: list[dict]) -> list[str]:
    """FovVideoVDP against N for every sequence and family beside the paper's user study, and
    whether the metric agrees with the people."""
    if not _has_jod(rs):
        return []
    plot = jod_plot(out, rs, PAPER_NOTICEABLE_ABOVE_N, JOD_NOTICEABLE_LOSS)
    seqs = list(dict.fromkeys(r["sequence"] for r in rs))
    md = [
        "## FovVideoVDP against N, and the paper's user study",
        "",
        "The paper's participants rated how noticeable RRM was on a scale of 1 (not noticeable) "
        f"to 10: {PAPER_DEFAULT_RATING} on average at the default N = {PAPER_DEFAULT_N}, rising "
        f"with N, and above 5 for N larger than {PAPER_NOTICEABLE_ABOVE_N} (Smith, Booth & "
        "Bailey 2014, Fig. 10; the bunny scene, free viewing). FovVideoVDP answers a different "
        "question on another scale (JOD: 1 JOD below the reference = 75% of observers would "
        "pick the reference side by side); here a loss of "
        f"{JOD_NOTICEABLE_LOSS:g} JOD or more is read as noticeable.",
        "",
        f"![JOD against N]({plot})",
        "",
    ]
    for seq in seqs:
        sub = [r for r in rs if r["sequence"] == seq and r["fovea_deg"] == HEADLINE_FOVEA_DEG]
        fams = list(dict.fromkeys(r["family"] for r in sub if r["moving_jod"] is not None))
        ns = sorted({r["n"] for r in sub if r["moving_jod"] is not None})
        header = ["N", *(f"{f} JOD" for f in fams), f"{RRM_FAMILY} FLIP"]
        body = []
        for n in ns:
            cell = {r["family"]: r for r in sub if r["n"] == n}
            rrm = cell.get(RRM_FAMILY)
            body.append(
                [str(n), *(_jod(cell.get(f)) for f in fams)]
                + [_f(rrm["moving_flip_periphery"]) if rrm else "-"]
            )
        md += [f"### {seq}", "", _table(header, body), ""]
        curve = [(r["n"], r["moving_jod"]) for r in sub if r["family"] == RRM_FAMILY]
        curve = sorted((n, j) for n, j in curve if j is not None)
        md += [paper_verdict(curve), ""]
    return md


def paper_verdict(curve: list[tuple[int, float]]) -> str:
    """Whether RRM's JOD against N, [(N, JOD)], agrees with the paper's user study: quality falls
    as N rises, barely noticeable at N <= 12, noticeable for N > 20."""
    if len(curve) < 2:
        return "Too few N with a JOD to compare with the user study."
    ns = [n for n, _ in curve]
    jods = [j for _, j in curve]
    steps = list(zip(jods, jods[1:], strict=False))
    falls = sum(b < a for a, b in steps)
    if falls == len(steps):
        trend = "JOD falls at every step of N"
    elif jods[-1] < jods[0]:
        trend = f"JOD falls overall but not at every step ({falls} of {len(steps)} steps fall)"
    else:
        trend = "JOD does not fall with N"
    loss = {n: JOD_MAX - j for n, j in curve}
    low = [n for n in ns if n <= PAPER_DEFAULT_N]
    high = [n for n in ns if n > PAPER_NOTICEABLE_ABOVE_N]
    noticed = [n for n in ns if loss[n] >= JOD_NOTICEABLE_LOSS]
    first = (
        f"first N with a loss of {JOD_NOTICEABLE_LOSS:g} JOD or more: {noticed[0]}"
        if noticed
        else f"no N loses {JOD_NOTICEABLE_LOSS:g} JOD"
    )
    quiet_low = all(loss[n] < JOD_NOTICEABLE_LOSS for n in low)
    loud_high = bool(high) and all(loss[n] >= JOD_NOTICEABLE_LOSS for n in high)
    direction = falls == len(steps) or jods[-1] < jods[0]
    if direction and quiet_low and loud_high:
        verdict = "the metric agrees with the people"
    elif direction and not quiet_low:
        verdict = (
            "the metric agrees on the direction but is stricter than the people: it already "
            f"finds N <= {PAPER_DEFAULT_N} noticeable"
        )
    elif direction and not loud_high:
        verdict = (
            "the metric agrees on the direction but is more lenient than the people: it does "
            f"not find every N > {PAPER_NOTICEABLE_ABOVE_N} noticeable"
        )
    else:
        verdict = "the metric disagrees with the people"
    losses = ", ".join(f"N = {n}: {loss[n]:.2f}" for n in ns)
    return (
        f"RRM serpentine, JOD lost against the full render ({losses}). {trend}; {first} "
        f"(the paper: above 5 of 10 for N > {PAPER_NOTICEABLE_ABOVE_N}). So {verdict}."
    )


def write_report(
    out: Path,
    results: list[ErrorResult],
    speeds: dict[tuple[str, Config], Speed],
    refs: dict[str, np.ndarray],
    meta: dict,
) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    rs = rows(results, speeds)
    _write_numbers(out, rs, meta)
    md = _method_section(meta) + _timing_notes(rs, meta) + _jod_section(out, rs)
    for seq in dict.fromkeys(r["sequence"] for r in rs):
        md += _sequence_section(out, results, rs, refs, seq)
    md += ["Numbers: `results.json`, `results.csv` beside this file."]
    path = out / "report.md"
    path.write_text("\n".join(md) + "\n")
    return path


def _family_at(sub: list[dict], fam: str, speedup: float, metric: str = "moving_flip_periphery"):
    """A family's headline-fovea rows and its `metric` (peripheral FLIP) at `speedup` (None
    outside its range, or where the metric was not computed)."""
    b = [x for x in _headline_rows(sub, fam) if x[metric] is not None]
    if not b:
        return b, None
    values = np.array([x[metric] for x in b], dtype=float)
    return b, at_equal_speedup(np.array([x["speedup"] for x in b]), values, speedup)


def _out_of_range(b: list[dict], who: str = "the baseline's") -> str:
    if not b:
        return "not measured"
    return (
        f"outside {who} measured {min(x['speedup'] for x in b):.{RATIO_DIGITS}f}x-"
        f"{max(x['speedup'] for x in b):.{RATIO_DIGITS}f}x"
    )


def _headline(sub: list[dict]) -> list[str]:
    """The issue's target: RRM (plain, with reprojection, and with adaptive refresh on top) at
    the headline N and fovea, against the baselines at its speedup, by FLIP and (where it ran)
    FovVideoVDP."""
    out: list[str] = []
    first = None
    for fam in RRM_FAMILIES:
        r = _headline_rows(sub, fam)
        r = [x for x in r if x["n"] == HEADLINE_N] or r[-1:]
        if not r:
            continue
        r = r[0]
        first = first or r
        who = {RRM_FAMILY: "RRM", REPROJECT_FAMILY: "RRM with reprojection"}.get(
            fam, "RRM with reprojection and adaptive refresh"
        )
        jod = f", JOD {r['moving_jod']:.{RATIO_DIGITS}f}" if r["moving_jod"] is not None else ""
        out.append(
            f"**{who} (N = {r['n']}, {HEADLINE_FOVEA_DEG:g} degrees, moving):** measured "
            f"{r['speedup']:.{RATIO_DIGITS}f}x (ideal {r['ideal']:.{RATIO_DIGITS}f}x), "
            f"peripheral FLIP {r['moving_flip_periphery']:.{DIGITS}f}{jod}."
        )
        for b_fam in BASELINE_FAMILIES:
            b, got = _family_at(sub, b_fam, r["speedup"])
            if not got:
                if b:
                    out.append(f"The {b_fam} never reaches that speedup ({_out_of_range(b)}).")
                continue
            verdict = f"{who} wins" if r["moving_flip_periphery"] < got[0] else "the baseline wins"
            line = (
                f"The {b_fam} at the same speedup: FLIP {got[0]:.{DIGITS}f} ({got[1]}): "
                f"{verdict} by FLIP"
            )
            _, j = _family_at(sub, b_fam, r["speedup"], "moving_jod")
            if j and r["moving_jod"] is not None:
                better = who if r["moving_jod"] > j[0] else "the baseline"
                line += f"; JOD {j[0]:.{RATIO_DIGITS}f}: {better} by JOD (higher is better)"
            out.append(line + ".")
    if first is None:
        return []
    r = first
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
