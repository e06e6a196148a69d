#!/usr/bin/env bash
# An older build against this one, side by side in one run: `rrm bench` (Whitted at 1080p, depth 0
# and 3, full refresh and RRM) and `rrm bench-mesh` (primary rays, rrm's GPU traversals only),
# alternating the two builds ROUNDS times so load drifts hit both alike. For refactors that must
# cost nothing (issue 10).
#
#   cp -r python/rrm /tmp/old/rrm     # before rebuilding: the old package with its _core.abi3.so
#   ... rebuild ...
#   bash benchmarks/ab_builds.sh /tmp/old [ROUNDS]
set -euo pipefail
old=${1:?usage: ab_builds.sh OLD_PACKAGE_PARENT [ROUNDS]}
rounds=${2:-2}
here=$(cd "$(dirname "$0")/.." && pwd)
py=${PY:-$here/.venv/bin/python}
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp}
[ -f "$old/rrm/_core.abi3.so" ] || { echo "no rrm/_core.abi3.so under $old" >&2; exit 2; }

run() { # label, PYTHONPATH
  echo "== $1"
  PYTHONPATH=$2 "$py" -m rrm bench --grid 2x2 2>/dev/null | tail -n +3
  PYTHONPATH=$2 "$py" -m rrm bench-mesh --no-embree --repeats 3 2>/dev/null \
    | sed -n '/throughput/,$p' || true
}
for r in $(seq "$rounds"); do
  run "old (round $r)" "$old"
  run "new (round $r)" "$here/python"
done
