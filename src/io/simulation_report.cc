#include "fleetrhc/io/simulation_report.h"

#include <malloc.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <string>

namespace fleetrhc {

namespace {
// JSON has no infinity: distances with no pair to measure are null.
nlohmann::json Distance(double d) { return std::isfinite(d) ? nlohmann::json(d) : nlohmann::json(); }

}  // namespace

double ResidentMemoryMb() {
  std::ifstream statm("/proc/self/statm");
  long long size = 0, resident = 0;
  if (!(statm >> size >> resident)) return std::nan("");
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / 1048576.0;
}

double HeapInUseMb() {
  const struct mallinfo2 info = mallinfo2();
  return static_cast<double>(info.uordblks + info.hblkhd) / 1048576.0;
}

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (pos - lo) * (v[hi] - v[lo]);
}

nlohmann::json SimulationSummaryToJson(const ScenarioFile& file, const SimulationResult& r,
                                       const std::vector<ResidentMemorySample>& memory,
                                       bool complete) {
  const Config& c = file.config;
  const auto& names = c.vehicle_names;
  nlohmann::json j;
  j["scenario"] = file.scenario.name;
  j["source"] = c.source;
  j["complete"] = complete && !r.interrupted;
  j["duration_s"] = file.scenario.duration;
  j["steps"] = static_cast<int>(r.steps.size());
  j["delta_s"] = c.grid.sample_time();
  j["horizon_s"] = c.grid.horizon();
  j["r"] = c.problem.safety.r;
  j["rho_min"] = c.problem.safety.rho_min;
  j["separation"] = ToString(c.problem.safety.separation);
  // A partial summary (a run still going, or killed) has no monitor totals yet: null.
  j["min_separation"] = complete ? Distance(r.min_distance) : nlohmann::json();
  j["min_separation_members"] = complete ? Distance(r.min_distance_members) : nlohmann::json();
  if (complete && r.min_pair_i >= 0) {
    j["min_separation_pair"] = {names[r.min_pair_i], names[r.min_pair_j]};
    j["min_separation_time_s"] = r.min_time;
  }
  double min_sample = INFINITY;
  std::vector<double> solve_times, step_times;
  nlohmann::json fallbacks = nlohmann::json::array(), notes = nlohmann::json::array();
  std::map<std::string, int> sources;
  int infeasible = 0, holds = 0;
  for (const StepRecord& s : r.steps) {
    min_sample = std::min(min_sample, s.min_member_distance_at_sample);
    for (const std::string& n : s.notes) notes.push_back({{"step", s.step}, {"time_s", s.time}, {"event", n}});
    if (s.hold) ++holds;
    const bool commanded = std::any_of(s.roles.begin(), s.roles.end(),
                                       [](Role role) { return role == Role::kMember; });
    if (!commanded) continue;
    const StepReport& rep = s.report;
    ++sources[ToString(rep.source)];
    if (!s.hold) solve_times.push_back(rep.solve_time_s);
    step_times.push_back(rep.total_time_s);
    if (!rep.feasible) ++infeasible;
    if (rep.fallback || s.hold) {
      nlohmann::json f = {{"step", s.step},           {"time_s", s.time},
                          {"source", ToString(rep.source)}, {"cause", rep.cause},
                          {"feasible", rep.feasible}, {"hold", s.hold}};
      if (s.fault != InjectedFault::kNone) f["injected"] = ToString(s.fault);
      if (!rep.violations.empty()) f["violates"] = rep.violations;
      fallbacks.push_back(f);
    }
  }
  j["min_sample_separation_members"] = Distance(min_sample);
  j["violations"] = complete ? nlohmann::json(r.violations.size()) : nlohmann::json();
  nlohmann::json vl = nlohmann::json::array();
  for (const auto& v : r.violations) {
    vl.push_back({{"pair", {names[v.vehicle_i], names[v.vehicle_j]}},
                  {"start_s", v.start},
                  {"end_s", v.end},
                  {"min_distance", v.min_distance}});
  }
  j["violation_list"] = vl;
  // Counted from the steps, so a partial summary is as true as the final one.
  int solver_failures = 0, fallback_count = 0;
  for (const StepRecord& step : r.steps) {
    solver_failures += step.report.solver_failed ? 1 : 0;
    fallback_count += step.report.fallback ? 1 : 0;
  }
  j["solver_failures"] = solver_failures;
  j["fallbacks"] = fallback_count;
  j["plan_sources"] = sources;
  j["infeasible_plans"] = infeasible;
  j["hold_steps"] = holds;
  j["fallback_log"] = fallbacks;
  j["events"] = notes;
  j["median_solve_s"] = Quantile(solve_times, 0.5);
  j["p95_solve_s"] = Quantile(solve_times, 0.95);
  j["max_solve_s"] = solve_times.empty() ? 0.0 : *std::max_element(solve_times.begin(), solve_times.end());
  j["median_step_s"] = Quantile(step_times, 0.5);
  j["wall_time_s"] = r.wall_time_s;
  j["disturbance_seed"] = file.scenario.disturbances.seed;
  nlohmann::json rss = nlohmann::json::array();
  for (const ResidentMemorySample& m : memory) {
    rss.push_back({{"time_s", m.time_s}, {"resident_mb", m.resident_mb},
                   {"heap_in_use_mb", m.heap_in_use_mb}});
  }
  j["resident_memory"] = rss;  // at every simulated hour and at the end
  // How well the formation (55)/(23) settled: each member's |p - c| - r_hat at the end.
  const CostSpec& cost = c.problem.cost;
  if (!r.steps.empty() && !r.trace.empty() &&
      (cost.type == CostType::kFormation || cost.type == CostType::kJoinHolding)) {
    const TraceSample& last = r.trace.back();
    const Eigen::VectorXd center = cost.type == CostType::kFormation
                                       ? Eigen::VectorXd::Zero(c.fleet->position_dim())
                                       : cost.center;
    nlohmann::json radii = nlohmann::json::object();
    for (int i = 0; i < c.fleet->size(); ++i) {
      if (last.roles[i] != Role::kMember) continue;
      radii[names[i]] = (c.fleet->PositionOf(last.state, i) - center).norm();
    }
    j["final_radius_m"] = radii;
    j["formation_radius_m"] = cost.radius;
  }
  return j;
}

}  // namespace fleetrhc
