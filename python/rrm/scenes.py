"""Built-in scenes."""

from __future__ import annotations

import os
from pathlib import Path

from ._core import Mesh, Scene

# The test meshes and gaze recordings live beside the repository (../shared), never inside it.
_SHARED_ENV = "RRM_SHARED"
_MODELS_ENV = "RRM_MODELS"
BUNNY_FILES = {5000: "stanford-bunny-5k.obj", 69451: "stanford-bunny.obj"}


def whitted(depth: int = 3) -> Scene:
    """The classic Whitted scene (the paper's Fig. 11a/b): checkerboard floor, mirror sphere,
    glass sphere, one point light with hard shadows, a sky.

    ``depth`` is the number of secondary (reflection/refraction) levels; 0 traces primary rays
    and shadows only, the paper's "without secondary rays".
    """
    return Scene.whitted(depth)


def shared_dir() -> Path:
    """The project's shared data (test meshes in ``models/``, gaze recordings in ``gaze/``):
    ``$RRM_SHARED``, else ``../shared`` beside the repository (or beside the current directory)."""
    env = os.environ.get(_SHARED_ENV)
    if env:
        return Path(env)
    repo = Path(__file__).resolve().parents[2]
    for base in (repo, Path.cwd()):
        d = base.parent / "shared"
        if d.is_dir():
            return d
    return repo.parent / "shared"


def models_dir() -> Path:
    """Where the bundled test meshes are looked for: ``$RRM_MODELS``, else
    ``shared_dir()/models``."""
    env = os.environ.get(_MODELS_ENV)
    return Path(env) if env else shared_dir() / "models"


def bunny_mesh(path: str | os.PathLike | None = None, triangles: int = 5000) -> Mesh:
    """The Stanford bunny as an :class:`rrm.Mesh`: 5,000 triangles (the paper's) or 69,451."""
    from .mesh import load_mesh

    if path is None:
        if triangles not in BUNNY_FILES:
            raise ValueError(
                f"triangles must be one of {sorted(BUNNY_FILES)} (the bundled bunnies), "
                f"got {triangles}; pass path= for another model"
            )
        path = models_dir() / BUNNY_FILES[triangles]
        if not Path(path).is_file():
            raise FileNotFoundError(
                f"the bunny model is not at {path}; pass path= or set ${_MODELS_ENV}"
            )
    return load_mesh(path)


def bunny(path: str | os.PathLike | None = None, triangles: int = 5000) -> Scene:
    """The paper's Fig. 11c: the Stanford bunny on a textured floor, primary rays and shadows.

    ``path`` defaults to the 5,000-triangle bunny in ``models_dir()``; ``triangles=69451``
    picks the full-resolution bunny.
    """
    return Scene.mesh_floor(bunny_mesh(path, triangles))


def bunny_mirror(
    path: str | os.PathLike | None = None, triangles: int = 5000, depth: int = 2
) -> Scene:
    """The bunny beside a mirror sphere: secondary rays hit the mesh."""
    return Scene.mesh_mirror(bunny_mesh(path, triangles), depth)


def lumpy(nu: int = 96, nv: int = 32) -> Scene:
    """A procedural closed mesh on the textured floor (``Mesh.lumpy_torus``: a dented torus,
    2 * nu * nv triangles): the bunny scene's properties with no model file."""
    return Scene.mesh_floor(Mesh.lumpy_torus(nu, nv))


def lumpy_mirror(nu: int = 96, nv: int = 32, depth: int = 2) -> Scene:
    """The procedural mesh beside a mirror sphere: secondary rays hit the mesh."""
    return Scene.mesh_mirror(Mesh.lumpy_torus(nu, nv), depth)


def bunny_rain(
    bodies: int = 50, triangles: int = 5000, seed: int = 0, path: str | os.PathLike | None = None
) -> Scene:
    """The paper's physics scene: ``bodies`` balls held above the bunny on the floor, random for
    ``seed``, to be dropped by :class:`rrm.physics.World`. The holes in the bunny's base are
    capped (``Mesh.capped()``): physics needs a closed surface, and the rendered mesh is the same
    one."""
    return Scene.mesh_rain(bunny_mesh(path, triangles).capped(), bodies, seed)


def mesh(m: Mesh) -> Scene:
    """Any mesh on the textured floor, scaled to stand 1 unit tall."""
    return Scene.mesh_floor(m)


__all__ = [
    "BUNNY_FILES",
    "bunny",
    "bunny_mesh",
    "bunny_mirror",
    "lumpy",
    "lumpy_mirror",
    "bunny_rain",
    "mesh",
    "models_dir",
    "shared_dir",
    "whitted",
]
