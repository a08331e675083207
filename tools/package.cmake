# The Blender add-on zips, part of the default build: tools/package.py packs addon/,
# blender_manifest.toml and the orientkit_native module into
#   ${CMAKE_BINARY_DIR}/dist/orientkit-<version>.zip         (Blender 4.2+ extension)
#   ${CMAKE_BINARY_DIR}/dist/orientkit-<version>-legacy.zip  (Blender 3.x-4.1 add-on)
# Include it from CMakeLists.txt after the orientkit_native target (Python_EXECUTABLE must be set).
# package.py stops the build if PROJECT_VERSION, the manifest and bl_info disagree.

file(GLOB_RECURSE ORIENTKIT_ADDON_FILES CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/addon/*")
list(FILTER ORIENTKIT_ADDON_FILES EXCLUDE REGEX "/__pycache__/|\\.pyc$")
set(ORIENTKIT_DIST "${CMAKE_BINARY_DIR}/dist")
set(ORIENTKIT_ZIPS "${ORIENTKIT_DIST}/orientkit-${PROJECT_VERSION}.zip"
                   "${ORIENTKIT_DIST}/orientkit-${PROJECT_VERSION}-legacy.zip")

add_custom_command(
  OUTPUT ${ORIENTKIT_ZIPS}
  COMMAND "${Python_EXECUTABLE}" "${PROJECT_SOURCE_DIR}/tools/package.py"
          --native-dir "$<TARGET_FILE_DIR:orientkit_native>" --out "${ORIENTKIT_DIST}"
  # A target name here also makes the zips depend on the module file itself.
  DEPENDS orientkit_native ${ORIENTKIT_ADDON_FILES} "${PROJECT_SOURCE_DIR}/blender_manifest.toml"
          "${PROJECT_SOURCE_DIR}/tools/package.py"
  COMMENT "Packaging the Blender add-on into ${ORIENTKIT_DIST}"
  VERBATIM)
add_custom_target(orientkit_package ALL DEPENDS ${ORIENTKIT_ZIPS})
