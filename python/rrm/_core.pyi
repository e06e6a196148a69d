import os
import pathlib
from collections.abc import Callable, Sequence
from typing import Any, final

import numpy as np
import numpy.typing as npt
from typing_extensions import disjoint_base

# Defaults that are tuples or named constants are written `...` with the value in a comment:
# PyO3's text signatures show them as `...`, and stubtest compares every other default.

__all__ = [
    "BUNNY_FILES",
    "BUNNY_TRIANGLES",
    "DEFAULT_SCREEN_SIZE_M",
    "DEFAULT_SIZE",
    "DEFAULT_VIEWING_DISTANCE_M",
    "GAZE_MIN_CONFIDENCE",
    "GAZE_TRACE_FORMATS",
    "HID_USAGE_EYE_TRACKER",
    "HID_USAGE_PAGE",
    "LUMPY_SIZE",
    "PRESETS",
    "RAIN_BODIES",
    "RAIN_SEED",
    "SCHEDULE_DEFAULTS",
    "DeviceError",
    "FilterConfig",
    "Mapping",
    "Mesh",
    "OneEuroFilter",
    "PushSource",
    "Renderer",
    "ReplaySource",
    "Sample",
    "Scene",
    "Source",
    "UdpSource",
    "World",
    "adapters",
    "eccentricity_deg",
    "gaze_clock_ns",
    "gaze_hid_example",
    "gaze_load_trace",
    "gaze_native_datagram",
    "gaze_parse_hid_report",
    "gaze_remap",
    "gaze_synthetic_trace",
    "max_period",
    "models_dir",
    "scene_registry",
    "set_package_data",
    "shared_dir",
    "trace",
    "trace_reference",
    "view_main",
]

# The default display of every API that takes one (rrm_core's Display::DEFAULT): a 24-inch 16:9
# monitor viewed from 0.6 m.
DEFAULT_SCREEN_SIZE_M: tuple[float, float]
DEFAULT_VIEWING_DISTANCE_M: float
# Recorded gaze files (rrm_core::gaze::recorded): the formats read, Pupil's confidence threshold.
GAZE_MIN_CONFIDENCE: float
GAZE_TRACE_FORMATS: list[str]

# The core's registry (rrm_core::scene::registry, schedule::Preset): the image size every API
# defaults to, the modes configure(preset=...) takes, ScheduleConfig's defaults (with
# Renderer.config's keys less the ones derived for an image size), the bundled bunnies by
# triangle count, the procedural mesh's size and the physics scene's balls and seed.
DEFAULT_SIZE: tuple[int, int]
PRESETS: list[str]
SCHEDULE_DEFAULTS: dict[str, object]
BUNNY_FILES: dict[int, str]
BUNNY_TRIANGLES: int
LUMPY_SIZE: tuple[int, int]
RAIN_BODIES: int
RAIN_SEED: int
# The HID usage page of eye trackers (HUTRR74) and its Eye Tracker usage.
HID_USAGE_PAGE: int
HID_USAGE_EYE_TRACKER: int

def scene_registry() -> list[dict[str, object]]: ...
def shared_dir(bases: Sequence[str | os.PathLike[str]]) -> pathlib.Path: ...
def models_dir(bases: Sequence[str | os.PathLike[str]]) -> pathlib.Path: ...
def set_package_data(dir: str | os.PathLike[str]) -> None: ...
def max_period(
    n: int,
    adaptive: bool = False,
    rates: str = "uniform",
    *,
    saccade_repay: float = 0.0,
    saccade_cap: float = 1.0,
) -> int: ...
def eccentricity_deg(
    width: int,
    height: int,
    gaze: Sequence[float],
    screen_size_m: tuple[float, float] = ...,  # DEFAULT_SCREEN_SIZE_M
    viewing_distance_m: float = ...,  # DEFAULT_VIEWING_DISTANCE_M
) -> npt.NDArray[np.float32]: ...

class DeviceError(RuntimeError): ...

def adapters() -> list[dict[str, str]]: ...

@final
class Mesh:
    def __new__(cls, vertices: npt.ArrayLike, faces: npt.ArrayLike) -> Mesh: ...
    @staticmethod
    def lumpy_torus(nu: int = 96, nv: int = 32) -> Mesh: ...
    @property
    def vertices(self) -> npt.NDArray[np.float32]: ...
    @property
    def faces(self) -> npt.NDArray[np.uint32]: ...
    @property
    def triangle_count(self) -> int: ...
    @property
    def dropped(self) -> int: ...
    @property
    def bounds(self) -> tuple[list[float], list[float]]: ...
    def build(
        self, leaf_size: int = 4, bounds: str = "aabb", bins: int = 16, cache: bool = True
    ) -> dict[str, object]: ...
    def build_stats(self) -> dict[str, object]: ...
    @property
    def is_closed(self) -> bool: ...
    def capped(self) -> Mesh: ...
    def __len__(self) -> int: ...

def trace(
    mesh: Mesh,
    origins: npt.ArrayLike,
    directions: npt.ArrayLike,
    tmax: float | npt.ArrayLike | None = None,
    *,
    device: str = "auto",
    traversal: str | None = None,
    coherent: bool = False,
) -> dict[str, np.ndarray]: ...
def trace_reference(
    mesh: Mesh,
    origins: npt.ArrayLike,
    directions: npt.ArrayLike,
    tmax: float | npt.ArrayLike | None = None,
    *,
    brute_force: bool = False,
) -> dict[str, np.ndarray]: ...

# Gaze (wrapped by rrm.gaze)
def gaze_synthetic_trace(
    duration_s: float,
    rate_hz: float,
    size_px: tuple[float, float],
    screen_size_m: tuple[float, float],
    viewing_distance_m: float,
    seed: int,
    blinks_per_min: float,
) -> dict[str, npt.NDArray[np.generic]]: ...
def gaze_load_trace(
    path: str, format: str | None = None, min_confidence: float = ..., block: int | None = None
) -> dict[str, Any]: ...
def gaze_parse_hid_report(descriptor: bytes, report: bytes) -> dict[str, int | bool]: ...
def gaze_hid_example(timestamp_us: int, gaze_x: int, gaze_y: int) -> tuple[bytes, bytes]: ...
def gaze_native_datagram(
    seq: int, t_us: int, x: float, y: float, valid: bool = True, normalised: bool = False
) -> bytes: ...
def gaze_clock_ns() -> int: ...

@final
class Sample:
    @property
    def x(self) -> float: ...
    @property
    def y(self) -> float: ...
    @property
    def raw_x(self) -> float: ...
    @property
    def raw_y(self) -> float: ...
    @property
    def t_us(self) -> int: ...
    @property
    def valid(self) -> bool: ...
    @property
    def stale(self) -> bool: ...
    @property
    def saccade(self) -> bool: ...
    @property
    def seq(self) -> int | None: ...
    @property
    def arrival_ns(self) -> int: ...
    @property
    def available_ns(self) -> int: ...

@final
class Mapping:
    def __new__(
        cls,
        tracker_size: tuple[float, float] = ...,  # (1920.0, 1080.0)
        window_offset: tuple[float, float] = ...,  # (0.0, 0.0)
        window_size: tuple[float, float] | None = None,
        render_size: tuple[float, float] | None = None,
    ) -> Mapping: ...
    @property
    def tracker_size(self) -> tuple[float, float]: ...
    @property
    def window_offset(self) -> tuple[float, float]: ...
    @property
    def window_size(self) -> tuple[float, float]: ...
    @property
    def render_size(self) -> tuple[float, float]: ...
    def to_render(self, x: float, y: float, normalised: bool = False) -> tuple[float, float]: ...

@final
class FilterConfig:
    def __new__(
        cls,
        *,
        enabled: bool = True,
        min_cutoff: float = 1.0,
        beta: float = 0.3,
        d_cutoff: float = 1.0,
        saccade_deg_s: float = 100.0,
        velocity_cutoff_hz: float = 40.0,
        saccade_passthrough: bool = True,
        reset_gap_ms: float = 100.0,
    ) -> FilterConfig: ...
    def as_dict(self) -> dict[str, float | bool]: ...

@final
class OneEuroFilter:
    def __new__(
        cls, min_cutoff: float = 1.0, beta: float = 0.3, d_cutoff: float = 1.0
    ) -> OneEuroFilter: ...
    def __call__(self, t_s: float, x: float) -> float: ...
    def filter(
        self, t_s: npt.NDArray[np.float64], x: npt.NDArray[np.float64]
    ) -> npt.NDArray[np.float64]: ...
    def reset(self) -> None: ...

@disjoint_base
class Source:
    def latest(self) -> Sample | None: ...
    @property
    def stale(self) -> bool: ...
    def stats(self) -> dict[str, object]: ...
    @property
    def running(self) -> bool: ...
    @property
    def mapping(self) -> Mapping: ...
    @property
    def filter(self) -> FilterConfig: ...
    def close(self) -> None: ...
    def __enter__(self) -> Source: ...
    def __exit__(self, *args: object) -> None: ...

@final
class UdpSource(Source):
    def __new__(
        cls,
        port: int = 0,
        format: str = "native",
        host: str = "127.0.0.1",
        *,
        tracker: tuple[str, int] | None = None,
        mapping: Mapping | None = None,
        filter: FilterConfig | None = None,
        stale_ms: float = 100.0,
        screen_size_m: tuple[float, float] = ...,  # DEFAULT_SCREEN_SIZE_M
        viewing_distance_m: float = ...,  # DEFAULT_VIEWING_DISTANCE_M
    ) -> UdpSource: ...
    @property
    def port(self) -> int: ...
    @property
    def host(self) -> str: ...
    @property
    def format(self) -> str: ...

@final
class ReplaySource(Source):
    def __new__(
        cls,
        path: str | os.PathLike[str],
        speed: float = 1.0,
        *,
        loop: bool = False,
        format: str | None = None,
        min_confidence: float = ...,  # GAZE_MIN_CONFIDENCE
        mapping: Mapping | None = None,
        filter: FilterConfig | None = None,
        stale_ms: float = 100.0,
        screen_size_m: tuple[float, float] = ...,  # DEFAULT_SCREEN_SIZE_M
        viewing_distance_m: float = ...,  # DEFAULT_VIEWING_DISTANCE_M
    ) -> ReplaySource: ...
    @property
    def samples(self) -> int: ...
    @property
    def format(self) -> str: ...
    @property
    def done(self) -> bool: ...

@disjoint_base
class PushSource(Source):
    def __new__(
        cls,
        *,
        descriptor: bytes | None = None,
        mapping: Mapping | None = None,
        filter: FilterConfig | None = None,
        stale_ms: float = 100.0,
        screen_size_m: tuple[float, float] = ...,  # DEFAULT_SCREEN_SIZE_M
        viewing_distance_m: float = ...,  # DEFAULT_VIEWING_DISTANCE_M
        check_clock: bool = True,
    ) -> PushSource: ...
    def push(
        self,
        x: float,
        y: float,
        t_us: int,
        valid: bool = True,
        *,
        seq: int | None = None,
        normalised: bool = False,
    ) -> bool: ...
    def push_report(self, report: bytes) -> bool: ...

def gaze_remap(
    x: npt.NDArray[np.float64],
    y: npt.NDArray[np.float64],
    src_size_px: tuple[float, float],
    src_screen_m: tuple[float, float],
    src_distance_m: float,
    dst_size_px: tuple[float, float],
    dst_screen_m: tuple[float, float],
    dst_distance_m: float,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...

@final
class Scene:
    @staticmethod
    def whitted(depth: int = 3) -> Scene: ...
    @staticmethod
    def builtin(name: str, depth: int | None = None, mesh: Mesh | None = None) -> Scene: ...
    @staticmethod
    def mesh_floor(mesh: Mesh) -> Scene: ...
    @staticmethod
    def mesh_mirror(mesh: Mesh, depth: int = 2) -> Scene: ...
    @staticmethod
    def mesh_rain(mesh: Mesh, bodies: int = 50, seed: int = 0) -> Scene: ...
    @property
    def mesh(self) -> Mesh | None: ...
    @property
    def spheres(self) -> list[tuple[str, list[float], float]]: ...
    @property
    def camera(self) -> dict[str, object]: ...
    def with_mesh_options(
        self,
        *,
        traversal: str | None = None,
        bounds: str | None = None,
        leaf_size: int | None = None,
        bins: int | None = None,
    ) -> Scene: ...
    @property
    def triangles(self) -> int: ...
    @property
    def depth(self) -> int: ...
    @property
    def objects(self) -> list[str]: ...
    @property
    def features(self) -> list[tuple[str, float]]: ...
    def to_bytes(self) -> bytes: ...
    @staticmethod
    def from_bytes(data: bytes) -> Scene: ...
    def __reduce__(self) -> tuple[Callable[[bytes], Scene], tuple[bytes]]: ...

@final
class Renderer:
    def __new__(
        cls,
        scene: Scene,
        width: int = 1920,
        height: int = 1080,
        device: str = "auto",
        debug: dict[str, int] | None = None,
    ) -> Renderer: ...
    def configure(
        self,
        *,
        group: tuple[int, int] | None = None,
        order: str | Sequence[int] | None = None,
        fovea_deg: float | None = None,
        block: tuple[int, int] | None = None,
        screen_size_m: tuple[float, float] | None = None,
        viewing_distance_m: float | None = None,
        mode: str | None = None,
        upsample: str | None = None,
        reproject: bool | None = None,
        adaptive: bool | None = None,
        rates: str | None = None,
        saccade_refresh: bool | None = None,
        saccade_cap: float | None = None,
        saccade_repay: float | None = None,
        preset: str | None = None,
    ) -> None: ...
    @property
    def config(self) -> dict[str, object]: ...
    def set_gaze(self, x: float, y: float, *, saccade: bool = False) -> None: ...
    def attach_gaze(self, source: object | None) -> None: ...
    @property
    def gaze(self) -> tuple[float, float]: ...
    @property
    def camera(self) -> dict[str, object]: ...
    def set_camera(
        self,
        eye: Sequence[float] | npt.ArrayLike,
        target: Sequence[float] | npt.ArrayLike,
        up: Sequence[float] | npt.ArrayLike | None = None,
        fov_deg: float = 45.0,
    ) -> None: ...
    def set_object(
        self,
        name: str,
        *,
        center: Sequence[float] | npt.ArrayLike | None = None,
        radius: float | None = None,
    ) -> None: ...
    @property
    def objects(self) -> list[str]: ...
    def step(self, readback: bool = True) -> npt.NDArray[np.uint8] | None: ...
    def publish_lsl(self, name: str | None) -> Any: ...
    def render_full(self) -> npt.NDArray[np.uint8]: ...
    def last_refresh(self) -> npt.NDArray[np.int64]: ...
    def stats(self) -> dict[str, object]: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def frame(self) -> int: ...
    @property
    def adapter(self) -> str: ...
    @property
    def depth(self) -> int: ...
    def _lose_device(self) -> None: ...

def view_main(args: list[str]) -> None:
    """Runs the live view (crates/rrm-view) with command-line `args` until its window closes.
    Raises with the viewer's message: ValueError for a bad configuration (before any window
    opens), DeviceError for no display or Vulkan driver or a lost device, RuntimeError for any
    other failure. One window event loop per process: `rrm.view()` runs it in a child process."""

@final
class World:
    def __new__(
        cls,
        scene: Scene,
        *,
        mode: str = "perceptual",
        depth: str | int | None = None,
        proxy: str = "offset",
        fovea_deg: float | None = None,
        margin_deg: float | None = None,
        hysteresis_deg: float | None = None,
        dt: float | None = None,
        skin_m: float | None = None,
        soft_ccd_m: float | None = None,
        width: int = 1920,
        height: int = 1080,
        screen_size_m: tuple[float, float] | None = None,
        viewing_distance_m: float | None = None,
    ) -> World: ...
    def step(self, gaze: Sequence[float]) -> None: ...
    @property
    def positions(self) -> npt.NDArray[np.float32]: ...
    @property
    def names(self) -> list[str]: ...
    def __len__(self) -> int: ...
    @property
    def steps(self) -> int: ...
    @property
    def tree_depth(self) -> int: ...
    def cut_gap(self, depth: int) -> float: ...
    @property
    def proxy_stats(self) -> dict[str, Any]: ...
    @property
    def proxy_levels(self) -> list[dict[str, float]]: ...
    def states(self, gaze: Sequence[float]) -> dict[str, np.ndarray]: ...
    def timing(self) -> dict[str, float]: ...
    def sync(self, renderer: Renderer) -> None: ...
    def add_ball(self, name: str, center: Sequence[float], radius: float) -> None: ...
    def place(
        self, name: str, center: Sequence[float], velocity: Sequence[float] | None = None
    ) -> None: ...
    def set_camera(
        self,
        eye: Sequence[float],
        target: Sequence[float],
        up: Sequence[float] | None = None,
        fov_deg: float | None = None,
    ) -> None: ...
    @property
    def config(self) -> dict[str, object]: ...
