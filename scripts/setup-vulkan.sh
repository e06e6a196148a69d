#!/usr/bin/env bash
# Vulkan for rrm. With a GPU (a DRM render node or an NVIDIA device), its driver is the user's
# business: nothing is installed but the Vulkan loader. Without one, rrm runs on Mesa's lavapipe,
# and needs Mesa 24.1 or newer: Mesa 25's lavapipe renders the Whitted scene 1.7-1.9x faster than
# Debian bookworm's 22.3 and has ray queries. On bookworm that Mesa comes from bookworm-backports.
set -euo pipefail
if [ "$(id -u)" = 0 ]; then sudo=; else sudo=sudo; fi
# A package that is not installed makes dpkg-query fail: under pipefail that is an empty answer,
# not the end of the script.
have() { { dpkg-query -W -f='${Status} ${Version}\n' "$1" 2>/dev/null || true; } | awk '/install ok installed/ {print $4}'; }
apt_install() {
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "$@" >/dev/null
}
if ! command -v dpkg-query >/dev/null; then
    ls /usr/share/vulkan/icd.d/*.json >/dev/null 2>&1 \
        || { echo "vulkan: no Vulkan driver and no apt here: install Mesa's lavapipe (>= 24.1)"; exit 1; }
    exit 0
fi
if ls /dev/dri/renderD* /dev/nvidia0 >/dev/null 2>&1; then
    [ -n "$(have libvulkan1)" ] || { echo "vulkan: installing the Vulkan loader"; apt_install libvulkan1; }
    exit 0
fi
mesa=$(have mesa-vulkan-drivers)
if [ -n "$mesa" ] && dpkg --compare-versions "$mesa" ge 24.1; then
    exit 0
fi
. /etc/os-release
if [ "${VERSION_CODENAME:-}" = bookworm ]; then
    list=/etc/apt/sources.list.d/rrm-bookworm-backports.list
    if ! grep -rqs "bookworm-backports" /etc/apt/sources.list /etc/apt/sources.list.d/; then
        echo "vulkan: adding Debian's bookworm-backports to apt's sources ($list)"
        echo "deb http://deb.debian.org/debian bookworm-backports main" | $sudo tee "$list" >/dev/null
    fi
    echo "vulkan: no GPU and Mesa ${mesa:-(none)} < 24.1: installing lavapipe from bookworm-backports"
    apt_install -t bookworm-backports mesa-vulkan-drivers libvulkan1
else
    echo "vulkan: no GPU: installing Mesa's lavapipe (mesa-vulkan-drivers)"
    apt_install mesa-vulkan-drivers libvulkan1
fi
echo "vulkan: lavapipe from Mesa $(have mesa-vulkan-drivers)"
