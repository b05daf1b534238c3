# fleetrhc: the two commands of the README. Each does all set-up on a fresh Debian bookworm
# machine: install missing packages, configure, build, then run.
BUILD_DIR ?= build
JOBS ?= $(shell nproc)
CLI := $(BUILD_DIR)/apps/fleetrhc/fleetrhc
DEMO_DIR := $(BUILD_DIR)/demo
# Debian's interpreter (where python3-numpy and python3-pytest are), not one earlier on PATH.
PYTHON ?= $(shell test -x /usr/bin/python3 && echo /usr/bin/python3 || command -v python3)

.PHONY: all deps configure build demo test bench sanitize fuzz install deb clean

all: build

deps:
	@bash scripts/install-deps.sh

configure: deps
	@mkdir -p $(BUILD_DIR)
	@cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=Release -DFLEETRHC_BUILD_TESTS=ON \
	  -DFLEETRHC_BUILD_BENCHMARKS=ON -DPython_EXECUTABLE=$(PYTHON) \
	  > $(BUILD_DIR)/configure.log 2>&1 || \
	  { cat $(BUILD_DIR)/configure.log; exit 1; }

build: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS)

# The paper's example (Sect. 5), end to end: validate the config, check a Fig. 2-like
# manoeuvre (two drones 23 m apart, head-on) with the independent checker by the paper's
# grid-point separation and by the exact continuous one, then compute phi3 from that start
# with both backends and re-check the solution; finally Table 1 (psi for r = 23, 25, 27 m)
# with the paper's protocol, beside the paper's values; then the joining scenario in closed
# loop (snapshots at t = 0, 7, 14, 21 s and an animation).
demo: build
	@mkdir -p $(DEMO_DIR)
	@echo "== fleetrhc validate examples/paper_drones.yaml"
	@$(CLI) validate examples/paper_drones.yaml
	@echo
	@echo "== fleetrhc rollout (separation: grid, the paper's (41))"
	@$(CLI) rollout examples/paper_drones.yaml --zeta examples/paper_zeta.json \
	  --controls examples/paper_controls.json --json $(DEMO_DIR)/rollout_grid.json
	@echo
	@echo "== fleetrhc rollout --separation continuous (closest approach between samples)"
	@$(CLI) rollout examples/paper_drones.yaml --zeta examples/paper_zeta.json \
	  --controls examples/paper_controls.json --separation continuous \
	  --json $(DEMO_DIR)/rollout_continuous.json
	@echo
	@echo "== fleetrhc phi3: the best separation the fleet can keep from that start (Polak-He)"
	@$(CLI) phi3 examples/paper_drones.yaml --zeta examples/paper_zeta.json \
	  --json $(DEMO_DIR)/phi3.json
	@echo
	@echo "== phi3 with the separation measured between samples too"
	@$(CLI) phi3 examples/paper_drones.yaml --zeta examples/paper_zeta.json \
	  --separation continuous --json $(DEMO_DIR)/phi3_continuous.json
	@echo
	@echo "== the same by the IPOPT backend (the cross-check; slower)"
	@$(CLI) phi3 examples/paper_drones.yaml --zeta examples/paper_zeta.json --backend ipopt \
	  --starts 1 --json $(DEMO_DIR)/phi3_ipopt.json
	@echo
	@echo "== the phi3 solution fed back to the independent checker"
	@$(CLI) rollout examples/paper_drones.yaml --zeta examples/paper_zeta.json \
	  --controls $(DEMO_DIR)/phi3.json --json $(DEMO_DIR)/phi3_check.json
	@echo
	@echo "== Table 1: psi(r) for r = 23, 25, 27 m, 5000 vectors of I(r) per r (fleetrhc psi)"
	@bash scripts/table1.sh $(CLI) $(DEMO_DIR)/table1
	@echo
	@echo "== The controller (Algorithm 2.1): three drones circling, a fourth joining (Figs. 3-6)"
	@$(CLI) simulate examples/paper_join.yaml --quiet --out $(DEMO_DIR)/paper_join
	@echo
	@echo "Reports in $(DEMO_DIR)/"

test: build
	@cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS)

# The libraries (fleetrhc::core ... with find_package(fleetrhc)), headers, CLI, pkg-config
# file and examples, into PREFIX.
PREFIX ?= /usr/local
install: build
	@cmake --install $(BUILD_DIR) --prefix $(PREFIX)

# A Debian package of the same (CPack): $(BUILD_DIR)/fleetrhc_<version>_<arch>.deb.
deb: build
	@cd $(BUILD_DIR) && cpack -G DEB > cpack.log 2>&1 || { cat cpack.log; exit 1; }
	@ls $(BUILD_DIR)/fleetrhc_*.deb

# Benchmarks are built by `make build` and never run by `make test`.
bench: build
	@$(BUILD_DIR)/bench/core_benchmark --benchmark_repetitions=10 \
	  --benchmark_report_aggregates_only=true
	@$(BUILD_DIR)/bench/qp_benchmark --benchmark_repetitions=3 \
	  --benchmark_report_aggregates_only=true
	@$(BUILD_DIR)/bench/phi3_benchmark --count 20 --ipopt 4
	@$(BUILD_DIR)/bench/rhc_benchmark --steps 40

# The test suite under AddressSanitizer + UndefinedBehaviorSanitizer (CMakePresets.json: asan;
# any finding fails its test), then ThreadSanitizer on the threaded tests: ParallelFor, the psi
# engine with 1 and 2 threads (library and CLI) and the Monte-Carlo runs. The mpirun tests are
# left out of both: OpenMPI's own start-up allocations read as leaks and its shared-memory
# transport as races. FallbackBudgetBoundsTheStep asserts a wall-clock budget, which the
# sanitizers' 3-5x slowdown breaks by design. InstallTest builds a consumer without the
# sanitizers' runtime against the instrumented libraries, which cannot link.
SAN_TESTS_TSAN := ParallelFor|Determin|Thread|MonteCarlo
SAN_EXCLUDE := Mpirun|FallbackBudgetBoundsTheStep|InstallTest|PythonTest
sanitize: deps
	@cmake --preset asan > /dev/null
	@cmake --build build-asan -j $(JOBS)
	@cd build-asan && ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 \
	  LSAN_OPTIONS=suppressions=$(CURDIR)/scripts/sanitizers/lsan.supp \
	  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  ctest -j $(JOBS) --timeout 1800 --output-on-failure -E '$(SAN_EXCLUDE)'
	@cmake --preset tsan > /dev/null
	@cmake --build build-tsan -j $(JOBS) --target common_test safety_test cli_test fleetrhc
	@cd build-tsan && TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1 \
	  ctest -j $(JOBS) --timeout 1800 --output-on-failure -R '$(SAN_TESTS_TSAN)' -E '$(SAN_EXCLUDE)'

# libFuzzer on every reader of user input (fuzz/): FUZZ_SECONDS per target (default 60);
# fails on a crash, a sanitizer finding, a leak or a hang (10 s per input). Reports
# executions and coverage per target; findings land in build-fuzz/artifacts.
FUZZ_SECONDS ?= 60
fuzz:
	@bash scripts/install-deps.sh clang libclang-rt-14-dev
	@cmake -S . -B build-fuzz -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
	  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DFLEETRHC_BUILD_TESTS=OFF \
	  -DFLEETRHC_BUILD_BENCHMARKS=OFF -DFLEETRHC_BUILD_FUZZERS=ON -DFLEETRHC_WERROR=OFF \
	  "-DCMAKE_CXX_FLAGS=-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined" \
	  "-DCMAKE_EXE_LINKER_FLAGS=-fsanitize=address,undefined" > /dev/null
	@cmake --build build-fuzz --target fuzz_targets -j $(JOBS)
	@bash scripts/run-fuzzers.sh build-fuzz $(FUZZ_SECONDS)

clean:
	@rm -rf $(BUILD_DIR)
