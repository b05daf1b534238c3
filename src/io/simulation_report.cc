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

SimulationSummary::SimulationSummary(const ScenarioFile& file)
    : file_(file), total_steps_(ScenarioSteps(file.scenario, file.config.grid.sample_time())) {}

void SimulationSummary::Add(const StepRecord& s) {
  ++steps_;
  min_sample_ = std::min(min_sample_, s.min_member_distance_at_sample);
  for (const std::string& n : s.notes) events_.push_back({s.step, s.time, n});
  if (s.hold) ++holds_;
  const StepReport& rep = s.report;
  solver_failures_ += rep.solver_failed ? 1 : 0;
  fallback_count_ += rep.fallback ? 1 : 0;
  const bool commanded = std::any_of(s.roles.begin(), s.roles.end(),
                                     [](Role role) { return role == Role::kMember; });
  if (commanded) {
    ++sources_[ToString(rep.source)];
    if (!s.hold) solve_times_.push_back(rep.solve_time_s);
    step_times_.push_back(rep.total_time_s);
    if (!rep.feasible) ++infeasible_;
    if (rep.fallback || s.hold) {
      fallbacks_.push_back(
          {s.step, s.time, rep.source, rep.cause, rep.feasible, s.hold, s.fault, rep.violations});
    }
  }
  // Memory at every simulated hour, and at the end. A step's solves (phi3's multi-start
  // above all) allocate and free megabytes, and glibc keeps freed pages below the top of its
  // heap, so the resident set is the high-water mark of the largest step so far; measured
  // again after handing those pages back (malloc_trim) it is what the run holds. (Once an
  // hour: trimming after every step cost the next step's solves their page faults, a median
  // of 210 against 164 ms over the soak day's first 870 steps.)
  const double hour = 3600.0, t_end = s.time + file_.config.grid.sample_time();
  if (std::floor(t_end / hour) > std::floor(s.time / hour) || s.step + 1 == total_steps_) {
    ResidentMemorySample m;
    m.time_s = t_end;
    m.resident_mb = ResidentMemoryMb();
    malloc_trim(0);
    m.resident_trimmed_mb = ResidentMemoryMb();
    m.heap_in_use_mb = HeapInUseMb();
    memory_.push_back(m);
  }
}

nlohmann::json SimulationSummary::ToJson(const SimulationResult* finished) const {
  const Config& c = file_.config;
  const auto& names = c.vehicle_names;
  const bool complete = finished != nullptr;
  nlohmann::json j;
  j["scenario"] = file_.scenario.name;
  j["source"] = c.source;
  j["complete"] = complete && !finished->interrupted;
  j["duration_s"] = file_.scenario.duration;
  j["steps"] = steps_;
  j["delta_s"] = c.grid.sample_time();
  j["horizon_s"] = c.grid.horizon();
  j["r"] = c.problem.safety.r;
  j["rho_min"] = c.problem.safety.rho_min;
  j["separation"] = ToString(c.problem.safety.separation);
  // A partial summary (a run still going, or killed) has no monitor totals yet: null.
  j["min_separation"] = complete ? Distance(finished->min_distance) : nlohmann::json();
  j["min_separation_members"] = complete ? Distance(finished->min_distance_members) : nlohmann::json();
  if (complete && finished->min_pair_i >= 0) {
    j["min_separation_pair"] = {names[finished->min_pair_i], names[finished->min_pair_j]};
    j["min_separation_time_s"] = finished->min_time;
  }
  j["min_sample_separation_members"] = Distance(min_sample_);
  j["violations"] = complete ? nlohmann::json(finished->violations.size()) : nlohmann::json();
  nlohmann::json vl = nlohmann::json::array();
  if (complete) {
    for (const auto& v : finished->violations) {
      vl.push_back({{"pair", {names[v.vehicle_i], names[v.vehicle_j]}},
                    {"start_s", v.start},
                    {"end_s", v.end},
                    {"min_distance", v.min_distance}});
    }
  }
  j["violation_list"] = vl;
  // Counted from the steps, so a partial summary is as true as the final one.
  j["solver_failures"] = solver_failures_;
  j["fallbacks"] = fallback_count_;
  j["plan_sources"] = sources_;
  j["infeasible_plans"] = infeasible_;
  j["hold_steps"] = holds_;
  nlohmann::json fallbacks = nlohmann::json::array(), events = nlohmann::json::array();
  for (const Fallback& f : fallbacks_) {
    nlohmann::json e = {{"step", f.step},     {"time_s", f.time},         {"source", ToString(f.source)},
                        {"cause", f.cause},   {"feasible", f.feasible},   {"hold", f.hold}};
    if (f.fault != InjectedFault::kNone) e["injected"] = ToString(f.fault);
    if (!f.violations.empty()) e["violates"] = f.violations;
    fallbacks.push_back(std::move(e));
  }
  for (const Event& e : events_) {
    events.push_back({{"step", e.step}, {"time_s", e.time}, {"event", e.note}});
  }
  j["fallback_log"] = std::move(fallbacks);
  j["events"] = std::move(events);
  j["median_solve_s"] = Quantile(solve_times_, 0.5);
  j["p95_solve_s"] = Quantile(solve_times_, 0.95);
  j["max_solve_s"] =
      solve_times_.empty() ? 0.0 : *std::max_element(solve_times_.begin(), solve_times_.end());
  j["median_step_s"] = Quantile(step_times_, 0.5);
  j["wall_time_s"] = complete ? finished->wall_time_s : 0.0;
  j["disturbance_seed"] = file_.scenario.disturbances.seed;
  nlohmann::json rss = nlohmann::json::array();
  for (const ResidentMemorySample& m : memory_) {
    rss.push_back({{"time_s", m.time_s},
                   {"resident_mb", m.resident_mb},
                   {"resident_trimmed_mb", m.resident_trimmed_mb},
                   {"heap_in_use_mb", m.heap_in_use_mb}});
  }
  j["resident_memory"] = rss;  // at every simulated hour and at the end
  // How well the formation (55)/(23) settled: each member's |p - c| - r_hat at the end.
  const CostSpec& cost = c.problem.cost;
  if (complete && steps_ > 0 && !finished->trace.empty() &&
      (cost.type == CostType::kFormation || cost.type == CostType::kJoinHolding)) {
    const TraceSample& last = finished->trace.back();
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
