"""Ten lines of the Python API against the installed wheel (scripts/check-wheel.sh runs it)."""

import numpy as np
import rrm

r = rrm.Renderer(rrm.scenes.whitted(depth=2), width=160, height=96)
r.configure(group=(3, 4), fovea_deg=5.0)
r.set_gaze(80.0, 48.0)
frames = [r.step() for _ in range(12)]
assert frames[-1].shape == (96, 160, 4) and (frames[-1] == r.render_full()).all()
# A mesh made with numpy: the octahedron |x| + |y| + |z| = 1.
v = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], np.float32)
f = np.array([[a, b, c] for a in (0, 1) for b in (2, 3) for c in (4, 5)])
s = np.linspace(-0.2, 0.2, 1000)
o, d = np.tile([0.0, 0.0, -3.0], (1000, 1)), np.c_[s, np.zeros(1000), np.ones(1000)]
hits = rrm.trace(rrm.Mesh(v, f), o, d)
# The ray (s t, 0, t - 3) meets the near faces where |s| t + 3 - t = 1: t = 2 / (1 - |s|).
np.testing.assert_allclose(hits["t"], 2 / (1 - np.abs(s)), rtol=1e-5)
# The paper's scenes on the bunny the wheel carries (check-wheel.sh hides any shared data).
bunny = rrm.scenes.bunny_rain(bodies=8)
assert bunny.triangles >= 5000 and rrm.scenes.bunny().triangles == 5000, bunny.triangles
assert rrm.Scene.builtin("bunny-mirror").triangles == rrm.scenes.bunny_mirror().triangles
print(
    f"wheel API: 12 RRM frames equal render_full(); {len(o)} rays hit exactly ({r.adapter}); "
    "the bunny scenes load from the wheel"
)
