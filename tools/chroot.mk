# Debian's own GUI builds of newer Blenders, each in a minimal Debian root of its own, included
# from the root Makefile after tools/ui.mk:
#
#   chroot-root-S    the root of suite S (tools/chroot/make_root.sh: debootstrap, then Debian's
#                    blender, numpy, Xvfb, xdotool, Mesa, tesseract), made once into
#                    $(ORIENTKIT_CACHE)/chroots and reused: trixie (Blender 4.3.2, CPython 3.13)
#                    and sid (Blender 5.2.2, CPython 3.14)
#   test-blender-S   the Blender suite (tests/blender) in its Blender in background mode
#   test-ui-S        the interface tests (tests/ui: session.py, then live_session.py, as
#                    test-ui) in its Blender in a window on Xvfb
#   test-python-sid  the Python API tests (tests/python) against the cp314 wheel, installed with
#                    pip into a venv of sid's CPython 3.14 (sid's numpy, scipy as the oracle)
#   test-python-abi3-sid  the same against the cp312-abi3 wheel (the stable ABI of 3.12, built
#                    on 3.13), installed with pip as test-python-sid installs the cp314 one
#   test-chroots     those of them that pass today (part of `make test`): test-blender-S,
#                    test-ui-S, test-python-sid, test-python-abi3-sid
#   test-chroots-pending   the rest, each failing for a known reason that is not this file's
#                    (docs/blender-chroots.md, "What fails"): move each into test-chroots once
#                    it passes; none today
#   probe-abi3       tools/chroot/abi3_probe.py in both Blenders: does the installer take a
#                    cp312-abi3 wheel of a compiled module (tools/chroot/abi3_probe.c, built here
#                    with the host's gcc against CPython 3.14's headers, Py_LIMITED_API = 3.12)
#                    (docs/blender-chroots.md; not part of `make test`)
#
# Each installs the extension zip from build/dist into an empty user directory under
# build/blender-user/, as a user does. Every run is tools/chroot/run.sh: the checkout read-only
# and build/ writable at /src, in a private mount and PID namespace that nothing outlives.

CHROOT_SUITES := trixie sid
# The probe's stable-ABI module: any CPython headers of 3.12 or newer serve, as Py_LIMITED_API
# hides what 3.12's stable ABI lacks (tools/wheels.mk's PY314_HEADERS are fetched once).
ABI3_PROBE_MODULE := $(BUILD)/abi3-probe/_native.abi3.so
$(ABI3_PROBE_MODULE): tools/chroot/abi3_probe.c $(PY314_HEADERS)/include/Python.h
	mkdir -p $(dir $@)
	gcc -shared -fPIC -O2 -Wall -Wextra -Werror -I$(PY314_HEADERS)/include $< -o $@
# A shell word naming suite $(1)'s root, made first if it is not there yet (when a recipe runs).
chroot_root = "$$(tools/chroot/make_root.sh $(ORIENTKIT_CACHE) $(1))"
# blender_user_env's directories as the root sees them (/src/build is $(BUILD)).
chroot_user_env = BLENDER_USER_RESOURCES=/src/build/blender-user/$(1) \
  BLENDER_USER_CONFIG=/src/build/blender-user/$(1)/config \
  BLENDER_USER_SCRIPTS=/src/build/blender-user/$(1)/scripts \
  BLENDER_USER_DATAFILES=/src/build/blender-user/$(1)/datafiles \
  BLENDER_USER_EXTENSIONS=/src/build/blender-user/$(1)/extensions

.PHONY: test-chroots test-chroots-pending test-python-sid test-python-abi3-sid probe-abi3 \
  $(foreach s,$(CHROOT_SUITES),chroot-root-$(s) test-blender-$(s) test-ui-$(s) probe-abi3-$(s))

define chroot_suite
chroot-root-$(1):
	@echo "the $(1) root: $$(call chroot_root,$(1))"

test-blender-$(1): package
	rm -rf $(BLENDER_USER)/$(1)
	tools/chroot/run.sh $$(call chroot_root,$(1)) . $(BUILD) env $(call chroot_user_env,$(1)) \
	  blender -b --factory-startup --python-exit-code 1 --python tests/blender/run.py -- \
	  --dist /src/build/dist

test-ui-$(1): package
	rm -rf $(BLENDER_USER)/ui-$(1) $(BLENDER_USER)/ui-live-$(1)
	tools/chroot/run.sh $$(call chroot_root,$(1)) . $(BUILD) env $(call chroot_user_env,ui-$(1)) \
	  python3 tests/ui/run.py --blender blender --dist /src/build/dist --out /src/build/ui-$(1)
	tools/chroot/run.sh $$(call chroot_root,$(1)) . $(BUILD) env $(call chroot_user_env,ui-live-$(1)) \
	  python3 tests/ui/run.py --blender blender --dist /src/build/dist --out /src/build/ui-live-$(1) \
	  --session live_session.py

probe-abi3-$(1): $(ABI3_PROBE_MODULE)
	rm -rf $(BLENDER_USER)/probe-$(1)
	tools/chroot/run.sh $$(call chroot_root,$(1)) . $(BUILD) env $(call chroot_user_env,probe-$(1)) \
	  blender -b --factory-startup --python-exit-code 1 --python tools/chroot/abi3_probe.py -- \
	  /src/build/abi3-probe/_native.abi3.so
endef
$(foreach s,$(CHROOT_SUITES),$(eval $(call chroot_suite,$(s))))

probe-abi3: $(foreach s,$(CHROOT_SUITES),probe-abi3-$(s))

# The venv is made anew each run in build/ (a minute's work: nothing is downloaded), with sid's
# packages visible (one per wheel, so that both targets can run at once); the wheel $(1) is
# imported from outside the checkout first, as tools/wheels.mk's test_wheel does, so only the
# installed package can answer.
PY314_CHROOT_VENV = /src/build/py314-sid-venv-$(word 3,$(subst -, ,$(notdir $(1))))
define sid_wheel_test
tools/chroot/run.sh $(call chroot_root,sid) . $(BUILD) sh -ec '\
  rm -rf $(PY314_CHROOT_VENV); \
  python3 -m venv --system-site-packages $(PY314_CHROOT_VENV); \
  $(PY314_CHROOT_VENV)/bin/python -m pip install -q --no-index --no-deps \
    /src/build/wheels/$(notdir $(1)); \
  cd / && $(PY314_CHROOT_VENV)/bin/python -c "import orientkit_native as ok, sys; \
    assert \"-packages\" in ok.__file__, ok.__file__; \
    print(\"installed\", ok.__version__, \"for Python\", sys.version.split()[0], \"at\", ok._core.__file__)"; \
  cd /src && $(PY314_CHROOT_VENV)/bin/python -m pytest tests/python -q -p no:cacheprovider'
endef

test-python-sid: $(WHEEL_314)
	$(call sid_wheel_test,$(WHEEL_314))

# pip takes the cp312-abi3 wheel for 3.14 by its tag; its one binary, `_core.abi3.so`, answers.
test-python-abi3-sid: $(WHEEL_ABI3)
	$(call sid_wheel_test,$(WHEEL_ABI3))

test-chroots: test-blender-trixie test-blender-sid test-ui-trixie test-ui-sid test-python-sid \
  test-python-abi3-sid

test-chroots-pending:
