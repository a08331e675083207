# orientkit's native reliability checks, included from the root Makefile after its first target:
#
#   test-sanitize  the C++ unit tests (tests/cpp) built with g++ under AddressSanitizer and
#                  UndefinedBehaviorSanitizer in $(SANITIZE_BUILD) (no Python module) and run;
#                  any report fails the run
#   fuzz-build     the libFuzzer harness fuzz/fuzz_batch.cpp (clang, ASan + UBSan) over the
#                  batch, bake and fit entry points, in $(FUZZ_BUILD)
#   test-fuzz      a bounded fuzz run ($(FUZZ_TEST_SECONDS) s) from the seeds in fuzz/corpus
#   fuzz           a long fuzz run ($(FUZZ_SECONDS) s), then tests/python/test_fuzz.py with
#                  $(FUZZ_EXAMPLES) examples per test instead of 60
#
# A fuzz run prints libFuzzer's execution count and the harness's totals; the table per entry
# point and input class (docs/reliability.md) is written to $(FUZZ_BUILD)/stats-*.md. New inputs
# go to $(FUZZ_BUILD)/corpus (fuzz/corpus holds only the seeds, from fuzz/make_corpus.py); a
# failing input to $(FUZZ_BUILD)/artifacts/, replayed with
#   ORIENTKIT_FUZZ_VERBOSE=1 $(FUZZ_BIN) <file>      (prints the call's arguments)

BUILD ?= build
JOBS  ?= 2

# clang and its compiler-rt (libFuzzer, the sanitizer runtimes), installed by the root `deps`.
APT_PACKAGES += clang libclang-rt-14-dev

SANITIZE_BUILD := $(BUILD)/sanitize
FUZZ_BUILD     := $(BUILD)/fuzz
FUZZ_BIN       := $(FUZZ_BUILD)/fuzz_batch

# g++ has float-cast-overflow outside `undefined` (clang has it inside).
SANITIZERS     := address,undefined,float-cast-overflow
SANITIZE_FLAGS := -O1 -g -fsanitize=$(SANITIZERS) -fno-sanitize-recover=all -fno-omit-frame-pointer

# The first report ends the process with a failure (leaks: at exit).
ASAN_OPTS    := halt_on_error=1:abort_on_error=1:detect_leaks=1:detect_stack_use_after_return=1
ASAN_OPTS    := $(ASAN_OPTS):strict_string_checks=1:check_initialization_order=1
SANITIZE_ENV := ASAN_OPTIONS=$(ASAN_OPTS) UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1

FUZZ_TEST_SECONDS ?= 45
FUZZ_SECONDS      ?= 600
FUZZ_EXAMPLES     ?= 2000
# -timeout: an input running longer is a hang and fails the run (30 s: fit_keys of 9 samples at
# frames near 1e8, where float32 keys are 8 frames apart and no key spacing reaches the
# tolerance, inserts about 300 keys in 0.3 s, 7 to 20 s under the sanitizers on a busy
# machine); -rss_limit_mb and -malloc_limit_mb: a runaway allocation is reported instead of
# swapping the shared machine.
FUZZ_FLAGS := -timeout=30 -rss_limit_mb=2048 -malloc_limit_mb=1024 -print_final_stats=1 \
  -artifact_prefix=$(FUZZ_BUILD)/artifacts/

.PHONY: test-sanitize fuzz-build test-fuzz fuzz

# Debug: Eigen's asserts stay on; -O1 keeps the sanitized tests fast.
$(SANITIZE_BUILD)/CMakeCache.txt: | deps
	cmake -S . -B $(SANITIZE_BUILD) -DCMAKE_BUILD_TYPE=Debug -DORIENTKIT_BUILD_PYTHON=OFF \
	  $(CCACHE_LAUNCHER) \
	  -DCMAKE_CXX_FLAGS="$(SANITIZE_FLAGS)" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=$(SANITIZERS)"

test-sanitize: $(SANITIZE_BUILD)/CMakeCache.txt
	cmake --build $(SANITIZE_BUILD) -j $(JOBS)
	cd $(SANITIZE_BUILD) && $(SANITIZE_ENV) ctest --output-on-failure

$(FUZZ_BUILD)/CMakeCache.txt: fuzz/CMakeLists.txt | deps
	cmake -S fuzz -B $(FUZZ_BUILD) -DCMAKE_CXX_COMPILER=clang++ $(CCACHE_LAUNCHER)

fuzz-build: $(FUZZ_BUILD)/CMakeCache.txt
	cmake --build $(FUZZ_BUILD) -j $(JOBS)

# $(1): seconds, $(2): name of the statistics file.
fuzz_run = mkdir -p $(FUZZ_BUILD)/corpus $(FUZZ_BUILD)/artifacts && \
  $(SANITIZE_ENV) ORIENTKIT_FUZZ_STATS=$(FUZZ_BUILD)/stats-$(2).md \
  $(FUZZ_BIN) $(FUZZ_FLAGS) -max_total_time=$(1) $(FUZZ_BUILD)/corpus fuzz/corpus

test-fuzz: fuzz-build
	$(call fuzz_run,$(FUZZ_TEST_SECONDS),test)

fuzz: fuzz-build build
	$(call fuzz_run,$(FUZZ_SECONDS),long)
	ORIENTKIT_FUZZ_EXAMPLES=$(FUZZ_EXAMPLES) PYTHONPATH=$(BUILD)/python \
	  $(VPY) -m pytest tests/python/test_fuzz.py -q
