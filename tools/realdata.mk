# orientkit on real captures (tests/realdata), included from the root Makefile after its first
# target:
#
#   test-realdata   fetch the pinned captures (tests/realdata/clips.py) into $(REALDATA_CACHE),
#                   run every variant in the bpy 5.0 module (.venv-bpy) and, when
#                   $(REALDATA_PYTHON313) is set, Blender 5.3's own conversion in .venv-bpy53;
#                   measure in .venv (scipy) and run tests/realdata under pytest. The report
#                   goes to $(REALDATA_OUT)/realdata.md
#   realdata-docs   test-realdata's report copied to docs/realdata.md (even if tests failed)
#
# The captures are downloaded once into the cache, outside the checkout, and never committed.
# Blender's user directories are isolated under $(BLENDER_USER)/realdata as in tools/blender.mk.

REALDATA_CACHE ?= $(HOME)/.cache/orientkit/realdata
REALDATA_OUT   ?= $(BUILD)/realdata
# A CPython 3.13 for bpy 5.3 (tools/python313.sh builds one into the cache); empty: no 5.3 rows.
REALDATA_PYTHON313 ?= $(wildcard $(HOME)/.cache/orientkit/python-3.13/bin/python3.13)
BPY53_VENV     := .venv-bpy53
BPY53_PY       := $(BPY53_VENV)/bin/python

REALDATA_EXPORT = tests/realdata/blender_export.py --cache $(REALDATA_CACHE) --out $(REALDATA_OUT)

.PHONY: test-realdata realdata-fetch realdata-export realdata-export-53 realdata-docs

$(BPY53_VENV)/.installed: tools/requirements-bpy53.txt
	rm -rf $(BPY53_VENV)
	$(REALDATA_PYTHON313) -m venv $(BPY53_VENV)
	$(BPY53_PY) -m pip install -q -r tools/requirements-bpy53.txt
	touch $@

realdata-fetch: venv
	$(VPY) tests/realdata/fetch.py --cache $(REALDATA_CACHE)

realdata-export: realdata-fetch package $(BPY_VENV)/.installed
	rm -rf $(REALDATA_OUT) $(BLENDER_USER)/realdata
	mkdir -p $(REALDATA_OUT)
	$(call blender_user_env,realdata) $(BPY_PY) $(REALDATA_EXPORT) --dist $(DIST)

# Blender 5.3 has no add-on here: only its import and its own convert_rotation_mode.
realdata-export-53: realdata-export $(if $(REALDATA_PYTHON313),$(BPY53_VENV)/.installed)
	$(if $(REALDATA_PYTHON313),$(call blender_user_env,realdata-53) $(BPY53_PY) \
	  $(REALDATA_EXPORT) --blender-only,@echo "REALDATA_PYTHON313 unset: no Blender 5.3 rows")

test-realdata: realdata-export-53
	$(VPY) tests/realdata/analyze.py --cache $(REALDATA_CACHE) --out $(REALDATA_OUT) \
	  --doc $(REALDATA_OUT)/realdata.md > /dev/null
	REALDATA_OUT=$(abspath $(REALDATA_OUT)) $(VPY) -m pytest tests/realdata

realdata-docs:
	cp $(REALDATA_OUT)/realdata.md docs/realdata.md
