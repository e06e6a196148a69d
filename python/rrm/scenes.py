"""Built-in scenes."""

from ._core import Scene


def whitted(depth: int = 3) -> Scene:
    """The classic Whitted scene (the paper's Fig. 11a/b): checkerboard floor, mirror sphere,
    glass sphere, one point light with hard shadows, a sky.

    ``depth`` is the number of secondary (reflection/refraction) levels; 0 traces primary rays
    and shadows only, the paper's "without secondary rays".
    """
    return Scene.whitted(depth)


__all__ = ["whitted"]
