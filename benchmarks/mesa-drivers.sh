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
sed "s|\"library_path\": \"[^\"]*\"|\"library_path\": \"$lib\"|" \
    "$tmp/root/usr/share/vulkan/icd.d/lvp_icd.x86_64.json" > "$tmp/old.json"
new=/usr/share/vulkan/icd.d/lvp_icd.x86_64.json
for round in 1 2; do
    for icd in "$tmp/old.json" "$new"; do
        echo "== round $round, $(VK_ICD_FILENAMES=$icd "$py" -m rrm adapters)"
        VK_ICD_FILENAMES=$icd "$py" -m rrm bench --grid 2x2
        VK_ICD_FILENAMES=$icd "$py" -m rrm bench-mesh --triangles 69451 --no-embree --repeats 3
    done
done
