# orientkit's Blender side, included from the root Makefile after its first target (`all`):
#
#   blender-deps    Debian's `blender` (3.4) with the numpy its Python imports: the root `deps`
#   bpy-venv        .venv-bpy: Blender 5.0 as a Python module (PyPI `bpy`), tools/requirements-bpy.txt
#   package         `build`, which makes build/dist/orientkit-<version>.zip (4.2+ extension) and
#                   build/dist/orientkit-<version>-legacy.zip (3.x-4.1) through tools/package.cmake
#   test-blender    the Blender suite (tests/blender) in both: test-blender-debian, test-blender-bpy
#
# Each suite run starts from an empty user directory under build/blender-user/, so it installs the
# add-on from its zip like a new user, and never reads or writes ~/.config/blender.

BUILD ?= build

BLENDER      ?= blender
BPY_PYTHON   ?= python3.11
BPY_VENV     := .venv-bpy
BPY_PY       := $(BPY_VENV)/bin/python
DIST         := $(BUILD)/dist
BLENDER_USER := $(BUILD)/blender-user

# Debian packages of the Blender side, installed by the root Makefile's `deps` with the others:
# Debian's blender depends on libpython3.11 but not on numpy, which the add-on imports;
# python3-venv makes .venv-bpy.
APT_PACKAGES += blender python3-numpy python3-venv

# Environment of one suite run: every Blender user directory inside $(BLENDER_USER)/$(1).
# Blender 3.4 reads BLENDER_USER_{RESOURCES,CONFIG,SCRIPTS,DATAFILES}; 4.2+ also
# BLENDER_USER_EXTENSIONS. tests/blender/run.py refuses to run if any of them is outside.
blender_user_env = BLENDER_USER_RESOURCES=$(abspath $(BLENDER_USER)/$(1)) \
  BLENDER_USER_CONFIG=$(abspath $(BLENDER_USER)/$(1))/config \
  BLENDER_USER_SCRIPTS=$(abspath $(BLENDER_USER)/$(1))/scripts \
  BLENDER_USER_DATAFILES=$(abspath $(BLENDER_USER)/$(1))/datafiles \
  BLENDER_USER_EXTENSIONS=$(abspath $(BLENDER_USER)/$(1))/extensions

.PHONY: blender-deps bpy-venv package test-blender test-blender-debian test-blender-bpy

blender-deps: deps

$(BPY_VENV)/.installed: tools/requirements-bpy.txt | blender-deps
	rm -rf $(BPY_VENV)
	$(BPY_PYTHON) -m venv $(BPY_VENV)
	$(BPY_PY) -m pip install -q -r tools/requirements-bpy.txt
	touch $@

bpy-venv: $(BPY_VENV)/.installed

# The zips are made by the CMake build itself (tools/package.cmake: target orientkit_package,
# part of ALL, re-run when addon/, the manifest or the native module change).
ADDON_VERSION := $(shell sed -n 's/^version *= *"\(.*\)"/\1/p' blender_manifest.toml)
ADDON_ZIPS    := $(DIST)/orientkit-$(ADDON_VERSION).zip $(DIST)/orientkit-$(ADDON_VERSION)-legacy.zip

package: build
	@for zip in $(ADDON_ZIPS); do test -f $$zip || { \
	  echo "$$zip was not built: CMakeLists.txt must include(tools/package.cmake)"; exit 1; }; done

test-blender: test-blender-debian test-blender-bpy

# Debian's Blender 3.4 binary: the legacy zip.
test-blender-debian: package blender-deps
	rm -rf $(BLENDER_USER)/blender
	$(call blender_user_env,blender) $(BLENDER) -b --factory-startup --python-exit-code 1 \
	  --python tests/blender/run.py -- --dist $(DIST)

# Blender 5.0 as a Python module: the extension zip.
test-blender-bpy: package $(BPY_VENV)/.installed
	rm -rf $(BLENDER_USER)/bpy
	$(call blender_user_env,bpy) $(BPY_PY) tests/blender/run.py --dist $(DIST)
