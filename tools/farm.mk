# orientkit on a render farm (farm/, docs/farm.md), included from the root Makefile after its
# first target:
#
#   test-farm   tests/farm under pytest: `openjd check` and `openjd run` (openjd-cli, pinned in
#               requirements.txt) of farm/openjd/orientkit-batch.yaml with Debian's Blender and
#               the legacy zip installed into an isolated user folder ($(BLENDER_USER)/farm);
#               farm/flamenco/orientkit-batch.js compiled under Node (Debian's nodejs) by
#               tests/farm/flamenco_harness.js, a stand-in for the Manager's job compiler API.
#   farm-cost   tools/farm_cost.py: what one task costs here, the table of docs/farm.md
#
# No Manager or farm runs here: the Flamenco test checks the tasks and commands the job type
# compiles, the OpenJD test runs the template's tasks in local sessions.

FARM_OUT := $(BUILD)/farm

APT_PACKAGES += nodejs

.PHONY: test-farm farm-cost

test-farm: package blender-deps venv
	rm -rf $(FARM_OUT) $(BLENDER_USER)/farm
	mkdir -p $(FARM_OUT)
	$(call blender_user_env,farm) ORIENTKIT_FARM_DIR=$(abspath $(FARM_OUT))/openjd \
	  ORIENTKIT_FARM_ZIP=$(abspath $(DIST)/orientkit-$(ADDON_VERSION)-legacy.zip) \
	  BLENDER=$(BLENDER) $(VPY) -m pytest -p no:cacheprovider tests/farm

# What one task costs here (docs/farm.md): tools/farm_cost.py's table. Not a test.
farm-cost: package blender-deps venv
	rm -rf $(BUILD)/farm-cost $(BLENDER_USER)/farm-cost
	$(call blender_user_env,farm-cost) $(BLENDER) -b --factory-startup --python-exit-code 1 \
	  --python-expr "import bpy; bpy.ops.preferences.addon_install(filepath='$(abspath $(DIST)/orientkit-$(ADDON_VERSION)-legacy.zip)')"
	$(call blender_user_env,farm-cost) $(VPY) tools/farm_cost.py --blender $(BLENDER) \
	  --cli $(abspath $(BLENDER_USER))/farm-cost/scripts/addons/orientkit/cli.py \
	  --work $(BUILD)/farm-cost
