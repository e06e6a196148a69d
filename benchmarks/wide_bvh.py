"""The wide BVH against the BVH2 walks on the same rays, alternating (issue 12 item 4).

    .venv/bin/python benchmarks/wide_bvh.py [--rounds 5] [--size 1920x1080] [--device auto]

The 69,451-triangle bunny (the procedural lumpy torus of the same size without the shared
models), 1080p primary rays from `rrm bench-mesh`'s two cameras ("frame": 17% of the rays hit,
"tight": most do). Each round traces every (camera, traversal) once through `rrm.trace`, the
order of the traversals rotating from round to round, so the machine's drift and another
process's load fall on all of them alike; it prints every round, then the median and best
Mrays/s per traversal and camera, and checks that every traversal returns the stack's hits
(face index for face index). Node memory comes from the renderer's `stats()["bvh"]`. Then the
same alternation for whole frames: `render_full()` of the paper's bunny scene (the 5k bunny on
the textured floor, primary rays and shadows) at the same size, wall time per frame.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np
import rrm
from rrm.bench_mesh import CAMERAS, primary_rays

TRAVERSALS = ("stack", "wide", "stackless")
TRI_BYTES = 48


def mesh() -> rrm.Mesh:
    try:
        return rrm.scenes.bunny_mesh(triangles=69451)
    except FileNotFoundError as e:
        print(f"{e}; using the procedural lumpy torus instead", file=sys.stderr)
        return rrm.Mesh.lumpy_torus(257, 135)


def node_bytes(m: rrm.Mesh, traversal: str) -> int:
    s = rrm.Scene.mesh_floor(m).with_mesh_options(traversal=traversal)
    b = rrm.Renderer(s, 8, 8).stats()["bvh"]
    return b["gpu_bytes"] - TRI_BYTES * b["triangles"]


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--size", default="1920x1080")
    p.add_argument("--device", default="auto")
    a = p.parse_args()
    w, h = (int(x) for x in a.size.split("x"))
    m = mesh()
    adapter = rrm.Renderer(rrm.scenes.whitted(0), 8, 8, device=a.device).stats()["adapter"]
    print(f"adapter: {adapter}")
    print(f"{m.triangle_count} triangles, {w}x{h} primary rays, {a.rounds} rounds")
    for t in ("stack", "wide"):
        print(f"node memory, {t}: {node_bytes(m, t) / 2**20:.2f} MiB")
    rays = {cam: primary_rays(m, w, h, fill=fill) for cam, fill in CAMERAS.items()}
    ref = {}
    for cam, (o, d) in rays.items():
        for t in TRAVERSALS:  # warm-up: pipelines, uploads, buffers
            hits = rrm.trace(m, o, d, device=a.device, traversal=t)
            if t == "stack":
                ref[cam] = hits
            else:
                same = np.array_equal(hits["prim"], ref[cam]["prim"])
                print(f"{cam}: {t} hits == stack hits: {same}")
                if not same:
                    n = int(np.sum(hits["prim"] != ref[cam]["prim"]))
                    print(f"  {n} of {len(o)} rays differ")
        print(f"{cam}: hit fraction {float(np.mean(ref[cam]['prim'] >= 0)):.2f}")
    mr: dict[tuple[str, str], list[float]] = {}
    for r in range(a.rounds):
        order = TRAVERSALS[r % 3 :] + TRAVERSALS[: r % 3]
        line = [f"round {r + 1}:"]
        for cam, (o, d) in rays.items():
            for t in order:
                t0 = time.perf_counter()
                rrm.trace(m, o, d, device=a.device, traversal=t)
                v = len(o) / (time.perf_counter() - t0) / 1e6
                mr.setdefault((cam, t), []).append(v)
                line.append(f"{cam}/{t} {v:.2f}")
        print("  ".join(line), flush=True)
    print(f"\n{'camera':>6} {'traversal':>10} {'median':>7} {'best':>7}  Mrays/s")
    for cam in rays:
        for t in TRAVERSALS:
            v = mr[(cam, t)]
            print(f"{cam:>6} {t:>10} {statistics.median(v):>7.2f} {max(v):>7.2f}")
        ratio = statistics.median(mr[(cam, "wide")]) / statistics.median(mr[(cam, "stack")])
        print(f"{cam:>6} wide / stack (medians): {ratio:.2f}")
    frames(a, w, h)


def frames(a: argparse.Namespace, w: int, h: int) -> None:
    try:
        scene = rrm.scenes.bunny()
    except FileNotFoundError as e:
        print(f"{e}; using the lumpy torus scene instead", file=sys.stderr)
        scene = rrm.scenes.lumpy()
    rs = {
        t: rrm.Renderer(scene.with_mesh_options(traversal=t), w, h, device=a.device)
        for t in TRAVERSALS
    }
    images = {t: r.render_full() for t, r in rs.items()}  # warm-up
    for t in TRAVERSALS[1:]:
        print(f"frame: {t} image == stack image: {np.array_equal(images[t], images['stack'])}")
    ms: dict[str, list[float]] = {}
    for r in range(a.rounds):
        order = TRAVERSALS[r % 3 :] + TRAVERSALS[: r % 3]
        for t in order:
            t0 = time.perf_counter()
            rs[t].render_full()
            ms.setdefault(t, []).append((time.perf_counter() - t0) * 1e3)
    print(f"\nbunny scene, render_full() {w}x{h}, ms: median / best")
    for t in TRAVERSALS:
        print(f"{t:>10} {statistics.median(ms[t]):>8.1f} {min(ms[t]):>8.1f}")


if __name__ == "__main__":
    main()
