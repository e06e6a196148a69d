import functools
import math
import os
from pathlib import Path

import numpy as np
import pytest
import rrm
import rrm.gaze

# LSL (the LSL gaze and frame-stream tests, and the processes they start: the relay,
# LabRecorder) stays on this machine: liblsl reads this file when it first starts.
os.environ.setdefault("LSLAPICFG", str(Path(__file__).with_name("lsl_api.cfg")))

# Small images keep the suite fast on lavapipe; the schedule logic is size-independent.
W, H = 160, 96

# CI sets this: there a missing shared file is a failure, never a skip.
REQUIRE_SHARED = os.environ.get("RRM_REQUIRE_SHARED") == "1"
# The paper's bunny in the shared data. The package carries a copy (python/rrm/data), so scenes
# on it need no shared data; tests that compare against the shared file itself ask for it.
BUNNY_5K = "models/stanford-bunny-5k.obj"


def shared_file(rel: str) -> Path:
    """A file of the project's shared data (``rrm.scenes.shared_dir()``: ../shared beside the
    repository, or $RRM_SHARED). Absent, the test skips with the reason, so a fresh clone
    without the data passes; the same properties are checked on generated data elsewhere."""
    path = rrm.scenes.shared_dir() / rel
    if not path.is_file():
        why = (
            f"needs the shared file {path}: put the project's shared/ folder beside the "
            "repository or set RRM_SHARED to it"
        )
        if REQUIRE_SHARED:
            pytest.fail(f"RRM_REQUIRE_SHARED=1 but this test {why}")
        pytest.skip(why)
    return path


# Hardware a machine may lack (an HID eye tracker, /dev/uhid): a test skipped for it says so with
# this prefix. CI sets RRM_REQUIRE_NO_SKIPS=1: there every other skip fails the run, listed.
NO_HARDWARE = "no hardware: "
REQUIRE_NO_SKIPS = os.environ.get("RRM_REQUIRE_NO_SKIPS") == "1"


def _skips(config) -> list[tuple[str, str, bool]]:
    """(test, reason, for absent hardware) of every skipped test so far."""
    tr = config.pluginmanager.get_plugin("terminalreporter")
    out = []
    for rep in tr.stats.get("skipped", []) if tr is not None else []:
        reason = rep.longrepr[2] if isinstance(rep.longrepr, tuple) else str(rep.longrepr)
        reason = reason.removeprefix("Skipped: ")
        out.append((rep.nodeid, reason, reason.startswith(NO_HARDWARE)))
    return out


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    """Lists every skip with its reason, and under RRM_REQUIRE_NO_SKIPS=1 says which fail the
    run (pytest_sessionfinish sets the status)."""
    skips = _skips(config)
    if not skips:
        return
    terminalreporter.section("skips")
    for test, reason, hardware in skips:
        kind = "hardware" if hardware else "NOT HARDWARE"
        terminalreporter.write_line(f"{kind}  {test}: {reason}")
    bad = sum(not h for _, _, h in skips)
    if REQUIRE_NO_SKIPS and bad:
        terminalreporter.write_line(
            f"RRM_REQUIRE_NO_SKIPS=1: {bad} test(s) skipped for a reason other than absent "
            f"hardware (a reason starting '{NO_HARDWARE}'): the run fails",
            red=True,
        )


@pytest.hookimpl(trylast=True)
def pytest_sessionfinish(session, exitstatus):
    if REQUIRE_NO_SKIPS and exitstatus == 0 and any(not h for _, _, h in _skips(session.config)):
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


# The slow tests, by their measured cost (pytest --durations on the 2-core machine: about 2 s or
# more each, or a module of them), not by what they check: `make check`, the quick loop, runs
# the others (`-m "not slow"`), `make test` every test. A whole module, or one test function
# with all its parameters.
SLOW = (
    "test_view.py",  # a viewer process per test
    "test_soak.py",
    "test_device_shape.py",  # every frame again in a child at the other vector width
    "test_eval_workers.py",  # the eval on worker processes and Ray actors
    "test_api.py::test_scenes_pickle_and_round_trip_through_bytes",
    "test_api.py::test_step_returns_rgba_and_none_without_readback",
    "test_cli.py::test_bench_measures_any_preset_but_full",
    "test_eval_baseline.py::test_the_image_is_the_newest_samples_whatever_the_frames_before_read_back",
    "test_eval_pipeline.py::test_quick_eval_writes_the_whole_report",
    "test_eval_pipeline.py::test_the_schedules_focus_runs_its_configurations_alone",
    "test_failure_paths.py::test_a_tiny_queue_drops_and_counts_rays_through_the_python_api",
    "test_failure_paths.py::test_the_layers_messages_reach_rrm",
    "test_gaze_lsl.py::test_labrecorder_records_the_timeline_into_xdf",
    "test_gaze_lsl.py::test_a_stream_that_goes_away_and_comes_back_is_recovered_by_liblsl",
    "test_gaze_udp.py::test_flood_is_bounded_and_responsive",
    "test_mesh.py::test_bench_mesh_times_the_packet_walks_and_the_primary_pass",
    "test_mesh.py::test_trace_matches_the_brute_force_oracle",
    "test_mesh.py::test_trace_of_a_generated_mesh_matches_the_brute_force_oracle",
    "test_mesh.py::test_every_traversal_renders_the_same_frame",
    "test_physics.py::test_bodies_are_rendered_where_the_world_puts_them",
    "test_physics.py::test_sync_with_a_renderer_of_another_scene_moves_nothing",
    "test_physics.py::test_no_body_penetrates_the_true_surface",
    "test_physics.py::test_auto_coarsens_far_from_a_corner_gaze_with_every_gap_below_the_acuity_limit",
    "test_rates.py::test_a_repaid_refresh_pauses_the_regular_one_and_keeps_the_bound",
    "test_reproject.py::test_bench_reproject_runs_every_method_side_by_side",
    "test_schedule.py::test_still_scene_converges_to_full_render",
    "test_schedule.py::test_moving_camera_refreshes_every_pixel_every_n_frames",
)


def pytest_collection_modifyitems(config, items):
    """Marks the SLOW tests; an entry of SLOW that names no test of a module collected here is a
    usage error (a test renamed or removed), so the list cannot go stale quietly."""
    used = set()
    modules = set()
    for item in items:
        module, _, name = item.nodeid.split("[")[0].rpartition("/")[2].partition("::")
        modules.add(module)
        for entry in SLOW:
            if entry == module or entry == f"{module}::{name}":
                item.add_marker(pytest.mark.slow)
                used.add(entry)
    stale = [e for e in SLOW if e.partition("::")[0] in modules and e not in used]
    if stale:
        raise pytest.UsageError(f"conftest.SLOW names tests that do not exist: {stale}")


# The seed of the tests' random data. No expected value may depend on it: a test whose numbers
# do (a tolerance measured on particular data) keeps its own seed and says so.
TEST_SEED = 20261216


def seeded_rng(seed: int = TEST_SEED) -> np.random.Generator:
    """The tests' one random generator: every test that draws random numbers takes it, from the
    `rng` fixture or, with its own seed (said why where it is), from here."""
    return np.random.default_rng(seed)


@pytest.fixture
def rng() -> np.random.Generator:
    """A fresh generator per test, so a test's data does not depend on which tests ran first."""
    return seeded_rng()


@pytest.fixture(scope="session")
def device() -> str:
    return "auto"


@functools.cache
def _ray_queries() -> tuple[bool, str]:
    """Whether the default adapter has ray queries, and its name (asked once per session)."""
    r = rrm.Renderer(rrm.scenes.whitted(0), 8, 8)
    return r.stats()["ray_queries"], r.adapter


def require_ray_queries() -> None:
    """Skips (with the reason) where the adapter has no ray queries; CI, on Mesa 25's lavapipe
    which has them, sets RRM_REQUIRE_RAY_QUERY=1 and fails instead."""
    has, adapter = _ray_queries()
    if not has:
        why = f"'{adapter}' has no ray queries (traversal='hardware')"
        if os.environ.get("RRM_REQUIRE_RAY_QUERY") == "1":
            pytest.fail(f"RRM_REQUIRE_RAY_QUERY=1 but {why}")
        pytest.skip(why)


def gpu_ms(r: rrm.Renderer) -> dict[str, float]:
    """The last frame's GPU time per pass; skips (with the reason) where the adapter has no
    timestamp queries, since then it reports none and a check of the passes would check nothing."""
    ms = r.stats()["gpu_ms"]
    if not ms:
        pytest.skip(f"'{r.adapter}' has no timestamp queries: stats()['gpu_ms'] is empty")
    return ms


def make(
    depth: int = 3,
    w: int = W,
    h: int = H,
    scene: str = "whitted",
    debug: dict[str, int] | None = None,
    **cfg,
) -> rrm.Renderer:
    """A small renderer of a built-in scene (`rrm.scenes.build`): "whitted", "bunny" (a mesh,
    at depth 0 on the floor) or "bunny-mirror" (a mesh seen in a mirror sphere, so secondary
    rays hit triangles), and "lumpy" / "lumpy-mirror", the same with a procedural mesh. `debug`
    goes to the constructor, the rest to configure()."""
    r = rrm.Renderer(rrm.scenes.build(scene, depth), w, h, device="auto", debug=debug)
    if cfg:
        r.configure(**cfg)
    return r


class Waits:
    """The longest any pixel waits between two traces, from the frames' `last_refresh() == i`
    maps, counting at the end the wait since its last trace too."""

    def __init__(self, h: int = H, w: int = W) -> None:
        self.last = np.full((h, w), -1)
        self.gaps = np.zeros((h, w), int)

    def traced(self, i: int, mask: np.ndarray) -> None:
        since = np.where(self.last >= 0, i - self.last, 0)
        self.gaps = np.maximum(self.gaps, np.where(mask, since, 0))
        self.last[mask] = i

    def longest(self, frames: int) -> int:
        return int(np.maximum(self.gaps, frames - 1 - self.last).max())


def fovea_blocks(r: rrm.Renderer) -> np.ndarray:
    """Boolean (blocks_y, blocks_x) map of the blocks the foveal rectangle covers, computed here
    from the configuration (the radius in pixels), independently of the renderer's schedule."""
    c = r.config
    bw, bh = c["block"]
    rx, ry = c["fovea_radius_px"]
    bx_n, by_n = math.ceil(r.width / bw), math.ceil(r.height / bh)
    gx, gy = r.gaze
    m = np.zeros((by_n, bx_n), dtype=bool)
    if c["fovea_deg"] == 0:
        return m
    # The rectangle spans [g - r, g + r]; it is block-aligned, so it covers every block that
    # overlaps that span, plus at most one extra block on the far side.
    x0 = math.floor((gx - rx) / bw)
    y0 = math.floor((gy - ry) / bh)
    nx = math.ceil(2 * rx / bw) + 1
    ny = math.ceil(2 * ry / bh) + 1
    xs = np.arange(x0, x0 + nx)
    ys = np.arange(y0, y0 + ny)
    xs = xs[(xs >= 0) & (xs < bx_n)]
    ys = ys[(ys >= 0) & (ys < by_n)]
    if len(xs) and len(ys):
        m[np.ix_(ys, xs)] = True
    return m


def block_map(r: rrm.Renderer, refreshed: np.ndarray) -> np.ndarray:
    """(blocks_y, blocks_x) map of blocks refreshed; fails unless each block is all or nothing."""
    bw, bh = r.config["block"]
    bx_n, by_n = math.ceil(r.width / bw), math.ceil(r.height / bh)
    pad = np.zeros((by_n * bh, bx_n * bw), dtype=np.int8) - 1
    pad[: r.height, : r.width] = refreshed
    blocks = pad.reshape(by_n, bh, bx_n, bw).transpose(0, 2, 1, 3).reshape(by_n, bx_n, -1)
    on_any = (blocks == 1).any(-1)
    off_any = (blocks == 0).any(-1)
    assert not (on_any & off_any).any(), "a block was refreshed only in part"
    return on_any


# ---- gaze recordings -------------------------------------------------------------------------

# The shared recording's display (../shared/gaze/README.md).
REC_SCREEN = dict(src_size_px=(576, 304), src_screen_m=(0.475, 0.2506), src_distance_m=0.753)


def recording() -> Path:
    return shared_file("gaze/freeview-1000hz-576x304.csv")


def generated_recording(path: Path) -> Path:
    """A stand-in for the real recording, in its format (t_ms,x,y,valid at 1000 Hz on a 576x304
    screen): 10 s of synthetic fixations and saccades with blinks, written with 3 decimals."""
    tr = rrm.gaze.synthetic_trace(
        10.0,
        1000.0,
        width=576,
        height=304,
        screen_size_m=REC_SCREEN["src_screen_m"],
        viewing_distance_m=REC_SCREEN["src_distance_m"],
        blinks_per_min=20.0,
        seed=3,
    )
    rows = zip(tr["t_us"] // 1000, tr["x"], tr["y"], tr["valid"], strict=True)
    lines = [f"{t},{x:.3f},{y:.3f},{int(v)}" for t, x, y, v in rows]
    path.write_text("t_ms,x,y,valid\n" + "\n".join(lines) + "\n")
    return path


@pytest.fixture(params=["recorded", "generated"])
def trace_file(request, tmp_path) -> Path:
    """The real recording (skipped without the shared data) and a generated one in its
    format, so that every test of a recording also runs on a fresh clone."""
    if request.param == "recorded":
        return recording()
    return generated_recording(tmp_path / "generated.csv")
