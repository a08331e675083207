# orientkit — the two commands of README.md: `make demo` and `make test`.
# Each installs what is missing (Debian packages via apt-get, pinned Python packages into
# .venv), configures and builds with CMake, then runs.

PYTHON ?= python3
VENV   := .venv
VPY    := $(VENV)/bin/python
BUILD  := build
JOBS   ?= 2

# Debian packages the build and the tests need (python3-dev: the headers CMake's FindPython
# needs for the module; python3-venv: the venvs).
APT_PACKAGES := g++ make cmake libeigen3-dev libgtest-dev clang-format python3 python3-dev \
  python3-venv

# Installs those of the Debian packages $(1) that are not installed yet (one apt-get call for all
# of them; nothing at all when every one is there). Used by `deps` and bench/bench.mk's bench-deps.
define apt_install
missing=""; for p in $(1); do \
  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || missing="$$missing $$p"; \
done; \
if [ -n "$$missing" ]; then \
  echo "installing Debian packages:$$missing"; \
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing; \
fi
endef

.PHONY: all deps venv configure build test test-cpp test-python lint demo clean fresh-check

# A recipe that fails removes the file it was making (a half-written CMakeCache.txt, a partial
# wheel), so a re-run never takes a failed step for done.
.DELETE_ON_ERROR:

all: build

include tools/wheels.mk
include tools/cross.mk
include tools/blender.mk
include tools/ui.mk
include bench/bench.mk
include tools/reliability.mk
include tools/realdata.mk
include tools/farm.mk

deps:
	@$(call apt_install,$(APT_PACKAGES))

$(VENV)/.installed: requirements.txt | deps
	$(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install -q --upgrade pip
	$(VPY) -m pip install -q -r requirements.txt
	touch $@

venv: $(VENV)/.installed

$(BUILD)/CMakeCache.txt: | deps venv
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release \
	  -DPython_EXECUTABLE=$(abspath $(VPY)) \
	  -Dpybind11_DIR="$$($(VPY) -m pybind11 --cmakedir)"

configure: deps venv $(BUILD)/CMakeCache.txt

build: configure
	cmake --build $(BUILD) -j $(JOBS)

test-cpp: build
	cd $(BUILD) && ctest --output-on-failure

# The Python API suite runs against the shipped wheels, installed (tools/wheels.mk).
test-python: test-wheels

lint: venv deps
	$(VPY) -m ruff check .
	$(VPY) -m ruff format --check .
	clang-format --dry-run -Werror $$(git ls-files 'native/*.hpp' 'native/*.cpp' 'tests/*.cpp' 'tests/*.hpp' 'bench/*.cpp' 'bench/*.hpp' 'fuzz/*.cpp')

test: lint test-cpp test-python test-cross test-sanitize test-fuzz test-blender test-ui test-farm test-realdata test-sanitize-blender

# The textbook table, then the demo scene baked in Debian's Blender 3.4, the oldest supported,
# so that build/demo/orientkit_demo.blend opens in every supported Blender (3.4 cannot read a
# file saved by 5.x), from the legacy zip as unpacked by a user, and the picture of its paths
# (tools/demo.py reads the module that `build` puts in $(BUILD)/python).
demo: build package blender-deps
	PYTHONPATH=$(BUILD)/python $(VPY) tools/demo.py
	rm -rf $(BUILD)/demo/addon $(BLENDER_USER)/demo
	$(VPY) -m zipfile -e $(DIST)/orientkit-$(ADDON_VERSION)-legacy.zip $(BUILD)/demo/addon
	$(call blender_user_env,demo) $(BLENDER) -b --factory-startup --python-exit-code 1 \
	  --python tools/demo_report.py -- --addon-dir $(BUILD)/demo/addon --out-dir $(BUILD)/demo
	$(VPY) tools/demo_plot.py --paths $(BUILD)/demo/paths.json --out $(BUILD)/demo/orientkit_demo.png

# The README's two commands from nothing, in a minimal Debian 12 made with debootstrap (root;
# not part of `make test`): FRESH_TARGETS="demo" checks one of them.
FRESH_TARGETS ?= demo test
fresh-check:
	tools/fresh_check.sh $(FRESH_TARGETS)

clean:
	rm -rf $(BUILD)
