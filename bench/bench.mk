# orientkit's benchmarks: `make bench` (not part of `make test`). Included from the root Makefile
# after tools/blender.mk; uses the root's VPY, BUILD, JOBS, DIST and its targets build and
# package, and tools/blender.mk's BLENDER, BLENDER_USER, blender_user_env and BPY_VENV_5.3.
#
#   bench-deps     Debian's libbenchmark-dev (Google Benchmark), installed by the root Makefile's
#                  apt_install, like `deps` (not part of `make test`'s packages)
#   bench-cpp      bench/cpp: orientkit against Eigen, built by bench/CMakeLists.txt in its own
#                  build directory, build/bench-cmake (-DORIENTKIT_BUILD_BENCH=ON, no Python
#                  module, no tests; Release -O2 like build/) -> build/bench/cpp.json
#   bench-python   bench/python: orientkit_native against scipy and numpy -> python.json
#   bench-blender  bench/blender: the bake against scripts, at both ends of the supported range:
#                  Debian's Blender 3.4 binary (legacy zip) and the bpy 5.3 module (extension
#                  zip), each from an empty user directory under build/blender-user/
#                  -> blender.json, bpy.json
#   bench-blender-scenes
#                  the same two runs on the scenes of BENCH_SCENES only (bake_bench.py --scene;
#                  default: the 50-object and the two 200-owner scenes, no sweep)
#                  -> blender-scenes.json, bpy-scenes.json (the report does not read them)
#   bench-convert  bench/blender/convert_bench.py: orientkit's convert_rotation_mode against
#                  Blender 5.3's own conversion (Object/PoseBone.convert_rotation_mode and
#                  anim.rotation_mode_convert, bake off and on), in the bpy 5.3 module (extension
#                  zip), from an empty user directory -> convert.json; then convert_bench.py
#                  --floors-only in Debian's Blender 3.4 (legacy zip: orientkit at its defaults
#                  against the floor of its keys on the target cases) -> convert-blender.json
#   bench-live     bench/blender/live_bench.py: Live slerp keys on issue 21's shot (100 bones x 500
#                  frames), the latency of each kind of edit and the refit of a file load, in
#                  Debian's Blender 3.4 (legacy zip) and the bpy 5.3 module (extension zip), each
#                  from an empty user directory -> live-blender.json, live-bpy.json
#   bench-live-report
#                  bench-live alone, then only its section of docs/performance.md and its entry
#                  in results.json
#   bench-fit      bench/python/bench_fit.py alone, with the real captures' rows and the greedy
#                  against the minimum (the realdata cache, tools/realdata.mk), then only its
#                  section of docs/performance.md; FIT_BASELINE=other-fit.json keeps the rows of
#                  another build (its own bench_fit.py --out) beside
#   bench          all of them, then build/bench/results.json, docs/performance.md and
#                  docs/performance.png (bench/report.py)
#   bench-convert-report
#                  bench-convert alone, then only its section of docs/performance.md, its row
#                  of the targets table and its entry in results.json (the other sections stay
#                  as the last full run wrote them)
#   bench-blender-report
#                  bench-blender alone, then only its sections of docs/performance.md (the
#                  bake against the scripts, the adaptive bake, the cost against frame count),
#                  its rows of both targets tables, docs/performance.png and its entry in
#                  results.json
#
# Every comparison is a ratio of two measurements made in the same run (the machines are shared
# and noisy); nothing here is a pass/fail test.

BENCH_BUILD := $(BUILD)/bench-cmake
BENCH_OUT   := $(BUILD)/bench
BENCH_APT   := libbenchmark-dev

.PHONY: bench bench-fit bench-deps bench-cpp bench-python bench-blender bench-blender-scenes \
  bench-blender-report bench-convert bench-convert-report bench-live bench-live-report

bench-deps: deps
	@$(call apt_install,$(BENCH_APT))

$(BENCH_BUILD)/CMakeCache.txt: | bench-deps
	cmake -S . -B $(BENCH_BUILD) -DCMAKE_BUILD_TYPE=Release -DORIENTKIT_BUILD_BENCH=ON \
	  -DORIENTKIT_BUILD_PYTHON=OFF -DORIENTKIT_BUILD_TESTS=OFF

# Google Benchmark: 5 repetitions of each row in random order (rows of one comparison alternate
# instead of running back to back); the report takes the medians.
bench-cpp: $(BENCH_BUILD)/CMakeCache.txt
	cmake --build $(BENCH_BUILD) -j $(JOBS) --target orientkit_bench
	mkdir -p $(BENCH_OUT)
	$(BENCH_BUILD)/orientkit_bench --benchmark_repetitions=5 --benchmark_min_time=0.2 \
	  --benchmark_enable_random_interleaving=true \
	  --benchmark_out=$(BENCH_OUT)/cpp.json --benchmark_out_format=json

bench-python: build realdata-fetch
	mkdir -p $(BENCH_OUT)
	PYTHONPATH=$(BUILD)/python $(VPY) bench/python/bench_native.py --out $(BENCH_OUT)/python.json
	PYTHONPATH=$(BUILD)/python $(VPY) bench/python/bench_fit.py --out $(BENCH_OUT)/fit.json \
	  --cache $(REALDATA_CACHE)

bench-fit: build realdata-fetch
	mkdir -p $(BENCH_OUT)
	PYTHONPATH=$(BUILD)/python $(VPY) bench/python/bench_fit.py --out $(BENCH_OUT)/fit.json \
	  --cache $(REALDATA_CACHE) $(if $(FIT_BASELINE),--baseline $(FIT_BASELINE))
	$(VPY) bench/report.py --dir $(BENCH_OUT) --results $(BENCH_OUT)/results.json \
	  --markdown docs/performance.md --only fit

# $(1): the output's stem, $(2): bake_bench.py's options.
define bench_blender_runs
	mkdir -p $(BENCH_OUT)
	rm -rf $(BLENDER_USER)/bench-blender
	$(call blender_user_env,bench-blender) $(BLENDER) -b --factory-startup --python-exit-code 1 \
	  --python bench/blender/bake_bench.py -- --dist $(DIST) --out $(BENCH_OUT)/blender$(1).json $(2)
	rm -rf $(BLENDER_USER)/bench-bpy
	$(call blender_user_env,bench-bpy) $(BPY_VENV_5.3)/bin/python bench/blender/bake_bench.py \
	  --dist $(DIST) --out $(BENCH_OUT)/bpy$(1).json $(2)
endef

BENCH_SCENES ?= objects objects200 bones200

bench-blender: package blender-deps $(BPY_VENV_5.3)/.installed
	$(call bench_blender_runs,,)

bench-blender-scenes: package blender-deps $(BPY_VENV_5.3)/.installed
	$(call bench_blender_runs,-scenes,$(foreach s,$(BENCH_SCENES),--scene $(s)))

bench-blender-report: bench-blender venv
	$(VPY) bench/report.py --dir $(BENCH_OUT) --results $(BENCH_OUT)/results.json \
	  --markdown docs/performance.md --plot docs/performance.png --only blender

bench-convert: package blender-deps $(BPY_VENV_5.3)/.installed
	mkdir -p $(BENCH_OUT)
	rm -rf $(BLENDER_USER)/bench-convert
	$(call blender_user_env,bench-convert) $(BPY_VENV_5.3)/bin/python \
	  bench/blender/convert_bench.py --dist $(DIST) --out $(BENCH_OUT)/convert.json
	rm -rf $(BLENDER_USER)/bench-convert-blender
	$(call blender_user_env,bench-convert-blender) $(BLENDER) -b --factory-startup \
	  --python-exit-code 1 --python bench/blender/convert_bench.py -- --dist $(DIST) \
	  --out $(BENCH_OUT)/convert-blender.json --floors-only

bench-convert-report: bench-convert venv
	$(VPY) bench/report.py --dir $(BENCH_OUT) --results $(BENCH_OUT)/results.json \
	  --markdown docs/performance.md --only convert
	$(VPY) bench/report.py --dir $(BENCH_OUT) --results $(BENCH_OUT)/results.json \
	  --markdown docs/performance.md --only convert-blender

bench-live: package blender-deps $(BPY_VENV_5.3)/.installed
	mkdir -p $(BENCH_OUT)
	rm -rf $(BLENDER_USER)/bench-live-blender
	$(call blender_user_env,bench-live-blender) $(BLENDER) -b --factory-startup \
	  --python-exit-code 1 --python bench/blender/live_bench.py -- --dist $(DIST) \
	  --out $(BENCH_OUT)/live-blender.json
	rm -rf $(BLENDER_USER)/bench-live-bpy
	$(call blender_user_env,bench-live-bpy) $(BPY_VENV_5.3)/bin/python bench/blender/live_bench.py \
	  --dist $(DIST) --out $(BENCH_OUT)/live-bpy.json

bench-live-report: bench-live venv
	$(VPY) bench/report.py --dir $(BENCH_OUT) --results $(BENCH_OUT)/results.json \
	  --markdown docs/performance.md --only live

bench: bench-cpp bench-python bench-blender bench-convert bench-live venv
	$(VPY) bench/report.py --dir $(BENCH_OUT) --results $(BENCH_OUT)/results.json \
	  --markdown docs/performance.md --plot docs/performance.png
