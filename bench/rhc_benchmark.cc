// Solve time per RHC step (Algorithm 2.1) for holding patterns of N drones: each fleet flies a
// generated holding-pattern scenario in closed loop (plant, RK4 prediction, cost (55)) once
// per solver, and the primary solve of every step is timed. Per fleet size and solver: the
// median and 95th percentile solve time, the largest distance of a drone from the formation
// circle at the end, the plans' cost, and the cost IPOPT reaches on the same OCP from the
// same warm start (the controller's reference solve, for the default solver; it never changes
// what is flown), the
// violations of the plant's safety monitor and the fallbacks.
//
//   ./build/bench/rhc_benchmark [--vehicles 4,8,16,32] [--steps 12] [--json OUT]
//       [--solvers default,baseline] [--reference ipopt|none] [--long-horizon]
//
// Solvers: "default" is the controller's default (polak_he_gn), "baseline" the first-order
// Polak-He as it landed before it (polak_he, the paper's options, no variable scaling),
// "scaled" that with the leverage scaling, "nofilter" the default without the reachability
// pair filter; any registry name works too. --long-horizon runs
// T = 2 Delta = 14 s (N = 70) instead of T = Delta.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "fleetrhc/io/scenario.h"

namespace {

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (pos - lo) * (v[hi] - v[lo]);
}

std::vector<std::string> Split(const std::string& text) {
  std::vector<std::string> parts;
  std::stringstream in(text);
  for (std::string part; std::getline(in, part, ',');) parts.push_back(part);
  return parts;
}

int Usage(const std::string& problem) {
  std::fprintf(stderr,
               "rhc_benchmark: %s\nusage: rhc_benchmark [--vehicles 4,8,16,32] [--steps 12] "
               "[--json OUT] [--solvers default,baseline] [--reference ipopt|none] "
               "[--long-horizon]\n",
               problem.c_str());
  return 2;
}

// The controller options of a benchmark solver name (empty: unknown).
bool Configure(const std::string& name, fleetrhc::ControllerOptions* o) {
  if (name == "default") return true;  // the controller's own defaults
  if (name == "nofilter") {
    o->pair_filter = false;
    return true;
  }
  if (name == "baseline" || name == "scaled") {
    o->solver_name = "polak_he";
    o->solver.feasibility_tolerance = 0.0;  // the landed options exactly
    o->solver.optimality_tolerance = 1e-6;
    o->scale_variables = name == "scaled";
    o->pair_filter = false;  // as landed: every pair in the problem
    return true;
  }
  std::string error;
  if (fleetrhc::MakeSolver(name, &error) == nullptr) return false;
  o->solver_name = name;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  int steps = 12;
  std::vector<int> sizes = {4, 8, 16, 32};
  std::vector<std::string> solvers = {"default", "baseline"};
  std::string json_path, reference = "ipopt";
  bool long_horizon = false;
  for (int a = 1; a < argc; ++a) {
    const std::string flag = argv[a];
    if (flag == "--long-horizon") {
      long_horizon = true;
      continue;
    }
    if (a + 1 >= argc) return Usage(flag + " needs a value");
    const std::string value = argv[++a];
    if (flag == "--steps") {
      steps = std::atoi(value.c_str());
      if (steps < 1) return Usage("--steps " + value + ": expected an integer >= 1");
    } else if (flag == "--vehicles") {
      sizes.clear();
      for (const std::string& part : Split(value)) {
        const int n = std::atoi(part.c_str());
        if (n < 2) return Usage("--vehicles " + value + ": expected sizes >= 2");
        sizes.push_back(n);
      }
    } else if (flag == "--solvers") {
      solvers = Split(value);
      fleetrhc::ControllerOptions probe;
      for (const std::string& s : solvers) {
        if (!Configure(s, &probe)) return Usage("--solvers: unknown solver '" + s + "'");
      }
    } else if (flag == "--json") {
      json_path = value;
    } else if (flag == "--reference") {
      reference = value == "none" ? "" : value;
      std::string error;
      if (!reference.empty() && fleetrhc::MakeSolver(reference, &error) == nullptr) {
        return Usage("--reference: " + error);
      }
    } else {
      return Usage("unknown argument " + flag);
    }
  }

  nlohmann::json results = nlohmann::json::array();
  std::printf("%-8s %-9s %-18s %9s %9s %9s %8s %12s %12s %9s %5s %5s %6s\n", "vehicles",
              "solver", "grid", "median ms", "p95 ms", "max ms", "radius m", "cost",
              "ipopt cost", "ratio max", "viol", "fall", "kept");
  for (int n : sizes) {
    fleetrhc::HoldingScenarioOptions o;
    o.vehicles = n;
    o.joins = 0;
    o.duration = steps * 7.0;
    o.seed = 1;
    std::string yaml = fleetrhc::GenerateHoldingScenario(o);
    if (long_horizon) {
      const std::string from = "horizon: 7.0\n  steps: 35";
      yaml.replace(yaml.find(from), from.size(), "horizon: 14.0\n  steps: 70");
    }
    for (const std::string& name : solvers) {
      fleetrhc::ScenarioFile file = fleetrhc::ParseScenario(yaml, "<generated>");
      fleetrhc::ControllerOptions& options = file.scenario.controller;
      Configure(name, &options);
      options.time_budget_s = 60.0;  // time the solve, do not cut it
      // The reference (an IPOPT solve per step) for the default solver only: what it
      // measures is how close the default's plans are to optimal.
      options.reference_solver = name == "default" ? reference : "";
      const fleetrhc::Config& c = file.config;
      const fleetrhc::SimulationResult r =
          fleetrhc::RunSimulation(*c.fleet, c.grid, c.problem, file.scenario);
      std::vector<double> times, step_times;
      double cost = 0.0, reference_cost = 0.0, worst_ratio = 0.0;
      int compared = 0;
      double pieces = 0.0, pieces_kept = 0.0;
      for (const auto& s : r.steps) {
        times.push_back(s.report.solve_time_s);
        step_times.push_back(s.report.total_time_s);
        pieces += s.report.separation_pieces + s.report.terminal_pairs;
        pieces_kept += s.report.separation_pieces_kept + s.report.terminal_pairs_kept;
        // Steps where both the primary solve and the reference gave a checked plan.
        if (options.reference_solver.empty() || !std::isfinite(s.report.solve_cost) ||
            !std::isfinite(s.report.reference_cost) ||
            s.report.source != fleetrhc::PlanSource::kSolve) {
          continue;
        }
        ++compared;
        cost += s.report.solve_cost;
        reference_cost += s.report.reference_cost;
        worst_ratio = std::max(worst_ratio, s.report.solve_cost /
                                                std::max(s.report.reference_cost, 1e-300));
      }
      // How well the formation holds: the largest | |p| - r_hat | at the end.
      double radius_error = 0.0;
      for (int i = 0; i < c.fleet->size(); ++i) {
        radius_error =
            std::max(radius_error, std::abs(c.fleet->PositionOf(r.trace.back().state, i).norm() -
                                            c.problem.cost.radius));
      }
      char grid[64];
      std::snprintf(grid, sizeof grid, "T = %g s, N = %d", c.grid.horizon(), c.grid.steps());
      const double median = Quantile(times, 0.5), p95 = Quantile(times, 0.95);
      char costs[64] = "           -            -         -";
      if (compared > 0) {
        std::snprintf(costs, sizeof costs, "%12.6g %12.6g %9.4f", cost, reference_cost,
                      worst_ratio);
      }
      std::printf("%-8d %-9s %-18s %9.1f %9.1f %9.1f %8.2f %s %5zu %5d %6.3f\n", n,
                  name.c_str(), grid, 1e3 * median, 1e3 * p95,
                  1e3 * *std::max_element(times.begin(), times.end()), radius_error, costs,
                  r.violations.size(), r.fallbacks, pieces > 0.0 ? pieces_kept / pieces : 1.0);
      std::fflush(stdout);
      nlohmann::json row = {{"vehicles", n},
                            {"solver", name},
                            {"median_solve_s", median},
                            {"p95_solve_s", p95},
                            {"max_solve_s", *std::max_element(times.begin(), times.end())},
                            // the whole controller step: problem set-up (the filter's
                            // enclosures), solve, plan check, fallbacks
                            {"median_step_s", Quantile(step_times, 0.5)},
                            {"radius_error_m", radius_error},
                            {"violations", r.violations.size()},
                            {"fallbacks", r.fallbacks},
                            {"steps", times.size()},
                            {"horizon_s", c.grid.horizon()},
                            {"min_distance_m", r.min_distance},
                            // (16)/(17) pieces in the solves over all steps, of those that
                            // involve a commanded drone: the reachability filter's share.
                            {"pair_pieces_kept_fraction",
                             pieces > 0.0 ? pieces_kept / pieces : 1.0}};
      // Sums over the steps compared; null without a reference.
      row["cost"] = compared > 0 ? nlohmann::json(cost) : nlohmann::json(nullptr);
      row["ipopt_cost"] = compared > 0 ? nlohmann::json(reference_cost) : nlohmann::json(nullptr);
      row["cost_ratio_max"] = compared > 0 ? nlohmann::json(worst_ratio) : nlohmann::json(nullptr);
      row["steps_compared"] = compared;
      results.push_back(row);
      // Rewritten after every row: a long run that is stopped keeps its finished rows.
      if (!json_path.empty()) {
        std::ofstream out(json_path);
        out << nlohmann::json{{"results", results}, {"reference", reference}}.dump(2) << "\n";
        if (!out) {
          std::fprintf(stderr, "rhc_benchmark: cannot write %s\n", json_path.c_str());
          return 1;
        }
      }
    }
  }
  return 0;
}
