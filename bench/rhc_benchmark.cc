// Solve time per RHC step (Algorithm 2.1) for holding patterns of 4, 8 and 16 drones: each
// fleet flies a generated holding-pattern scenario in closed loop (plant, RK4 prediction,
// cost (55)), and the primary solve of every step is timed. Reports the median and the
// 95th percentile per fleet size, for the paper's Polak-He on the controls (the default)
// beside the leverage-scaled solve (scale_variables), and the largest distance of a drone
// from the formation circle at the end; with --long-horizon also T = 14 s (N = 70).
//   ./build/bench/rhc_benchmark [--steps 40] [--vehicles 4,8,16] [--long-horizon]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "fleetrhc/io/scenario.h"

namespace {

double Quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (pos - lo) * (v[hi] - v[lo]);
}

}  // namespace

int main(int argc, char** argv) {
  int steps = 40;
  std::vector<int> sizes = {4, 8, 16};
  bool long_horizons = false;
  for (int a = 1; a < argc; ++a) {
    if (std::strcmp(argv[a], "--long-horizon") == 0) {
      long_horizons = true;
      continue;
    }
    if (a + 1 >= argc) break;
    if (std::strcmp(argv[a], "--steps") == 0) {
      steps = std::atoi(argv[++a]);
    } else if (std::strcmp(argv[a], "--vehicles") == 0) {
      sizes.clear();
      std::stringstream in(argv[++a]);
      for (std::string part; std::getline(in, part, ',');) sizes.push_back(std::atoi(part.c_str()));
    }
  }
  if (steps < 1 || sizes.empty()) {
    std::fprintf(stderr, "usage: rhc_benchmark [--steps N] [--vehicles 4,8,16] [--long-horizon]\n");
    return 2;
  }
  std::printf("%-9s %-26s %6s %10s %10s %10s %9s %8s %9s\n", "vehicles", "grid", "steps",
              "median ms", "p95 ms", "max ms", "fallback", "min m", "radius m");
  for (int n : sizes) {
    fleetrhc::HoldingScenarioOptions o;
    o.vehicles = n;
    o.joins = 0;
    o.duration = steps * 7.0;
    o.seed = 1;
    const std::string text = fleetrhc::GenerateHoldingScenario(o);
    for (const int variant : {0, 1, 2}) {
      // 0: the default, the paper's Polak-He (delta = 1) on the controls; 1: with the leverage
      // scaling (scale_variables, delta x 10); 2: that at T = 14 s (--long-horizon).
      const bool long_horizon = variant == 2;
      if (long_horizon && !long_horizons) continue;
      std::string yaml = text;
      if (long_horizon) {
        const std::string from = "horizon: 7.0\n  steps: 35";
        yaml.replace(yaml.find(from), from.size(), "horizon: 14.0\n  steps: 70");
      }
      fleetrhc::ScenarioFile file = fleetrhc::ParseScenario(yaml, "<generated>");
      file.scenario.controller.time_budget_s = 60.0;  // time the solve, do not cut it
      file.scenario.controller.scale_variables = variant != 0;
      const fleetrhc::Config& c = file.config;
      const fleetrhc::SimulationResult r =
          fleetrhc::RunSimulation(*c.fleet, c.grid, c.problem, file.scenario);
      std::vector<double> times;
      for (const auto& s : r.steps) times.push_back(s.report.solve_time_s);
      char grid[64];
      std::snprintf(grid, sizeof grid, "T = %g s, N = %d, %s", c.grid.horizon(), c.grid.steps(),
                    variant == 0 ? "unscaled" : "scaled");
      // How well the formation holds: the largest | |p| - r_hat | at the end.
      double radius_error = 0.0;
      for (int i = 0; i < c.fleet->size(); ++i) {
        radius_error = std::max(radius_error, std::abs(c.fleet->PositionOf(r.trace.back().state, i).norm() -
                                                       c.problem.cost.radius));
      }
      std::printf("%-9d %-26s %6zu %10.1f %10.1f %10.1f %9d %8.2f %9.2f\n", n, grid, times.size(),
                  1e3 * Quantile(times, 0.5), 1e3 * Quantile(times, 0.95),
                  1e3 * *std::max_element(times.begin(), times.end()), r.fallbacks, r.min_distance,
                  radius_error);
      std::fflush(stdout);
    }
  }
  return 0;
}
