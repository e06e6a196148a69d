#!/usr/bin/env bash
# Mesa 22.3 (Debian 12) against Mesa 25 (bookworm-backports) lavapipe on the same build, in one
# run, alternating drivers twice: `rrm bench` (Whitted, depth 0 and 3) and `rrm bench-mesh`
# (69k bunny or its procedural stand-in, no Embree). The installed lavapipe is one side; the
# other is unpacked from Debian's package into a temporary folder and picked through
# VK_ICD_FILENAMES (Mesa 22's lavapipe links LLVM 15, which Debian 12's OpenGL stack brings).
#
#     bash benchmarks/mesa-drivers.sh [OLD_VERSION]     (default 22.3.6-1+deb12u2)
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
py="$repo/.venv/bin/python"
old=${1:-22.3.6-1+deb12u2}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
(cd "$tmp" && apt-get download -q "mesa-vulkan-drivers=$old" >/dev/null 2>&1 && dpkg -x ./*.deb root)
lib="$tmp/root/usr/lib/x86_64-linux-gnu/libvulkan_lvp.so"
# The ICD file is lvp_icd.x86_64.json up to Mesa 22 and lvp_icd.json from Mesa 24 on.
icd_of() { ls "$1"/lvp_icd*.json 2>/dev/null | head -1; }
sed "s|\"library_path\": \"[^\"]*\"|\"library_path\": \"$lib\"|" \
    "$(icd_of "$tmp/root/usr/share/vulkan/icd.d")" > "$tmp/old.json"
new=$(icd_of /usr/share/vulkan/icd.d)
[ -n "$new" ] || { echo "no installed lavapipe ICD in /usr/share/vulkan/icd.d" >&2; exit 2; }
for round in 1 2; do
    for icd in "$tmp/old.json" "$new"; do
        echo "== round $round, $(VK_ICD_FILENAMES=$icd "$py" -m rrm adapters)"
        VK_ICD_FILENAMES=$icd "$py" -m rrm bench --grid 2x2
        VK_ICD_FILENAMES=$icd "$py" -m rrm bench-mesh --triangles 69451 --no-embree --repeats 3
    done
done
