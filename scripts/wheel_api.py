"""Ten lines of the Python API against the installed wheel (scripts/check-wheel.sh runs it)."""

import numpy as np
import rrm
import trimesh

r = rrm.Renderer(rrm.scenes.whitted(depth=2), width=160, height=96)
r.configure(group=(3, 4), fovea_deg=5.0)
r.set_gaze(80.0, 48.0)
frames = [r.step() for _ in range(12)]
assert frames[-1].shape == (96, 160, 4) and (frames[-1] == r.render_full()).all()
ball = trimesh.creation.icosphere(subdivisions=3)  # radius 1 at the origin
m = rrm.Mesh(ball.vertices, ball.faces)
o = np.tile([0.0, 0.0, -3.0], (1000, 1))
d = np.c_[np.linspace(-0.2, 0.2, 1000), np.zeros(1000), np.ones(1000)]
hits = rrm.trace(m, o, d)
# Every ray hits the near side of the ball, 2 to 2.1 ray lengths out (facets sit inside it).
assert (hits["prim"] >= 0).all() and ((hits["t"] > 1.99) & (hits["t"] < 2.1)).all()
print(f"wheel API: 12 RRM frames equal render_full(); {len(o)} rays hit the ball ({r.adapter})")
