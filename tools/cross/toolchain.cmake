# CMake toolchain of the cross builds (tools/cross.mk): zig's clang as the C++ compiler for the
# target ORIENTKIT_ZIG_TARGET (x86_64-windows-gnu, aarch64-macos.11.0, x86_64-macos.10.15) through
# the wrappers in tools/zig (ORIENTKIT_ZIG names the zig executable). Eigen's headers are the
# build machine's (header-only, platform-independent); nothing else is searched on it.
set(ORIENTKIT_ZIG_TARGET "$ENV{ORIENTKIT_ZIG_TARGET}")
if(ORIENTKIT_ZIG_TARGET MATCHES "windows")
  set(CMAKE_SYSTEM_NAME Windows)
elseif(ORIENTKIT_ZIG_TARGET MATCHES "macos")
  set(CMAKE_SYSTEM_NAME Darwin)
else()
  message(FATAL_ERROR "ORIENTKIT_ZIG_TARGET=${ORIENTKIT_ZIG_TARGET}: not a Windows or macOS target")
endif()
string(REGEX MATCH "^[a-z0-9_]+" CMAKE_SYSTEM_PROCESSOR "${ORIENTKIT_ZIG_TARGET}")

get_filename_component(ORIENTKIT_ZIG_WRAPPERS "${CMAKE_CURRENT_LIST_DIR}/../zig" ABSOLUTE)
set(CMAKE_C_COMPILER "${ORIENTKIT_ZIG_WRAPPERS}/cc")
set(CMAKE_CXX_COMPILER "${ORIENTKIT_ZIG_WRAPPERS}/c++")
set(CMAKE_AR "${ORIENTKIT_ZIG_WRAPPERS}/ar" CACHE FILEPATH "")
set(CMAKE_RANLIB "${ORIENTKIT_ZIG_WRAPPERS}/ranlib" CACHE FILEPATH "")
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_USER_MAKE_RULES_OVERRIDE "${CMAKE_CURRENT_LIST_DIR}/zig-rules.cmake")
