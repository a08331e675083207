# orientkit in Blender's real interface, included from the root Makefile after tools/blender.mk:
#
#   test-ui   tests/ui: Debian's Blender 3.4 with a window on Xvfb (Mesa's software OpenGL, no
#             window manager), the add-on installed from the legacy zip into an empty user
#             directory, driven by xdotool; tesseract reads the screenshots. The bpy modules
#             have no window, so this runs with the 3.4 binary only. Screenshots and the
#             session's log go to build/ui.

# xvfb-run needs xauth; tesseract-ocr brings its English data (tesseract-ocr-eng).
APT_PACKAGES += xvfb xauth xdotool tesseract-ocr

.PHONY: test-ui

test-ui: package blender-deps
	rm -rf $(BLENDER_USER)/ui
	$(call blender_user_env,ui) $(PYTHON) tests/ui/run.py --blender $(BLENDER) \
	  --dist $(DIST) --out $(BUILD)/ui
