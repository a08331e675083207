# orientkit on real captures (tests/realdata), included from the root Makefile after its first
# target:
#
#   test-realdata   fetch the pinned captures (tests/realdata/clips.py) into $(REALDATA_CACHE),
#                   run every variant in the bpy 5.0 module and Blender 5.3's own conversion in
#                   the bpy 5.3 module (tools/blender.mk's venvs); measure in .venv (scipy) and
#                   run tests/realdata under pytest. The report goes to $(REALDATA_OUT)/realdata.md
#   realdata-docs   test-realdata's report copied to docs/realdata.md (even if tests failed)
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
