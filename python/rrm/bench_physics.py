"""`rrm bench-physics`: the paper's physics scene (50 balls on the bunny) stepped side by side
with exact collisions, with perceptual ones, and in pybullet, under one synthetic gaze trace.

Every step runs the three worlds one after the other with the same gaze, so machine noise hits
all three alike; times are means over the steps (the paper averaged 1000 frames). The errors are
measured against the true surface: penetration (the deepest any body goes, in the perceptual
world and, beside it, in the exact one), the resting gap of peripheral bodies (coarse, touching
the mesh's stand-in, slower than REST_SPEED), and the divergence of the perceptual run's
positions from the exact run's.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np

from . import gaze, physics, scenes
from ._extras import require

DT = 1.0 / 60.0
# Most balls a scene holds (the renderer's limit); the bench adds the rest to the worlds.
SCENE_BALLS = 64
# A body slower than this (m/s) counts as resting: a ball rolling at 5 cm/s moves under a
# millimetre per step.
REST_SPEED = 0.05
# The gaze of `--gaze away`: far off the image, so every ball is peripheral (what the coarse
# stand-ins gain with no ball held exact in the fovea).
AWAY = (-5000.0, -5000.0)
KEYS = (
    "bodies",
    "triangles",
    "depth",
    "proxy",
    "gaze",
    "proxy_build_ms",
    "exact_ms",
    "perceptual_ms",
    "speedup",
    "pybullet_ms",
    "coarse_fraction",
    "max_penetration_m",
    "exact_penetration_m",
    "mean_gap_m",
    "max_gap_deg",
    "rms_divergence_m",
    "mesh_share",
    "mesh_speedup",
)


class PyBulletScene:
    """The same scene in pybullet: the mesh as GEOM_MESH with GEOM_FORCE_CONCAVE_TRIMESH, the
    floor as a static box, the balls with Rapier's mass (density 1), friction, damping and dt.
    Solvers keep their defaults (Rapier 4 iterations, pybullet's own)."""

    def __init__(self, scene, extra, angular_damping: float, dt: float = DT):
        pb = require("pybullet", "the pybullet comparison (rrm bench-physics)")
        self.pb = pb
        self.client = pb.connect(pb.DIRECT)
        c = self.client
        pb.setGravity(0, -9.81, 0, physicsClientId=c)
        pb.setTimeStep(dt, physicsClientId=c)
        m = scene.mesh
        shape = pb.createCollisionShape(
            pb.GEOM_MESH,
            vertices=m.vertices.astype(float).tolist(),
            indices=m.faces.astype(int).ravel().tolist(),
            flags=pb.GEOM_FORCE_CONCAVE_TRIMESH,
            physicsClientId=c,
        )
        pb.createMultiBody(0, shape, physicsClientId=c)
        floor = pb.createCollisionShape(
            pb.GEOM_BOX, halfExtents=[8.0, 0.05, 8.0], physicsClientId=c
        )
        pb.createMultiBody(0, floor, basePosition=[0, -0.05, 0], physicsClientId=c)
        self.bodies = []
        for _, center, radius in [*scene.spheres, *extra]:
            s = pb.createCollisionShape(pb.GEOM_SPHERE, radius=radius, physicsClientId=c)
            mass = 4.0 / 3.0 * math.pi * radius**3
            b = pb.createMultiBody(mass, s, basePosition=list(center), physicsClientId=c)
            pb.changeDynamics(
                b,
                -1,
                lateralFriction=0.5,
                restitution=0.0,
                linearDamping=0.0,
                angularDamping=angular_damping,
                physicsClientId=c,
            )
            self.bodies.append(b)

    def step(self) -> float:
        t0 = time.perf_counter()
        self.pb.stepSimulation(physicsClientId=self.client)
        return (time.perf_counter() - t0) * 1e3

    def close(self) -> None:
        self.pb.disconnect(physicsClientId=self.client)


def extra_balls(scene, bodies: int, seed: int) -> list[tuple[str, tuple, float]]:
    """Balls beyond the scene's (a scene holds at most SCENE_BALLS): drawn like its own, over
    the mesh's footprint, in a column as much taller as there are more of them, 2.5 radii
    apart from each other and from the scene's."""
    r = scene.spheres[0][2]
    have = np.empty((bodies, 3))
    n = len(scene.spheres)
    have[:n] = [c for _, c, _ in scene.spheres]
    lo, hi = (np.asarray(v, float) for v in scene.mesh.bounds)
    top = 1.2 + 1.2 * bodies / n
    rng = np.random.default_rng(seed)
    out = []
    while n < bodies:
        c = np.array([rng.uniform(lo[0], hi[0]), rng.uniform(1.2, top), rng.uniform(lo[2], hi[2])])
        if np.linalg.norm(have[:n] - c, axis=1).min() > 2.5 * r:
            have[n] = c
            n += 1
            out.append((f"extra{len(out)}", tuple(float(x) for x in c), r))
    return out


class Skipped(Exception):
    """A row the mesh cannot have: a fixed depth beyond its proxy's levels or cuts (the offset
    proxy has 3 levels on the 5k bunny, 5 on the 69k one; the hulls' cuts go deeper)."""


def measure(
    bodies: int = 50,
    triangles: int = 5000,
    depth: str | int = "auto",
    steps: int = 1000,
    seed: int = 0,
    pybullet: bool = True,
    proxy: str = "offset",
    gaze_kind: str = "synthetic",
) -> dict:
    """One record of the benchmark for one mesh size (see KEYS); `gaze_kind` "synthetic" (a
    seeded eye-movement trace) or "away" (off the image)."""
    if gaze_kind not in ("synthetic", "away"):
        raise ValueError(f"gaze must be 'synthetic' or 'away', got {gaze_kind!r}")
    scene = scenes.bunny_rain(bodies=min(bodies, SCENE_BALLS), triangles=triangles, seed=seed)
    extra = extra_balls(scene, bodies, seed)
    try:
        perc = physics.World(scene, mode="perceptual", depth=depth, proxy=proxy)
    except ValueError as e:
        if depth in ("auto", "top"):
            raise
        raise Skipped(f"depth {depth} with proxy {proxy!r} on {triangles} triangles: {e}") from e
    exact = physics.World(scene, mode="exact")
    for w in (exact, perc):
        for name, c, r in extra:
            w.add_ball(name, c, r)
    pb = PyBulletScene(scene, extra, perc.config["angular_damping"]) if pybullet else None
    w, h = perc.config["width"], perc.config["height"]
    tr = gaze.synthetic_trace(steps * DT + 1.0, 1.0 / DT, width=w, height=h, seed=seed)
    gx = np.clip(tr["x"][:steps], 0, w - 1)
    gy = np.clip(tr["y"][:steps], 0, h - 1)
    t_exact, t_perc, t_pb = [], [], []
    cd_exact, cd_perc, t_choose = [], [], []
    coarse = probes = 0
    # Deepest any ball went into the true surface, in each world: Rapier's solver lets a
    # contact sink up to its allowed linear error (1 mm) under a heavy pile, exact or not.
    max_pen = exact_pen = 0.0
    gaps_m, gaps_deg, below = [], [], []
    sq_div = 0.0
    for k in range(steps):
        g = (float(gx[k]), float(gy[k])) if gaze_kind == "synthetic" else AWAY
        exact.step(g)
        te = exact.timing()
        perc.step(g)
        tp = perc.timing()
        if pb is not None:
            t_pb.append(pb.step())
        t_exact.append(te["step_ms"])
        t_perc.append(tp["step_ms"])
        cd_exact.append(te["collision_ms"])
        cd_perc.append(tp["collision_ms"] + tp["choose_ms"])
        t_choose.append(tp["choose_ms"])
        coarse += tp["coarse_bodies"]
        probes += tp["probes"]
        se, sp = exact.states(g), perc.states(g)
        exact_pen = max(exact_pen, float(-se["surface_m"].min()))
        max_pen = max(max_pen, float(-sp["surface_m"].min()))
        rest = (
            (sp["depth"] >= 0)
            & sp["on_mesh"]
            & (np.linalg.norm(sp["velocity"], axis=1) < REST_SPEED)
        )
        gaps_m.extend(sp["surface_m"][rest].tolist())
        gaps_deg.extend(sp["surface_deg"][rest].tolist())
        below.extend((sp["surface_deg"][rest] <= sp["limit_deg"][rest]).tolist())
        sq_div += float(((se["center"] - sp["center"]) ** 2).sum(axis=1).mean())
    if pb is not None:
        pb.close()
    e_ms, p_ms = float(np.mean(t_exact)), float(np.mean(t_perc))
    share = float(np.mean(cd_exact)) / e_ms
    return {
        "bodies": bodies,
        "triangles": triangles,
        "depth": depth,
        "proxy": proxy,
        "gaze": gaze_kind,
        "proxy_build_ms": perc.proxy_stats["build_ms"],
        "proxy_origin": perc.proxy_stats["origin"],
        "proxy_faces": perc.proxy_stats["faces"],
        "steps": steps,
        "exact_ms": e_ms,
        "perceptual_ms": p_ms,
        "speedup": e_ms / p_ms,
        "pybullet_ms": float(np.mean(t_pb)) if t_pb else None,
        "coarse_fraction": coarse / (steps * bodies),
        "max_penetration_m": max_pen,
        "exact_penetration_m": exact_pen,
        "mean_gap_m": float(np.mean(gaps_m)) if gaps_m else 0.0,
        "max_gap_m": float(np.max(gaps_m)) if gaps_m else 0.0,
        "max_gap_deg": float(np.max(gaps_deg)) if gaps_deg else 0.0,
        "resting_peripheral_body_steps": len(gaps_m),
        "gap_below_acuity_fraction": float(np.mean(below)) if below else 1.0,
        "rms_divergence_m": math.sqrt(sq_div / steps),
        "mesh_share": share,
        "mesh_speedup": float(np.mean(cd_exact)) / float(np.mean(cd_perc)),
        "choose_ms": float(np.mean(t_choose)),
        "probes_per_step": probes / steps,
        "tree_depth": perc.tree_depth,
    }


def _row(r: dict) -> str:
    pb = f"{r['pybullet_ms']:8.3f}" if r["pybullet_ms"] is not None else "       -"
    return (
        f"{r['bodies']:>6} {str(r['depth']):>5} {r['proxy']:>4} {r['proxy_build_ms'] / 1e3:6.2f}"
        f"{r['proxy_origin'][0]}"
        f" {r['triangles']:>9,} {r['exact_ms']:8.3f} {r['perceptual_ms']:8.3f} {r['speedup']:6.2f}x"
        f" {pb} {r['coarse_fraction']:7.1%} {r['max_penetration_m'] * 1e3:7.3f}"
        f"/{r['exact_penetration_m'] * 1e3:.3f}"
        f" {r['mean_gap_m'] * 1e3:7.2f} {r['max_gap_m'] * 1e3:7.2f} {r['max_gap_deg']:7.3f}"
        f" {r['gap_below_acuity_fraction']:6.1%} {r['rms_divergence_m'] * 1e3:7.1f}"
        f" {r['mesh_share']:6.1%} {r['mesh_speedup']:6.2f}x"
    )


def run_bench_physics(
    bodies: int | tuple[int, ...] = 50,
    triangles: tuple[int, ...] = (5000, 69451),
    depth: str | int | tuple[str | int, ...] = "auto",
    steps: int = 1000,
    json_path: str | None = None,
    pybullet: bool = True,
    seed: int = 0,
    proxy: str | tuple[str, ...] = "offset",
    gaze_kind: str = "synthetic",
) -> list[dict]:
    """Every combination of `bodies` x `triangles` x `depth` x `proxy`, a row each; a fixed
    depth a proxy does not have on a mesh is skipped with its reason, the other rows run."""
    as_tuple = lambda v: v if isinstance(v, tuple) else (v,)  # noqa: E731
    bodies_, depths, proxies = as_tuple(bodies), as_tuple(depth), as_tuple(proxy)
    if pybullet:  # fail before minutes of stepping, not at the first comparison
        require("pybullet", "the pybullet comparison (rrm bench-physics; --no-pybullet skips it)")
    print(
        f"rrm bench-physics: balls on the bunny, {steps} steps at dt = 1/60, {gaze_kind} gaze; "
        "times are means per step (ms)",
        flush=True,
    )
    print(
        "bodies depth kind  build(s) triangles    exact   percep speedup pybullet  coarse"
        " pen/exact(mm)"
        " gap(mm) max(mm)"
        "  max(deg) <acuity div(mm)  cd%   cd-speedup"
    )
    out = []
    for b in bodies_:
        for n in triangles:
            for d in depths:
                for k in proxies:
                    try:
                        r = measure(b, n, d, steps, seed, pybullet, k, gaze_kind)
                    except Skipped as e:
                        print(f"skipped: {e}", flush=True)
                        continue
                    out.append(r)
                    print(_row(r), flush=True)
    print(
        "build: the perceptual world's proxies (s; b built now, d loaded from the disk cache, "
        "m kept in memory, r rebuilt); "
        "exact/percep: Rapier step with exact / perceptual collisions (the choice included); "
        "gap: resting peripheral bodies above the true surface; <acuity: share of those below "
        "the acuity limit; div: RMS distance between the two runs' bodies; cd%: collision "
        "detection's share of the exact step, cd-speedup: of that part alone (choice included)."
    )
    if json_path:
        Path(json_path).parent.mkdir(parents=True, exist_ok=True)
        Path(json_path).write_text(json.dumps(out, indent=2) + "\n")
        print(f"wrote {json_path}")
    return out
