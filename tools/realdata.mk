# orientkit on real captures (tests/realdata), included from the root Makefile after its first
# target:
#
#   test-realdata   fetch the pinned captures (tests/realdata/clips.py) into $(REALDATA_CACHE),
#                   run every variant in the bpy 5.0 module and Blender 5.3's own conversion in
#                   the bpy 5.3 module (tools/blender.mk's venvs); measure in .venv (scipy) and
#                   run tests/realdata under pytest. The report goes to $(REALDATA_OUT)/realdata.md
#   realdata-docs   test-realdata's report copied to docs/realdata.md (even if tests failed)
#   test-sanitize-blender  tests/realdata/asan_workflow.py: the workflow on a capture in bpy 5.0
#                   with the native module built under AddressSanitizer
#
# The captures are downloaded once into the cache, outside the checkout, and never committed.
# Blender's user directories are isolated under $(BLENDER_USER)/realdata as in tools/blender.mk.

REALDATA_CACHE ?= $(ORIENTKIT_CACHE)/realdata
REALDATA_OUT   ?= $(BUILD)/realdata

REALDATA_EXPORT = tests/realdata/blender_export.py --cache $(REALDATA_CACHE) --out $(REALDATA_OUT)

.PHONY: test-realdata realdata-fetch realdata-export realdata-export-53 realdata-docs

realdata-fetch: venv
	$(VPY) tests/realdata/fetch.py --cache $(REALDATA_CACHE)

realdata-export: realdata-fetch package $(BPY_VENV)/.installed
	rm -rf $(REALDATA_OUT) $(BLENDER_USER)/realdata
	mkdir -p $(REALDATA_OUT)
	$(call blender_user_env,realdata) $(BPY_PY) $(REALDATA_EXPORT) --dist $(DIST)

# Blender 5.3 has no add-on here: only its import and its own convert_rotation_mode.
realdata-export-53: realdata-export $(BPY_VENV_5.3)/.installed
	$(call blender_user_env,realdata-53) $(BPY_VENV_5.3)/bin/python $(REALDATA_EXPORT) --blender-only

test-realdata: realdata-export-53
	$(VPY) tests/realdata/analyze.py --cache $(REALDATA_CACHE) --out $(REALDATA_OUT) \
	  --doc $(REALDATA_OUT)/realdata.md > /dev/null
	REALDATA_OUT=$(abspath $(REALDATA_OUT)) $(VPY) -m pytest tests/realdata

realdata-docs:
	cp $(REALDATA_OUT)/realdata.md docs/realdata.md

# The real-capture workflow of tests/realdata/asan_workflow.py in the bpy 5.0 module, with the
# add-on's native module built under AddressSanitizer (Blender itself is not instrumented: the
# ASan runtime is preloaded, leak checks are off). The legacy zip is unpacked and its compiled
# module replaced by the ASan build for the same CPython (3.11). g++ 12's maybe-uninitialized
# warnings are off: ASan's instrumentation gives false ones in binding templates (the module
# builds with -Werror).
ASAN_PY_BUILD := $(BUILD)/asan-python
ASAN_ADDON    := $(BUILD)/asan-addon
ASAN_BLENDER_OPTS := halt_on_error=1:abort_on_error=1:detect_leaks=0:detect_stack_use_after_return=1

.PHONY: test-sanitize-blender

$(ASAN_PY_BUILD)/CMakeCache.txt: | deps venv
	cmake -S . -B $(ASAN_PY_BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DORIENTKIT_BUILD_TESTS=OFF \
	  $(CCACHE_LAUNCHER) \
	  -DCMAKE_CXX_FLAGS="-fsanitize=address -fno-omit-frame-pointer -Wno-maybe-uninitialized" \
	  -DCMAKE_MODULE_LINKER_FLAGS="-fsanitize=address" \
	  -DPython_EXECUTABLE=$(abspath $(VPY)) -Dnanobind_DIR="$$($(VPY) -m nanobind --cmake_dir)"

test-sanitize-blender: realdata-fetch package $(BPY_VENV)/.installed $(ASAN_PY_BUILD)/CMakeCache.txt
	cmake --build $(ASAN_PY_BUILD) -j $(JOBS) --target orientkit_native
	rm -rf $(ASAN_ADDON) $(BLENDER_USER)/asan
	$(VPY) -m zipfile -e $(DIST)/orientkit-$(ADDON_VERSION)-legacy.zip $(ASAN_ADDON)
	cp $(ASAN_PY_BUILD)/python/orientkit_native/_core.*.so $(ASAN_ADDON)/orientkit/orientkit_native/
	$(call blender_user_env,asan) ASAN_OPTIONS=$(ASAN_BLENDER_OPTS) \
	  LD_PRELOAD=$$(g++ -print-file-name=libasan.so) $(BPY_PY) tests/realdata/asan_workflow.py \
	  --cache $(REALDATA_CACHE) --addon-dir $(ASAN_ADDON) --out $(BUILD)/asan-workflow
