#!/usr/bin/env bash
# The wheel stands alone: build the abi3 wheel, install it into a fresh virtualenv outside the
# source tree with nothing but its own dependencies (numpy, trimesh), and use it there: the
# command line, a missing extra, and the Python API.
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
py=${PY:-python3}
work=$(mktemp -d "${TMPDIR:-/tmp}/rrm-wheel.XXXXXX")
trap 'rm -rf "$work"' EXIT

echo "wheel: building the abi3 wheel ..."
# With the virtualenv's interpreter, as `maturin develop` has it, so the wheel reuses the
# extension's release build (not quiet: what it compiles again shows in the stage's count; after
# clippy, pyo3's build script reruns and pyo3 and rrm-py link again: BENCHMARKS.md).
(cd "$repo" && "$repo/.venv/bin/maturin" build --release -i "$repo/.venv/bin/python" -o "$work/dist")
wheel=$(ls "$work"/dist/rrm-*-abi3-*.whl)
echo "wheel: $(basename "$wheel") into a fresh virtualenv in $work"
"$py" -m venv "$work/venv"
"$work/venv/bin/pip" install -q "$wheel"
cd "$work"   # nothing of the source tree is importable from here
bin="$work/venv/bin"

"$bin/python" - <<'PY'
import importlib.metadata as md
import rrm
assert "site-packages" in rrm.__file__, rrm.__file__
extras = {r.split(";")[0].split(">")[0].strip() for r in md.requires("rrm") if "extra ==" not in r}
assert extras == {"numpy", "trimesh"}, extras
PY
"$bin/rrm" adapters
# No shared data here: the paper's bunny scenes run on the copy the wheel carries.
export RRM_SHARED="$work/no-shared"
"$bin/rrm" bench --scene bunny --size 160x96 --grid 1x1 >"$work/bench-bunny.txt"
grep -q "bunny" "$work/bench-bunny.txt" || { echo "wheel: rrm bench --scene bunny printed no row"; exit 1; }
echo "wheel: rrm bench --scene bunny ran on the packaged bunny"
"$bin/rrm" demo --size 160x96 --frames 12 --no-bench --out "$work/demo" >/dev/null
for f in "$work"/demo/*.png; do
    head -c 8 "$f" | od -An -tx1 | grep -q "89 50 4e 47" || { echo "wheel: $f is not a PNG"; exit 1; }
done
echo "wheel: rrm demo wrote $(ls "$work"/demo/*.png | wc -l) PNG images"
# A missing extra: one line naming the pip install, status 2.
set +e
msg=$("$bin/rrm" eval --quick --out "$work/eval" 2>&1)
status=$?
set -e
if [ "$status" != 2 ] || [ "$(printf '%s\n' "$msg" | wc -l)" != 1 ] \
    || ! printf '%s' "$msg" | grep -q "pip install 'rrm\[eval\]'"; then
    echo "wheel: rrm eval without the eval extra gave status $status: $msg"
    exit 1
fi
echo "wheel: rrm eval without its extra: $msg"
"$bin/python" "$repo/scripts/wheel_api.py"
echo "wheel: OK"
