# fleetrhc: the two commands of the README. Each does all set-up on a fresh Debian bookworm
# machine: install missing packages, configure, build, then run.
BUILD_DIR ?= build
JOBS ?= $(shell nproc)
CLI := $(BUILD_DIR)/apps/fleetrhc/fleetrhc
DEMO_DIR := $(BUILD_DIR)/demo

.PHONY: all deps configure build demo test bench clean

all: build

deps:
	@bash scripts/install-deps.sh

configure: deps
	@mkdir -p $(BUILD_DIR)
	@cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=Release -DFLEETRHC_BUILD_TESTS=ON \
	  -DFLEETRHC_BUILD_BENCHMARKS=ON > $(BUILD_DIR)/configure.log 2>&1 || \
	  { cat $(BUILD_DIR)/configure.log; exit 1; }

build: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS)

# The paper's example (Sect. 5), end to end: validate the config, then check a Fig. 2-like
# manoeuvre (two drones 23 m apart, head-on) with the independent checker, by the paper's
# grid-point separation and by the exact continuous one.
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
	@echo "Reports: $(DEMO_DIR)/rollout_grid.json, $(DEMO_DIR)/rollout_continuous.json"

test: build
	@cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS)

# Benchmarks are built by `make build` and never run by `make test`.
bench: build
	@$(BUILD_DIR)/bench/core_benchmark --benchmark_repetitions=10 \
	  --benchmark_report_aggregates_only=true

clean:
	@rm -rf $(BUILD_DIR)
