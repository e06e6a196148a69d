"""Perceptual collision detection: rigid balls on a static mesh, stepped by Rapier.

Each step every ball collides with exactly one representation of the mesh, chosen from its
eccentricity on the display from the current gaze: the exact triangles inside the fovea plus a
margin, a cut of rrm's BVH outside (each node's convex hull, ``proxy="hull"``, or its box,
``proxy="box"``; one compound collider per cut), with hysteresis. ``depth="auto"`` picks per
ball the coarsest cut whose gap bound within its reach is below the acuity limit at its
eccentricity; ``"top"`` (the paper's choice, depth 0) or an integer fixes it. The proxies are
built once per mesh and cached beside the BVH (``World.proxy_stats``).

    scene = rrm.scenes.bunny_rain(bodies=50)
    world = rrm.physics.World(scene, depth="auto")
    r = rrm.Renderer(scene, 960, 540)
    for _ in range(120):
        world.step(gaze)
        rrm.physics.sync(world, r)
        img = r.step()
"""

from __future__ import annotations

from ._core import Renderer, World

# The acuity limit at each body's eccentricity (rrm-core physics/acuity.rs: MAR = 1/48 deg +
# 0.022 x eccentricity, Guenter et al. 2012) is in World.states()["limit_deg"].


def sync(world: World, renderer: Renderer) -> None:
    """Moves the renderer's spheres to the world's bodies (same names) for the next frame: the
    core's sync, which the live view runs too. ValueError, and nothing moves, if the renderer's
    scene lacks one of them."""
    world.sync(renderer)


__all__ = ["World", "sync"]
