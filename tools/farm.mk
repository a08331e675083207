# orientkit on a render farm (farm/, docs/farm.md), included from the root Makefile after its
# first target:
#
#   test-farm   tests/farm under pytest in two Blenders (in `make test`):
#     test-farm-debian   Debian's Blender 3.4 with the legacy zip installed into an isolated
#                 user folder ($(BLENDER_USER)/farm), the script launcher;
#     test-farm-trixie   the trixie root's Blender 4.3.2 (tools/chroot.mk's root, reused, never
#                 made anew here) with the extension zip installed as a user does, the extension
#                 launcher (`blender -c orientkit`): `openjd run` on the host, each Blender it
#                 starts run in the root by tools/chroot/blender.sh; the work folder is under
#                 /tmp, which the root shares, so paths are the same on both sides.
#               Each: `openjd check` and `openjd run` (openjd-cli, pinned in requirements.txt) of
#               farm/openjd/orientkit-batch.yaml; farm/flamenco/orientkit-batch.js compiled
#               under Node (Debian's nodejs) by tests/farm/flamenco_harness.js, a stand-in for
#               the Manager's job compiler API.
#   farm-cost   tools/farm_cost.py: what a task of 1, 4 and 16 shots costs here, the tables of
#               docs/farm.md (Debian's Blender 3.4; not a test)
#
# No Manager or farm runs here: the Flamenco test checks the tasks and commands the job type
# compiles, the OpenJD test runs the template's tasks in local sessions.

FARM_OUT := $(BUILD)/farm

APT_PACKAGES += nodejs

.PHONY: test-farm test-farm-debian test-farm-trixie farm-cost

test-farm: test-farm-debian test-farm-trixie

test-farm-debian: package blender-deps venv
	rm -rf $(FARM_OUT) $(BLENDER_USER)/farm
	mkdir -p $(FARM_OUT)
	$(call blender_user_env,farm) ORIENTKIT_FARM_DIR=$(abspath $(FARM_OUT))/openjd \
	  ORIENTKIT_FARM_LAUNCHER=script \
	  ORIENTKIT_FARM_ZIP=$(abspath $(DIST)/orientkit-$(ADDON_VERSION)-legacy.zip) \
	  BLENDER=$(BLENDER) $(VPY) -m pytest -p no:cacheprovider tests/farm

test-farm-trixie: package venv
	work=$$(mktemp -d /tmp/orientkit-farm.XXXXXX); \
	BLENDER_USER_RESOURCES=$$work/user BLENDER_USER_CONFIG=$$work/user/config \
	  BLENDER_USER_SCRIPTS=$$work/user/scripts BLENDER_USER_DATAFILES=$$work/user/datafiles \
	  BLENDER_USER_EXTENSIONS=$$work/user/extensions ORIENTKIT_CHROOT=$(call chroot_root,trixie) \
	  ORIENTKIT_FARM_DIR=$$work/openjd ORIENTKIT_FARM_LAUNCHER=extension \
	  ORIENTKIT_FARM_ZIP=$(abspath $(DIST)/orientkit-$(ADDON_VERSION).zip) \
	  BLENDER=$(abspath tools/chroot/blender.sh) $(VPY) -m pytest -p no:cacheprovider tests/farm; \
	status=$$?; rm -rf $$work; exit $$status

# What one task costs here (docs/farm.md): tools/farm_cost.py's table. Not a test.
farm-cost: package blender-deps venv
	rm -rf $(BUILD)/farm-cost $(BLENDER_USER)/farm-cost
	$(call blender_user_env,farm-cost) $(BLENDER) -b --factory-startup --python-exit-code 1 \
	  --python-expr "import bpy; bpy.ops.preferences.addon_install(filepath='$(abspath $(DIST)/orientkit-$(ADDON_VERSION)-legacy.zip)')"
	$(call blender_user_env,farm-cost) $(VPY) tools/farm_cost.py --blender $(BLENDER) \
	  --cli $(abspath $(BLENDER_USER))/farm-cost/scripts/addons/orientkit/cli.py \
	  --work $(BUILD)/farm-cost $(FARM_COST_ARGS)
