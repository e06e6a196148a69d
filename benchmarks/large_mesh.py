"""Meshes past one storage binding: build time, memory, bindings, ray throughput and a 1080p
frame for procedural meshes of millions of triangles (`rrm.Mesh.lumpy_torus`).

    .venv/bin/python benchmarks/large_mesh.py [--triangles 3500000,6000000] [--device auto]

Rays: 1080p primary rays with the mesh filling 180% of the view (bench-mesh's "tight" camera),
best of 3 after a warm-up call. Memory is the process's peak resident set after each step (on
lavapipe the GPU buffers are host memory too), so the figures are cumulative: read them as
"what it takes to get here".
"""

from __future__ import annotations

import argparse
import math
import os
import resource
import time

import numpy as np
import rrm
from rrm.bench_mesh import primary_rays

# A BVH of millions of triangles is hundreds of MB: not worth caching for a benchmark.
os.environ.setdefault("RRM_CACHE_DIR", "off")


def peak_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def torus_for(triangles: int) -> rrm.Mesh:
    # 2 * nu * nv faces with nu = 2 nv (squarish quads): nv = sqrt(triangles / 4).
    nv = round(math.sqrt(triangles / 4))
    return rrm.Mesh.lumpy_torus(2 * nv, nv)


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--triangles", default="3500000,6000000")
    p.add_argument("--device", default="auto")
    a = p.parse_args()
    print(
        f"{'triangles':>10} {'build ms':>9} {'nodes':>9} {'bindings':>8} {'GPU MB':>7} "
        f"{'Mrays/s':>8} {'hit':>5} {'1080p ms':>9} {'peak MiB':>9}"
    )
    for n in (int(x) for x in a.triangles.split(",")):
        m = torus_for(n)
        b = m.build(cache=False)
        o, d = primary_rays(m, 1920, 1080, fill=1.8)
        rrm.trace(m, o, d, device=a.device)  # upload, pipeline, first-use costs
        best = math.inf
        for _ in range(3):
            t0 = time.perf_counter()
            h = rrm.trace(m, o, d, device=a.device)
            best = min(best, time.perf_counter() - t0)
        mrays = len(o) / best / 1e6
        r = rrm.Renderer(rrm.scenes.mesh(m), 1920, 1080, device=a.device)
        r.render_full()
        t0 = time.perf_counter()
        img = r.render_full()
        frame_ms = (time.perf_counter() - t0) * 1e3
        s = r.stats()["bvh"]
        assert img.shape == (1080, 1920, 4) and (h["prim"] >= 0).any()
        print(
            f"{m.triangle_count:>10} {b['build_ms']:>9.0f} {b['nodes']:>9} {s['bindings']:>8} "
            f"{s['gpu_bytes'] / 1e6:>7.0f} {mrays:>8.2f} {np.mean(h['prim'] >= 0):>5.2f} "
            f"{frame_ms:>9.0f} {peak_mib():>9.0f}",
            flush=True,
        )
        del r, m, h


if __name__ == "__main__":
    main()
