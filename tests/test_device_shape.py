"""A second device shape: lavapipe at 128-bit vectors (LP_NATIVE_VECTOR_WIDTH=128: 4-wide
subgroups, a different mapping of workgroups to threads) renders every frame of
shape_frames.py byte for byte as at 256 bits (8-wide). Nothing in a pixel's result depends on
the subgroup: the subgroup walk shares a packet's traversal but each lane keeps its own nearest
hit, and the queues' order (atomic appends) decides where a ray is stored, not what it finds.
CI also runs the GPU tests at 128 bits (make test-4wide)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import shape_frames
from conftest import NO_HARDWARE, _ray_queries, require_ray_queries

CHILD_S = 600  # the child renders ~200 small frames and builds ~30 pipelines on one lavapipe


def test_frames_do_not_depend_on_the_vector_width(tmp_path):
    here = shape_frames.adapter()
    if "llvmpipe" not in here:
        pytest.skip(f"{NO_HARDWARE}the second shape is lavapipe's vector width; this is {here}")
    if os.environ.get("RRM_REQUIRE_RAY_QUERY") == "1":
        require_ray_queries()
    has_rq = _ray_queries()[0]
    other = "256" if "128 bits" in here else "128"
    out = tmp_path / "other.npz"
    p = subprocess.run(
        [sys.executable, str(Path(shape_frames.__file__)), str(out), "1" if has_rq else "0"],
        env={**os.environ, "LP_NATIVE_VECTOR_WIDTH": other},
        capture_output=True,
        text=True,
        timeout=CHILD_S,
    )
    assert p.returncode == 0, p.stderr
    theirs = np.load(out)
    assert f"{other} bits" in str(theirs["adapter"]), str(theirs["adapter"])  # it took effect
    ours = shape_frames.frames(has_rq)
    assert sorted(ours) == sorted(k for k in theirs.files if k != "adapter")
    differ = {
        k: int((ours[k] != theirs[k]).any(axis=-1).sum())
        for k in ours
        if not np.array_equal(ours[k], theirs[k])
    }
    assert not differ, f"pixels that differ at {other} bits against {here}: {differ}"
