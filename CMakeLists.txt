cmake_minimum_required(VERSION 3.18)
# The version has one source, blender_manifest.toml, and one reader, tools/version.py (any
# Python 3: the one the build was given, Python_EXECUTABLE, else python3 on the PATH); bl_info in
# addon/__init__.py is checked against it by tools/package.py.
if(DEFINED Python_EXECUTABLE)
  set(ORIENTKIT_VERSION_PYTHON "${Python_EXECUTABLE}")
else()
  find_program(ORIENTKIT_VERSION_PYTHON NAMES python3 python REQUIRED)
endif()
execute_process(
  COMMAND "${ORIENTKIT_VERSION_PYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/tools/version.py"
  OUTPUT_VARIABLE ORIENTKIT_VERSION
  OUTPUT_STRIP_TRAILING_WHITESPACE
  RESULT_VARIABLE ORIENTKIT_VERSION_RESULT)
if(NOT ORIENTKIT_VERSION_RESULT EQUAL 0 OR NOT ORIENTKIT_VERSION MATCHES "^[0-9]+\\.[0-9]+\\.[0-9]+$")
  message(FATAL_ERROR "tools/version.py gave no version X.Y.Z (${ORIENTKIT_VERSION})")
endif()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             "${CMAKE_CURRENT_SOURCE_DIR}/blender_manifest.toml")
project(orientkit VERSION ${ORIENTKIT_VERSION} LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
# NDEBUG: Eigen's and nanobind's asserts are off in what ships (a failing assert would abort the
# host Blender instead of raising ValueError); tests/build/test_build.py checks the built modules.
if(MSVC)
  set(CMAKE_CXX_FLAGS_RELEASE "/O2 /DNDEBUG")
else()
  set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")
endif()

# Warnings are errors with every compiler: the library takes the strict set, the module, tests
# and benchmarks the common one. MSVC: /permissive- for standard conformance, /utf-8 as the
# sources are UTF-8, /bigobj for the binding's many template instantiations.
if(MSVC)
  set(ORIENTKIT_STRICT_WARNINGS /W4 /WX /permissive- /utf-8)
  set(ORIENTKIT_WARNINGS /W4 /WX /permissive- /utf-8 /bigobj)
else()
  set(ORIENTKIT_STRICT_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Werror)
  set(ORIENTKIT_WARNINGS -Wall -Wextra -Werror)
endif()

option(ORIENTKIT_BUILD_PYTHON "Build the orientkit_native Python module" ON)
option(ORIENTKIT_BUILD_TESTS "Build the C++ unit tests" ON)

# Eigen: the system's (Debian's libeigen3-dev, Homebrew, vcpkg), else the copy an sdist carries in
# third_party/eigen (tools/sdist.py), so `pip install` of the sdist needs no Eigen on the machine.
find_package(Eigen3 3.3 QUIET NO_MODULE)
if(NOT TARGET Eigen3::Eigen)
  set(ORIENTKIT_EIGEN_COPY "${CMAKE_CURRENT_SOURCE_DIR}/third_party/eigen")
  if(NOT EXISTS "${ORIENTKIT_EIGEN_COPY}/Eigen/Core")
    message(FATAL_ERROR "Eigen 3.3+ not found: install it (Debian: libeigen3-dev) or build from "
                        "the sdist, which carries a copy in third_party/eigen")
  endif()
  add_library(Eigen3::Eigen INTERFACE IMPORTED)
  set_target_properties(Eigen3::Eigen PROPERTIES INTERFACE_INCLUDE_DIRECTORIES
                                                 "${ORIENTKIT_EIGEN_COPY}")
  message(STATUS "Eigen: the sdist's copy in third_party/eigen")
endif()

# The mathematics: no Python, no Blender.
add_library(orientkit STATIC native/src/batch.cpp native/src/bake.cpp native/src/values.cpp
                              native/src/fit.cpp native/src/orthonormalize_scaled.cpp
                              native/src/owners.cpp native/src/slerp_keys.cpp
                              native/src/keyed_curves.cpp)
target_include_directories(orientkit PUBLIC native/include)
find_package(Threads REQUIRED)
target_link_libraries(orientkit PUBLIC Eigen3::Eigen Threads::Threads)
target_compile_options(orientkit PRIVATE ${ORIENTKIT_STRICT_WARNINGS})
# Off for toolchains whose runtime lacks the CPU model ifunc resolvers read (zig's, used for the
# manylinux wheels): the slerp sampler is then built for the baseline x86-64 only.
option(ORIENTKIT_CPU_DISPATCH "Pick AVX2/FMA or baseline slerp sampling when loading" ON)
if(NOT ORIENTKIT_CPU_DISPATCH)
  target_compile_definitions(orientkit PRIVATE ORIENTKIT_NO_CPU_DISPATCH)
endif()
# The slerp sampler's portable lanes (plain loops, what MSVC builds) as interpolate()'s default
# where the vector extensions exist too; the C++ tests compare both lanes in every build.
option(ORIENTKIT_PORTABLE_LANES "Sample slerp with the portable lanes by default" OFF)
if(ORIENTKIT_PORTABLE_LANES)
  target_compile_definitions(orientkit PRIVATE ORIENTKIT_PORTABLE_LANES)
endif()

if(ORIENTKIT_BUILD_PYTHON)
  # The Python package orientkit_native: a thin __init__.py re-exporting the compiled module
  # orientkit_native._core, its type stubs and py.typed. Built into build/python/orientkit_native
  # (PYTHONPATH=build/python imports it); `pip install .` (scikit-build-core) installs the same.
  # Cross builds (tools/cross.mk) name the target CPython's headers (and, for Windows, its
  # import library) instead of an interpreter to ask: the module is then built with nanobind's
  # sources alone, with the target platform's extension suffix.
  set(ORIENTKIT_PYTHON_INCLUDE_DIRS "" CACHE STRING "Cross builds: the target CPython's include directories")
  set(ORIENTKIT_PYTHON_LIBRARY "" CACHE FILEPATH "Cross builds to Windows: python3XX's import library")
  set(ORIENTKIT_PYTHON_EXT_SUFFIX "" CACHE STRING "Cross builds: the target's extension suffix")
  set(ORIENTKIT_PY_PACKAGE "${CMAKE_BINARY_DIR}/python/orientkit_native")
  set(ORIENTKIT_PY_FILES native/python/orientkit_native/__init__.py
                         native/python/orientkit_native/__init__.pyi
                         native/python/orientkit_native/py.typed)
  if(ORIENTKIT_PYTHON_INCLUDE_DIRS)
    # nanobind's own library, compiled here from the sources its package carries (nanobind_DIR
    # is its cmake/ folder), for the stable ABI when ORIENTKIT_PYTHON_STABLE_ABI is on.
    option(ORIENTKIT_PYTHON_STABLE_ABI "Cross builds: the stable ABI of CPython 3.12+ (abi3)" OFF)
    get_filename_component(ORIENTKIT_NB_DIR "${nanobind_DIR}" DIRECTORY)
    add_library(orientkit_nanobind STATIC "${ORIENTKIT_NB_DIR}/src/nb_combined.cpp")
    target_include_directories(orientkit_nanobind SYSTEM PUBLIC ${ORIENTKIT_PYTHON_INCLUDE_DIRS}
                               "${ORIENTKIT_NB_DIR}/include" "${ORIENTKIT_NB_DIR}/ext/robin_map/include")
    target_compile_definitions(orientkit_nanobind PRIVATE NB_BUILD NB_COMPACT_ASSERTIONS)
    if(ORIENTKIT_PYTHON_STABLE_ABI)
      target_compile_definitions(orientkit_nanobind PUBLIC Py_LIMITED_API=0x030C0000)
    endif()
    if(NOT MSVC)
      target_compile_options(orientkit_nanobind PRIVATE -fno-strict-aliasing)
    endif()
    set_target_properties(orientkit_nanobind PROPERTIES CXX_VISIBILITY_PRESET hidden
                          VISIBILITY_INLINES_HIDDEN ON)
    add_library(orientkit_native MODULE native/python/orientkit_native.cpp)
    target_link_libraries(orientkit_native PRIVATE orientkit_nanobind)
    set_target_properties(orientkit_native PROPERTIES PREFIX "" SUFFIX "${ORIENTKIT_PYTHON_EXT_SUFFIX}"
                          CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
    if(WIN32)
      target_link_libraries(orientkit_native PRIVATE "${ORIENTKIT_PYTHON_LIBRARY}")
    elseif(APPLE)
      # Python's symbols come from the interpreter that loads the module.
      target_link_options(orientkit_native PRIVATE -undefined dynamic_lookup)
    endif()
  else()
    # STABLE_ABI: on CPython 3.12 and newer the module uses only the stable ABI (abi3: one
    # binary for every later CPython); on 3.11 it is a version-specific build.
    find_package(Python 3.8 REQUIRED COMPONENTS Interpreter Development.Module
                 OPTIONAL_COMPONENTS Development.SABIModule)
    find_package(nanobind CONFIG REQUIRED)
    nanobind_add_module(orientkit_native STABLE_ABI NB_STATIC NOMINSIZE native/python/orientkit_native.cpp)
  endif()
  # nanobind's headers print to stderr and take <stdio.h> from Python.h, which leaves it out under
  # the limited API; with libc++ (zig's) nothing else brings it in. Included first everywhere.
  foreach(target orientkit_native orientkit_nanobind nanobind-static nanobind-static-abi3)
    if(TARGET ${target})
      if(MSVC)
        target_compile_options(${target} PRIVATE /FIstdio.h)
      else()
        target_compile_options(${target} PRIVATE "SHELL:-include stdio.h")
      endif()
    endif()
  endforeach()
  target_link_libraries(orientkit_native PRIVATE orientkit)
  target_compile_definitions(orientkit_native PRIVATE ORIENTKIT_VERSION="${PROJECT_VERSION}")
  target_compile_options(orientkit_native PRIVATE ${ORIENTKIT_WARNINGS})
  set_target_properties(orientkit_native PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY
                                                    "${ORIENTKIT_PY_PACKAGE}")
  foreach(file ${ORIENTKIT_PY_FILES})
    get_filename_component(name ${file} NAME)
    configure_file(${file} "${ORIENTKIT_PY_PACKAGE}/${name}" COPYONLY)
  endforeach()
  if(SKBUILD)
    install(TARGETS orientkit_native LIBRARY DESTINATION orientkit_native)
    install(FILES ${ORIENTKIT_PY_FILES} DESTINATION orientkit_native)
  endif()
endif()

if(ORIENTKIT_BUILD_TESTS)
  enable_testing()
  # Cross builds compile GoogleTest from its sources (Debian's libgtest-dev ships them) for the
  # target; native builds use the installed one.
  set(ORIENTKIT_GTEST_SOURCE_DIR "" CACHE PATH "Build GoogleTest from these sources")
  if(ORIENTKIT_GTEST_SOURCE_DIR)
    set(gtest_force_shared_crt ON CACHE BOOL "" FORCE)
    set(INSTALL_GTEST OFF CACHE BOOL "" FORCE)
    add_subdirectory("${ORIENTKIT_GTEST_SOURCE_DIR}" googletest EXCLUDE_FROM_ALL)  # GTest::gtest
  else()
    find_package(GTest REQUIRED)
  endif()
  file(GLOB ORIENTKIT_CPP_TESTS CONFIGURE_DEPENDS tests/cpp/*.cpp)
  if(ORIENTKIT_CPP_TESTS)
    add_executable(orientkit_tests ${ORIENTKIT_CPP_TESTS})
    target_link_libraries(orientkit_tests PRIVATE orientkit GTest::gtest GTest::gtest_main)
    target_compile_options(orientkit_tests PRIVATE ${ORIENTKIT_WARNINGS})
    if(CMAKE_CROSSCOMPILING)
      # Run on the target (tools/cross.mk runs the Windows build under wine).
      add_test(NAME orientkit_tests COMMAND orientkit_tests)
    else()
      include(GoogleTest)
      gtest_discover_tests(orientkit_tests)
    endif()
  endif()
endif()

option(ORIENTKIT_BUILD_BENCH "Build the C++ benchmarks (bench/, Google Benchmark)" OFF)
if(ORIENTKIT_BUILD_BENCH)
  add_subdirectory(bench)
endif()
