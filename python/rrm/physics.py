"""Perceptual collision detection: rigid balls on a static mesh, stepped by Rapier.

Each step every ball collides with exactly one representation of the mesh, chosen from its
eccentricity on the display from the current gaze: the exact triangles inside the fovea plus a
margin, a coarse stand-in outside, with hysteresis. The stand-ins (``proxy=``):

- ``"offset"`` (the default): the mesh simplified to a few levels (a quarter of its triangles,
  then a third of that each, down to about 100; quadric edge collapse), each collided with as a
  trimesh thickened by a sound bound on how far the true surface lies outside it, so no ball
  reaches the true surface; a ball resting on a level floats at most ``skin_m + reach_m`` + the
  gap bound of the level's triangles near it above it (``World.proxy_levels``: reach_m and the
  largest gap_m per level). ``depth`` is a level: 0 (``"top"``) the coarsest.
- ``"hull"`` / ``"box"``: cuts of rrm's BVH, each node's convex hull or box, one compound
  collider per cut; ``depth`` is the cut's depth.

``depth="auto"`` picks per ball the coarsest stand-in whose gap bound within the ball's reach is
below the acuity limit at its eccentricity. The stand-ins are built once per mesh, kept in
memory and on disk beside the BVH cache (``World.proxy_stats``).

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
