"""Perceptual collision detection (rrm.physics) on the Stanford bunny (skipped where the shared
models are absent) and on a bumpy closed surface made here: real Rapier steps, no mocks."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest
import rrm
import trimesh
from conftest import seeded_rng

RADIUS = 0.04  # rrm's bunny-rain ball radius (m)
AWAY = (-5000.0, -5000.0)  # a gaze far off the image: every body is peripheral
W, H = 1920, 1080


def bumpy_mesh() -> rrm.Mesh:
    """A closed, bumpy surface: an icosphere whose radius is modulated, so faces, edges and
    vertices point every way (concave edges included)."""
    s = trimesh.creation.icosphere(subdivisions=3)
    v = s.vertices * (1.0 + 0.12 * np.sin(5 * s.vertices[:, :1]) * np.cos(4 * s.vertices[:, 2:]))
    return rrm.Mesh(v, s.faces)


def bunny_mesh() -> rrm.Mesh:
    return rrm.scenes.bunny_mesh().capped()


@pytest.fixture(params=["bumpy", "bunny"])
def mesh(request) -> rrm.Mesh:
    return bumpy_mesh() if request.param == "bumpy" else bunny_mesh()


def drop_targets(scene: rrm.Scene, per_kind: int = 10) -> np.ndarray:
    """Upward-facing vertices, edge midpoints and face centroids of the scene's (world-space)
    mesh, spread over it: `per_kind` of each, at least 3 ball radii apart."""
    m = scene.mesh
    v, f = m.vertices.astype(np.float64), m.faces.astype(np.int64)
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    up = n[:, 1] / np.linalg.norm(n, axis=1) > 0.6
    faces = f[up]
    kinds = [v[faces[:, 0]], 0.5 * (v[faces[:, 0]] + v[faces[:, 1]]), v[faces].mean(axis=1)]
    out: list[np.ndarray] = []
    # Its own seed, not the rng fixture's: the penetration bounds of the tests were measured on
    # the drops this choice makes.
    rng = seeded_rng(0)
    for pts in kinds:
        # Only points open to the sky: a ball dropped over one under an overhang would start
        # inside the mesh.
        up = np.tile([0.0, 1.0, 0.0], (len(pts), 1))
        hit = rrm.trace_reference(m, pts + up * 1e-3, up, brute_force=True)["prim"]
        pts = pts[hit < 0]
        taken = 0
        for p in pts[rng.permutation(len(pts))]:
            if all(np.linalg.norm(p - q) > 3 * RADIUS for q in out):
                out.append(p)
                taken += 1
                if taken == per_kind:
                    break
    return np.array(out)


def world_with_drops(mesh: rrm.Mesh, **kw) -> rrm.physics.World:
    """A world over `mesh` on the floor with balls held 0.25 m over its drop targets (those
    whose ball starts clear of the surface: one near a wall would start overlapping it)."""
    scene = rrm.Scene.mesh_rain(mesh, 1, 0)
    starts = drop_targets(scene) + (0, 0.25, 0)
    probe = rrm.physics.World(scene, mode="exact")
    for i, p in enumerate(starts):
        probe.add_ball(f"drop{i}", p, RADIUS)
    clear = probe.states(AWAY)["surface_m"][1:] > 0.01
    w = rrm.physics.World(scene, **kw)
    for i, p in enumerate(starts[clear]):
        w.add_ball(f"drop{i}", p, RADIUS)
    w.place("ball0", (3.0, 1.0, 3.0))  # the scene's own ball: out of the way, on the floor
    return w


@pytest.mark.parametrize(
    "kw",
    [
        {"mode": "exact"},
        {"depth": "top"},
        {"depth": "auto"},
        {"depth": "top", "proxy": "hull"},
        {"depth": "auto", "proxy": "hull"},
    ],
)
def test_no_body_penetrates_the_true_surface(mesh, kw):
    w = world_with_drops(mesh, **kw)
    worst = worst_coarse = 0.0
    touched = coarse_seen = 0
    for _ in range(100):
        w.step(AWAY)
        s = w.states(AWAY)
        worst = max(worst, float(-s["surface_m"].min()))
        coarse = s["depth"] >= 0
        coarse_seen += int(coarse.sum())
        if coarse.any():
            worst_coarse = max(worst_coarse, float(-s["surface_m"][coarse].min()))
        touched = max(touched, int(s["on_mesh"].sum()))
    assert touched >= 10, "balls landed on the mesh (or its stand-in)"
    # Exact mode never uses a cut; the others must, or the coarse bound below checks nothing.
    assert (coarse_seen > 0) == (kw != {"mode": "exact"}), f"{kw}: {coarse_seen} coarse body-steps"
    # Resting contacts sink by up to Rapier's allowed error (1 mm) into the 2 mm skin, so they
    # stay above the surface; 1e-4 m is the f32 noise of the distance query at 1 m.
    # Coarse bounds contain the mesh (a cut's hulls, a level thickened by its reach): a ball
    # colliding with one never reaches the true surface (1e-4 m: f32 noise of the distance
    # query at 1 m).
    assert worst_coarse <= 1e-4, f"{kw}: a coarse ball sank {worst_coarse * 1e3:.3f} mm"
    # Exact contacts (also balls dropped inside the root's box, which may not coarsen while
    # they overlap it) are soft and linearised once per step, so an impact can press a ball
    # about a millimetre into the surface; the world puts such a ball back on the surface after
    # each step (World::keep_out), so none is inside when a step ends (1e-4 m, as above).
    assert worst <= 1e-4, f"{kw}: a ball sank {worst * 1e3:.3f} mm into the surface"


# Least share of the balls far from the gaze and on the mesh that are coarse. Measured on these
# drops: hulls 96-100% of body-steps; simplified levels 100% on the bunny, 70% on the bumpy
# sphere with the gaze in the corner (its finest level's reach, 19 mm, is the limit 22 degrees
# out); the bounds leave room for where no stand-in is tight enough and a ball stays exact.
FAR_COARSE = {"hull": 0.8, "offset": 0.6}


@pytest.mark.parametrize("proxy", ["offset", "hull"])
def test_auto_coarsens_far_from_a_corner_gaze_with_every_gap_below_the_acuity_limit(mesh, proxy):
    # Balls dropped onto the mesh with the gaze in the image's corner (the mesh 15-35 degrees
    # out) and off the image (every ball peripheral).
    for gaze in [(0.0, 0.0), AWAY]:
        w = world_with_drops(mesh, depth="auto", proxy=proxy)
        c = w.config
        band = c["fovea_deg"] + c["margin_deg"] + c["hysteresis_deg"]
        ratios, depths, far_exact = [], set(), 0
        for _ in range(150):
            w.step(gaze)
            s = w.states(gaze)
            # On the mesh (or its proxy), not on the floor.
            on = s["on_mesh"] & (s["center"][:, 1] > 1.5 * RADIUS)
            coarse = on & (s["depth"] >= 0)
            assert (s["surface_m"][coarse] >= 0).all(), "above the true surface"
            ratios.extend((s["surface_deg"][coarse] / s["limit_deg"][coarse]).tolist())
            depths |= set(s["depth"][coarse].tolist())
            far_exact += int((on & (s["depth"] < 0) & (s["eccentricity_deg"] > band)).sum())
        assert len(ratios) >= 100, f"{gaze}: balls on coarse proxies ({len(ratios)} body-steps)"
        # Far from the gaze, balls on the mesh are coarse (FAR_COARSE).
        share = len(ratios) / (len(ratios) + far_exact)
        assert share >= FAR_COARSE[proxy], f"{gaze}: only {share:.0%} of the far balls are coarse"
        # Every touching coarse ball, resting or rolling, floats above the true surface by less
        # than the acuity limit at its eccentricity: the gap bound is sound (the branch and bound
        # of physics/hausdorff.rs), and 2% covers the ball having rolled since the choice.
        assert max(ratios) <= 1.02, f"{gaze}: gaps up to {max(ratios):.2f}x the acuity limit"
        if gaze != AWAY:  # (off the image, the root's hull passes everywhere)
            assert max(depths) > 0, "not trivially the root's hull"


def pixel_of_body0(w: rrm.physics.World) -> tuple[float, float]:
    """Where body 0 is in the image: the gaze at which its eccentricity is smallest (pattern
    search; eccentricity is convex enough around a point for it)."""
    x, y, step = W / 2, H / 2, 256.0
    best = w.states((x, y))["eccentricity_deg"][0]
    while step > 0.01:
        moved = False
        for dx, dy in ((step, 0), (-step, 0), (0, step), (0, -step)):
            e = w.states((x + dx, y + dy))["eccentricity_deg"][0]
            if e < best:
                best, x, y, moved = e, x + dx, y + dy, True
        if not moved:
            step /= 2
    assert best < 0.01
    return x, y


def boundary_gaze(w: rrm.physics.World) -> tuple[float, float]:
    """A gaze on body 0's image row at exactly the fovea + margin eccentricity (bisection)."""
    c = w.config
    boundary = c["fovea_deg"] + c["margin_deg"]
    px = pixel_of_body0(w)
    lo, hi = px[0], px[0] + 1500.0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        ecc = w.states((mid, px[1]))["eccentricity_deg"][0]
        lo, hi = (mid, hi) if ecc < boundary else (lo, mid)
    return lo, px[1]


@pytest.mark.parametrize("hysteresis", [1.0, 0.0])
def test_a_body_on_the_fovea_boundary_does_not_flicker(hysteresis):
    # A ball resting on the floor beside the mesh; the gaze jitters across the boundary.
    scene = rrm.Scene.mesh_rain(bumpy_mesh(), 1, 0)
    w = rrm.physics.World(scene, depth="top", hysteresis_deg=hysteresis)
    w.place("ball0", (-0.8, RADIUS, 0.5))
    for _ in range(30):
        w.step(AWAY)
    g = boundary_gaze(w)
    # 0.3 degrees either side: about 11 pixels at 1080p on the default 24-inch display.
    jitter = 0.3 * W / (2 * math.degrees(math.atan(0.5 * 0.531 / 0.6)))
    depths = []
    for k in range(60):
        gk = (g[0] + (jitter if k % 2 else -jitter), g[1])
        w.step(gk)
        depths.append(int(w.states(gk)["depth"][0]))
    switches = sum(a != b for a, b in zip(depths, depths[1:], strict=False))
    if hysteresis > 0:
        assert switches <= 1, f"{switches} switches inside the band"
    else:
        assert switches >= 50, "without a band it switches every step (the test can fail)"


def test_a_body_entering_the_fovea_settles_without_gaining_energy(mesh):
    scene = rrm.Scene.mesh_rain(mesh, 1, 0)
    # Boxes: a ball rests on the root's box far above the surface (a hull's top is the mesh's
    # own), the hardest switch there is.
    w = rrm.physics.World(scene, depth="top", proxy="box")
    # At rest on the top face of the root's box (the mesh stands 1 tall, so the face is at
    # y = 1), over a point of the surface well below it.
    low = next(p for p in drop_targets(scene) if 0.5 < p[1] < 0.75)
    w.place("ball0", (low[0], 1.2, low[2]))
    for _ in range(120):
        w.step(AWAY)
    s0 = w.states(AWAY)
    assert s0["depth"][0] == 0 and s0["on_mesh"][0], "at rest on the root's box"
    assert np.linalg.norm(s0["velocity"][0]) < 0.05 and s0["surface_m"][0] > 0.1
    e0, gap0 = float(s0["energy"][0]), float(s0["surface_m"][0])
    gaze = pixel_of_body0(w)
    energies, velocities, surface = [], [s0["velocity"][0]], []
    for k in range(180):
        w.step(gaze)
        s = w.states(gaze)
        if k == 0:
            assert s["depth"][0] == -1, "exact from the step the gaze lands on it"
        energies.append(float(s["energy"][0]))
        velocities.append(s["velocity"][0])
        surface.append(float(s["surface_m"][0]))
    mass = 4 / 3 * math.pi * RADIUS**3
    # Never above its energy at rest on the box, to 1e-3 m of height (solver noise); being
    # pushed out of a box would add the box's whole penetration depth.
    assert max(energies) <= e0 + mass * 9.81 * 1e-3, (e0, max(energies))
    # No kick at the switch: while it falls through the gap, each step changes its velocity
    # by gravity alone (g dt; 1e-3 m/s for the solver), until it reaches the surface.
    steps_to_fall = int(math.sqrt(2 * gap0 / 9.81) / (1 / 60))
    for a, b in zip(velocities[:steps_to_fall], velocities[1:steps_to_fall], strict=False):
        assert np.linalg.norm(b - a) <= 9.81 / 60 + 1e-3, (a, b)
    assert min(surface) < 0.1 * gap0, "it came down from the box onto the true surface"


@pytest.mark.parametrize(
    "mode,proxy", [("exact", "offset"), ("perceptual", "offset"), ("perceptual", "hull")]
)
def test_worlds_are_bitwise_deterministic(mesh, mode, proxy):
    scene = rrm.Scene.mesh_rain(mesh, 20, 3)

    def run():
        w = rrm.physics.World(scene, mode=mode, proxy=proxy)
        for _ in range(150):
            w.step((W / 2, H / 2))
        return w.positions

    a, b = run(), run()
    assert a.tobytes() == b.tobytes()
    start = np.array([c for _, c, _ in scene.spheres])
    assert np.linalg.norm(a - start, axis=1).max() > 0.3, "the balls moved"


def test_bodies_away_from_the_mesh_probe_it_rarely():
    """The per-ball choice is amortised: a ball probes the stand-ins near it again only when it
    has moved out of what its last probe covered, and one far from the mesh (falling, or rolling
    on the floor) covers as far as one distance query shows nothing to be. Before that bound
    the 20 balls here probed on 85% of their steps (each falling or rolling one every step);
    now 11%. 30% leaves room for Rapier's trajectories to shift without letting the old
    behaviour pass."""
    scene = rrm.Scene.mesh_rain(bumpy_mesh(), 20, 3)
    w = rrm.physics.World(scene)
    steps, probes = 240, 0
    for _ in range(steps):
        w.step(AWAY)
        probes += w.timing()["probes"]
    moving = ~w.states(AWAY)["sleeping"]
    assert moving.sum() >= 10, "most balls are still moving, so they would probe every step"
    assert probes / (steps * len(w.names)) < 0.3


def loads_from_disk_in_a_new_process(tmp_path, w, verts, faces, file, proxy: str) -> None:
    """A new process on the mesh (`verts`, `faces`) loads `proxy`'s stand-ins from `file` in the
    cache directory `tmp_path` and steps as the world `w` (fresh, built here) does; a damaged
    file is rebuilt, and says why."""
    np.save(tmp_path / "v.npy", verts)
    np.save(tmp_path / "f.npy", faces)
    for _ in range(60):
        w.step((0.0, 0.0))
    code = (
        "import numpy as np, rrm, sys; d = sys.argv[1];"
        "m = rrm.Mesh(np.load(d + '/v.npy'), np.load(d + '/f.npy'));"
        "w = rrm.physics.World(rrm.Scene.mesh_rain(m, 2, 0), proxy=sys.argv[2]);"
        "o = w.proxy_stats['origin'];"
        "[w.step((0.0, 0.0)) for _ in range(60)]; print(o, w.positions.tobytes().hex())"
    )
    run = lambda: subprocess.run(  # noqa: E731
        [sys.executable, "-c", code, str(tmp_path), proxy],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    assert run() == ["disk", w.positions.tobytes().hex()]
    data = bytearray(file.read_bytes())
    data[-3] ^= 0x40
    file.write_bytes(bytes(data))
    assert run()[:2] == ["rebuilt", "(corrupt:"]
    assert run()[0] == "disk", "the rebuilt file is good again"


def test_proxies_are_built_once_per_mesh_and_reported(tmp_path, monkeypatch):
    monkeypatch.setenv("RRM_CACHE_DIR", str(tmp_path))
    m = bumpy_mesh()
    exact = rrm.physics.World(rrm.Scene.mesh_rain(m, 2, 0), mode="exact")
    assert exact.proxy_stats["kind"] is None and exact.proxy_stats["proxies"] == 0
    # A mesh no other test uses (scaled), so that its first world builds.
    verts = m.vertices * 1.01
    scene = rrm.Scene.mesh_rain(rrm.Mesh(verts, m.faces), 2, 0)
    first = rrm.physics.World(scene, proxy="hull").proxy_stats
    again = rrm.physics.World(scene, proxy="hull").proxy_stats
    boxes = rrm.physics.World(scene, proxy="box").proxy_stats
    assert first["kind"] == "hull" and first["origin"] == "built" and first["build_ms"] > 0
    assert again["origin"] == "memory" and again["proxies"] == first["proxies"] > 1
    assert first["hulls"] == first["proxies"], "a closed smooth surface: no flat node"
    assert boxes["kind"] == "box" and boxes["hulls"] == 0 and boxes["origin"] == "built"
    # Quickhull keeps every vertex in (refused past 1e-5 m, physics/proxy.rs).
    assert first["outside_m"] <= 1e-5
    files = sorted(tmp_path.glob("proxies-*-hull.bin"))
    assert len(files) == 1, "written beside the BVH cache"

    # ... and steps the same: the loaded hulls are the built ones.
    w = rrm.physics.World(scene, proxy="hull")
    loads_from_disk_in_a_new_process(tmp_path, w, verts, m.faces, files[0], "hull")


def test_simplified_levels_are_built_once_per_mesh_and_bounded(tmp_path, monkeypatch):
    monkeypatch.setenv("RRM_CACHE_DIR", str(tmp_path))
    # A mesh no other test uses (scaled), so that its first world builds.
    m = bumpy_mesh()
    verts = m.vertices * 1.02
    scene = rrm.Scene.mesh_rain(rrm.Mesh(verts, m.faces), 2, 0)
    first = rrm.physics.World(scene)
    again = rrm.physics.World(scene)
    s, levels = first.proxy_stats, first.proxy_levels
    assert s["kind"] == "offset" and s["origin"] == "built" and s["build_ms"] > 0
    assert again.proxy_stats["origin"] == "memory" and again.proxy_levels == levels
    assert s["proxies"] == len(levels) >= 2 and s["refused"] == 0
    assert s["faces"] == sum(lv["triangles"] for lv in levels)
    tris = [lv["triangles"] for lv in levels]
    assert tris == sorted(tris) and tris[-1] <= m.faces.shape[0] // 4 + 1, "coarsest first"
    # The coarser, the farther the true surface lies outside it.
    reach = [lv["reach_m"] for lv in levels]
    assert reach == sorted(reach, reverse=True) and reach[-1] > 0
    assert all(lv["gap_m"] >= 0 for lv in levels)
    with pytest.raises(ValueError, match="cuts"):
        first.cut_gap(0)
    # A fixed depth names a level; past the coarsest-to-finest range it is refused.
    top = rrm.physics.World(scene, depth="top")
    assert top.proxy_levels == levels
    with pytest.raises(ValueError, match=f"go from 0 \\(the coarsest\\) to {len(levels) - 1}"):
        rrm.physics.World(scene, depth=len(levels))
    # The hulls report no levels.
    assert rrm.physics.World(scene, proxy="hull", depth="top").proxy_levels == []

    # They are kept beside the BVH cache too.
    (file,) = tmp_path.glob("levels-*.bin")
    loads_from_disk_in_a_new_process(tmp_path, first, verts, m.faces, file, "offset")


def test_bad_input_raises_and_changes_nothing():
    scene = rrm.Scene.mesh_rain(bumpy_mesh(), 2, 0)
    w = rrm.physics.World(scene)
    w.step((W / 2, H / 2))
    before = (w.positions.copy(), w.steps, len(w))
    with pytest.raises(ValueError, match="finite"):
        w.add_ball("x", (math.nan, 0, 0), 0.1)
    with pytest.raises(ValueError, match="finite"):
        w.add_ball("x", (0, math.inf, 0), 0.1)
    with pytest.raises(ValueError, match="radius"):
        w.add_ball("x", (0, 1, 0), 0.0)
    with pytest.raises(ValueError, match="radius"):
        w.add_ball("x", (0, 1, 0), -1.0)
    with pytest.raises(ValueError, match="already"):
        w.add_ball("ball0", (0, 1, 0), 0.1)
    with pytest.raises(ValueError, match="finite"):
        w.step((math.nan, 0.0))
    with pytest.raises(TypeError):
        w.step("centre")
    with pytest.raises(ValueError, match="finite"):
        w.place("ball0", (math.inf, 0, 0))
    with pytest.raises(ValueError, match="no body"):
        w.place("nope", (0, 1, 0))
    assert (w.positions.tobytes(), w.steps, len(w)) == (before[0].tobytes(), *before[1:])

    with pytest.raises(ValueError, match="bodies"):
        rrm.Scene.mesh_rain(bumpy_mesh(), 0, 0)
    with pytest.raises(ValueError, match="no bodies"):
        rrm.physics.World(rrm.scenes.mesh(bumpy_mesh()))
    with pytest.raises(ValueError, match="deeper"):
        rrm.physics.World(scene, depth=w.tree_depth + 1, proxy="hull")
    with pytest.raises(ValueError, match="level"):
        rrm.physics.World(scene, depth=w.tree_depth + 1)
    with pytest.raises(ValueError, match="depth"):
        rrm.physics.World(scene, depth=-1)
    with pytest.raises(ValueError, match="depth"):
        rrm.physics.World(scene, depth="deep")
    with pytest.raises(TypeError, match="depth"):
        rrm.physics.World(scene, depth=1.5)
    with pytest.raises(ValueError, match="mode"):
        rrm.physics.World(scene, mode="fast")
    with pytest.raises(ValueError, match="proxy"):
        rrm.physics.World(scene, proxy="sphere")
    with pytest.raises(ValueError, match="fovea_deg"):
        rrm.physics.World(scene, fovea_deg=math.nan)
    m = bumpy_mesh()
    holed = rrm.Mesh(m.vertices, m.faces[1:])
    assert m.is_closed and not holed.is_closed
    with pytest.raises(ValueError, match="not closed"):
        rrm.physics.World(rrm.Scene.mesh_rain(holed, 1, 0))
    assert holed.capped().is_closed


def test_the_bunny_needs_capping_and_bunny_rain_caps_it():
    raw = rrm.scenes.bunny_mesh()
    assert not raw.is_closed, "the scanned bunny has holes in its base"
    with pytest.raises(ValueError, match="not closed"):
        rrm.physics.World(rrm.Scene.mesh_rain(raw, 1, 0))
    s = rrm.scenes.bunny_rain(bodies=50, seed=0)
    assert s.mesh.is_closed and len(s.spheres) == 50
    assert s.objects[:2] == ["ball0", "ball1"]


def test_bodies_are_rendered_where_the_world_puts_them():
    # 50 spheres reach the shaders (the sphere limit was 16) and follow the world.
    scene = rrm.Scene.mesh_rain(bumpy_mesh(), 50, 1)
    w = rrm.physics.World(scene, width=160, height=96)
    r = rrm.Renderer(scene, 160, 96, device="auto")
    first = r.render_full()
    for _ in range(60):
        w.step((80.0, 48.0))
    rrm.physics.sync(w, r)
    moved = r.render_full()
    assert (first != moved).any(axis=-1).mean() > 0.01, "the balls fell in the image"
    r.set_object("ball49", center=(50.0, 50.0, 50.0))
    assert (r.render_full() != moved).any(), "the 50th sphere is drawn"


def test_sync_with_a_renderer_of_another_scene_moves_nothing():
    scene = rrm.Scene.mesh_rain(bumpy_mesh(), 3, 1)
    w = rrm.physics.World(scene, width=160, height=96)
    for _ in range(10):
        w.step((80.0, 48.0))
    other = rrm.Renderer(rrm.Scene.mesh_rain(bumpy_mesh(), 2, 1), 32, 32)
    before = other.render_full()
    with pytest.raises(ValueError, match="no object 'ball2'"):
        rrm.physics.sync(w, other)
    assert np.array_equal(other.render_full(), before)
    with pytest.raises(TypeError):
        rrm.physics.sync(w, "a renderer")


def test_bench_physics_writes_every_key(tmp_path, capsys):
    from rrm.bench_physics import KEYS, run_bench_physics

    out = tmp_path / "physics.json"
    # A few steps: the command's plumbing, not its figures (those are in BENCHMARKS.md).
    # 70 balls: more than a scene holds, so the bench adds the rest to the worlds. Depth 10
    # (the command) is past the offset proxy's levels: skipped with its reason.
    run_bench_physics(
        bodies=70,
        triangles=(5000,),
        depth=("top", 10, 2),
        steps=5,
        json_path=str(out),
        pybullet=False,
    )
    assert "skipped: depth 10 with proxy 'offset' on 5000 triangles: level 10 does not exist" in (
        capsys.readouterr().out
    )
    rec, rec3 = json.loads(out.read_text())
    assert set(KEYS) <= set(rec)
    assert rec["bodies"] == 70 and rec["triangles"] == 5000 and rec["pybullet_ms"] is None
    assert (rec["depth"], rec3["depth"], rec["proxy"]) == ("top", 2, "offset")
    assert rec["exact_ms"] > 0 and rec["perceptual_ms"] > 0
    assert 0.0 <= rec["coarse_fraction"] <= 1.0 and rec["gaze"] == "synthetic"
    # With the gaze off the image every ball is peripheral, so every one is coarse.
    (away,) = run_bench_physics(
        bodies=20, triangles=(5000,), steps=3, pybullet=False, gaze_kind="away"
    )
    assert away["gaze"] == "away" and away["coarse_fraction"] == 1.0


def test_demo_physics_writes_frames(tmp_path):
    from rrm.demo_physics import run_demo_physics

    out = run_demo_physics(str(tmp_path), 96, 64, frames=4, every=2)
    assert sorted(p.name for p in out.iterdir()) == ["frame_002.png", "frame_004.png"]
