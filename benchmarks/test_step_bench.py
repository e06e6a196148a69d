"""pytest-benchmark benches for `Renderer.step()` at 1920x1080, full refresh against RRM (N = 12,
3x4 serpentine, 5 degree fovea) and the spatial-degradation baseline, with the paper's method:
every round cycles the gaze over a 4x3 grid of foveal positions. Not part of the test suite:
run with `make bench-py` or `.venv/bin/python -m pytest benchmarks`. Compare the rows of one run
(`--benchmark-compare` across runs only on a quiet machine)."""

import pytest
import rrm
from rrm.bench import gaze_grid

W, H = 1920, 1080
CASES = {
    "full": {"group": (1, 1), "fovea_deg": 0.0, "mode": "rrm"},
    "rrm-n12": {"group": (3, 4), "fovea_deg": 5.0, "mode": "rrm", "order": "serpentine"},
    "degraded-n12-nearest": {
        "group": (3, 4),
        "fovea_deg": 5.0,
        "mode": "degraded",
        "upsample": "nearest",
    },
    "degraded-n12-blur": {
        "group": (3, 4),
        "fovea_deg": 5.0,
        "mode": "degraded",
        "upsample": "blur",
    },
}


@pytest.fixture(scope="module", params=[0, 3], ids=lambda d: f"depth{d}")
def renderer(request):
    r = rrm.Renderer(rrm.scenes.whitted(request.param), W, H, device="auto")
    for cfg in CASES.values():  # compile every pipeline before timing
        r.configure(**cfg)
        r.step(readback=False)
    return r


@pytest.mark.parametrize("case", list(CASES))
def test_step_1080p(benchmark, renderer, case):
    renderer.configure(**CASES[case])
    grid = gaze_grid(W, H, 4, 3)

    def frame(i=[0]):  # noqa: B006 - the counter persists across calls on purpose
        renderer.set_gaze(*grid[i[0] % len(grid)])
        i[0] += 1
        renderer.step(readback=False)  # returns once the GPU has finished the frame

    benchmark.extra_info["adapter"] = renderer.adapter
    benchmark.pedantic(frame, rounds=12 if case == "full" else 24, warmup_rounds=1)
