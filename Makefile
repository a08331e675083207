# orientkit's build. README.md names two commands, `make demo` and `make test`; each installs what
# is missing (Debian packages via apt-get, pinned Python packages into .venv), configures and
# builds with CMake, then runs. Every target:
#
#   demo          the textbook example, then the demo scene in Debian's Blender 3.4 (only what the
#                 demo uses: the development module, no wheels, no other Blenders)
#   check         the contributors' loop (90 s warm, README): lint, the C++ unit tests, the
#                 Python API tests against the development module in build/python
#   test          everything below (what CI runs)
#     lint          ruff (check, format) and clang-format
#     test-cpp      the C++ unit tests (GoogleTest through CTest)
#     test-python   the Python API tests against the shipped wheels, installed (tools/wheels.mk)
#     test-cross    the Windows and macOS builds (tools/cross.mk)
#     test-sanitize, test-fuzz     ASan + UBSan, a bounded libFuzzer run (tools/reliability.mk)
#     test-blender  the Blender suite in every supported Blender (tools/blender.mk)
#     test-ui       the add-on in Blender 3.4's real interface on Xvfb (tools/ui.mk)
#     test-chroots  Debian's Blender 4.3.2 (trixie) and 5.2.2 (sid) in minimal chroots, made once
#                   into ~/.cache/orientkit/chroots: the Blender suite in 4.3.2 and 5.2.2
#                   (test-blender-trixie, test-blender-sid), the interface tests in both
#                   (test-ui-trixie, test-ui-sid), tests/python on sid's CPython 3.14
#                   against the cp314 and the cp312-abi3 wheel (test-python-sid,
#                   test-python-abi3-sid) (tools/chroot.mk)
#   test-chroots-pending   chroot targets not part of test yet, failing for known reasons
#                 (docs/blender-chroots.md): none today
#     test-farm     the farm job descriptions in Debian's Blender 3.4 and the trixie root's 4.3.2
#                   (test-farm-debian, test-farm-trixie; tools/farm.mk)
#     test-repo     the extension repository: install from its URL, then upgrade (tools/repo.mk)
#     test-realdata, test-sanitize-blender   the real captures (tools/realdata.mk)
#   bench         the benchmarks, docs/performance.md (bench/bench.mk; not part of test)
#   probe-abi3    does Blender 4.3.2's and 5.2.2's installer take a cp312-abi3 wheel (not part of test)
#   fresh-check   demo and test from nothing in a minimal Debian 12 (root; not part of test;
#                 the chroots' roots bound in read-only, FRESH_CHROOTS=build makes them inside)
#   build, wheels, package, cross, sdist   the development build, the wheels, the zips, the cross
#                 builds, the sdist
#   clean         removes build/ (the caches of ~/.cache/orientkit stay)

PYTHON ?= python3
VENV   := .venv
VPY    := $(VENV)/bin/python
BUILD  := build
JOBS   ?= 2

# The host compiles (the development, sanitizer, fuzzer and ASan module builds) go through
# ccache, its cache in ~/.cache/orientkit/ccache: a clean clone, what CI builds, compiles only
# what no earlier build of any clone compiled. Paths inside the checkout are hashed relative to
# it and the build directory is not hashed, so every clone shares one cache. The zig builds
# (wheels, cross) do without: their target is in the environment, which ccache does not hash.
CCACHE_LAUNCHER := -DCMAKE_CXX_COMPILER_LAUNCHER=ccache
export CCACHE_DIR = $(ORIENTKIT_CACHE)/ccache
export CCACHE_BASEDIR := $(abspath .)
export CCACHE_NOHASHDIR := 1

# Debian packages of the development build (python3-dev: the headers CMake's FindPython needs
# for the module; python3-venv: .venv), then those the tests add (the included files append).
BUILD_APT_PACKAGES := g++ make cmake ccache libeigen3-dev libgtest-dev python3 python3-dev \
  python3-venv
APT_PACKAGES := $(BUILD_APT_PACKAGES) clang-format

# Installs those of the Debian packages $(1) that are not installed yet (one apt-get call for all
# of them; nothing at all when every one is there). Used by `deps`, `build-deps`, `demo-deps` and
# bench/bench.mk's bench-deps.
define apt_install
missing=""; for p in $(1); do \
  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || missing="$$missing $$p"; \
done; \
if [ -n "$$missing" ]; then \
  echo "installing Debian packages:$$missing"; \
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing; \
fi
endef

.PHONY: all deps build-deps demo-deps venv configure build test test-cpp test-python \
  test-dev-python check lint demo clean fresh-check

# A recipe that fails removes the file it was making (a half-written CMakeCache.txt, a partial
# wheel), so a re-run never takes a failed step for done.
.DELETE_ON_ERROR:

all: build

include tools/wheels.mk
include tools/cross.mk
include tools/blender.mk
include tools/repo.mk
include tools/ui.mk
include tools/chroot.mk
include bench/bench.mk
include tools/reliability.mk
include tools/realdata.mk
include tools/farm.mk

deps:
	@$(call apt_install,$(APT_PACKAGES))

build-deps:
	@$(call apt_install,$(BUILD_APT_PACKAGES))

# .venv in two steps: the demo's packages (tools/requirements-demo.txt), then the rest of
# requirements.txt, so `make demo` downloads only what it uses.
$(VENV)/.demo-installed: tools/requirements-demo.txt | build-deps
	$(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install -q --upgrade pip
	$(VPY) -m pip install -q -r tools/requirements-demo.txt
	touch $@

$(VENV)/.installed: requirements.txt $(VENV)/.demo-installed | deps
	$(VPY) -m pip install -q -r requirements.txt
	touch $@

venv: $(VENV)/.installed

$(BUILD)/CMakeCache.txt: | build-deps $(VENV)/.demo-installed
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $(CCACHE_LAUNCHER) \
	  -DPython_EXECUTABLE=$(abspath $(VPY)) \
	  -Dnanobind_DIR="$$($(VPY) -m nanobind --cmake_dir)"

configure: $(BUILD)/CMakeCache.txt

build: configure
	cmake --build $(BUILD) -j $(JOBS)

test-cpp: build
	cd $(BUILD) && ctest --output-on-failure

# The Python API suite runs against the shipped wheels, installed (tools/wheels.mk).
test-python: test-wheels

# The same suite against the development module (what `check` runs).
test-dev-python: build venv
	PYTHONPATH=$(BUILD)/python $(VPY) -m pytest tests/python -q -p no:cacheprovider

check: lint test-cpp test-dev-python

lint: venv deps
	$(VPY) -m ruff check .
	$(VPY) -m ruff format --check .
	clang-format --dry-run -Werror $$(git ls-files 'native/*.hpp' 'native/*.cpp' 'tests/*.cpp' 'tests/*.hpp' 'bench/*.cpp' 'bench/*.hpp' 'fuzz/*.cpp')

test: lint test-cpp test-python test-cross test-sanitize test-fuzz test-blender test-ui test-chroots test-farm test-repo test-realdata test-sanitize-blender

# The textbook table, then the demo scene baked in Debian's Blender 3.4, the oldest supported,
# so that build/demo/orientkit_demo.blend opens in every supported Blender (3.4 cannot read a
# file saved by 5.x), with the add-on folder a legacy install has (addon/ as orientkit/, the
# development module beside it: the demo runs on this machine only, so it needs no wheel), and
# the picture of its paths.
DEMO_APT_PACKAGES := $(BUILD_APT_PACKAGES) $(BLENDER_APT_PACKAGES)

demo-deps:
	@$(call apt_install,$(DEMO_APT_PACKAGES))

demo: demo-deps configure
	cmake --build $(BUILD) -j $(JOBS) --target orientkit_native
	PYTHONPATH=$(BUILD)/python $(VPY) tools/demo.py
	rm -rf $(BUILD)/demo/addon $(BLENDER_USER)/demo
	mkdir -p $(BUILD)/demo/addon
	cp -r addon $(BUILD)/demo/addon/orientkit
	cp -r $(BUILD)/python/orientkit_native $(BUILD)/demo/addon/orientkit/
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
