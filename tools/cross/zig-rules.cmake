# Read by CMake after its platform files (CMAKE_USER_MAKE_RULES_OVERRIDE in toolchain.cmake).
# zig's Mach-O linker writes an empty file for `-bundle` and crashes on
# -headerpad_max_install_names, so a macOS module (a MODULE library) is linked as a dynamic
# library: dlopen, which Python's importer uses, loads both kinds alike. -s leaves out the debug
# map (the build's object paths).
if(CMAKE_SYSTEM_NAME STREQUAL "Darwin")
  set(CMAKE_SHARED_MODULE_CREATE_CXX_FLAGS "-shared -s")
  set(CMAKE_SHARED_LIBRARY_CREATE_CXX_FLAGS "-shared")
endif()
