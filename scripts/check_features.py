"""One build serves everything: every crate that both the extension's build (`maturin`:
`-p rrm-py`, no dev-dependencies) and the tests' build (`cargo test --workspace`, with them)
compile must get the same features in both, or cargo compiles it, and every crate above it, twice
(a feature of naga's `half` parted them once: wgpu and rrm-core built again, 10 minutes here).
Prints each crate whose features differ and exits 1; `cargo tree` only, nothing is built."""

from __future__ import annotations

import re
import subprocess
import sys

# `cargo tree -f '{p} [{f}]'`: "name vX.Y.Z (path) [feat,feat]", sometimes with " (*)".
LINE = re.compile(r"^(?P<pkg>\S+ v\S+)(?: \([^)]*\))? \[(?P<features>[^\]]*)\]")


def features(*args: str) -> dict[str, str]:
    out = subprocess.run(
        ["cargo", "tree", "--prefix", "none", "--no-dedupe", "-f", "{p} [{f}]", *args],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    found: dict[str, str] = {}
    for line in out.splitlines():
        m = LINE.match(line.strip())
        if m:
            found[m["pkg"]] = m["features"]
    if not found:
        sys.exit(f"check_features: cargo tree {' '.join(args)} listed no crate")
    return found


def main() -> int:
    extension = features("-p", "rrm-py", "-e", "normal,build")
    tests = features("--workspace", "-e", "normal,build,dev")
    parted = {k: (v, tests[k]) for k, v in extension.items() if k in tests and tests[k] != v}
    for pkg, (ext, test) in sorted(parted.items()):
        print(f"check_features: {pkg}: extension [{ext}], tests [{test}]")
    if parted:
        print(
            "check_features: the extension's and the tests' builds compile these crates with "
            "different features, so each is compiled twice: ask for the tests' features in "
            "crates/rrm-core/Cargo.toml (see the comment there)"
        )
        return 1
    print(f"check_features: {len(extension)} crates, one feature set for every build")
    return 0


if __name__ == "__main__":
    sys.exit(main())
