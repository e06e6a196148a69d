"""Frames that must not depend on the device's shape (lavapipe's vector width: 8-wide
subgroups at 256 bits, 4-wide at 128): every scene kind and traversal, full refresh and RRM
steps, reprojection under a moving camera. `python tests/shape_frames.py OUT.npz` writes them
as this process's driver makes them (test_device_shape.py runs it under the other width)."""

from __future__ import annotations

import sys

import numpy as np
import rrm

W, H = 160, 96
STEPS = 6
TRAVERSALS = ("stack", "stackless", "wide", "subgroup", "packet", "interval", "hardware")


def scenes() -> dict[str, rrm.Scene]:
    s = rrm.scenes
    out = {"whitted": s.whitted(3), "lumpy-mirror": s.lumpy_mirror()}
    for t in TRAVERSALS:
        out[f"bunny-{t}"] = s.bunny().with_mesh_options(traversal=t)
        out[f"bunny-mirror-{t}"] = s.bunny_mirror().with_mesh_options(traversal=t)
    return out


def frames(has_ray_queries: bool) -> dict[str, np.ndarray]:
    out = {}
    for name, scene in scenes().items():
        if name.endswith("-hardware") and not has_ray_queries:
            continue
        r = rrm.Renderer(scene, W, H)
        out[f"{name}/full"] = r.render_full()
        for k in range(STEPS):
            r.set_gaze(20 + 20 * k, 30 + 5 * k)
            out[f"{name}/rrm{k}"] = r.step()
        r.configure(preset="reproject")
        cam = r.camera
        eye = np.asarray(cam["eye"], float)
        for k in range(STEPS):
            r.set_camera(eye + [0.02 * k, 0.0, 0.0], cam["target"], cam["up"], cam["fov_deg"])
            out[f"{name}/reproject{k}"] = r.step()
    return out


def adapter() -> str:
    return rrm.Renderer(rrm.scenes.whitted(0), 8, 8).adapter


if __name__ == "__main__":
    has_rq = sys.argv[2] == "1"
    np.savez(sys.argv[1], adapter=np.array(adapter()), **frames(has_rq))
