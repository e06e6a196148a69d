"""Image error metrics for the evaluation, each computed as a per-pixel map once per frame and then
averaged over masks (fovea, periphery, overall):

- PSNR on the 8-bit sRGB values, all three channels (inf where the mask has no error).
- SSIM (Wang, Bovik, Sheikh, Simoncelli 2004) on luma Y = 0.299 R + 0.587 G + 0.114 B of the 8-bit
  sRGB values, as Wang's reference implementation does, with an 11x11 Gaussian window (sigma 1.5),
  K1 = 0.01, K2 = 0.03, L = 255. The window is applied with edge padding so the map has the
  image's size and can be masked; the mask mean is the mean of the map over the mask.
- FLIP (LDR-FLIP, Andersson et al. 2020) through the `flip-evaluator` package, with the pixels per
  degree of the display geometry.
- FovVideoVDP (Mantiuk et al. 2021) through `pyfvvdp` (the optional extra rrm[vdp]), on a whole
  sequence, foveated on the gaze of every frame, on the same display geometry (`fovvdp`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from .._core import DEFAULT_SCREEN_SIZE_M, DEFAULT_VIEWING_DISTANCE_M, eccentricity_deg
from .._extras import require

MASKS = ("fovea", "periphery", "overall")


@dataclass(frozen=True)
class Display:
    """The physical screen the image fills, and where the eye is."""

    width_px: int
    height_px: int
    screen_size_m: tuple[float, float] = DEFAULT_SCREEN_SIZE_M  # the paper's 24-inch monitor
    viewing_distance_m: float = DEFAULT_VIEWING_DISTANCE_M

    @property
    def pixels_per_degree(self) -> float:
        """At the screen centre, as FLIP defines it (its "vc" viewing conditions)."""
        w_m = self.screen_size_m[0]
        return self.viewing_distance_m * (self.width_px / w_m) * math.pi / 180.0

    def eccentricity_deg(self, gaze: tuple[float, float]) -> np.ndarray:
        """(H, W) float32 visual angle in degrees between each pixel centre and the gaze point
        (the core's `Display::angle_deg`, the eye on the screen centre's normal)."""
        return eccentricity_deg(
            self.width_px, self.height_px, gaze, self.screen_size_m, self.viewing_distance_m
        )


def _rgb(img: np.ndarray) -> np.ndarray:
    if img.ndim != 3 or img.shape[2] not in (3, 4) or img.dtype != np.uint8:
        raise ValueError(f"expected an (H, W, 3|4) uint8 image, got {img.shape} {img.dtype}")
    return img[..., :3]


def _check_pair(ref: np.ndarray, test: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a, b = _rgb(ref), _rgb(test)
    if a.shape != b.shape:
        raise ValueError(f"reference {a.shape} and test {b.shape} differ in size")
    return a, b


def squared_error_map(ref: np.ndarray, test: np.ndarray) -> np.ndarray:
    """(H, W) squared error of the 8-bit values, mean over the three channels."""
    a, b = _check_pair(ref, test)
    d = a.astype(np.int32) - b.astype(np.int32)
    return (d * d).sum(axis=2) / 3.0


def psnr_from_mse(mse: float) -> float:
    return math.inf if mse == 0 else 10.0 * math.log10(255.0**2 / mse)


def psnr(ref: np.ndarray, test: np.ndarray, mask: np.ndarray | None = None) -> float:
    return psnr_from_mse(masked_mean(squared_error_map(ref, test), mask))


def gaussian_window(size: int = 11, sigma: float = 1.5) -> np.ndarray:
    x = np.arange(size) - (size - 1) / 2
    g = np.exp(-(x * x) / (2 * sigma * sigma))
    return g / g.sum()


def _filter(img: np.ndarray, g: np.ndarray) -> np.ndarray:
    """Separable 'same' convolution with edge padding."""
    r = len(g) // 2
    p = np.pad(img, r, mode="edge")
    h, w = img.shape
    tmp = np.zeros((h + 2 * r, w))
    for k, gk in enumerate(g):
        tmp += gk * p[:, k : k + w]
    out = np.zeros((h, w))
    for k, gk in enumerate(g):
        out += gk * tmp[k : k + h, :]
    return out


def luma(img: np.ndarray) -> np.ndarray:
    c = _rgb(img).astype(np.float64)
    return 0.299 * c[..., 0] + 0.587 * c[..., 1] + 0.114 * c[..., 2]


def ssim_map(ref: np.ndarray, test: np.ndarray) -> np.ndarray:
    """(H, W) SSIM of the luma (see the module docstring)."""
    _check_pair(ref, test)
    x, y = luma(ref), luma(test)
    g = gaussian_window()
    c1, c2 = (0.01 * 255) ** 2, (0.03 * 255) ** 2
    mx, my = _filter(x, g), _filter(y, g)
    sxx = _filter(x * x, g) - mx * mx
    syy = _filter(y * y, g) - my * my
    sxy = _filter(x * y, g) - mx * my
    return ((2 * mx * my + c1) * (2 * sxy + c2)) / ((mx * mx + my * my + c1) * (sxx + syy + c2))


def ssim(ref: np.ndarray, test: np.ndarray, mask: np.ndarray | None = None) -> float:
    return masked_mean(ssim_map(ref, test), mask)


def flip_map(ref: np.ndarray, test: np.ndarray, ppd: float) -> np.ndarray:
    """(H, W) LDR-FLIP error in [0, 1] at `ppd` pixels per degree."""
    flip_evaluator = require("flip_evaluator", "FLIP (rrm eval)")

    a, b = _check_pair(ref, test)
    if not (math.isfinite(ppd) and ppd > 0):
        raise ValueError(f"pixels per degree must be finite and > 0, got {ppd}")
    fa = np.ascontiguousarray(a, dtype=np.float32) / 255.0
    fb = np.ascontiguousarray(b, dtype=np.float32) / 255.0
    m, _, _ = flip_evaluator.evaluate(
        fa, fb, "LDR", applyMagma=False, computeMeanError=False, parameters={"ppd": float(ppd)}
    )
    return np.asarray(m, dtype=np.float64).reshape(a.shape[:2])


def flip(ref: np.ndarray, test: np.ndarray, ppd: float, mask: np.ndarray | None = None) -> float:
    return masked_mean(flip_map(ref, test, ppd), mask)


def masked_mean(values: np.ndarray, mask: np.ndarray | None) -> float:
    """Mean of an (H, W) map over a boolean mask (all pixels for None); NaN for an empty mask."""
    if mask is None:
        return float(values.mean())
    if mask.shape != values.shape or mask.dtype != bool:
        raise ValueError(f"mask must be a bool array of shape {values.shape}, got {mask.shape}")
    n = int(mask.sum())
    return float(values[mask].mean()) if n else math.nan


def region_masks(fovea: np.ndarray) -> dict[str, np.ndarray]:
    """The three regions every metric is reported over, from a boolean foveal mask."""
    return {"fovea": fovea, "periphery": ~fovea, "overall": np.ones_like(fovea)}


def rect_mask(width: int, height: int, rect: list[int] | None) -> np.ndarray:
    """(H, W) bool of a rectangle [x0, y0, x1, y1] in pixels, end exclusive, as
    ``Renderer.stats()["fovea"]`` gives the foveal rectangle it traced (None: no fovea)."""
    m = np.zeros((height, width), dtype=bool)
    if rect is not None:
        x0, y0, x1, y1 = rect
        m[y0:y1, x0:x1] = True
    return m


@dataclass
class FrameErrors:
    """Every metric over every region for one frame, plus error against eccentricity."""

    psnr: dict[str, float]
    ssim: dict[str, float]
    flip: dict[str, float]
    mse: dict[str, float]
    ecc_flip: np.ndarray  # mean FLIP per eccentricity bin (NaN for empty bins or cheap frames)


ECC_BINS_DEG = np.arange(0.0, 32.0, 2.0)  # lower edges; the last bin is open


def eccentricity_profile(values: np.ndarray, ecc: np.ndarray) -> np.ndarray:
    idx = np.clip(np.digitize(ecc, ECC_BINS_DEG) - 1, 0, len(ECC_BINS_DEG) - 1).ravel()
    sums = np.bincount(idx, weights=values.ravel(), minlength=len(ECC_BINS_DEG))
    counts = np.bincount(idx, minlength=len(ECC_BINS_DEG))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)


def frame_errors(
    ref: np.ndarray,
    test: np.ndarray,
    fovea: np.ndarray,
    display: Display,
    gaze: tuple[float, float],
    full: bool = True,
) -> FrameErrors:
    """All metrics for one frame. With `full` False only the cheap ones (MSE, PSNR) are computed
    and SSIM/FLIP are NaN; an identical pair skips the expensive ones, since their value is known
    (SSIM 1, FLIP 0: tested in tests/test_eval_metrics.py)."""
    masks = region_masks(fovea)
    se = squared_error_map(ref, test)
    mse = {k: masked_mean(se, m) for k, m in masks.items()}
    nan = dict.fromkeys(MASKS, math.nan)
    identical = not se.any()
    if full and not identical:
        sm = ssim_map(ref, test)
        fm = flip_map(ref, test, display.pixels_per_degree)
        ss = {k: masked_mean(sm, m) for k, m in masks.items()}
        fl = {k: masked_mean(fm, m) for k, m in masks.items()}
        ecc_flip = eccentricity_profile(fm, display.eccentricity_deg(gaze))
    elif full:
        ss = {k: (1.0 if m.any() else math.nan) for k, m in masks.items()}
        fl = {k: (0.0 if m.any() else math.nan) for k, m in masks.items()}
        ecc_flip = np.where(
            np.isnan(eccentricity_profile(se, display.eccentricity_deg(gaze))), np.nan, 0.0
        )
    else:
        ss, fl = nan, dict(nan)
        ecc_flip = np.full(len(ECC_BINS_DEG), np.nan)
    return FrameErrors(
        psnr={k: psnr_from_mse(v) if not math.isnan(v) else math.nan for k, v in mse.items()},
        ssim=ss,
        flip=fl,
        mse=mse,
        ecc_flip=ecc_flip,
    )


def fovvdp_available() -> bool:
    """Whether `pyfvvdp` (the optional extra rrm[vdp]) can be imported."""
    try:
        import pyfvvdp  # noqa: F401
    except ImportError:
        return False
    return True


# FovVideoVDP's photometry: a 24-inch SDR monitor (pyfvvdp's "standard_fhd": 200 cd/m^2 peak,
# contrast 1000:1, office light of 250 lux), the paper's kind of screen. Its geometry, which
# sets the pixels per degree and the eccentricity of every pixel, is the eval's own (`Display`).
FOVVDP_PHOTOMETRY = "standard_fhd"


def fovvdp_geometry(display: Display):
    """pyfvvdp's display geometry for `display`: its resolution, its width's field of view at its
    viewing distance (so the width in metres and the pixels per degree are the eval's), square
    pixels. Not a named display: that would place a smaller image in the middle of a larger
    screen."""
    pyfvvdp = require("pyfvvdp", "FovVideoVDP (rrm eval)")
    w_m = display.screen_size_m[0]
    fov_h = 2.0 * math.degrees(math.atan(w_m / (2.0 * display.viewing_distance_m)))
    return pyfvvdp.fvvdp_display_geometry(
        (display.width_px, display.height_px),
        distance_m=display.viewing_distance_m,
        fov_horizontal=fov_h,
    )


@functools.cache
def _fovvdp_metric(display: Display):
    """One foveated FovVideoVDP per display geometry (loading its tables takes a while)."""
    pyfvvdp = require("pyfvvdp", "FovVideoVDP (rrm eval)")
    return pyfvvdp.fvvdp(
        display_name=FOVVDP_PHOTOMETRY,
        display_geometry=fovvdp_geometry(display),
        foveated=True,
        heatmap=None,
        quiet=True,
    )


def fovvdp(
    ref_frames: np.ndarray,
    test_frames: np.ndarray,
    gaze: np.ndarray,
    fps: float,
    display: Display,
) -> float:
    """FovVideoVDP (Mantiuk et al. 2021, `pyfvvdp`) quality in JOD of a test video against its
    reference: 10 = indistinguishable, lower = worse. Foveated, with the gaze of every frame:
    `gaze` is (F, 2) in pixels (x right, y down, a pixel's centre at +0.5, as the renderer
    reports it); frame f's sensitivity falls off with each pixel's eccentricity from gaze[f].
    Frames (F, H, W, 3|4) uint8 sRGB on `display`'s geometry. Raises MissingExtra without
    pyfvvdp (pip install 'rrm[vdp]')."""
    require("pyfvvdp", "FovVideoVDP (rrm eval)")
    import torch

    a, b = np.asarray(ref_frames), np.asarray(test_frames)
    if a.ndim != 4 or a.shape[3] not in (3, 4) or a.dtype != np.uint8:
        raise ValueError(f"expected (F, H, W, 3|4) uint8 frames, got {a.shape} {a.dtype}")
    if a.shape[:3] != b.shape[:3] or b.dtype != np.uint8:
        raise ValueError(f"reference {a.shape} and test {b.shape} {b.dtype} differ")
    f, h, w = a.shape[:3]
    if (w, h) != (display.width_px, display.height_px):
        raise ValueError(f"frames are {w}x{h}, the display {display.width_px}x{display.height_px}")
    g = np.asarray(gaze, dtype=np.float64)
    if g.shape != (f, 2) or not np.isfinite(g).all():
        raise ValueError(f"gaze must be ({f}, 2) finite pixels, got {g.shape}")
    if not (math.isfinite(fps) and fps > 0):
        raise ValueError(f"frames per second must be finite and > 0, got {fps}")
    # pyfvvdp indexes pixels from 0 and adds half a pixel to the fixation itself.
    fix = torch.as_tensor(g - 0.5, dtype=torch.float32)
    with torch.no_grad():
        q, _ = _fovvdp_metric(display).predict(
            torch.as_tensor(np.ascontiguousarray(b[..., :3])),
            torch.as_tensor(np.ascontiguousarray(a[..., :3])),
            dim_order="FHWC",
            frames_per_second=float(fps),
            fixation_point=fix,
        )
    return float(q)
