"""Issue 24, item 1's second proxy: a conservatively offset simplified mesh, measured against
the convex hulls rrm uses. `.venv/bin/python benchmarks/offset_mesh_proxy.py [--steps 1000]`.

The simplified mesh is the bunny decimated by quadric edge collapse (fast_simplification; `pip
install fast-simplification rtree scipy` for this benchmark) to a share of its triangles. If
every point of the true surface lies within d of the simplified one, a ball kept r + d off the
simplified mesh (a contact skin of d on its collider) never touches the true one, and rests at
most d + d' above it, d' the distance from the simplified surface back to the true one. Both
are sampled here (each mesh's vertices and 200,000 points on it, against the other), lower
bounds on sound ones, so the gap bound d + d' is optimistic for this proxy; it is set beside
the hull cut's sound bound (`World.cut_gap`).

Speed: the offset proxy collides as the simplified mesh does (the skin is free), so the exact
world on the simplified mesh, stepped beside the exact world on the true mesh with the same
balls under the same gaze, is the most such a proxy can gain, before any per-ball switching.
The perceptual world with hulls (`depth="auto"`) runs beside them for comparison."""

from __future__ import annotations

import argparse
import math

import numpy as np
import rrm
from rrm import gaze, physics, scenes

DT = 1.0 / 60.0
# Shares of the true mesh's triangles kept.
KEEP = {5000: (0.25, 0.1, 0.03), 69451: (0.1, 0.03, 0.01, 0.003)}
SAMPLES = 200_000


def simplify(vertices: np.ndarray, faces: np.ndarray, keep: float):
    """Quadric edge collapse (fast_simplification) to `keep` of the triangles, and the gap
    bound d + d' (sampled; see the module's text)."""
    try:
        import fast_simplification
        import rtree  # noqa: F401  (trimesh's nearest-point queries)
        import scipy  # noqa: F401
    except ImportError as e:
        raise SystemExit(
            f"{e.name} is missing: pip install fast-simplification rtree scipy (for this "
            "benchmark only)"
        ) from None
    import trimesh

    sv, sf = fast_simplification.simplify(
        vertices.astype(np.float32), faces.astype(np.int64), target_reduction=1.0 - keep
    )
    true = trimesh.Trimesh(vertices, faces, process=False)
    simple = trimesh.Trimesh(sv, sf, process=False)

    def far(a, b) -> float:
        pts = np.vstack([a.vertices, a.sample(SAMPLES, seed=0)])
        return float(b.nearest.on_surface(pts)[1].max())

    return sv.astype(np.float32), sf.astype(np.uint32), far(true, simple) + far(simple, true)


def run(triangles: int, steps: int, seed: int) -> list[dict]:
    scene = scenes.bunny_rain(50, triangles, seed)
    mesh = scene.mesh
    v, f = np.asarray(mesh.vertices, float), np.asarray(mesh.faces)
    worlds = {"exact": physics.World(scene, mode="exact")}
    worlds["hulls auto"] = physics.World(scene, mode="perceptual", depth="auto", proxy="hull")
    info = {"exact": (mesh.triangle_count, math.nan), "hulls auto": (mesh.triangle_count, math.nan)}
    for keep in KEEP.get(triangles, (0.1, 0.03, 0.01)):
        sv, sf, gap = simplify(v, f, keep)
        simple = rrm.Scene.mesh_rain(rrm.Mesh(sv, sf), len(scene.spheres), seed)
        try:
            w = physics.World(simple, mode="exact")
        except ValueError as e:  # the decimation flipped or duplicated a face
            print(f"keep {keep:g}: the simplified mesh is refused ({e})")
            continue
        # The same balls: the simplified scene is placed (scaled to stand 1 tall) within a
        # fraction of a millimetre of the true one; its balls are put where the true scene's are.
        for name, c, _ in scene.spheres:
            w.place(name, c)
        worlds[f"offset {keep:g}"] = w
        info[f"offset {keep:g}"] = (len(sf), gap)
    cfg = worlds["hulls auto"].config
    tr = gaze.synthetic_trace(
        steps * DT + 1.0, 1.0 / DT, width=cfg["width"], height=cfg["height"], seed=seed
    )
    times = {k: [] for k in worlds}
    coll = {k: [] for k in worlds}
    for k in range(steps):
        g = (
            float(np.clip(tr["x"][k], 0, cfg["width"] - 1)),
            float(np.clip(tr["y"][k], 0, cfg["height"] - 1)),
        )
        for name, w in worlds.items():
            w.step(g)
            t = w.timing()
            times[name].append(t["step_ms"])
            coll[name].append(t["collision_ms"] + t["choose_ms"])
    e_ms, e_cd = float(np.mean(times["exact"])), float(np.mean(coll["exact"]))
    hull_gaps = []
    for dd in range(worlds["hulls auto"].tree_depth + 1):
        try:
            hull_gaps.append(worlds["hulls auto"].cut_gap(dd))
        except ValueError:  # below the deepest cut with proxies
            break
    rows = []
    for name in worlds:
        tris, gap = info[name]
        ms, cd = float(np.mean(times[name])), float(np.mean(coll[name]))
        rows.append(
            {
                "proxy": name,
                "triangles": tris,
                "gap_bound_mm": gap * 1e3 if name.startswith("offset") else math.nan,
                "step_ms": ms,
                "speedup": e_ms / ms,
                "collision_ms": cd,
                "collision_speedup": e_cd / cd,
            }
        )
    print(f"\n{triangles} triangles, 50 balls, {steps} steps (means per step)")
    print("proxy                 triangles  gap bound(mm)  step ms  speedup  collision ms  speedup")
    for r in rows:
        gb = "" if math.isnan(r["gap_bound_mm"]) else f"{r['gap_bound_mm']:.1f}"
        print(
            f"{r['proxy']:20s} {r['triangles']:>10,} {gb:>14s} {r['step_ms']:8.3f}"
            f" {r['speedup']:8.2f} {r['collision_ms']:13.3f} {r['collision_speedup']:8.2f}"
        )
    print("hull cut gap bound by depth (mm): " + ", ".join(f"{g * 1e3:.0f}" for g in hull_gaps))
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--triangles", default="5000,69451")
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    for n in a.triangles.split(","):
        run(int(n), a.steps, a.seed)


if __name__ == "__main__":
    main()
