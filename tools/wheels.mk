# orientkit_native's wheels, included from the root Makefile after its first target:
#
#   wheels       build/wheels/orientkit_native-<version>-cp311-cp311-manylinux_2_28_x86_64.whl and
#                the cp313 one: `pip wheel .` (scikit-build-core, the same CMakeLists.txt) with zig
#                as the C++ compiler targeting glibc 2.28 and its C++ runtime linked statically,
#                then `auditwheel repair`, which checks the policy and writes the manylinux tag;
#                and the cp314 one (Debian sid's Blender 5.2.2 runs CPython 3.14), compiled by
#                the same zig against the headers of sid's libpython3.14-dev
#                (tools/cpython_dev_headers.sh: this machine has no 3.14 interpreter, and the
#                mirror no 3.14 source), packed by tools/cross/make_wheel.py, then auditwheel.
#                Blender's extension zip ships all three (tools/package.py).
#                And the cp312-abi3 one, for pip on CPython 3.12 and every later CPython: pip's
#                build on 3.13 with scikit-build-core's `wheel.py-api=cp312`, in the cp313
#                wheel's build directory, whose module is already the stable-ABI one (nanobind's
#                STABLE_ABI: Py_LIMITED_API 0x030C0000, `_core.abi3.so`), so it adds a link and
#                a pack, no compile. The cp313 wheel carries that same module under its own tag,
#                as Blender's installer needs (docs/blender-chroots.md: it refuses an extension
#                that holds an abi3 wheel beside the cp311 one); the zips never take the abi3 one.
#   test-python  the Python API suite (tests/python) against each wheel installed into a venv of
#                its CPython, without PYTHONPATH (what a pipeline TD's `pip install` gives): the
#                cp311 wheel in 3.11, the cp313 and the cp312-abi3 wheel in 3.13 (the abi3 one in
#                sid's 3.14 too: tools/chroot.mk's test-python-abi3-sid), and tests/build on the
#                built modules (NDEBUG, the manylinux policy, the abi3 wheel's tag, its limited
#                API imports, the cp313 wheel's package the same bytes).
#
# Interpreters: $(PYTHON) for 3.11; 3.13 from tools/python313.sh (PYTHON313=... overrides; else
# python3.13 on PATH; else one built once from Debian's source into $(ORIENTKIT_CACHE)). The
# venvs live in $(ORIENTKIT_CACHE) too, named after a hash of their requirements, so a new clone
# on the same machine reuses them and a changed pin makes a new one.

ORIENTKIT_CACHE ?= $(HOME)/.cache/orientkit
PYTHON313 ?=
# A shell word that runs tools/python313.sh when a recipe runs (never while make parses).
PY313_CMD = "$$(tools/python313.sh $(ORIENTKIT_CACHE) $(PYTHON313))"

WHEELS         := $(BUILD)/wheels
WHEEL_PLATFORM := manylinux_2_28_x86_64
ZIG_TARGET     := x86_64-linux-gnu.2.28
WHEEL_VERSION  := $(shell $(PYTHON) tools/version.py)
WHEEL_311      := $(WHEELS)/orientkit_native-$(WHEEL_VERSION)-cp311-cp311-$(WHEEL_PLATFORM).whl
WHEEL_313      := $(WHEELS)/orientkit_native-$(WHEEL_VERSION)-cp313-cp313-$(WHEEL_PLATFORM).whl
WHEEL_314      := $(WHEELS)/orientkit_native-$(WHEEL_VERSION)-cp314-cp314-$(WHEEL_PLATFORM).whl
WHEEL_ABI3     := $(WHEELS)/orientkit_native-$(WHEEL_VERSION)-cp312-abi3-$(WHEEL_PLATFORM).whl
# The headers of CPython 3.14 (Debian sid's libpython3.14-dev, unpacked, never installed).
PY314_HEADERS  := $(ORIENTKIT_CACHE)/cpython-3.14-linux
WHEEL_SOURCES  := $(wildcard native/src/* native/include/orientkit/* native/python/*.cpp \
                    native/python/orientkit_native/*) CMakeLists.txt pyproject.toml \
                  blender_manifest.toml LICENSE THIRD_PARTY_NOTICES.md

requirements_hash = $(shell sha256sum $(1) | cut -c1-12)
PY311_VENV := $(ORIENTKIT_CACHE)/py311-$(call requirements_hash,tools/requirements-wheel.txt)
PY313_VENV := $(ORIENTKIT_CACHE)/py313-$(call requirements_hash,tools/requirements-wheel.txt)

.PHONY: wheels test-wheels

# $(1): venv directory, $(2): a command running its base interpreter.
define make_venv
rm -rf $(1)
$(2) -m venv $(1)
$(1)/bin/python -m pip install -q --upgrade pip
$(1)/bin/python -m pip install -q -r tools/requirements-wheel.txt
touch $(1)/.installed
endef

# Order-only: the venv's name holds the hash of its requirements, so a new clone (whose files are
# all newer than the cache) reuses it, and changed requirements make a new one.
$(PY311_VENV)/.installed: | tools/requirements-wheel.txt deps
	$(call make_venv,$(PY311_VENV),$(PYTHON))

$(PY313_VENV)/.installed: | tools/requirements-wheel.txt deps
	$(call make_venv,$(PY313_VENV),$(PY313_CMD))

# $(1): the venv's python, $(2): the interpreter's tag (cp311), $(3): the wheel's python-abi tag
# (cp311-cp311, cp312-abi3), $(4): further pip options. Builds in $(BUILD)/wheel-<$(2)> (kept:
# the next build is incremental), then auditwheel checks the module against the manylinux_2_28
# policy and names the wheel after it; a module needing a newer glibc or another library stops
# here.
#   The interpreter's pyconfig.h goes to $(BUILD)/pyconfig-<tag> first, on zig's include path:
# Debian's is a multiarch wrapper whose include zig's target does not search (tools/pyconfig_h.py).
define build_wheel
rm -rf $(WHEELS)/raw-$(3) $(WHEELS)/orientkit_native-*-$(3)-*.whl
$(1) tools/pyconfig_h.py $(BUILD)/pyconfig-$(2) >/dev/null
ORIENTKIT_ZIG="$$($(VPY) -c 'import os, ziglang; print(os.path.join(os.path.dirname(ziglang.__file__), "zig"))')" \
ORIENTKIT_ZIG_TARGET=$(ZIG_TARGET) \
$(1) -m pip wheel -q --no-build-isolation --no-deps -w $(WHEELS)/raw-$(3) $(4) \
  -C build-dir=$(abspath $(BUILD))/wheel-$(2) \
  -C cmake.define.CMAKE_CXX_COMPILER=$(abspath tools/zig/c++) \
  -C cmake.define.CMAKE_AR=$(abspath tools/zig/ar) \
  -C cmake.define.CMAKE_RANLIB=$(abspath tools/zig/ranlib) \
  -C cmake.define.CMAKE_CXX_FLAGS="-isystem $(abspath $(BUILD))/pyconfig-$(2)" \
  -C cmake.define.ORIENTKIT_CPU_DISPATCH=OFF .
PATH="$(abspath $(VENV))/bin:$$PATH" $(VPY) -m auditwheel repair --plat $(WHEEL_PLATFORM) --only-plat \
  -w $(WHEELS) \
  $(WHEELS)/raw-$(3)/*.whl
rm -rf $(WHEELS)/raw-$(3)
test -f $@
endef

$(WHEEL_311): $(WHEEL_SOURCES) $(PY311_VENV)/.installed | venv deps
	$(call build_wheel,$(PY311_VENV)/bin/python,cp311,cp311-cp311)

$(WHEEL_313): $(WHEEL_SOURCES) $(PY313_VENV)/.installed | venv deps
	$(call build_wheel,$(PY313_VENV)/bin/python,cp313,cp313-cp313)

# After the cp313 wheel: its build directory, never two builds in it at once.
$(WHEEL_ABI3): $(WHEEL_313)
	$(call build_wheel,$(PY313_VENV)/bin/python,cp313,cp312-abi3,-C wheel.py-api=cp312)

$(PY314_HEADERS)/include/Python.h:
	tools/cpython_dev_headers.sh $(PY314_HEADERS) 3.14 sid

# CMake's headers-only build of the module (CMakeLists.txt's ORIENTKIT_PYTHON_INCLUDE_DIRS, as
# the cross builds) with the options pip's build gets: Release, no C++ tests, no CPU dispatch,
# and stripped as nanobind_add_module strips a Release module.
# In $(BUILD)/wheel-cp314 (kept: incremental); auditwheel checks and names it as the others.
$(WHEEL_314): $(WHEEL_SOURCES) tools/cross/make_wheel.py $(PY314_HEADERS)/include/Python.h | venv deps
	rm -rf $(WHEELS)/raw-cp314 $(WHEELS)/orientkit_native-*-cp314-*.whl
	ORIENTKIT_ZIG=$(ZIG_PATH) ORIENTKIT_ZIG_TARGET=$(ZIG_TARGET) \
	cmake -S . -B $(BUILD)/wheel-cp314 -DCMAKE_BUILD_TYPE=Release \
	  -DCMAKE_CXX_COMPILER=$(abspath tools/zig/c++) -DCMAKE_AR=$(abspath tools/zig/ar) \
	  -DCMAKE_RANLIB=$(abspath tools/zig/ranlib) \
	  -Dnanobind_DIR="$$($(VPY) -m nanobind --cmake_dir)" \
	  -DORIENTKIT_PYTHON_INCLUDE_DIRS=$(PY314_HEADERS)/include \
	  -DORIENTKIT_PYTHON_EXT_SUFFIX=.cpython-314-x86_64-linux-gnu.so \
	  -DORIENTKIT_BUILD_TESTS=OFF -DORIENTKIT_CPU_DISPATCH=OFF -DCMAKE_MODULE_LINKER_FLAGS=-s
	ORIENTKIT_ZIG=$(ZIG_PATH) ORIENTKIT_ZIG_TARGET=$(ZIG_TARGET) \
	cmake --build $(BUILD)/wheel-cp314 -j $(JOBS) --target orientkit_native
	$(VPY) tools/cross/make_wheel.py --package $(BUILD)/wheel-cp314/python/orientkit_native \
	  --tag cp314-cp314-linux_x86_64 --out $(WHEELS)/raw-cp314
	PATH="$(abspath $(VENV))/bin:$$PATH" $(VPY) -m auditwheel repair --plat $(WHEEL_PLATFORM) \
	  --only-plat -w $(WHEELS) $(WHEELS)/raw-cp314/*.whl
	rm -rf $(WHEELS)/raw-cp314
	test -f $@

wheels: $(WHEEL_311) $(WHEEL_313) $(WHEEL_314) $(WHEEL_ABI3)

# $(1): venv, $(2): wheel. Installed as `pip install` does; imported from a directory outside
# the checkout with PYTHONPATH unset, so only the installed package can answer.
define install_wheel
$(1)/bin/python -m pip install -q --force-reinstall --no-deps $(2)
cd / && env -u PYTHONPATH $(abspath $(1))/bin/python -c \
  "import orientkit_native as ok, sys; assert '-packages' in ok.__file__, ok.__file__; \
   print('installed', ok.__version__, 'for Python', sys.version.split()[0], 'at', ok._core.__file__)"
endef
# Installed, then tests/python against it.
define test_wheel
$(call install_wheel,$(1),$(2))
env -u PYTHONPATH $(1)/bin/python -m pytest tests/python -q -p no:cacheprovider
endef

test-wheels: wheels build
	$(call test_wheel,$(PY311_VENV),$(WHEEL_311))
	$(call test_wheel,$(PY313_VENV),$(WHEEL_313))
	$(call test_wheel,$(PY313_VENV),$(WHEEL_ABI3))
	ORIENTKIT_WHEELS=$(WHEELS) ORIENTKIT_DEV_MODULE_DIR=$(BUILD)/python \
	  ORIENTKIT_LIMITED_API_HEADERS=$(PY314_HEADERS)/include \
	  $(VPY) -m pytest tests/build -q -p no:cacheprovider
