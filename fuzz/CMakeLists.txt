# The libFuzzer harness over orientkit's batch and bake entry points (see fuzz_batch.cpp), a
# project of its own so that it can be built with clang while the main build uses the default
# compiler. tools/reliability.mk configures it in build/fuzz with -DCMAKE_CXX_COMPILER=clang++.
cmake_minimum_required(VERSION 3.18)
project(orientkit_fuzz LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "libFuzzer needs clang: configure with -DCMAKE_CXX_COMPILER=clang++")
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
get_filename_component(ORIENTKIT_REPO "${CMAKE_CURRENT_SOURCE_DIR}/.." ABSOLUTE)
# The sources fuzzed: this checkout's native/ (another tree, e.g. a snapshot of a commit, with
# -DORIENTKIT_FUZZ_ROOT=path).
set(ORIENTKIT_FUZZ_ROOT "${ORIENTKIT_REPO}" CACHE PATH "Tree whose native/ is fuzzed")
file(GLOB ORIENTKIT_FUZZ_SOURCES CONFIGURE_DEPENDS "${ORIENTKIT_FUZZ_ROOT}/native/src/*.cpp")

# ASan + UBSan (clang's `undefined` includes float-cast-overflow); every report is fatal. The
# library is built here from its sources with coverage instrumentation, with asserts on (no
# NDEBUG), so Eigen's own range checks run too.
set(ORIENTKIT_FUZZ_SANITIZE -fsanitize=address,undefined -fno-sanitize-recover=all
                            -fno-omit-frame-pointer)
set(ORIENTKIT_FUZZ_OPT -O1 -g)

add_library(orientkit_fuzzed STATIC ${ORIENTKIT_FUZZ_SOURCES})
target_include_directories(orientkit_fuzzed PUBLIC "${ORIENTKIT_FUZZ_ROOT}/native/include")
target_link_libraries(orientkit_fuzzed PUBLIC Eigen3::Eigen)
target_compile_options(orientkit_fuzzed PUBLIC ${ORIENTKIT_FUZZ_OPT} ${ORIENTKIT_FUZZ_SANITIZE}
                                               -fsanitize=fuzzer-no-link)

add_executable(fuzz_batch fuzz_batch.cpp)
target_link_libraries(fuzz_batch PRIVATE orientkit_fuzzed)
target_compile_options(fuzz_batch PRIVATE -Wall -Wextra -Werror)
target_link_options(fuzz_batch PRIVATE -fsanitize=fuzzer,address,undefined)
