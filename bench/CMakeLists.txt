# orientkit's C++ benchmarks: orientkit against Eigen on the same data in the same binary
# (Google Benchmark from Debian's libbenchmark-dev). Added by the root CMakeLists.txt when
# ORIENTKIT_BUILD_BENCH is ON; `make bench` configures its own build directory,
# build/bench-cmake, with it (bench/bench.mk). Not part of `make test`.
find_package(benchmark REQUIRED)

file(GLOB ORIENTKIT_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cpp/*.cpp)
add_executable(orientkit_bench ${ORIENTKIT_BENCH_SOURCES})
target_link_libraries(orientkit_bench PRIVATE orientkit benchmark::benchmark
                                              benchmark::benchmark_main)
target_compile_options(orientkit_bench PRIVATE ${ORIENTKIT_WARNINGS})
set_target_properties(orientkit_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}")
