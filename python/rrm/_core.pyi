from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

class DeviceError(RuntimeError): ...

def adapters() -> list[dict[str, str]]: ...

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
def gaze_load_trace(path: str) -> dict[str, npt.NDArray[np.generic]]: ...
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

class Scene:
    @staticmethod
    def whitted(depth: int = 3) -> Scene: ...
    @property
    def depth(self) -> int: ...
    @property
    def objects(self) -> list[str]: ...
    @property
    def features(self) -> list[tuple[str, float]]: ...

class Renderer:
    def __init__(
        self, scene: Scene, width: int = 1920, height: int = 1080, device: str = "auto"
    ) -> None: ...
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
    ) -> None: ...
    @property
    def config(self) -> dict[str, object]: ...
    def set_gaze(self, x: float, y: float) -> None: ...
    @property
    def gaze(self) -> tuple[float, float]: ...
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
