"""Built-in scenes, by name from the core's registry (``registry()``: names, default depths and
cameras, the model files) or by their own functions with their extra options.

A mesh scene at depth 0 stands its mesh on the floor; above 0 it puts the mesh beside a mirror
sphere (``bunny`` and ``bunny-mirror`` differ only in their default depth)."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

from . import _core
from ._core import Mesh, Scene

_REGISTRY: dict[str, dict[str, Any]] = {s["name"]: s for s in _core.scene_registry()}
# The test meshes and gaze recordings live beside the repository (../shared), never inside it.
_MODELS_ENV = "RRM_MODELS"
BUNNY_FILES: dict[int, str] = dict(_core.BUNNY_FILES)
# What the wheel carries (data/README.md): the paper's 5k bunny, gzip-compressed. The core reads
# it from here too (the viewer's bunny scenes), once this package has told it where it is.
PACKAGE_DATA = Path(__file__).resolve().parent / "data"
_core.set_package_data(PACKAGE_DATA)
NAMES: tuple[str, ...] = tuple(_REGISTRY)


def registry() -> list[dict[str, Any]]:
    """The built-in scenes, in order: ``name``, ``about``, ``depth`` (the default),
    ``bench_depths``, ``mesh`` ("bunny", "lumpy" or None), ``rain`` (the physics scene) and
    ``camera`` (its start, as ``Renderer.set_camera``'s keywords)."""
    return [dict(s) for s in _REGISTRY.values()]


def default_depth(name: str) -> int:
    """The depth the built-in scene ``name`` has when none is asked for."""
    return int(_info(name)["depth"])


def _info(name: str) -> dict[str, Any]:
    if name not in _REGISTRY:
        raise ValueError(f"unknown scene '{name}'; choose from {', '.join(NAMES)}")
    return _REGISTRY[name]


def whitted(depth: int = _REGISTRY["whitted"]["depth"]) -> Scene:
    """The classic Whitted scene (the paper's Fig. 11a/b): checkerboard floor, mirror sphere,
    glass sphere, one point light with hard shadows, a sky.

    ``depth`` is the number of secondary (reflection/refraction) levels; 0 traces primary rays
    and shadows only, the paper's "without secondary rays".
    """
    return Scene.whitted(depth)


def _bases() -> list[Path]:
    # ../shared beside this package's repository, or beside the current directory.
    return [Path(__file__).resolve().parents[2], Path.cwd()]


def shared_dir() -> Path:
    """The project's shared data (test meshes in ``models/``, gaze recordings in ``gaze/``):
    ``$RRM_SHARED``, else ``../shared`` beside the repository (or beside the current directory)."""
    return Path(_core.shared_dir(_bases()))


def models_dir() -> Path:
    """Where the bundled test meshes are looked for: ``$RRM_MODELS``, else
    ``shared_dir()/models``."""
    return Path(_core.models_dir(_bases()))


def bunny_mesh(
    path: str | os.PathLike | None = None, triangles: int = _core.BUNNY_TRIANGLES
) -> Mesh:
    """The Stanford bunny as an :class:`rrm.Mesh`: 5,000 triangles (the paper's) or 69,451, from
    ``models_dir()``; the 5,000-triangle one falls back to the copy this package carries."""
    from .mesh import load_mesh

    if path is None:
        if triangles not in BUNNY_FILES:
            raise ValueError(
                f"triangles must be one of {sorted(BUNNY_FILES)} (the bundled bunnies), "
                f"got {triangles}; pass path= for another model"
            )
        path = models_dir() / BUNNY_FILES[triangles]
        if not path.is_file():
            packaged = PACKAGE_DATA / (BUNNY_FILES[triangles] + ".gz")
            if packaged.is_file():
                return load_mesh(packaged)
            raise FileNotFoundError(
                f"the bunny model is not at {path} (the wheel carries only the "
                f"{_core.BUNNY_TRIANGLES}-triangle one); pass path= or set ${_MODELS_ENV}"
            )
    return load_mesh(path)


def build(name: str, depth: int | None = None) -> Scene:
    """The built-in scene ``name`` (``registry()``) at ``depth`` (None: its own). The bunny is
    read with trimesh (``bunny_mesh``), the others as their functions make them."""
    info = _info(name)
    mesh = {"bunny": bunny_mesh, "lumpy": Mesh.lumpy_torus}.get(info["mesh"])
    return Scene.builtin(name, depth, mesh() if mesh else None)


def bunny(path: str | os.PathLike | None = None, triangles: int = _core.BUNNY_TRIANGLES) -> Scene:
    """The paper's Fig. 11c: the Stanford bunny on a textured floor, primary rays and shadows.

    ``path`` defaults to the 5,000-triangle bunny in ``models_dir()``; ``triangles=69451``
    picks the full-resolution bunny.
    """
    return Scene.mesh_floor(bunny_mesh(path, triangles))


def bunny_mirror(
    path: str | os.PathLike | None = None,
    triangles: int = _core.BUNNY_TRIANGLES,
    depth: int = _REGISTRY["bunny-mirror"]["depth"],
) -> Scene:
    """The bunny beside a mirror sphere: secondary rays hit the mesh."""
    return Scene.mesh_mirror(bunny_mesh(path, triangles), depth)


def lumpy(nu: int = _core.LUMPY_SIZE[0], nv: int = _core.LUMPY_SIZE[1]) -> Scene:
    """A procedural closed mesh on the textured floor (``Mesh.lumpy_torus``: a dented torus,
    2 * nu * nv triangles): the bunny scene's properties with no model file."""
    return Scene.mesh_floor(Mesh.lumpy_torus(nu, nv))


def lumpy_mirror(
    nu: int = _core.LUMPY_SIZE[0],
    nv: int = _core.LUMPY_SIZE[1],
    depth: int = _REGISTRY["lumpy-mirror"]["depth"],
) -> Scene:
    """The procedural mesh beside a mirror sphere: secondary rays hit the mesh."""
    return Scene.mesh_mirror(Mesh.lumpy_torus(nu, nv), depth)


def bunny_rain(
    bodies: int = _core.RAIN_BODIES,
    triangles: int = _core.BUNNY_TRIANGLES,
    seed: int = _core.RAIN_SEED,
    path: str | os.PathLike | None = None,
) -> Scene:
    """The paper's physics scene: ``bodies`` balls held above the bunny on the floor, random for
    ``seed``, to be dropped by :class:`rrm.physics.World`. The holes in the bunny's base are
    capped (``Mesh.capped()``): physics needs a closed surface, and the rendered mesh is the same
    one."""
    return Scene.mesh_rain(bunny_mesh(path, triangles).capped(), bodies, seed)


def mesh(m: Mesh) -> Scene:
    """Any mesh on the textured floor, scaled to stand 1 unit tall."""
    return Scene.mesh_floor(m)


def orbit(camera: dict[str, Any], yaw: float, rise: float = 0.0) -> dict[str, Any]:
    """``camera`` (``Renderer.set_camera``'s keywords, as ``Scene.camera`` gives them) swung
    ``yaw`` radians about the vertical axis through its target, its eye ``rise`` higher."""
    (ex, ey, ez), (tx, _, tz) = camera["eye"], camera["target"]
    r = math.hypot(ex - tx, ez - tz)
    a = math.atan2(ex - tx, ez - tz) + yaw
    return {**camera, "eye": (tx + r * math.sin(a), ey + rise, tz + r * math.cos(a))}


__all__ = [
    "BUNNY_FILES",
    "NAMES",
    "build",
    "bunny",
    "bunny_mesh",
    "bunny_mirror",
    "bunny_rain",
    "default_depth",
    "lumpy",
    "lumpy_mirror",
    "mesh",
    "models_dir",
    "orbit",
    "registry",
    "shared_dir",
    "whitted",
]
