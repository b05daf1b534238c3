// The summary of a closed-loop run (summary.json of `fleetrhc simulate`, DESIGN.md), shared
// by the CLI and the Python package.
#ifndef FLEETRHC_IO_SIMULATION_REPORT_H_
#define FLEETRHC_IO_SIMULATION_REPORT_H_

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "fleetrhc/io/scenario.h"
#include "fleetrhc/rhc/simulation.h"

namespace fleetrhc {

// The process's resident memory at a simulated time.
struct ResidentMemorySample {
  double time_s = 0.0;  // simulated
  double resident_mb = 0.0;          // as the process stands
  double resident_trimmed_mb = 0.0;  // right after handing freed heap pages back (malloc_trim)
  double heap_in_use_mb = 0.0;       // what malloc has handed out and not had back
};
// This process's resident set (MB, from /proc/self/statm); NaN when unknown.
double ResidentMemoryMb();
// The bytes malloc has allocated and not had freed (MB, mallinfo2): beside the resident set it
// tells live data from the allocator's free but unreturned memory.
double HeapInUseMb();

// The q-quantile of v (linear between order statistics); 0 for an empty v.
double Quantile(std::vector<double> v, double q);

// summary.json (min_separation, violations, fallbacks with their causes, plan sources, solve
// times, events, resident memory, the final formation radii), kept as running totals so that
// a run's memory does not grow with its length: per step it keeps two doubles (the solve and
// step times, for the quantiles); the fallback log and the events grow only with fallbacks
// and events. Shared by the CLI and the Python package.
class SimulationSummary {
 public:
  // `file` must outlive the summary; its scenario's duration gives the number of steps.
  explicit SimulationSummary(const ScenarioFile& file);

  // Adds a finished step: every step of the run, in order (ToJson counts only what was
  // added). Samples the memory at every simulated hour and after the last step.
  void Add(const StepRecord& step);
  int steps() const { return steps_; }

  // The summary of the steps added so far. `finished` null: a partial summary of a run still
  // going ("complete": false, the safety monitor's totals null); else the run's result, whose
  // monitor totals, violations, wall time and last trace sample (the final formation radii)
  // it reports; its `steps` are not read.
  nlohmann::json ToJson(const SimulationResult* finished) const;

 private:
  struct Fallback {
    int step = 0;
    double time = 0.0;
    PlanSource source = PlanSource::kSolve;
    std::string cause;
    bool feasible = false, hold = false;
    InjectedFault fault = InjectedFault::kNone;
    std::vector<std::string> violations;
  };
  struct Event {
    int step = 0;
    double time = 0.0;
    std::string note;
  };

  const ScenarioFile& file_;
  int total_steps_ = 0;
  int steps_ = 0;
  double min_sample_ = INFINITY;
  int infeasible_ = 0, holds_ = 0, solver_failures_ = 0, fallback_count_ = 0;
  std::map<std::string, int> sources_;
  std::vector<double> solve_times_, step_times_;
  std::vector<Fallback> fallbacks_;
  std::vector<Event> events_;
  std::vector<ResidentMemorySample> memory_;
};

}  // namespace fleetrhc

#endif  // FLEETRHC_IO_SIMULATION_REPORT_H_
