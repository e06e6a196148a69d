# The two commands (README): `make demo` and `make test`. Each sets up everything it needs on a
# fresh Debian machine: lavapipe (Mesa's CPU Vulkan) when no Vulkan driver is installed, a
# virtualenv with the Python tools, and a release build of the extension.

PY      ?= python3
VENV    := .venv
VPY     := $(VENV)/bin/python
# Mesa prints a warning per process without it; it has no other effect on compute.
export XDG_RUNTIME_DIR ?= /tmp

.PHONY: demo test setup vulkan build bench bench-py eval clean

demo: build
	$(VPY) -m rrm demo --out out

test: build
	cargo fmt --all --check
	cargo clippy --release --workspace --all-targets -- -D warnings
	cargo test --release --workspace
	$(VENV)/bin/ruff check python tests
	$(VENV)/bin/ruff format --check python tests
	$(VPY) -m pytest -q tests

bench: build
	$(VPY) -m rrm bench
	$(VPY) -m rrm bench --scene bunny
	$(VPY) -m rrm bench-mesh
	cargo bench -p rrm-core --bench frame
	cargo bench -p rrm-core --bench bvh

# pytest-benchmark: step() at 1080p, full refresh against RRM and the degraded baseline.
bench-py: build
	$(VPY) -m pytest benchmarks -q --benchmark-columns=mean,stddev,rounds

# Speed against error: the report in out/eval (under 15 minutes on the 2-core lavapipe machine).
eval: build
	$(VPY) -m rrm eval --out out/eval

vulkan:
	@if ! ls /usr/share/vulkan/icd.d/*.json >/dev/null 2>&1; then \
		echo "installing Mesa's Vulkan drivers (lavapipe) ..."; \
		if [ "$$(id -u)" = 0 ]; then S=; else S=sudo; fi; \
		$$S apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$S apt-get install -y -qq mesa-vulkan-drivers libvulkan1; \
	fi

$(VENV)/.installed: pyproject.toml
	$(PY) -m venv $(VENV)
	$(VPY) -m pip install -q --upgrade pip
	$(VPY) -m pip install -q "maturin>=1.7,<2" "numpy>=1.24" "pytest>=8" "pytest-benchmark>=4" "ruff>=0.6" \
		"trimesh>=4" "embreex>=2.17" "pybullet>=3.2" "hidapi>=0.14" "flip-evaluator>=1.7" "matplotlib>=3.8"
	touch $@

setup: vulkan $(VENV)/.installed

build: setup
	$(VENV)/bin/maturin develop --release -q

clean:
	rm -rf $(VENV) target out
