# curvetrack: set-up, build and test entry points.
#   make test   install what a fresh machine lacks, build, run ctest then pytest
#   make demo   the same set-up, then the main job on built-in defaults
#   make bench  the benchmarks under bench/ (they print figures)
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
VPY := $(VENV)/bin/python
STAMPS := build/stamps
CPP_BUILD := build/cpp
JOBS ?= $(shell nproc)
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

APT_PACKAGES := g++ cmake ninja-build pkg-config libeigen3-dev liborocos-kdl-dev liburdfdom-dev \
	libnlopt-cxx-dev libgtest-dev libyaml-cpp-dev libnanoflann-dev nlohmann-json3-dev python3-dev python3-venv
PIP_PACKAGES := "numpy>=1.22" "scipy>=1.9" "pyyaml>=6" "pytest>=7" "pytest-xdist>=3" "scikit-build-core>=0.9" "pybind11>=2.12" "toppra==0.6.10"

SOURCES := $(shell find cpp bindings python robots cmake tests/cpp examples bench/cpp -type f 2>/dev/null) \
	CMakeLists.txt pyproject.toml

.PHONY: test demo bench deps cpp-test py-test clean
test: cpp-test py-test

demo: $(STAMPS)/python-package
	$(VPY) -m curvetrack demo

bench: $(STAMPS)/python-package
	$(CPP_BUILD)/bench/cpp/bench_kinematics
	$(VPY) bench/kinematics.py
	$(VPY) bench/curves.py
	$(CPP_BUILD)/bench/cpp/bench_metrics
	$(VPY) bench/metrics.py
	$(CPP_BUILD)/bench/cpp/bench_redundancy
	$(VPY) bench/redundancy.py
	$(CPP_BUILD)/bench/cpp/bench_fitting
	$(VPY) bench/fitting.py
	$(CPP_BUILD)/bench/cpp/bench_emulator
	$(VPY) bench/emulator.py
	$(VPY) bench/fidelity.py --data ../shared/rsdata --out build/fidelity
	$(VPY) bench/adjustment.py

deps: $(STAMPS)/apt

# Debian packages: installed only when one is missing (dpkg-query answers in milliseconds).
$(STAMPS)/apt: Makefile
	@mkdir -p $(STAMPS)
	@missing=$$(for p in $(APT_PACKAGES); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q 'install ok installed' || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:" $$missing; \
	  $(SUDO) apt-get update -qq && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq $$missing; \
	fi
	@touch $@

$(STAMPS)/venv: $(STAMPS)/apt Makefile
	@mkdir -p $(STAMPS)
	[ -x $(VPY) ] || $(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install -q --upgrade pip
	$(VPY) -m pip install -q $(PIP_PACKAGES)
	@touch $@

# One CMake tree (build/cpp) serves the wheel, ctest and the C++ benchmarks, so the core compiles once:
# pip builds it with the tests and benchmarks switched on and installs the extension (component python);
# it is rebuilt incrementally when a source changes. A C++-only build needs no Python: see the README.
$(STAMPS)/python-package: $(STAMPS)/venv $(SOURCES)
	CMAKE_BUILD_PARALLEL_LEVEL=$(JOBS) $(VPY) -m pip install -q --no-build-isolation --no-deps \
	  -C build-dir=$(CPP_BUILD) -C cmake.define.CURVETRACK_BUILD_TESTS=ON -C cmake.define.CURVETRACK_BUILD_BENCH=ON .
	@touch $@

cpp-test: $(STAMPS)/python-package
	cd $(CPP_BUILD) && ctest --output-on-failure -j $(JOBS)

py-test: $(STAMPS)/python-package cpp-test
	$(VPY) -m pytest -q -n $(JOBS)

clean:
	rm -rf build $(VENV)
