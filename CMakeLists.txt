cmake_minimum_required(VERSION 3.18)
project(orientkit VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O2")

option(ORIENTKIT_BUILD_PYTHON "Build the orientkit_native Python module" ON)
option(ORIENTKIT_BUILD_TESTS "Build the C++ unit tests" ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)

# The mathematics: no Python, no Blender.
add_library(orientkit STATIC native/src/batch.cpp native/src/bake.cpp native/src/fit.cpp
                              native/src/orthonormalize_scaled.cpp)
target_include_directories(orientkit PUBLIC native/include)
target_link_libraries(orientkit PUBLIC Eigen3::Eigen)
target_compile_options(orientkit PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Werror)

if(ORIENTKIT_BUILD_PYTHON)
  find_package(Python 3.8 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG REQUIRED)
  pybind11_add_module(orientkit_native MODULE native/python/orientkit_native.cpp)
  target_link_libraries(orientkit_native PRIVATE orientkit)
  target_compile_definitions(orientkit_native PRIVATE ORIENTKIT_VERSION="${PROJECT_VERSION}")
  target_compile_options(orientkit_native PRIVATE -Wall -Wextra -Werror)
  set_target_properties(orientkit_native PROPERTIES LIBRARY_OUTPUT_DIRECTORY
                                                    "${CMAKE_BINARY_DIR}/python")
  include(tools/package.cmake)
endif()

if(ORIENTKIT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  file(GLOB ORIENTKIT_CPP_TESTS CONFIGURE_DEPENDS tests/cpp/*.cpp)
  if(ORIENTKIT_CPP_TESTS)
    add_executable(orientkit_tests ${ORIENTKIT_CPP_TESTS})
    target_link_libraries(orientkit_tests PRIVATE orientkit GTest::gtest GTest::gtest_main)
    target_compile_options(orientkit_tests PRIVATE -Wall -Wextra -Werror)
    include(GoogleTest)
    gtest_discover_tests(orientkit_tests)
  endif()
endif()

option(ORIENTKIT_BUILD_BENCH "Build the C++ benchmarks (bench/, Google Benchmark)" OFF)
if(ORIENTKIT_BUILD_BENCH)
  add_subdirectory(bench)
endif()
