#!/usr/bin/env bash
# `setup-apt.sh WHAT CHECK PACKAGE...`: installs Debian's PACKAGEs (as root, or through sudo)
# unless the shell command CHECK already succeeds, so a machine that has them pays nothing.
set -euo pipefail
what=$1
check=$2
shift 2
if sh -c "$check" >/dev/null 2>&1; then
    exit 0
fi
echo "installing $what ..."
if [ "$(id -u)" = 0 ]; then S=; else S=sudo; fi
$S apt-get update -qq
DEBIAN_FRONTEND=noninteractive $S apt-get install -y -qq "$@"
