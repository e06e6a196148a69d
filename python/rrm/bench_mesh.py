"""`rrm bench-mesh`: BVH build and primary-ray throughput on meshes, side by side with Embree.

Primary rays: the issue's setup, a pinhole camera with a 40 degree vertical field of view looking
at the mesh's centre from the front, one ray per pixel at 1920x1080. rrm runs `rrm.trace` on the
GPU (the adapter printed); Embree runs through the `embreex` package (a benchmark-only
dependency) in 2 worker processes over chunks of rays, each with its own copy of the scene, so
that both sides use the machine's two cores. Both sides take numpy rays and return numpy hits.
Build times are single-threaded (rrm's builder is).
"""

from __future__ import annotations

import multiprocessing as mp
import time
from functools import partial

import numpy as np

from . import scenes
from ._core import Mesh, trace
from ._extras import require

_EMBREE = {}


def primary_rays(mesh: Mesh, width: int, height: int, fov_deg: float = 40.0):
    lo, hi = (np.array(x, dtype=np.float64) for x in mesh.bounds)
    c, ext = (lo + hi) / 2, float((hi - lo).max())
    th = np.tan(np.radians(fov_deg) / 2)
    tw = th * width / height
    # Far enough back that the mesh's height fills about 80% of the view.
    dist = 0.5 * float(hi[1] - lo[1]) / (0.8 * th) + 0.5 * float(hi[2] - lo[2])
    eye = c + np.array([0.0, 0.0, max(dist, ext)])
    ys, xs = np.mgrid[0:height, 0:width]
    dx = ((xs + 0.5) / width * 2 - 1) * tw
    dy = (1 - (ys + 0.5) / height * 2) * th
    d = np.stack([dx, dy, -np.ones_like(dx)], -1).reshape(-1, 3).astype(np.float32)
    o = np.broadcast_to(eye.astype(np.float32), d.shape).copy()
    return o, d


def _embree_init(vertices, faces):
    mc = require("embreex.mesh_construction", "the Embree comparison")
    rtcs = require("embreex.rtcore_scene", "the Embree comparison")

    s = rtcs.EmbreeScene()
    mc.TriangleMesh(s, vertices, faces)
    _EMBREE["scene"] = s


def _embree_chunk(args):
    o, d = args
    r = _EMBREE["scene"].run(o, d, output=1)
    return r["tfar"], r["primID"]


class Embree:
    """Embree in `workers` processes (embreex holds the GIL, so threads would not scale)."""

    def __init__(self, mesh: Mesh, workers: int = 2):
        require("embreex", "the Embree comparison (rrm bench-mesh)")
        v = mesh.vertices.astype(np.float32)
        f = mesh.faces.astype(np.int32)
        self.workers = workers
        self.pool = mp.get_context("fork").Pool(workers, _embree_init, (v, f))
        # Warm every worker (scene build, first-call costs) outside the timings.
        o = np.zeros((workers * 4, 3), np.float32)
        d = np.ones((workers * 4, 3), np.float32)
        self.trace(o, d)

    def trace(self, o, d):
        chunks = [
            (a, b)
            for a, b in zip(
                np.array_split(o, self.workers * 4),
                np.array_split(d, self.workers * 4),
                strict=True,
            )
        ]
        parts = self.pool.map(_embree_chunk, chunks)
        t = np.concatenate([p[0] for p in parts])
        prim = np.concatenate([p[1] for p in parts])
        return t, prim

    def close(self):
        self.pool.close()
        self.pool.join()


def _best(fn, repeats):
    times = []
    out = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def subdivide_to(mesh: Mesh, target: int) -> Mesh:
    """Midpoint-subdivides the mesh until it has at least `target` triangles; the last round
    splits only as many faces as needed (T-junctions there do not matter for throughput)."""
    import trimesh

    v, f = mesh.vertices.astype(np.float64), mesh.faces.astype(np.int64)
    while len(f) * 4 <= target:
        v, f = trimesh.remesh.subdivide(v, f)
    extra = (target - len(f)) // 3
    if extra > 0:
        v, f = trimesh.remesh.subdivide(v, f, face_index=np.arange(extra))
    return Mesh(v, f)


def run_bench_mesh(
    width: int = 1920,
    height: int = 1080,
    sizes: tuple[int, ...] = (69451, 500_000, 2_000_000),
    device: str = "auto",
    repeats: int = 3,
    embree: bool = True,
) -> list[dict]:
    base = scenes.bunny_mesh(triangles=69451)
    rows = []
    print(f"rays: {width}x{height} primary, 40 deg vertical FOV; best of {repeats}")
    print("\nBVH build, one core (binned SAH, 16 bins, leaf size 4):")
    print(f"{'triangles':>10} {'bounds':>7} {'build ms':>9} {'SAH cost':>9} {'nodes':>8} {'MB':>6}")
    meshes = {}
    for n in sizes:
        m = base if n <= base.triangle_count else subdivide_to(base, n)
        meshes[n] = m
        for bounds in ("aabb", "sphere"):
            ms = min(m.build(bounds=bounds, cache=False)["build_ms"] for _ in range(repeats))
            s = m.build_stats()
            print(
                f"{m.triangle_count:>10} {bounds:>7} {ms:>9.1f} {s['sah_cost']:>9.2f} "
                f"{s['nodes']:>8} {s['bytes'] / 2**20:>6.1f}"
            )
            rows.append(
                {
                    "kind": "build",
                    "triangles": m.triangle_count,
                    "bounds": bounds,
                    "build_ms": ms,
                    "sah_cost": s["sah_cost"],
                    "bytes": s["bytes"],
                }
            )
    print("\nPrimary-ray throughput (Mrays/s):")
    hdr = f"{'triangles':>10} {'traversal':>10} {'bounds':>7} {'rrm':>7}"
    print(hdr + (f" {'embree x2':>10} {'ratio':>6} {'agree':>6}" if embree else ""))
    for m in meshes.values():
        o, d = primary_rays(m, width, height)
        emb = None
        if embree:
            e = Embree(m)
            et, (_, eprim) = _best(partial(e.trace, o, d), repeats)
            e.close()
            emb = (len(o) / et / 1e6, eprim)
        for bounds in ("aabb", "sphere"):
            m.build(bounds=bounds)
            for trav in ("stack", "stackless"):
                try:
                    trace(m, o[:4096], d[:4096], device=device, traversal=trav)
                    t, h = _best(partial(trace, m, o, d, device=device, traversal=trav), repeats)
                except (ValueError, RuntimeError) as err:
                    print(f"{m.triangle_count:>10} {trav:>10} {bounds:>7}  failed: {err}")
                    continue
                mr = len(o) / t / 1e6
                line = f"{m.triangle_count:>10} {trav:>10} {bounds:>7} {mr:>7.2f}"
                row = {
                    "kind": "trace",
                    "triangles": m.triangle_count,
                    "traversal": trav,
                    "bounds": bounds,
                    "mrays": mr,
                }
                if emb:
                    ehit = (emb[1].astype(np.int64) & 0xFFFFFFFF) != 0xFFFFFFFF
                    agree = float(np.mean((h["prim"] >= 0) == ehit))
                    line += f" {emb[0]:>10.2f} {mr / emb[0]:>6.2f} {agree:>6.4f}"
                    row.update(embree_mrays=emb[0], ratio=mr / emb[0], agree=agree)
                print(line)
                rows.append(row)
    return rows
