"""rrm: Refresh Rate Modulation, a gaze-contingent ray tracer on wgpu compute.

The foveal region around the gaze is re-traced every frame; the periphery once every N frames,
from a persistent GPU pixel buffer that keeps the stale pixels (Smith, Booth & Bailey, 2014).

    import rrm
    r = rrm.Renderer(rrm.scenes.whitted(depth=3), width=1920, height=1080)
    r.configure(group=(3, 4), order="serpentine", fovea_deg=5.0)
    r.set_gaze(960.0, 540.0)
    img = r.step()          # (H, W, 4) uint8
"""

from . import gaze, physics, scenes
from ._core import DeviceError, Mesh, Renderer, Scene, adapters, trace, trace_reference
from ._extras import MissingExtra
from .mesh import load_mesh
from .viewer import ViewError, view

__all__ = [
    "DeviceError",
    "Mesh",
    "MissingExtra",
    "Renderer",
    "Scene",
    "ViewError",
    "adapters",
    "gaze",
    "load_mesh",
    "physics",
    "scenes",
    "trace",
    "trace_reference",
    "view",
]
__version__ = "0.1.0"


def __getattr__(name: str):
    # `rrm.eval` (the evaluation harness) loads on first use: it brings in FLIP and matplotlib,
    # which rendering alone does not need.
    if name == "eval":
        import importlib

        return importlib.import_module(".eval", __name__)
    raise AttributeError(f"module 'rrm' has no attribute '{name}'")
