"""Meshes: loading, validation, the BVH and its cache, GPU ray queries against the CPU oracle,
and the mesh scenes under RRM."""

import functools
import gzip

import numpy as np
import pytest
import rrm
import trimesh
from conftest import require_ray_queries, seeded_rng, shared_file


def icosphere(subdiv: int = 2, radius: float = 1.0) -> rrm.Mesh:
    s = trimesh.creation.icosphere(subdivisions=subdiv, radius=radius)
    return rrm.Mesh(s.vertices, s.faces)


# Every traversal of the WGSL BVH with both bounds (the wide BVH quantises boxes, so boxes only;
# the packet walks are correct for any rays, so incoherent ones test them too), and the device's
# own acceleration structure (ray queries; the BVH's bounds do not apply to it).
WGSL_TRAVERSALS = [
    (t, b)
    for t in ("stack", "stackless", "packet", "interval", "subgroup")
    for b in ("aabb", "sphere")
] + [("wide", "aabb")]
TRAVERSALS = [*WGSL_TRAVERSALS, ("hardware", "aabb")]


def model(name: str):
    return shared_file(f"models/{name}")


def lumpy() -> rrm.Mesh:
    """The generated stand-in for the shared models: closed, non-convex, 20,480 triangles that
    are 25:1 slivers (the teapot's hard case)."""
    return rrm.Mesh.lumpy_torus(40, 256)


# ---- loading -----------------------------------------------------------------------------


@pytest.mark.parametrize("ext", [".obj", ".ply", ".stl", ".off", ".glb"])
def test_load_mesh_reads_every_format(tmp_path, ext):
    s = trimesh.creation.icosphere(subdivisions=2)
    path = tmp_path / f"sphere{ext}"
    s.export(path)
    m = rrm.load_mesh(path)
    assert m.triangle_count == len(s.faces) == 320
    # STL stores unshared vertices; every format keeps the geometry.
    np.testing.assert_allclose(m.bounds[0], s.bounds[0], atol=1e-6)
    np.testing.assert_allclose(m.bounds[1], s.bounds[1], atol=1e-6)


def test_quads_are_triangulated():
    m = rrm.load_mesh(model("suzanne.obj"))
    # suzanne.obj: 468 quads and 32 triangles.
    assert m.triangle_count == 468 * 2 + 32


def test_quads_of_a_written_obj_are_triangulated(tmp_path):
    # A cube of 6 quads beside 2 triangles, as suzanne mixes them.
    v = [(x, y, z) for x in (0, 1) for y in (0, 1) for z in (0, 1)]
    quads = [(1, 2, 4, 3), (5, 7, 8, 6), (1, 5, 6, 2), (3, 4, 8, 7), (1, 3, 7, 5), (2, 6, 8, 4)]
    text = "".join(f"v {x} {y} {z}\n" for x, y, z in v)
    text += "".join("f " + " ".join(map(str, q)) + "\n" for q in quads)
    text += "v 3 0 0\nv 4 0 0\nv 3 1 0\nv 3 0 1\nf 9 10 11\nf 9 11 12\n"
    p = tmp_path / "mixed.obj"
    p.write_text(text)
    m = rrm.load_mesh(p)
    assert (m.triangle_count, m.dropped) == (6 * 2 + 2, 0)


def test_coincident_vertices_make_a_degenerate_face():
    # Distinct indices, same position: zero area, dropped like a repeated index.
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 0, 0]], dtype=np.float32)
    m = rrm.Mesh(v, np.array([[0, 1, 2], [0, 1, 3]]))
    assert (m.triangle_count, m.dropped) == (1, 1)


def test_load_mesh_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="no mesh file"):
        rrm.load_mesh(tmp_path / "missing.obj")
    bad = tmp_path / "x.xyz"
    bad.write_text("1 2 3\n")
    with pytest.raises(ValueError, match="unsupported mesh format"):
        rrm.load_mesh(bad)
    junk = tmp_path / "junk.ply"
    junk.write_bytes(b"\x00\x01 not a ply file")
    with pytest.raises(ValueError):
        rrm.load_mesh(junk)


# ---- validation --------------------------------------------------------------------------

TRI_V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.float32)
TRI_F = np.array([[0, 1, 2]], dtype=np.int64)


@pytest.mark.parametrize(
    ("vertices", "faces", "exc", "msg"),
    [
        (np.array([[0, 0, np.nan], [1, 0, 0], [0, 1, 0]]), TRI_F, ValueError, "vertex 0"),
        (np.array([[0, 0, 0], [np.inf, 0, 0], [0, 1, 0]]), TRI_F, ValueError, "vertex 1"),
        (TRI_V, np.array([[0, 1, 3]]), ValueError, "face 0"),
        (TRI_V, np.array([[0, -1, 2]]), ValueError, "negative"),
        (np.zeros((0, 3), np.float32), TRI_F, ValueError, "no vertices"),
        (TRI_V, np.zeros((0, 3), np.int64), ValueError, "no faces"),
        (TRI_V[:, :2].copy(), TRI_F, ValueError, r"shape \(n, 3\)"),
        (TRI_V, np.array([[0, 1]]), ValueError, r"shape \(m, 3\)"),
        (TRI_V.astype(np.int32), TRI_F, TypeError, "float32 or float64"),
        (TRI_V, TRI_F.astype(np.float32), TypeError, "integer"),
        ([[0, 0, 0]], TRI_F, TypeError, "numpy array"),
        (TRI_V, np.array([[0, 0, 1]]), ValueError, "degenerate"),
    ],
)
def test_bad_meshes_raise_clear_errors(vertices, faces, exc, msg):
    with pytest.raises(exc, match=msg):
        rrm.Mesh(vertices, faces)


def test_degenerate_triangles_are_dropped():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 0, 0]], dtype=np.float64)
    f = np.array([[0, 1, 2], [0, 1, 3], [1, 1, 2]])
    m = rrm.Mesh(v, f)
    assert (m.triangle_count, m.dropped) == (1, 2)
    assert m.faces.tolist() == [[0, 1, 2]]


# ---- BVH and cache -----------------------------------------------------------------------


def test_build_stats_and_options(monkeypatch, tmp_path):
    monkeypatch.setenv("RRM_CACHE_DIR", str(tmp_path))
    m = icosphere(4)
    s = m.build_stats()
    for k in ("build_ms", "sah_cost", "nodes", "leaves", "max_depth", "bytes", "cache"):
        assert k in s
    assert s["nodes"] == 2 * s["leaves"] - 1
    assert s["triangles"] == 5120
    assert 1.0 < s["sah_cost"] < 100.0
    one = m.build(leaf_size=1, bounds="sphere")
    assert one["bounds"] == "sphere" and one["leaf_size"] == 1
    assert one["leaves"] >= 5120 / 1
    with pytest.raises(ValueError, match="leaf_size"):
        m.build(leaf_size=16)
    with pytest.raises(ValueError, match="bounds"):
        m.build(bounds="obb")


def test_cache_hit_and_rebuild_after_corruption(monkeypatch, tmp_path):
    monkeypatch.setenv("RRM_CACHE_DIR", str(tmp_path))
    a = icosphere(3)
    assert a.build()["cache"] == "built"
    b = icosphere(3)
    assert b.build()["cache"] == "hit"
    (f,) = list(tmp_path.glob("bvh-*.bin"))
    data = bytearray(f.read_bytes())
    data[len(data) // 2] ^= 0xFF
    f.write_bytes(bytes(data))
    c = icosphere(3)
    s = c.build()
    assert s["cache"].startswith("rebuilt") and "corrupt" in s["cache"], s["cache"]
    f.write_bytes(f.read_bytes()[:100])
    assert "truncated" in icosphere(3).build()["cache"]
    assert icosphere(3).build()["cache"] == "hit"
    assert icosphere(3).build(cache=False)["cache"] == "disabled"


# ---- ray queries -------------------------------------------------------------------------


def random_rays(rng, n, spread=3.0):
    o = rng.normal(size=(n, 3))
    o = o / np.linalg.norm(o, axis=1, keepdims=True) * spread
    d = rng.normal(size=(n, 3)) * (0.15 * spread) - o  # towards the centre, with scatter
    d *= rng.uniform(0.1, 5.0, size=(n, 1))  # not unit length
    return o, d


# The meshes the traversals are checked on: the paper's bunny; the teapot, which has sliver
# triangles; the generated closed mesh, so a fresh clone without the shared data checks the same.
ORACLE_MESHES = {
    "stanford-bunny-5k.obj": lambda: rrm.load_mesh(model("stanford-bunny-5k.obj")),
    "teapot.obj": lambda: rrm.load_mesh(model("teapot.obj")),
    "lumpy": lumpy,
}
ORACLE_RAYS = 20_000


@functools.cache
def oracle(name: str) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """One mesh's random rays and their brute-force CPU hits, computed once per session: the
    oracle (every ray against every triangle: 13 s on lumpy's 20,480 here) depends on neither
    the traversal nor the bounds a test checks, and the rays come from the tests' fixed seed."""
    m = ORACLE_MESHES[name]()
    lo, hi = (np.array(x) for x in m.bounds)
    o, d = random_rays(seeded_rng(), ORACLE_RAYS, spread=float(np.linalg.norm(hi - lo)))
    o += (lo + hi) / 2
    cpu = rrm.trace_reference(m, o, d, brute_force=True)
    for a in (o, d, *cpu.values()):
        a.flags.writeable = False  # shared by the tests: none may change it
    return o, d, cpu


@pytest.mark.parametrize(("traversal", "bounds"), WGSL_TRAVERSALS)
@pytest.mark.parametrize("name", ["stanford-bunny-5k.obj", "teapot.obj"])
def test_trace_matches_the_brute_force_oracle(traversal, bounds, name):
    check_trace_against_oracle(name, bounds, traversal)


@pytest.mark.parametrize(("traversal", "bounds"), TRAVERSALS)
def test_trace_of_a_generated_mesh_matches_the_brute_force_oracle(traversal, bounds):
    if traversal == "hardware":
        require_ray_queries()
    check_trace_against_oracle("lumpy", bounds, traversal)


def check_trace_against_oracle(name: str, bounds: str, traversal: str):
    m = ORACLE_MESHES[name]()  # a fresh mesh, built with this test's bounds
    m.build(bounds=bounds)
    o, d, cpu = oracle(name)
    gpu = rrm.trace(m, o, d, traversal=traversal)
    assert set(gpu) == {"t", "prim", "u", "v"}
    assert gpu["t"].shape == (ORACLE_RAYS,) and gpu["prim"].dtype == np.int64
    hit = cpu["prim"] >= 0
    assert hit.mean() > 0.2
    same = gpu["prim"] == cpu["prim"]
    # A ray through a shared edge may pick the other face when the GPU's t rounds one ulp
    # differently: at most 1 in 10^4 rays.
    assert (~same).sum() <= 2, np.flatnonzero(~same)
    both = same & hit
    # WGSL allows 2.5 ulp for division and sqrt: 1e-5 relative on t, 1e-4 on barycentrics.
    np.testing.assert_allclose(gpu["t"][both], cpu["t"][both], rtol=1e-5)
    np.testing.assert_allclose(gpu["u"][both], cpu["u"][both], atol=1e-4)
    assert np.all(np.isinf(gpu["t"][~hit & same]))
    assert np.all(gpu["prim"][~hit & same] == -1)
    # Hit points lie on their faces.
    v, f = m.vertices, m.faces
    p = o[both] + gpu["t"][both, None] * d[both]
    tri = v[f[gpu["prim"][both]]]
    u, w = gpu["u"][both, None], gpu["v"][both, None]
    q = tri[:, 0] * (1 - u - w) + tri[:, 1] * u + tri[:, 2] * w
    np.testing.assert_allclose(p, q, atol=1e-4)


def test_tmax_limits_hits():
    m = icosphere(2)
    o = np.array([[0, 0, -5.0], [0, 0, -5.0], [0, 0, -5.0]])
    d = np.array([[0, 0, 2.0], [0, 0, 2.0], [0, 0, 2.0]])  # |d| = 2: the sphere is at t ~ 2
    h = rrm.trace(m, o, d, tmax=np.array([1.9, 2.1, np.inf]))
    assert h["prim"].tolist()[0] == -1 and h["prim"][1] >= 0 and h["prim"][2] >= 0
    assert abs(h["t"][1] - 2.0) < 0.01
    assert rrm.trace(m, o, d, tmax=1.0)["prim"].tolist() == [-1, -1, -1]


def test_trace_bad_input():
    m = icosphere(1)
    o = np.zeros((2, 3), np.float32)
    d = np.ones((2, 3), np.float32)
    with pytest.raises(ValueError, match="directions has 3"):
        rrm.trace(m, o, np.ones((3, 3)))
    with pytest.raises(ValueError, match="direction 1"):
        rrm.trace(m, o, np.array([[1, 0, 0], [0, 0, 0]], np.float32))
    with pytest.raises(ValueError, match="origin 0"):
        rrm.trace(m, np.array([[np.nan, 0, 0], [0, 0, 0]]), d)
    with pytest.raises(ValueError, match="tmax"):
        rrm.trace(m, o, d, tmax=-1.0)
    with pytest.raises(ValueError, match="one per ray"):
        rrm.trace(m, o, d, tmax=np.ones(5))
    with pytest.raises(TypeError, match="float32 or float64"):
        rrm.trace(m, o.astype(np.int64), d)
    with pytest.raises(ValueError, match="traversal"):
        rrm.trace(m, o, d, traversal="bfs")
    # Nothing was broken: a good call still works.
    assert rrm.trace(m, o - 3, d)["prim"].min() >= 0


def test_millions_of_rays_in_one_call_are_batched():
    # 4.5M rays: more than one 4M-ray batch.
    m = icosphere(1)
    n = 4_500_000
    o = np.zeros((n, 3), np.float32)
    o[:, 2] = -3.0
    o[:, 0] = np.linspace(-1.5, 1.5, n, dtype=np.float32)
    d = np.zeros((n, 3), np.float32)
    d[:, 2] = 1.0
    h = rrm.trace(m, o, d)
    assert h["t"].shape == (n,)
    # Exactly the rays with |x| inside the mesh's silhouette at y = 0 hit; check both batches.
    idx = np.r_[0:1000, n // 2 - 500 : n // 2 + 500, n - 1000 : n]
    ref = rrm.trace_reference(m, o[idx], d[idx])
    np.testing.assert_array_equal(h["prim"][idx] >= 0, ref["prim"] >= 0)
    assert h["prim"][n // 2] >= 0 and h["prim"][0] == -1 and h["prim"][-1] == -1


# ---- scenes ------------------------------------------------------------------------------


def test_gzipped_meshes_load_and_bad_ones_are_named(tmp_path):
    # NAME.obj.gz is gunzipped and read as its inner format; the packaged bunny is one.
    plain = rrm.scenes.PACKAGE_DATA / "stanford-bunny-5k.obj.gz"
    unpacked = tmp_path / "bunny.obj"
    unpacked.write_bytes(gzip.decompress(plain.read_bytes()))
    a, b = rrm.load_mesh(plain), rrm.load_mesh(unpacked)
    assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.faces, b.faces)
    bad = tmp_path / "broken.obj.gz"
    bad.write_bytes(b"not gzip at all")
    with pytest.raises(ValueError, match="cannot read .*broken.obj.gz"):
        rrm.load_mesh(bad)
    odd = tmp_path / "mesh.gz"
    odd.write_bytes(gzip.compress(b"v 0 0 0\n"))
    with pytest.raises(ValueError, match="unsupported mesh format 'mesh.gz'"):
        rrm.load_mesh(odd)


def test_bunny_scene_defaults_and_errors(tmp_path):
    s = rrm.scenes.bunny()
    assert s.triangles == 5000 and s.depth == 0
    with pytest.raises(FileNotFoundError, match="no mesh file"):
        rrm.scenes.bunny(path=tmp_path / "bunny.obj")
    with pytest.raises(ValueError, match="triangles must be one of"):
        rrm.scenes.bunny(triangles=1234)
    r = rrm.Renderer(s, 64, 48)
    with pytest.raises(ValueError, match="static"):
        r.set_object("mesh", center=(0, 0, 0))
    r.render_full()
    b = r.stats()["bvh"]
    assert b["triangles"] == 5000 and b["nodes"] == 2 * b["leaves"] - 1
    assert (b["traversal"], b["bounds"]) == ("packet", "aabb")  # the defaults on lavapipe
    assert b["gpu_bytes"] >= 5000 * 48


def test_generated_mesh_scene_defaults_and_errors():
    s = rrm.scenes.lumpy(64, 16)
    assert s.triangles == 2 * 64 * 16 and s.depth == 0
    with pytest.raises(ValueError, match="nu must be in"):
        rrm.Mesh.lumpy_torus(2, 16)
    r = rrm.Renderer(s, 64, 48)
    with pytest.raises(ValueError, match="static"):
        r.set_object("mesh", center=(0, 0, 0))
    r.render_full()
    b = r.stats()["bvh"]
    assert b["triangles"] == 2 * 64 * 16 and b["nodes"] == 2 * b["leaves"] - 1
    assert (b["traversal"], b["bounds"], b["bindings"]) == ("packet", "aabb", 2)


def test_auto_traversal_is_the_device_kinds_measured_choice():
    # "auto" is the default spelled out. On lavapipe (BENCHMARKS.md, "Packets of coherent rays"):
    # packets of four rays in one invocation for the renderer's primary pass (camera rays and
    # their shadow rays) and for rrm.trace(coherent=True), the ordered stack for secondary rays
    # and rays in no order.
    r = rrm.Renderer(rrm.scenes.lumpy(32, 8).with_mesh_options(traversal="auto"), 32, 24)
    r.render_full()
    b = r.stats()["bvh"]
    assert b["traversal"] == "packet"
    assert b["traversal_by_pass"] == {
        "primary": "packet",
        "primary_shadows": "packet",
        "secondary": "stack",
    }
    m = rrm.Mesh.lumpy_torus(32, 8)
    o = np.tile(np.float32([[0.0, 0.0, 3.0]]), (64, 1))
    d = np.float32([[np.sin(a) * 0.4, np.cos(a) * 0.4, -1.0] for a in np.linspace(0, 6.2, 64)])
    stack = rrm.trace(m, o, d, traversal="stack")
    assert np.isfinite(stack["t"]).any()  # some rays hit, so the comparison means something
    for hits in (rrm.trace(m, o, d, traversal="auto"), rrm.trace(m, o, d, coherent=True)):
        for k in ("t", "prim", "u", "v"):
            np.testing.assert_array_equal(hits[k], stack[k])
    with pytest.raises(ValueError, match="'auto', 'stack'"):
        rrm.scenes.lumpy(32, 8).with_mesh_options(traversal="fastest")


def test_packets_of_image_rays_hit_what_the_stack_hits():
    # rrm.trace(coherent=True) on a camera's rays in row order (the case it is for), with
    # packets that straddle the silhouette and a width that leaves the last packet partial:
    # hits equal the stack walk's bit for bit, and the packet walks named explicitly too.
    m = lumpy()
    w, h = 157, 61
    ys, xs = np.mgrid[0:h, 0:w]
    d = np.stack([(xs + 0.5) / w - 0.5, 0.25 - (ys + 0.5) / h * 0.5, -np.ones(xs.shape)], -1)
    d = d.reshape(-1, 3).astype(np.float32)
    o = np.tile(np.float32([[0.2, 0.4, 3.0]]), (len(d), 1))
    stack = rrm.trace(m, o, d, traversal="stack")
    hit = np.isfinite(stack["t"]).mean()
    assert 0.2 < hit < 0.8, hit
    walks = ("packet", "interval", "subgroup")
    for kw in ({"coherent": True}, *({"traversal": t} for t in walks)):
        got = rrm.trace(m, o, d, **kw)
        for k in ("t", "prim", "u", "v"):
            np.testing.assert_array_equal(got[k], stack[k], err_msg=f"{kw} {k}")


def test_the_wide_bvh_refuses_sphere_bounds():
    m = rrm.Mesh.lumpy_torus(32, 8)
    m.build(bounds="sphere")
    o, d = np.float32([[0.0, 0.0, 3.0]]), np.float32([[0.0, 0.0, -1.0]])
    with pytest.raises(ValueError, match="'wide' quantises boxes"):
        rrm.trace(m, o, d, traversal="wide")
    s = rrm.scenes.lumpy(32, 8).with_mesh_options(traversal="wide", bounds="sphere")
    with pytest.raises(ValueError, match="'wide' quantises boxes"):
        rrm.Renderer(s, 32, 24)


MESH_SCENES = {
    "bunny": lambda: rrm.scenes.bunny(),
    "bunny-mirror": lambda: rrm.scenes.bunny_mirror(),
    "lumpy": lambda: rrm.scenes.lumpy(),
    "lumpy-mirror": lambda: rrm.scenes.lumpy_mirror(),
}


def mesh_scene(name: str) -> rrm.Scene:
    return MESH_SCENES[name]()


@pytest.mark.parametrize("name", list(MESH_SCENES))
def test_rrm_on_mesh_scenes_converges_to_full_refresh(name):
    scene = mesh_scene(name)
    r = rrm.Renderer(scene, 160, 96)
    r.configure(group=(3, 2), fovea_deg=3.0)
    r.set_gaze(50.0, 40.0)
    for _ in range(6):
        img = r.step()
    # Integer fixed-point accumulation makes the order of rays irrelevant: exactly equal.
    np.testing.assert_array_equal(img, r.render_full())
    lr = r.last_refresh()
    assert lr.min() >= 0, "every pixel refreshed within N frames"


@functools.cache
def default_frame(name: str) -> np.ndarray:
    """The full frame of a mesh scene with its default traversal and bounds, once per session:
    every traversal's test compares against it, and a renderer costs its pipelines' builds."""
    return rrm.Renderer(mesh_scene(name), 96, 64).render_full()


@pytest.mark.parametrize(("traversal", "bounds"), TRAVERSALS)
@pytest.mark.parametrize("name", ["bunny-mirror", "lumpy-mirror"])
def test_every_traversal_renders_the_same_frame(traversal, bounds, name):
    if traversal == "hardware":
        require_ray_queries()
    base = default_frame(name)
    s = mesh_scene(name).with_mesh_options(traversal=traversal, bounds=bounds)
    img = rrm.Renderer(s, 96, 64).render_full()
    # Same closest hits whatever the traversal: identical images.
    np.testing.assert_array_equal(img, base)


def test_bench_mesh_times_the_packet_walks_and_the_primary_pass(capsys):
    # A small run of `rrm bench-mesh` without Embree: every traversal has its throughput row on
    # each camera (the packet walks among them), each row the same hit fraction, and the
    # renderer's primary pass a row per traversal whose walks stats() reports.
    from rrm.bench_mesh import run_bench_mesh

    rows = run_bench_mesh(64, 48, sizes=(69451,), repeats=1, embree=False)
    trace_rows = [r for r in rows if r["kind"] == "trace"]
    for cam in ("frame", "tight"):
        got = {(r["traversal"], r["bounds"]) for r in trace_rows if r["camera"] == cam}
        want = {("packet", "aabb"), ("interval", "aabb"), ("subgroup", "sphere"), ("stack", "aabb")}
        assert want <= got
        fractions = {r["hit_fraction"] for r in trace_rows if r["camera"] == cam}
        assert len(fractions) == 1, fractions  # the same hits whatever the walk
    passes = {r["traversal"]: r for r in rows if r["kind"] == "primary_pass"}
    assert set(passes) == {"stack", "packet", "interval", "subgroup", "auto"}
    assert passes["auto"]["walks"] == {
        "primary": "packet",
        "primary_shadows": "packet",
        "secondary": "stack",
    }
    assert all(r["pass_ms"] > 0 and r["mrays"] > 0 for r in passes.values())
    assert "Renderer primary pass" in capsys.readouterr().out
