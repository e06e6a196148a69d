"""The configurations under test and the like-for-like comparison with the spatial-degradation
baseline (the paper's Fig. 8): the periphery traced every frame at one ray per gw x gh pixel cell
and upsampled (`Renderer.configure(mode="degraded", upsample="nearest" | "blur")`), which traces
the same number of rays per frame as RRM with group gw x gh."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._core import SCHEDULE_DEFAULTS, Renderer, max_period

# Near-square cycle groups for the paper's range of N (gw x gh blocks; the paper's default 3x4).
GROUPS: dict[int, tuple[int, int]] = {
    1: (1, 1),
    2: (1, 2),
    4: (2, 2),
    6: (2, 3),
    12: (3, 4),
    20: (4, 5),
    48: (6, 8),
    132: (11, 12),
}
ORDERS = ("serpentine", "horizontal", "scattered")
UPSAMPLES = ("nearest", "blur")
FOVEAE_DEG = (2.5, 5.0, 10.0)
BLOCK = SCHEDULE_DEFAULTS["block"]  # the renderer's default work unit, for every configuration

# What the report compares: the paper's default N and fovea, RRM with its default order against
# both baseline filters (Config.family names).
HEADLINE_N = 12
HEADLINE_FOVEA_DEG = 5.0
RRM_FAMILY = "RRM serpentine"
# RRM with its stale pixels reprojected (`configure(reproject=True)`), the same schedule; and
# with adaptive refresh on top (`adaptive=True`, which needs reprojection: its pass measures
# the motion), at the same mean rays per frame.
REPROJECT_FAMILY = "RRM serpentine + reprojection"
ADAPTIVE_FAMILY = "RRM serpentine + reprojection + adaptive"
# Perceptual scheduling beyond the paper (issue 27): eccentricity-graded rates, alone and with
# reprojection, and the periphery refresh at each saccade's landing (a whole cycle; half of one;
# a whole one repaid by pausing the regular refresh after it: the cap and the repay trade its
# rays against the error after landing), at the headline N and fovea.
ECCENTRIC_FAMILY = "RRM serpentine + eccentricity rates"
ECCENTRIC_REPROJECT_FAMILY = "RRM serpentine + reprojection + eccentricity rates"
SACCADE_FAMILY = "RRM serpentine + saccade refresh"
SACCADE_HALF_CAP = 0.5
SACCADE_HALF_FAMILY = f"RRM serpentine + saccade refresh (cap {SACCADE_HALF_CAP:g})"
SACCADE_FULL_REPAY = 1.0
SACCADE_REPAID_FAMILY = f"RRM serpentine + saccade refresh (repay {SACCADE_FULL_REPAY:g})"
SCHEDULE_FAMILIES = (
    ECCENTRIC_FAMILY,
    ECCENTRIC_REPROJECT_FAMILY,
    SACCADE_FAMILY,
    SACCADE_HALF_FAMILY,
    SACCADE_REPAID_FAMILY,
)
RRM_FAMILIES = (RRM_FAMILY, REPROJECT_FAMILY, ADAPTIVE_FAMILY)
BASELINE_FAMILIES = ("baseline nearest", "baseline blur")
COMPARED_FAMILIES = (*RRM_FAMILIES, *BASELINE_FAMILIES)
# N at which RRM also runs with reprojection, and with adaptive refresh (headline fovea).
REPROJECT_NS = (4, 12, 48)

# FovVideoVDP (the optional extra rrm[vdp]) costs about 0.2 s per 640x360 frame on 2 CPU cores,
# so it runs on a subset (`vdp_selected`) that keeps the whole eval under 20 minutes there: the
# headline fovea at these N, the paper's range (its user study: Smith, Booth & Bailey 2014,
# Fig. 10, N = 12 to 132) and the reprojection's; N = 1 costs nothing (identical to its reference).
VDP_NS = (1, 4, 12, 20, 48, 132)
# The baselines also run at these N on every sequence, FovVideoVDP included: reprojection's
# measured speedup (about 2x at 1080p on lavapipe) lies between them, so the two can be compared
# at equal measured speedup. (The baseline at N = 1 is the full render.)
BRACKET_NS = (1, 2)


@dataclass(frozen=True)
class Config:
    """One point of the sweep: RRM with an order, or the baseline with an upsample filter."""

    mode: str  # "rrm" | "degraded"
    n: int
    fovea_deg: float = 5.0
    order: str = "serpentine"  # RRM only
    upsample: str = "nearest"  # baseline only
    reproject: bool = False  # RRM only
    adaptive: bool = False  # RRM with reprojection only
    rates: str = "uniform"  # RRM only: "eccentricity" grades the periods (schedule/rates.rs)
    saccade_refresh: bool = False  # RRM only: the periphery refreshed at each saccade's landing
    saccade_cap: float = 1.0  # with saccade_refresh: the share of a whole cycle it traces
    saccade_repay: float = 0.0  # with saccade_refresh: the share repaid after the landing

    @property
    def group(self) -> tuple[int, int]:
        return GROUPS[self.n]

    @property
    def max_period(self) -> int:
        """The most frames between two traces of a peripheral pixel: Renderer.config's
        "max_period", from the core before a renderer exists."""
        repay = self.saccade_repay if self.saccade_refresh else 0.0
        return max_period(
            self.n, self.adaptive, self.rates, saccade_repay=repay, saccade_cap=self.saccade_cap
        )

    @property
    def preset(self) -> str:
        """The core's preset this configuration is in."""
        if self.mode != "rrm":
            return self.mode
        return "adaptive" if self.adaptive else "reproject" if self.reproject else "rrm"

    @property
    def family(self) -> str:
        if self.mode != "rrm":
            return f"baseline {self.upsample}"
        extra = (
            (" + reprojection" if self.reproject else "")
            + (" + adaptive" if self.adaptive else "")
            + (f" + {self.rates} rates" if self.rates != "uniform" else "")
            + (" + saccade refresh" if self.saccade_refresh else "")
            + self._saccade_options
        )
        return f"RRM {self.order}{extra}"

    @property
    def _saccade_options(self) -> str:
        """The saccade refresh's cap and repay where not the defaults: " (cap 0.5, repay 1)"."""
        if not self.saccade_refresh:
            return ""
        opts = [f"cap {self.saccade_cap:g}"] if self.saccade_cap != 1 else []
        opts += [f"repay {self.saccade_repay:g}"] if self.saccade_repay else []
        return f" ({', '.join(opts)})" if opts else ""

    @property
    def label(self) -> str:
        return f"{self.family}, N={self.n}, fovea {self.fovea_deg:g} deg"

    @property
    def keywords(self) -> dict[str, Any]:
        """`Renderer.configure`'s keywords for it, from any configuration."""
        kw: dict[str, Any] = {"upsample": self.upsample}
        if self.mode == "rrm":
            kw = {
                "order": self.order,
                "rates": self.rates,
                "saccade_refresh": self.saccade_refresh,
                "saccade_cap": self.saccade_cap,
                "saccade_repay": self.saccade_repay,
            }
        return {
            "preset": self.preset,
            "group": self.group,
            "fovea_deg": self.fovea_deg,
            "block": BLOCK,
            **kw,
        }

    def apply(self, r: Renderer) -> None:
        r.configure(**self.keywords)


def vdp_selected(cfg: Config, ns: tuple[int, ...] = VDP_NS) -> bool:
    """Whether the eval computes FovVideoVDP for `cfg`: the headline fovea, N in `ns` (or for a
    baseline in BRACKET_NS), and not one of RRM's other cycle orders (FLIP covers the order
    study). Decided on those fields alone, so a new kind of configuration (another mode, another
    option of RRM) at that fovea and those N gets its JOD too."""
    bracket = cfg.mode == "degraded" and cfg.n in BRACKET_NS
    if cfg.fovea_deg != HEADLINE_FOVEA_DEG or not (cfg.n in ns or bracket):
        return False
    return not (cfg.mode == "rrm" and cfg.order != ORDERS[0])


def default_configs(quick: bool = False) -> list[Config]:
    """The sweep: at a 5 degree fovea every N with every order and with both baseline filters (at
    N = 1 the orders and the filters are all the same image, so once each); at 2.5 and 10 degrees
    N in {4, 12, 48} for RRM (serpentine) and both filters; RRM with reprojection, and with
    adaptive refresh too, at 5 degrees and N in REPROJECT_NS; `schedule_configs`. `quick`: a few
    points."""
    if quick:
        ns = (1, 4, 12)
        out = [Config("rrm", n) for n in ns] + [Config("degraded", n) for n in ns]
        return out + [
            Config("degraded", 12, upsample="blur"),
            Config("rrm", 12, order="scattered"),
            Config("rrm", 12, reproject=True),
            Config("rrm", 12, reproject=True, adaptive=True),
            *schedule_configs(),
        ]
    out: list[Config] = []
    for n in GROUPS:
        out += [Config("rrm", n, order=o) for o in (ORDERS if n > 1 else ORDERS[:1])]
        out += [Config("degraded", n, upsample=u) for u in (UPSAMPLES if n > 1 else UPSAMPLES[:1])]
    out += [Config("rrm", n, reproject=True) for n in REPROJECT_NS]
    out += [Config("rrm", n, reproject=True, adaptive=True) for n in REPROJECT_NS]
    out += schedule_configs()
    for f in (2.5, 10.0):
        for n in (4, 12, 48):
            out.append(Config("rrm", n, f))
            out += [Config("degraded", n, f, upsample=u) for u in UPSAMPLES]
    return out


def schedule_configs() -> list[Config]:
    """SCHEDULE_FAMILIES at the headline N and fovea."""
    n = HEADLINE_N
    return [
        Config("rrm", n, rates="eccentricity"),
        Config("rrm", n, reproject=True, rates="eccentricity"),
        Config("rrm", n, saccade_refresh=True),
        Config("rrm", n, saccade_refresh=True, saccade_cap=SACCADE_HALF_CAP),
        Config("rrm", n, saccade_refresh=True, saccade_repay=SACCADE_FULL_REPAY),
    ]


def focus_configs(quick: bool = False) -> list[Config]:
    """`rrm eval --configs schedules`: uniform RRM at the headline N, with and without
    reprojection, the perceptual schedules, full refresh (N = 1) and the baselines at the N
    that bracket their measured speedups (BRACKET_NS and the headline's neighbours)."""
    ns = (1, 4, 12) if quick else (1, *BRACKET_NS[1:], 4, 6, 12, 20)
    out = [Config("rrm", HEADLINE_N), Config("rrm", HEADLINE_N, reproject=True)]
    out += schedule_configs()
    for n in ns:
        out += [Config("degraded", n, upsample=u) for u in (UPSAMPLES if n > 1 else UPSAMPLES[:1])]
    return out


def at_equal_speedup(
    speedups: np.ndarray, errors: np.ndarray, target: float
) -> tuple[float, str] | None:
    """The baseline's error at a measured speedup it may not have exactly: linear in
    log(speedup) between its two nearest measured points that bracket `target`. None where the
    baseline never reached that speedup (or only beyond its measured range)."""
    order = np.argsort(speedups)
    s, e = np.asarray(speedups)[order], np.asarray(errors)[order]
    ok = np.isfinite(e)
    s, e = s[ok], e[ok]
    if len(s) == 0 or target < s[0] or target > s[-1]:
        return None
    i = int(np.searchsorted(s, target))
    if s[i] == target or i == 0:
        return float(e[i]), f"measured at {s[i]:.2f}x"
    lo, hi = i - 1, i
    w = (math.log(target) - math.log(s[lo])) / (math.log(s[hi]) - math.log(s[lo]))
    return float(e[lo] + w * (e[hi] - e[lo])), f"interpolated between {s[lo]:.2f}x and {s[hi]:.2f}x"
