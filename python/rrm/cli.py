"""The `rrm` command line: `rrm demo [--physics]`, `rrm bench`, `rrm bench-mesh`,
`rrm bench-physics`, `rrm eval`, `rrm adapters`, `rrm gaze send|bench|relay|bench-relay`,
`rrm view`.

Each subcommand is two small functions here: `_add_NAME` declares its flags (defaults from the
core's registry where it has them), `_run_NAME` calls the module that does the work."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable

from ._core import DEFAULT_SIZE, SCHEDULE_DEFAULTS


def _pair(s: str, sep: str = "x") -> tuple[int, int]:
    try:
        a, b = s.lower().split(sep)
        return int(a), int(b)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected A{sep}B, got '{s}'") from None


def _ints(s: str) -> tuple[int, ...]:
    """A comma-separated list of integers (parsed when the command runs, so a bad one is the
    command's error, exit status 2)."""
    return tuple(int(x) for x in s.split(","))


def _wxh(p: tuple[int, int]) -> str:
    return f"{p[0]}x{p[1]}"


def _add_demo(sub) -> argparse.ArgumentParser:
    d = sub.add_parser("demo", help="render the Whitted scene under a moving gaze, then bench")
    d.add_argument("--out", default="out", help="folder for the images (default: out)")
    d.add_argument("--size", type=_pair, default=(960, 540), help="demo image WxH")
    d.add_argument("--frames", type=int, default=48)
    d.add_argument("--device", default="auto")
    d.add_argument("--no-bench", action="store_true", help="skip the bench table")
    d.add_argument(
        "--physics", action="store_true", help="the bunny-rain physics scene instead (images)"
    )
    return d


def _run_demo(a: argparse.Namespace) -> None:
    if a.physics:
        from .demo_physics import run_demo_physics

        run_demo_physics(a.out, a.size[0], a.size[1], device=a.device)
    else:
        from .demo import run_demo

        run_demo(a.out, a.size[0], a.size[1], a.frames, a.device, bench=not a.no_bench)


def _add_bench(sub) -> argparse.ArgumentParser:
    from .bench import GRID, MODES, SCENES

    b = sub.add_parser("bench", help="full refresh vs RRM frame times (the paper's method)")
    b.add_argument(
        "--size",
        type=_pair,
        default=DEFAULT_SIZE,
        help=f"image WxH (default {_wxh(DEFAULT_SIZE)})",
    )
    b.add_argument(
        "--scene",
        default=SCENES[0],
        help=f"{', '.join(SCENES)} (lumpy ones: a procedural mesh, no model file; default "
        f"{SCENES[0]})",
    )
    b.add_argument(
        "--depth",
        default=None,
        help="comma-separated depths (default: the scene's, 0,3 for whitted; a mesh scene at "
        "depth 0 stands on the floor, above 0 beside a mirror sphere)",
    )
    group = SCHEDULE_DEFAULTS["group"]
    b.add_argument(
        "--group", type=_pair, default=group, help=f"cycle group GWxGH (default {_wxh(group)})"
    )
    b.add_argument("--block", type=_pair, default=None, help="pixel block BWxBH")
    b.add_argument("--order", default=SCHEDULE_DEFAULTS["order"])
    b.add_argument("--fovea-deg", type=float, default=SCHEDULE_DEFAULTS["fovea_deg"])
    b.add_argument("--grid", type=_pair, default=GRID, help="foveal positions NXxNY")
    b.add_argument("--device", default="auto")
    b.add_argument(
        "--mode",
        choices=MODES,
        default=MODES[0],
        help="against full refresh: RRM (default), with reprojection or adaptive refresh, or "
        "the spatial-degradation baseline",
    )
    b.add_argument(
        "--live",
        action="store_true",
        help="the live loop instead: the window and step() for full, rrm, reproject and "
        "degraded in one run (under xvfb-run when there is no display; depth default 3)",
    )
    return b


def _run_bench(a: argparse.Namespace) -> None:
    if a.live:
        from .view_bench import run_live

        run_live("out", a.size, int(a.depth or 3), a.group, a.device)
        return
    from .bench import run_bench

    run_bench(
        a.size[0],
        a.size[1],
        _ints(a.depth) if a.depth else None,
        a.group,
        a.order,
        a.fovea_deg,
        a.grid,
        a.device,
        a.block,
        scene=a.scene,
        mode=a.mode,
    )


def _add_bench_mesh(sub) -> argparse.ArgumentParser:
    bm = sub.add_parser("bench-mesh", help="BVH build and ray throughput on meshes vs Embree")
    bm.add_argument(
        "--size",
        type=_pair,
        default=DEFAULT_SIZE,
        help=f"image WxH (default {_wxh(DEFAULT_SIZE)})",
    )
    bm.add_argument(
        "--triangles", default="69451,500000,2000000", help="comma-separated mesh sizes"
    )
    bm.add_argument("--repeats", type=int, default=3)
    bm.add_argument("--no-embree", action="store_true", help="skip the Embree comparison")
    bm.add_argument("--device", default="auto")
    return bm


def _run_bench_mesh(a: argparse.Namespace) -> None:
    from .bench_mesh import run_bench_mesh

    run_bench_mesh(
        a.size[0], a.size[1], _ints(a.triangles), a.device, a.repeats, embree=not a.no_embree
    )


def _add_bench_physics(sub) -> argparse.ArgumentParser:
    bp = sub.add_parser("bench-physics", help="exact vs perceptual collisions vs pybullet")
    bp.add_argument("--bodies", default="50", help="comma-separated ball counts (default 50)")
    bp.add_argument("--triangles", default="5000,69451", help="comma-separated bunny sizes")
    bp.add_argument(
        "--depth",
        default="auto",
        help="comma-separated: auto, top, or a BVH depth (hull, box) or level (offset; 0 the "
        "coarsest) (default auto)",
    )
    bp.add_argument(
        "--proxy",
        default="offset",
        help="comma-separated coarse proxies: offset, hull, box (default offset)",
    )
    bp.add_argument("--steps", type=int, default=1000)
    bp.add_argument(
        "--gaze",
        choices=("synthetic", "away"),
        default="synthetic",
        help="a synthetic eye-movement trace (default), or off the image: every ball peripheral",
    )
    bp.add_argument("--json", default=None, help="also write the records to this file")
    bp.add_argument("--no-pybullet", action="store_true", help="skip the pybullet comparison")
    return bp


def _run_bench_physics(a: argparse.Namespace) -> None:
    from .bench_physics import run_bench_physics

    depths = tuple(int(d) if d.isdigit() else d for d in a.depth.split(","))
    run_bench_physics(
        _ints(a.bodies),
        _ints(a.triangles),
        depths,
        a.steps,
        a.json,
        pybullet=not a.no_pybullet,
        proxy=tuple(a.proxy.split(",")),
        gaze_kind=a.gaze,
    )


def _add_eval(sub) -> argparse.ArgumentParser:
    e = sub.add_parser("eval", help="speed against error: RRM and the degraded baseline, report")
    e.add_argument("--out", default="out/eval", help="folder for the report (default: out/eval)")
    e.add_argument("--quick", action="store_true", help="the same pipeline, tiny (CI, < 2 min)")
    e.add_argument(
        "--gaze",
        default="synthetic",
        help="synthetic (default), recorded (the shared recording) or a gaze FILE: rrm's CSV, an "
        "EyeLink ASC or a Pupil Player export (gaze_positions.csv, gaze_positions_on_surface_*)",
    )
    e.add_argument("--device", default="auto")
    e.add_argument(
        "--configs",
        choices=("all", "schedules"),
        default="all",
        help="all (default): the whole sweep; schedules: the perceptual schedules beside "
        "uniform RRM at N = 12, with and without reprojection, and the baselines that bracket "
        "their speedups (a third of the time)",
    )
    e.add_argument(
        "--vdp",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="FovVideoVDP (JOD) on a subset, needs pip install 'rrm[vdp]' (default: where "
        "pyfvvdp is installed)",
    )
    e.add_argument(
        "--workers",
        type=_workers,
        default=None,
        metavar="N",
        help="the error pass in N local processes, a renderer each (default 1: this one); with "
        "--cluster, N Ray actors (default: one per CPU of the cluster). The speed is measured "
        "first, in this process alone; the report is the serial run's but for what is timed",
    )
    e.add_argument(
        "--cluster",
        type=_cluster,
        default=None,
        metavar="ray|ray://ADDRESS",
        help="the error pass as Ray actors: 'ray' starts Ray here (or joins the cluster "
        "$RAY_ADDRESS names), ray://ADDRESS connects a Ray client; needs pip install "
        "'rrm[cluster]', and rrm installed on the cluster's nodes",
    )
    return e


def _workers(text: str) -> int:
    from .eval.workers import check_workers

    try:
        n = int(text)
    except ValueError:
        n = text  # check_workers says what a count must be
    try:
        return check_workers(n)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _cluster(text: str) -> str:
    from .eval.workers import parse_cluster

    try:
        parse_cluster(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return text


def _run_eval(a: argparse.Namespace) -> None:
    from .eval import Settings, run
    from .eval.baseline import focus_configs

    # The flags that decide the numbers; --workers and --cluster, which do not, are in the
    # report's run sentence beside its time.
    cmd = "rrm eval" + (" --quick" if a.quick else "") + f" --gaze {a.gaze} --out {a.out}"
    settings = None
    if a.configs != "all":
        cmd += f" --configs {a.configs}"
        settings = Settings.for_quick() if a.quick else Settings()
        settings.configs = focus_configs(quick=a.quick)
    if a.vdp is not None:
        cmd += " --vdp" if a.vdp else " --no-vdp"
    run(
        a.out,
        a.quick,
        settings=settings,
        gaze=a.gaze,
        device=a.device,
        vdp=a.vdp,
        command=cmd,
        workers=a.workers,
        cluster=a.cluster,
    )


def _add_adapters(sub) -> argparse.ArgumentParser:
    return sub.add_parser("adapters", help="list the Vulkan adapters")


def _run_adapters(a: argparse.Namespace) -> None:
    from . import adapters

    for ad in adapters():
        print(f"{ad['name']}  [{ad['device_type']}, {ad['backend']}, {ad['driver']}]")


def _add_view(sub) -> argparse.ArgumentParser:
    # Listed for --help only: `main` hands `rrm view ...` to the viewer before parsing.
    return sub.add_parser(
        "view",
        help="the live view: a window driven by the mouse or an eye tracker (rrm view --help); "
        "--lsl-markers NAME publishes its frames as an LSL stream",
    )


def _add_gaze(sub) -> argparse.ArgumentParser:
    g = sub.add_parser("gaze", help="gaze tools: stream a trace over UDP, relay, latency benches")
    gsub = g.add_subparsers(dest="gaze_cmd", required=True)
    gs = gsub.add_parser("send", help="stream gaze over UDP (native datagrams or SMI ET_SPL lines)")
    gs.add_argument("--format", choices=("native", "smi"), default="native")
    gs.add_argument("--port", type=int, required=True)
    gs.add_argument("--host", default="127.0.0.1")
    src = gs.add_mutually_exclusive_group()
    src.add_argument("--trace", help="CSV trace (t_ms|t_us|t_s, x, y[, valid]) sent at its timing")
    src.add_argument("--synthetic", action="store_true", help="synthetic fixations (default)")
    gs.add_argument("--rate", type=float, default=1000.0, help="synthetic sample rate, Hz")
    gs.add_argument("--duration", type=float, default=None, help="seconds (synthetic default 10)")
    gs.add_argument("--size", type=_pair, default=DEFAULT_SIZE, help="synthetic screen WxH px")
    gs.add_argument("--seed", type=int, default=0)
    gb = gsub.add_parser("bench", help="latency: datagram -> sample, sample -> frame")
    gb.add_argument("--n", type=int, default=5000, help="datagrams for the arrival latency")
    gb.add_argument("--size", type=_pair, default=(320, 180), help="render WxH for frame latency")
    gb.add_argument("--jumps", type=int, default=100)
    gb.add_argument("--device", default="auto")
    gr = gsub.add_parser(
        "relay", help="gaze from LSL or Pupil Capture, sent on as native datagrams over UDP"
    )
    gr.add_argument(
        "spec",
        help="lsl:NAME[,OPTION=VALUE...] or pupil:[HOST[:PORT]][,OPTION=VALUE...] "
        "(options: python -m pydoc rrm.gaze_relay)",
    )
    gr.add_argument("--to", required=True, help="udp:PORT or udp:HOST:PORT")
    gr.add_argument("--duration", type=float, default=None, help="seconds (default: until killed)")
    gr.add_argument("--parent", type=int, default=None, help="also stop when process PID ends")
    gbr = gsub.add_parser("bench-relay", help="latency of the relay: LSL push -> datagram")
    gbr.add_argument("--n", type=int, default=5000, help="samples")
    gbr.add_argument("--rate", type=float, default=1000.0, help="sample rate, Hz")
    return g


def _run_gaze(a: argparse.Namespace) -> None:
    if a.gaze_cmd == "send":
        from .gaze_send import run_send

        run_send(
            a.format, a.port, a.host, a.trace, a.rate, a.duration, a.size[0], a.size[1], a.seed
        )
    elif a.gaze_cmd == "relay":
        from .gaze_relay import run_relay

        s = run_relay(a.spec, a.to, duration_s=a.duration, parent=a.parent)
        counts = ", ".join(f"{k} {v}" for k, v in s.items() if isinstance(v, int) and v)
        print(f"relay: {counts or 'nothing'}", file=sys.stderr)
    elif a.gaze_cmd == "bench-relay":
        from .gaze_relay import bench_relay

        bench_relay(a.n, a.rate)
    else:
        from .gaze_bench import run_gaze_bench

        run_gaze_bench(a.n, a.size, a.jumps, a.device)


# name -> (declare its flags, run it); None: handled before parsing.
_COMMANDS: dict[str, tuple[Callable, Callable[[argparse.Namespace], None] | None]] = {
    "demo": (_add_demo, _run_demo),
    "bench": (_add_bench, _run_bench),
    "bench-mesh": (_add_bench_mesh, _run_bench_mesh),
    "bench-physics": (_add_bench_physics, _run_bench_physics),
    "eval": (_add_eval, _run_eval),
    "adapters": (_add_adapters, _run_adapters),
    "view": (_add_view, None),
    "gaze": (_add_gaze, _run_gaze),
}


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rrm", description="Refresh Rate Modulation ray tracer")
    sub = p.add_subparsers(dest="cmd", required=True)
    for add, _ in _COMMANDS.values():
        add(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if args[:1] == ["view"]:
        # The viewer parses its own flags (the same as `cargo run -p rrm-view -- ...`).
        from .viewer import run_view

        return run_view(args[1:])
    a = parser().parse_args(args)
    from ._extras import MissingExtra

    run = _COMMANDS[a.cmd][1]
    assert run is not None, "rrm view is handed to the viewer above"
    try:
        run(a)
    except MissingExtra as e:
        print(f"rrm {a.cmd}: {e}", file=sys.stderr)
        return 2
    except (ValueError, RuntimeError, OSError) as e:
        print(f"rrm {a.cmd}: error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
