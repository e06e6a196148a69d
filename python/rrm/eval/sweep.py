"""The error pass: each configuration renders a sequence frame by frame and every frame is compared
with the full render of the same instant (rendered once per sequence and shared)."""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from .._core import Renderer
from .baseline import BLOCK, Config
from .metrics import (
    ECC_BINS_DEG,
    MASKS,
    Display,
    fovvdp,
    frame_errors,
    psnr_from_mse,
    rect_mask,
)
from .sequences import Sequence as Seq


@dataclass
class ErrorResult:
    """Per-frame errors of one configuration on one sequence. Frames 0 .. moving - 1 move, frames
    from `moving` on are still (k = i - moving frames after the motion stopped)."""

    config: Config
    sequence: str
    moving: int
    mse: dict[str, np.ndarray]
    psnr: dict[str, np.ndarray]
    ssim: dict[str, np.ndarray]  # NaN on frames where only the cheap metrics ran
    flip: dict[str, np.ndarray]
    ecc_flip: np.ndarray  # (frames, bins)
    rays: float  # mean rays traced per frame
    snapshot: np.ndarray | None = None  # the image of the last moving frame
    # FovVideoVDP of the moving frames `jod_frames` (start, stop) against their references,
    # foveated on each frame's gaze; NaN where it was not computed.
    jod: float = math.nan
    jod_frames: tuple[int, int] | None = None
    extra: dict = field(default_factory=dict)

    @property
    def still_frames(self) -> int:
        return len(self.mse["overall"]) - self.moving

    def moving_mean(self, metric: str, region: str = "periphery") -> float:
        """Mean over the moving frames where `metric` was computed. PSNR is that of the mean MSE
        (so one exact frame does not make the mean infinite)."""
        if metric == "psnr":
            return psnr_from_mse(float(np.mean(self.mse[region][: self.moving])))
        v = getattr(self, metric)[region][: self.moving]
        v = v[np.isfinite(v)]
        return float(v.mean()) if len(v) else math.nan

    def still(self, metric: str, k: int, region: str = "periphery") -> float:
        """`metric` k frames after the motion stopped (k = 0: the first still frame)."""
        return float(getattr(self, metric)[region][self.moving + k])

    def zero_after(self) -> int | None:
        """Frames after the stop from which the image equals the full render exactly, to the end
        of the sequence (1 = already the first still frame); None if never."""
        m = self.mse["overall"][self.moving :]
        nz = np.nonzero(m != 0)[0]
        if len(nz) == 0:
            return 1
        k = int(nz[-1]) + 1
        return k + 1 if k < len(m) else None

    def landing_flip(self) -> tuple[float, float]:
        """Mean peripheral FLIP of the moving frames after a saccade's landing
        (`extra["post_landing"]`) and of the other moving frames where FLIP ran; NaN where
        there are none."""
        post = np.asarray(self.extra.get("post_landing", np.zeros(0, bool)), bool)
        flip = self.flip["periphery"][: self.moving]
        post = np.pad(post, (0, max(0, len(flip) - len(post))))[: len(flip)]
        ok = np.isfinite(flip)

        def mean(m):
            return float(flip[m].mean()) if m.any() else math.nan

        return mean(ok & post), mean(ok & ~post)

    def landings(self) -> int:
        """Saccade landings within the moving frames."""
        post = np.asarray(self.extra.get("post_landing", np.zeros(0, bool)), bool)[: self.moving]
        return int(np.sum(post[1:] & ~post[:-1]) + (post[:1].sum() if len(post) else 0))

    def moving_ecc_flip(self) -> np.ndarray:
        e = self.ecc_flip[: self.moving]
        rows = e[np.isfinite(e).any(axis=1)]
        if not len(rows):
            return np.full(len(ECC_BINS_DEG), np.nan)
        # A bin with no value on any frame stays NaN, which np.nanmean warns of.
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return np.nanmean(rows, axis=0)


def render_references(r: Renderer, seq: Seq, log: Callable[[str], None] | None = None):
    """The full render of every distinct state: frames 0 .. moving (the last one is the still
    state), RGB uint8."""
    refs = []
    t0 = time.perf_counter()
    for i in range(seq.moving_frames + 1):
        seq.apply(r, i)
        refs.append(np.ascontiguousarray(r.render_full()[..., :3]))
        if log and (i % 30 == 29 or i == seq.moving_frames):
            log(f"  references: {i + 1}/{seq.moving_frames + 1} ({time.perf_counter() - t0:.0f} s)")
    return refs


def run_config(
    r: Renderer,
    seq: Seq,
    cfg: Config,
    refs: Sequence[np.ndarray],
    gaze: np.ndarray,
    display: Display,
    stride: int,
    still_tail: int,
    vdp_frames: range | None = None,
    saccades: np.ndarray | None = None,
) -> ErrorResult:
    """Renders the sequence with `cfg` on `r`: first N frames of the first state (so the
    persistent buffer holds a complete image, as in a running system), then the moving frames and
    `max_period` (N, or adaptive refresh's longest period) + `still_tail` still frames. All
    metrics on every `stride`-th moving frame and on still frames 0, N - 1, max_period - 1 and
    the last; MSE and PSNR on every frame. The state is set for every frame and the renderer
    starts afresh (`start_afresh`), so configurations can share one renderer in any order: the
    result does not depend on what it rendered before (which is what lets `rrm eval --workers`
    hand the configurations to several). `vdp_frames` (consecutive moving frames): also
    FovVideoVDP of those frames as one video at the sequence's rate, with the gaze the renderer
    used on each (needs pyfvvdp), whatever the configuration. `saccades` (per frame, as
    `sequences.saccade_per_frame`): the frames `set_gaze` marks as inside a saccade; all metrics
    also on the POST_LANDING_FRAMES after each landing (`extra["post_landing"]`, their mask)."""
    n = cfg.n
    start_afresh(r, seq, cfg, gaze[0])
    for _ in range(n):
        r.step(readback=False)
    # Still frames: until every pixel is traced once more (N, or adaptive refresh's longest
    # period), then the tail.
    period = int(r.config["max_period"])
    frames = seq.moving_frames + period + still_tail
    if len(gaze) < frames:
        raise ValueError(f"the gaze covers {len(gaze)} frames, {frames} are needed")
    still_full = {0, n - 1, period - 1, period + still_tail - 1}
    sacc = np.zeros(frames, bool) if saccades is None else np.asarray(saccades[:frames], bool)
    if len(sacc) < frames:
        raise ValueError(f"the saccade marks cover {len(sacc)} frames, {frames} are needed")
    post = post_landing(sacc)
    regions = {k: np.full(frames, np.nan) for k in MASKS}
    out = {m: {k: v.copy() for k, v in regions.items()} for m in ("mse", "psnr", "ssim", "flip")}
    ecc = np.full((frames, len(ECC_BINS_DEG)), np.nan)
    rays, saccade_rays, snapshot = [], [], None
    if vdp_frames is not None:
        w = vdp_frames
        if w.step != 1 or not (0 <= w.start < w.stop <= seq.moving_frames):
            raise ValueError(f"vdp_frames must be consecutive moving frames, got {vdp_frames}")
    vdp_test, vdp_gaze = [], []
    for i in range(frames):
        seq.apply(r, i)
        r.set_gaze(*gaze[i], saccade=bool(sacc[i]))
        img = r.step()
        # The gaze and foveal rectangle the renderer used for this frame, as it reports them.
        st = r.stats()
        g = st["gaze"]
        rays.append(st["rays"][0])
        saccade_rays.append(st["saccade_rays"])
        ref = refs[seq.state_frame(i)]
        fovea = rect_mask(r.width, r.height, st["fovea"])
        k = i - seq.moving_frames
        full = (i % stride == stride - 1 or post[i]) if k < 0 else (k in still_full)
        fe = frame_errors(ref, img, fovea, display, g, full=full)
        for m in out:
            for reg in MASKS:
                out[m][reg][i] = getattr(fe, m)[reg]
        ecc[i] = fe.ecc_flip
        if i == seq.moving_frames - 1:
            snapshot = np.ascontiguousarray(img[..., :3])
        if vdp_frames is not None and i in vdp_frames:
            vdp_test.append(np.ascontiguousarray(img[..., :3]))
            vdp_gaze.append(g)
    jod, jod_frames = math.nan, None
    extra: dict = {"post_landing": post, "saccade_rays": float(np.sum(saccade_rays))}
    if vdp_frames is not None:
        t = time.perf_counter()
        vdp_ref = np.stack([refs[seq.state_frame(i)] for i in vdp_frames])
        test = np.stack(vdp_test)
        # Identical videos score the maximum, 10 JOD (tests/test_eval_vdp.py): not recomputed.
        exact = np.array_equal(vdp_ref, test)
        jod = 10.0 if exact else fovvdp(vdp_ref, test, np.asarray(vdp_gaze), seq.fps, display)
        jod_frames = (vdp_frames.start, vdp_frames.stop)
        extra["vdp_s"] = time.perf_counter() - t
    return ErrorResult(
        config=cfg,
        sequence=seq.name,
        moving=seq.moving_frames,
        mse=out["mse"],
        psnr=out["psnr"],
        ssim=out["ssim"],
        flip=out["flip"],
        ecc_flip=ecc,
        rays=float(np.mean(rays)),
        snapshot=snapshot,
        jod=jod,
        jod_frames=jod_frames,
        extra=extra,
    )


# The frames after a saccade's landing whose error the report tabulates: 100 ms at 60 Hz.
POST_LANDING_FRAMES = 6


def post_landing(saccade: np.ndarray, frames: int = POST_LANDING_FRAMES) -> np.ndarray:
    """Per frame: whether it is one of the `frames` frames from a landing (the first frame out of
    a saccade) on."""
    s = np.asarray(saccade, bool)
    land = np.flatnonzero(~s[1:] & s[:-1]) + 1
    out = np.zeros(len(s), bool)
    for i in land:
        out[i : i + frames] = True
    return out & ~s


def start_afresh(r: Renderer, seq: Seq, cfg: Config, gaze: tuple[float, float]) -> None:
    """Sets `cfg` on `r` at the sequence's first state and gaze, as from a new renderer: what
    the renderer did before must not reach the result. Two things would: the frame counter, whose
    remainder modulo N is the cycle's phase (which blocks a frame traces), so it is stepped on to
    a multiple of N; and reprojection's surfaces (and adaptive refresh's credits), so
    reprojection is switched off and on again, which forgets them (its next frame traces every
    pixel) and starts the credits anew. Plain RRM's and the baseline's images hold nothing older
    than the N frames `run_config` renders first, each block traced once in them."""
    cfg.apply(r)
    seq.apply(r, 0)
    r.set_gaze(*gaze)
    while r.frame % cfg.n:
        r.step(readback=False)
    if cfg.reproject:
        replace(cfg, reproject=False, adaptive=False).apply(r)
        cfg.apply(r)


def new_renderer(seq: Seq, display: Display, device: str) -> Renderer:
    r = Renderer(seq.scene(), display.width_px, display.height_px, device=device)
    r.configure(
        screen_size_m=display.screen_size_m,
        viewing_distance_m=display.viewing_distance_m,
        block=BLOCK,
    )
    return r
