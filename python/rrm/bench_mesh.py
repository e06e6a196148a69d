"""`rrm bench-mesh`: BVH build and primary-ray throughput on meshes, side by side with Embree.

Primary rays: a pinhole camera with a 40 degree vertical field of view looking at the mesh's
centre from the front, one ray per pixel at 1920x1080, from two distances: "frame" (the mesh's
height fills 80% of the view, many rays miss) and "tight" (it fills 260%: most rays hit). rrm
runs `rrm.trace` on the GPU (the adapter printed); Embree runs through the `embreex` package (a
benchmark-only dependency) on the very same rays, in one thread per core over chunks of them:
embreex releases the GIL while it traces, so threads share one scene and scale (Embree's
strongest configuration here, stronger than the worker processes used before). Both sides take
numpy rays and return numpy hits; each row prints the fraction of rays that hit. The rays are an
image's in row order, so the packet walks ("packet": four rays to an invocation, "interval":
the same entering inner nodes by one interval test of the four, "subgroup": a subgroup's lanes
together) trace them with `coherent=True`, as a caller with such rays would.
Build times are single-threaded (rrm's builder is).

`rrm.trace` pays for converting, uploading and reading back its rays; the renderer's primary
pass pays for none of that, so the last table gives its throughput too: the camera rays of a
full refresh of `rrm.scenes.mesh(mesh)` at the same size over the pass's GPU time (the pass also
shades and traces a shadow ray per surface hit), for each traversal and "auto".
"""

from __future__ import annotations

import os
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from functools import partial

import numpy as np

from . import scenes
from ._core import Mesh, Renderer, trace
from ._extras import require

# Camera name -> the fraction of the view's height the mesh fills.
CAMERAS = {"frame": 0.8, "tight": 2.6}
# The traversals of the throughput rows; the packet walks get the rays as coherent.
TRAVERSALS = ("stack", "stackless", "wide", "hardware", "packet", "interval", "subgroup")
PACKETS = ("packet", "interval", "subgroup")


def primary_rays(mesh: Mesh, width: int, height: int, fov_deg: float = 40.0, fill: float = 0.8):
    lo, hi = (np.array(x, dtype=np.float64) for x in mesh.bounds)
    c = (lo + hi) / 2
    th = np.tan(np.radians(fov_deg) / 2)
    tw = th * width / height
    # Back from the mesh's front face so that its height fills `fill` of the view.
    dist = 0.5 * float(hi[1] - lo[1]) / (fill * th) + 0.5 * float(hi[2] - lo[2])
    eye = c + np.array([0.0, 0.0, dist])
    ys, xs = np.mgrid[0:height, 0:width]
    dx = ((xs + 0.5) / width * 2 - 1) * tw
    dy = (1 - (ys + 0.5) / height * 2) * th
    d = np.stack([dx, dy, -np.ones_like(dx)], -1).reshape(-1, 3).astype(np.float32)
    o = np.broadcast_to(eye.astype(np.float32), d.shape).copy()
    return o, d


class Embree:
    """One Embree scene traced by `threads` threads over chunks of the rays."""

    def __init__(self, mesh: Mesh, threads: int | None = None):
        mc = require("embreex.mesh_construction", "the Embree comparison (rrm bench-mesh)")
        rtcs = require("embreex.rtcore_scene", "the Embree comparison (rrm bench-mesh)")
        self.scene = rtcs.EmbreeScene()
        mc.TriangleMesh(self.scene, mesh.vertices.astype(np.float32), mesh.faces.astype(np.int32))
        self.threads = threads or os.cpu_count() or 1
        self.pool = ThreadPoolExecutor(self.threads)
        # The scene is committed on the first query: warm it outside the timings.
        self.trace(np.zeros((64, 3), np.float32), np.ones((64, 3), np.float32))

    def _chunk(self, args):
        o, d = args
        r = self.scene.run(o, d, output=1)
        return r["tfar"], r["primID"]

    def trace(self, o, d):
        n = self.threads * 8
        chunks = list(zip(np.array_split(o, n), np.array_split(d, n), strict=True))
        parts = list(self.pool.map(self._chunk, chunks))
        t = np.concatenate([p[0] for p in parts])
        prim = np.concatenate([p[1] for p in parts]).astype(np.int64) & 0xFFFFFFFF
        return t, np.where(prim == 0xFFFFFFFF, -1, prim)

    def close(self):
        self.pool.shutdown()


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
    if embree:
        require("embreex", "the Embree comparison (rrm bench-mesh; --no-embree skips it)")
    try:
        base = scenes.bunny_mesh(triangles=69451)
    except FileNotFoundError as e:
        # Without the shared data: a procedural mesh of the same size (2 * 257 * 135 faces).
        print(f"{e}; using the procedural lumpy torus instead", file=sys.stderr)
        base = Mesh.lumpy_torus(257, 135)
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
    threads = os.cpu_count() or 1
    print("\nPrimary-ray throughput (Mrays/s), the same rays on both sides:")
    hdr = f"{'triangles':>10} {'camera':>6} {'hit':>5} {'traversal':>10} {'bounds':>7} {'rrm':>7}"
    print(hdr + (f" {f'embree x{threads}':>10} {'ratio':>6} {'agree':>6}" if embree else ""))
    for m in meshes.values():
        e = Embree(m, threads) if embree else None
        for cam, fill in CAMERAS.items():
            o, d = primary_rays(m, width, height, fill=fill)
            emb = None
            if e is not None:
                et, (_, eprim) = _best(partial(e.trace, o, d), repeats)
                emb = (len(o) / et / 1e6, eprim)
            for bounds in ("aabb", "sphere"):
                m.build(bounds=bounds)
                for trav in TRAVERSALS:
                    if trav in ("wide", "hardware") and bounds != "aabb":
                        # The wide BVH quantises boxes; the device's own tree has its own.
                        continue
                    go = partial(
                        trace, m, o, d, device=device, traversal=trav, coherent=trav in PACKETS
                    )
                    try:
                        trace(m, o[:4096], d[:4096], device=device, traversal=trav)
                        t, h = _best(go, repeats)
                    except (ValueError, RuntimeError) as err:
                        print(
                            f"{m.triangle_count:>10} {cam:>6} {trav:>10} {bounds:>7}  failed: {err}"
                        )
                        continue
                    mr = len(o) / t / 1e6
                    hit = float(np.mean(h["prim"] >= 0))
                    line = (
                        f"{m.triangle_count:>10} {cam:>6} {hit:>5.2f} {trav:>10} {bounds:>7} "
                        f"{mr:>7.2f}"
                    )
                    row = {
                        "kind": "trace",
                        "triangles": m.triangle_count,
                        "camera": cam,
                        "hit_fraction": hit,
                        "traversal": trav,
                        "bounds": bounds,
                        "mrays": mr,
                    }
                    if emb:
                        agree = float(np.mean((h["prim"] >= 0) == (emb[1] >= 0)))
                        line += f" {emb[0]:>10.2f} {mr / emb[0]:>6.2f} {agree:>6.4f}"
                        row.update(
                            embree_mrays=emb[0],
                            embree_threads=threads,
                            ratio=mr / emb[0],
                            agree=agree,
                        )
                    print(line)
                    rows.append(row)
        if e is not None:
            e.close()
    rows += _primary_pass(meshes, width, height, device, repeats)
    return rows


def _primary_pass(meshes: dict, width: int, height: int, device: str, repeats: int) -> list[dict]:
    """The renderer's primary pass on each mesh: camera rays over its GPU time."""
    print(
        f"\nRenderer primary pass, full refresh of rrm.scenes.mesh at {width}x{height}, best of "
        f"{repeats}:\ncamera rays over the pass's GPU time (which includes shading and shadow rays)"
    )
    print("walks: camera rays / their shadow rays / secondary rays")
    print(f"{'triangles':>10} {'traversal':>10} {'walks':>24} {'pass ms':>8} {'Mrays/s':>8}")
    rows = []
    for m in meshes.values():
        for trav in ("stack", *PACKETS, "auto"):
            try:
                r = Renderer(
                    scenes.mesh(m).with_mesh_options(traversal=trav), width, height, device=device
                )
            except (ValueError, RuntimeError) as err:
                print(f"{m.triangle_count:>10} {trav:>10}  failed: {err}")
                continue
            r.render_full()
            ms = []
            for _ in range(repeats):
                r.render_full()
                ms.append(r.stats()["gpu_ms"]["primary"])
            walks = r.stats()["bvh"]["traversal_by_pass"]
            walk = f"{walks['primary']}/{walks['primary_shadows']}/{walks['secondary']}"
            mr = width * height / min(ms) / 1e3
            print(f"{m.triangle_count:>10} {trav:>10} {walk:>24} {min(ms):>8.1f} {mr:>8.2f}")
            rows.append(
                {
                    "kind": "primary_pass",
                    "triangles": m.triangle_count,
                    "traversal": trav,
                    "walks": walks,
                    "pass_ms": min(ms),
                    "mrays": mr,
                }
            )
    return rows
