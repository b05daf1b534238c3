// Benchmarks of the core hot loops on the paper's fleet (Sect. 5): 4 unicycle drones,
// T = Delta = 7 s, N = N_Delta = 35. One phi3 evaluation (42) is a rollout with control
// sensitivities plus every separation piece with its gradient, so these two set the pace of
// the safety search. Run (Release build):
//   ./build/bench/core_benchmark --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <cmath>
#include <memory>
#include <numbers>
#include <random>
#include <vector>

#include "fleetrhc/discretization/fleet.h"
#include "fleetrhc/discretization/rollout.h"
#include "fleetrhc/discretization/time_grid.h"
#include "fleetrhc/models/builtin_models.h"
#include "fleetrhc/problem/fleet_function.h"
#include "fleetrhc/problem/separation.h"

namespace fleetrhc {
namespace {

constexpr int kNumVehicles = 4;

// The paper's fleet with a realistic initial state and controls: drones within 150 m of the
// origin and at least 23 m apart (as in I(r) for r = 23 m), speeds in [13, 16] m/s, any
// heading, and controls inside the input box. Seeded, so every run times the same work.
struct PaperCase {
  PaperCase()
      : fleet(std::vector<std::shared_ptr<const VehicleModel>>(
            kNumVehicles, std::make_shared<const UnicycleModel>())),
        grid(7.0, 35, 7.0) {
    std::mt19937 rng(2010);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    zeta.resize(fleet.total_state_dim());
    std::vector<Eigen::Vector2d> positions;
    while (static_cast<int>(positions.size()) < kNumVehicles) {
      const double radius = 150.0 * std::sqrt(unit(rng));
      const double angle = 2.0 * std::numbers::pi * unit(rng);
      const Eigen::Vector2d p(radius * std::cos(angle), radius * std::sin(angle));
      bool separated = true;
      for (const Eigen::Vector2d& q : positions) separated = separated && (p - q).norm() >= 23.0;
      if (separated) positions.push_back(p);
    }
    for (int i = 0; i < kNumVehicles; ++i) {
      zeta.segment<4>(fleet.state_offset(i)) << positions[i], 13.0 + 3.0 * unit(rng),
          std::numbers::pi * (2.0 * unit(rng) - 1.0);
    }
    Eigen::VectorXd lower, upper;
    fleet.ControlBounds(grid.steps(), &lower, &upper);
    controls.resize(lower.size());
    for (Eigen::Index c = 0; c < controls.size(); ++c) {
      controls(c) = lower(c) + (upper(c) - lower(c)) * unit(rng);
    }
  }
  Fleet fleet;
  TimeGrid grid;
  Eigen::VectorXd zeta, controls;
};

void RunRollout(benchmark::State& state, const RolloutOptions& options) {
  const PaperCase paper;
  FleetTrajectory trajectory(paper.fleet, paper.grid, options);
  for (auto _ : state) {
    trajectory.Compute(paper.zeta, paper.controls);
    benchmark::DoNotOptimize(trajectory.State(kNumVehicles - 1, paper.grid.steps()).data());
    benchmark::ClobberMemory();
  }
}

// FleetTrajectory::Compute with dz_i(k)/du_i(j) for every k (what a solver iteration needs).
void BM_RolloutWithSensitivities(benchmark::State& state) { RunRollout(state, RolloutOptions{}); }
BENCHMARK(BM_RolloutWithSensitivities);

// Values only (line searches, the checker).
void BM_RolloutNoSensitivities(benchmark::State& state) {
  RolloutOptions options;
  options.control_sensitivities = false;
  RunRollout(state, options);
}
BENCHMARK(BM_RolloutNoSensitivities);

// Every separation piece of phi2 with its gradient in the stacked controls, on a precomputed
// trajectory: one Partials scratch and one preallocated gradient, as a solver would hold.
void RunSeparations(benchmark::State& state, SeparationKind kind) {
  const PaperCase paper;
  FleetTrajectory trajectory(paper.fleet, paper.grid);
  trajectory.Compute(paper.zeta, paper.controls);
  const FunctionList pieces = MakeSeparationPieces(kNumVehicles, paper.grid.sample_steps(), kind);
  Partials partials;
  Eigen::VectorXd grad(paper.fleet.total_control_dim(paper.grid.steps()));
  for (auto _ : state) {
    double sum = 0.0;
    for (const auto& piece : pieces) {
      sum += EvaluateWithGradient(*piece, trajectory, &partials, grad);
      benchmark::DoNotOptimize(grad.data());
    }
    benchmark::DoNotOptimize(sum);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(pieces.size()));
  state.counters["pieces"] = static_cast<double>(pieces.size());
}

// The paper's (41): d^2_ij(k) for 6 pairs x k = 0..35 (216 pieces).
void BM_AllSeparationsWithGradients(benchmark::State& state) {
  RunSeparations(state, SeparationKind::kGrid);
}
BENCHMARK(BM_AllSeparationsWithGradients);

// The continuous separation: segment closest approach for 6 pairs x 35 steps (210 pieces).
void BM_AllSegmentSeparationsWithGradients(benchmark::State& state) {
  RunSeparations(state, SeparationKind::kContinuous);
}
BENCHMARK(BM_AllSegmentSeparationsWithGradients);

}  // namespace
}  // namespace fleetrhc

BENCHMARK_MAIN();
