"""`rrm demo --physics`: the paper's physics scene rendered by RRM while the balls fall, the gaze
sweeping across it; writes a short image sequence with the fovea outlined."""

from __future__ import annotations

import math
from pathlib import Path

from . import physics
from ._core import Renderer
from .demo import outline_fovea
from .png import write_png
from .scenes import bunny_rain


def run_demo_physics(
    out_dir: str = "out",
    width: int = 960,
    height: int = 540,
    frames: int = 90,
    every: int = 10,
    device: str = "auto",
) -> Path:
    out = Path(out_dir) / "physics"
    scene = bunny_rain(bodies=50, triangles=5000, seed=0)
    r = Renderer(scene, width, height, device=device)
    r.configure(group=(3, 4), order="serpentine", fovea_deg=5.0)
    world = physics.World(scene, depth="auto", width=width, height=height)
    print(f"rrm demo --physics: {r}; {world}", flush=True)
    for f in range(frames):
        a = 2 * math.pi * f / frames
        g = (width * (0.5 + 0.3 * math.cos(a)), height * (0.45 + 0.2 * math.sin(a)))
        world.step(g)
        physics.sync(world, r)
        r.set_gaze(*g)
        img = r.step()
        if f % every == every - 1:
            coarse = world.timing()["coarse_bodies"]
            write_png(out / f"frame_{f + 1:03d}.png", outline_fovea(img, r))
            print(f"frame {f + 1}: {coarse}/{len(world)} balls on coarse proxies", flush=True)
    print(f"wrote {frames // every} frames to {out}/")
    return out
