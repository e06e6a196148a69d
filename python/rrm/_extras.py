"""Optional dependencies: each is imported through `require`, which names the extra that brings it.

Rendering needs only numpy (and trimesh to load mesh files); the evaluation (and its sweeps on a
Ray cluster), the Embree comparison, HID, LSL and Pupil trackers and the physics comparison pull
in packages of their own. A missing one raises `MissingExtra` (an ImportError) with a one-line
message; the command line prints it and exits with status 2.
"""

from __future__ import annotations

import importlib
from types import ModuleType

# module -> (the PyPI package that provides it, the extra of rrm that installs it)
EXTRAS: dict[str, tuple[str, str]] = {
    "flip_evaluator": ("flip-evaluator", "eval"),
    "matplotlib": ("matplotlib", "eval"),
    "embreex": ("embreex", "bench"),
    "hid": ("hidapi", "hid"),
    "msgpack": ("msgpack", "pupil"),
    "pybullet": ("pybullet", "bench"),
    "pylsl": ("pylsl", "lsl"),
    "pyfvvdp": ("pyfvvdp", "vdp"),
    "ray": ("ray", "cluster"),
    "zmq": ("pyzmq", "pupil"),
}


class MissingExtra(ImportError):
    """An optional dependency is not installed; the message says which `pip install` brings it."""


def install_hint(module: str) -> str:
    package, extra = EXTRAS[module.split(".")[0]]
    return f"pip install 'rrm[{extra}]' (or: pip install {package})"


def require(module: str, purpose: str) -> ModuleType:
    """Imports `module` (a key of EXTRAS, or a submodule of one) for `purpose`, or raises
    MissingExtra naming the extra that installs it."""
    try:
        return importlib.import_module(module)
    except ImportError as e:
        top = module.split(".")[0]
        # An ImportError from inside the package (a broken install) is not a missing extra.
        if e.name is not None and e.name.split(".")[0] != top:
            raise
        package, _ = EXTRAS[top]
        raise MissingExtra(
            f"{purpose} needs {package}, which is not installed: {install_hint(module)}"
        ) from None
