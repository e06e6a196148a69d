"""The `rrm` command line: `rrm demo`, `rrm bench`, `rrm eval`, `rrm adapters`."""

from __future__ import annotations

import argparse
import sys


def _pair(s: str, sep: str = "x") -> tuple[int, int]:
    try:
        a, b = s.lower().split(sep)
        return int(a), int(b)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected A{sep}B, got '{s}'") from None


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="rrm", description="Refresh Rate Modulation ray tracer")
    sub = p.add_subparsers(dest="cmd", required=True)

    d = sub.add_parser("demo", help="render the Whitted scene under a moving gaze, then bench")
    d.add_argument("--out", default="out", help="folder for the images (default: out)")
    d.add_argument("--size", type=_pair, default=(960, 540), help="demo image WxH")
    d.add_argument("--frames", type=int, default=48)
    d.add_argument("--device", default="auto")
    d.add_argument("--no-bench", action="store_true", help="skip the bench table")

    b = sub.add_parser("bench", help="full refresh vs RRM frame times (the paper's method)")
    b.add_argument("--size", type=_pair, default=(1920, 1080), help="image WxH (default 1920x1080)")
    b.add_argument("--depth", default="0,3", help="comma-separated depths (default 0,3)")
    b.add_argument("--group", type=_pair, default=(3, 4), help="cycle group GWxGH (default 3x4)")
    b.add_argument("--block", type=_pair, default=None, help="pixel block BWxBH")
    b.add_argument("--order", default="serpentine")
    b.add_argument("--fovea-deg", type=float, default=5.0)
    b.add_argument("--grid", type=_pair, default=(4, 3), help="foveal positions NXxNY")
    b.add_argument("--device", default="auto")

    e = sub.add_parser("eval", help="speed against error: RRM and the degraded baseline, report")
    e.add_argument("--out", default="out/eval", help="folder for the report (default: out/eval)")
    e.add_argument("--quick", action="store_true", help="the same pipeline, tiny (CI, < 2 min)")
    e.add_argument("--gaze", default="synthetic", choices=("synthetic", "recorded"))
    e.add_argument("--device", default="auto")

    sub.add_parser("adapters", help="list the Vulkan adapters")

    a = p.parse_args(argv)
    try:
        if a.cmd == "demo":
            from .demo import run_demo

            run_demo(a.out, a.size[0], a.size[1], a.frames, a.device, bench=not a.no_bench)
        elif a.cmd == "bench":
            from .bench import run_bench

            depths = tuple(int(x) for x in a.depth.split(","))
            run_bench(
                a.size[0],
                a.size[1],
                depths,
                a.group,
                a.order,
                a.fovea_deg,
                a.grid,
                a.device,
                a.block,
            )
        elif a.cmd == "eval":
            from .eval import run

            cmd = "rrm eval" + (" --quick" if a.quick else "") + f" --gaze {a.gaze} --out {a.out}"
            run(a.out, a.quick, gaze=a.gaze, device=a.device, command=cmd)
        else:
            from . import adapters

            for ad in adapters():
                print(f"{ad['name']}  [{ad['device_type']}, {ad['backend']}, {ad['driver']}]")
    except (ValueError, RuntimeError) as e:
        print(f"rrm {a.cmd}: error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
