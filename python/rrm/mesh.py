"""Loading meshes: OBJ, PLY, STL, OFF and GLB through trimesh (quads are triangulated)."""

from __future__ import annotations

import gzip
import os
from pathlib import Path

import numpy as np

from ._core import Mesh

FORMATS = (".obj", ".ply", ".stl", ".off", ".glb", ".gltf")


def load_mesh(path: str | os.PathLike) -> Mesh:
    """Reads a triangle mesh file into an :class:`rrm.Mesh`.

    A file ending in ``.gz`` is read through gzip. Scenes with several parts (GLB) are merged
    into one mesh in world coordinates. Faces with repeated vertices or zero area are dropped
    and counted in ``mesh.dropped``.
    """
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"no mesh file at {p}")
    gz = p.suffix.lower() == ".gz"
    suffix = Path(p.stem).suffix.lower() if gz else p.suffix.lower()
    if suffix not in FORMATS:
        raise ValueError(
            f"unsupported mesh format '{suffix or p.name}'; rrm reads {', '.join(FORMATS)} "
            "(each may be gzip-compressed, as NAME.obj.gz)"
        )
    try:
        import trimesh
    except ImportError as e:  # pragma: no cover - trimesh is a dependency
        raise ImportError("rrm.load_mesh needs trimesh: pip install trimesh") from e
    try:
        if gz:
            with gzip.open(p, "rb") as f:
                m = trimesh.load(f, file_type=suffix[1:], force="mesh", process=False)
        else:
            m = trimesh.load(str(p), force="mesh", process=False)
    except Exception as e:  # trimesh raises many types for malformed files
        raise ValueError(f"cannot read {p}: {e}") from e
    faces = np.asarray(getattr(m, "faces", np.empty((0, 3))), dtype=np.int64)
    verts = np.asarray(getattr(m, "vertices", np.empty((0, 3))), dtype=np.float64)
    if faces.size == 0:
        raise ValueError(f"{p} has no triangles")
    return Mesh(verts, faces.reshape(-1, 3))


def subdivide(mesh: Mesh, times: int = 1) -> Mesh:
    """Splits every triangle into four (midpoint subdivision), ``times`` times: 4^times the
    triangles with the same surface. Used to build large test meshes."""
    import trimesh

    v, f = mesh.vertices.astype(np.float64), mesh.faces.astype(np.int64)
    for _ in range(times):
        v, f = trimesh.remesh.subdivide(v, f)
    return Mesh(v, f)


__all__ = ["FORMATS", "Mesh", "load_mesh", "subdivide"]
