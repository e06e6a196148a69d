"""Digests of frames, refresh ages and ray-query hits over a fixed set of configurations.

A refactor that must not change what users see runs this on the build before and after and
compares the two JSON files (`--compare OLD NEW` prints every configuration that differs):

    python scripts/frame_digests.py --out /tmp/before.json
    ... rebuild ...
    python scripts/frame_digests.py --out /tmp/after.json --compare /tmp/before.json

Every configuration is small (160x96 or 192x108) so the whole set runs in about a minute on
lavapipe. The hardware traversal is included only where the adapter has ray queries.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys

import numpy as np
import rrm

W, H = 192, 108
STEPS = 14  # more than one cycle of the default N = 12, so every pixel is traced


def digest(a: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()[:16]


def scenes() -> dict[str, rrm.Scene]:
    out = {f"whitted{d}": rrm.scenes.whitted(d) for d in (0, 1, 3)}
    out["lumpy"] = rrm.scenes.lumpy(48, 16)
    out["lumpy-mirror"] = rrm.scenes.lumpy_mirror(48, 16)
    mesh_scene = rrm.scenes.lumpy_mirror(48, 16)
    # "auto" walks the primary rays in packets on lavapipe: the explicit stack, and the
    # subgroups' packets, beside it.
    for traversal in ("stackless", "stack", "subgroup"):
        out[f"lumpy-mirror-{traversal}"] = mesh_scene.with_mesh_options(traversal=traversal)
    out["lumpy-spheres"] = rrm.scenes.lumpy(48, 16).with_mesh_options(bounds="sphere")
    return out


def run_renderer(scene: rrm.Scene, **config: object) -> dict[str, str]:
    r = rrm.Renderer(scene, W, H, device="auto")
    if config:
        r.configure(**config)
    out: dict[str, str] = {}
    for i in range(STEPS):
        r.set_gaze(40 + 7 * i, 30 + 3 * i)
        frame = r.step()
        if i in (0, 5, STEPS - 1):
            out[f"step{i}"] = digest(frame)
    out["last_refresh"] = digest(r.last_refresh())
    out["full"] = digest(r.render_full())
    s = r.stats()
    out["rays"] = str(s["rays"])
    return out


def run_moving(depth: int, debug: dict[str, int] | None = None, **config: object) -> dict[str, str]:
    """The eval's Whitted swing (the camera and the glass sphere moving, then still), where
    reprojection and adaptive refresh do something: one digest over every frame's image and
    refresh ages, and its holes, gaps and rays."""
    from rrm.eval.sequences import whitted_sequence

    seq = whitted_sequence(depth, moving_frames=STEPS)
    try:
        r = rrm.Renderer(rrm.scenes.whitted(depth), W, H, device="auto", debug=debug)
    except ValueError:
        # A build from before the backward warp: it knows no scatter_reprojection, and its
        # reprojection is the scatter.
        debug = {k: v for k, v in (debug or {}).items() if k != "scatter_reprojection"}
        r = rrm.Renderer(rrm.scenes.whitted(depth), W, H, device="auto", debug=debug)
    r.configure(**config)
    h = hashlib.sha256()
    for i in range(STEPS + 2):
        seq.apply(r, i)
        h.update(np.ascontiguousarray(r.step()).tobytes())
        h.update(np.ascontiguousarray(r.last_refresh()).tobytes())
        s = r.stats()
        h.update(repr((s["holes"], s["filled"], s["rays"])).encode())
    return {"frames": h.hexdigest()[:16], "scatter": str(s.get("scatter"))}


def run_trace(hardware: bool, packets: bool = False) -> dict[str, str]:
    """Hits of random rays through each traversal; with `packets`, through the packet walks
    and `coherent=True` instead, each of which must equal the stack's (`--compare` checks)."""
    mesh = rrm.Mesh.lumpy_torus(64, 24)
    rng = np.random.default_rng(7)
    o = rng.normal(size=(20000, 3)).astype(np.float32) * 3
    d = (-o + rng.normal(size=o.shape).astype(np.float32) * 0.3).astype(np.float32)
    out = {}
    walks = ("packet", "interval", "subgroup", "coherent") if packets else ("stack", "stackless")
    for traversal in walks + (("hardware",) if hardware and not packets else ()):
        if traversal == "coherent":
            h = rrm.trace(mesh, o, d, coherent=True)
        else:
            h = rrm.trace(mesh, o, d, traversal=traversal)
        out[traversal] = digest(np.stack([h["t"], h["u"], h["v"]]).astype(np.float32)) + digest(
            h["prim"]
        )
    return out


def collect() -> dict[str, dict[str, str]]:
    res: dict[str, dict[str, str]] = {}
    hardware = _ray_queries()
    for name, scene in scenes().items():
        res[name] = run_renderer(scene)
        print(f"  {name}", file=sys.stderr)
    res["whitted3-degraded"] = run_renderer(rrm.scenes.whitted(3), mode="degraded")
    res["whitted3-degraded-blur"] = run_renderer(
        rrm.scenes.whitted(3), mode="degraded", upsample="blur"
    )
    res["whitted1-serpentine-4x2"] = run_renderer(
        rrm.scenes.whitted(1), group=(4, 2), order="serpentine", block=(4, 4)
    )
    res["whitted1-nofovea"] = run_renderer(rrm.scenes.whitted(1), fovea_deg=0.0)
    # Reprojection through the reference scatter (the default before the backward warp), then
    # through the warp.
    scatter = {"scatter_reprojection": 1}
    for depth in (0, 3):
        res[f"whitted{depth}-moving-reproject"] = run_moving(depth, scatter, reproject=True)
    # The same frames as whitted3-moving-reproject where the device scatters in one pass.
    res["whitted3-moving-reproject-two-pass"] = run_moving(
        3, {"two_pass_scatter": 1, **scatter}, reproject=True
    )
    res["whitted3-moving-adaptive"] = run_moving(3, scatter, reproject=True, adaptive=True)
    for depth in (0, 3):
        res[f"whitted{depth}-moving-warp"] = run_moving(depth, reproject=True)
    res["whitted3-moving-warp-adaptive"] = run_moving(3, reproject=True, adaptive=True)
    if hardware:
        res["lumpy-mirror-hardware"] = run_renderer(
            rrm.scenes.lumpy_mirror(48, 16).with_mesh_options(traversal="hardware")
        )
    res["trace"] = run_trace(hardware)
    res["trace-packets"] = run_trace(hardware, packets=True)
    return res


def _ray_queries() -> bool:
    r = rrm.Renderer(rrm.scenes.whitted(0), 16, 16)
    r.step(readback=False)
    return bool(r.stats()["ray_queries"])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--compare", help="an earlier output to compare with")
    a = ap.parse_args()
    res = collect()
    with open(a.out, "w") as f:
        json.dump(res, f, indent=1, sort_keys=True)
    # The packet walks' hits are the stack's, in this build.
    unequal = [k for k, v in res["trace-packets"].items() if v != res["trace"]["stack"]]
    if unequal:
        names = ", ".join(f"trace-packets.{k}" for k in unequal)
        print(f"DIFFERENT from the stack's hits: {names}")
        return 1
    if not a.compare:
        return 0
    with open(a.compare) as f:
        old = json.load(f)
    both = sorted(set(old) & set(res))
    bad = [
        f"{k}.{field}"
        for k in both
        for field in sorted(set(old[k]) & set(res[k]))
        if old[k][field] != res[k][field]
    ]
    # A configuration or field only one build has (one added since) is listed, not compared.
    only = sorted(set(old) ^ set(res)) + [
        f"{k}.{field}" for k in both for field in sorted(set(old[k]) ^ set(res[k]))
    ]
    print(("identical" if not bad else "DIFFERENT: " + ", ".join(bad)) + f" ({len(both)} compared)")
    if only:
        print("in one file only: " + ", ".join(only))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
