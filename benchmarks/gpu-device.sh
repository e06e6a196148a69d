#!/usr/bin/env bash
# GPU figures on a lent device machine (no network there, nothing built there).
#
#   here:   bash benchmarks/gpu-device.sh prepare   # the abi3 wheel + numpy/trimesh wheels in
#                                                   # benchmarks/device/ (git-ignored, < 64 MiB)
#   there:  bash benchmarks/gpu-device.sh run       # offline venv, then the benches below into
#                                                   # $OUT (or ./out/device), about 8 minutes
#
# `run` prints the adapter, `rrm bench` for Whitted depth 0/3 and the procedural mesh scene at
# 1080p and 4K, and `rrm bench-mesh` (no Embree) at 1080p. Record what it prints, with the
# device name, in BENCHMARKS.md.
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
dir="$repo/benchmarks/device"
case "${1:-}" in
prepare)
    rm -rf "$dir" && mkdir -p "$dir"
    (cd "$repo" && .venv/bin/maturin build --release -q -o "$dir")
    .venv/bin/pip download -q --only-binary=:all: -d "$dir" numpy trimesh
    du -sh "$dir"
    ;;
run)
    out=${OUT:-$repo/out/device}
    mkdir -p "$out"
    python3 -m venv "$out/venv"
    "$out/venv/bin/pip" install -q --no-index --find-links "$dir" rrm
    cd "$out"
    rrm=("$out/venv/bin/rrm")
    run() { echo "== rrm $*"; timeout 150 "${rrm[@]}" "$@" || echo "(exit $?)"; }
    {
        nvidia-smi -L 2>/dev/null || true
        run adapters
        run bench --size 1920x1080 --depth 0,3 --grid 3x2
        run bench --size 3840x2160 --depth 0,3 --grid 2x2
        run bench --scene lumpy --size 1920x1080 --grid 3x2
        run bench-mesh --triangles 69451,2000000 --no-embree --repeats 3
    } 2>&1 | tee "$out/gpu-bench.txt"
    ;;
*)
    echo "usage: $0 prepare|run" >&2
    exit 2
    ;;
esac
