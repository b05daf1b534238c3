// The summary of a closed-loop run (summary.json of `fleetrhc simulate`, DESIGN.md), shared
// by the CLI and the Python package.
#ifndef FLEETRHC_IO_SIMULATION_REPORT_H_
#define FLEETRHC_IO_SIMULATION_REPORT_H_

#include <vector>

#include <nlohmann/json.hpp>

#include "fleetrhc/io/scenario.h"
#include "fleetrhc/rhc/simulation.h"

namespace fleetrhc {

// The process's resident memory at a simulated time.
struct ResidentMemorySample {
  double time_s = 0.0;  // simulated
  double resident_mb = 0.0;
  double heap_in_use_mb = 0.0;  // of it, what malloc has handed out and not had back
};
// This process's resident set (MB, from /proc/self/statm); NaN when unknown.
double ResidentMemoryMb();
// The bytes malloc has allocated and not had freed (MB, mallinfo2): beside the resident set it
// tells live data from the allocator's free but unreturned memory.
double HeapInUseMb();

// The q-quantile of v (linear between order statistics); 0 for an empty v.
double Quantile(std::vector<double> v, double q);

// summary.json: min_separation, violations, fallbacks with their causes, plan sources, solve
// times, events, resident memory, the final formation radii. `complete` false: a partial
// summary of a run still going (the monitor's totals are null).
nlohmann::json SimulationSummaryToJson(const ScenarioFile& file, const SimulationResult& r,
                                       const std::vector<ResidentMemorySample>& memory,
                                       bool complete);

}  // namespace fleetrhc

#endif  // FLEETRHC_IO_SIMULATION_REPORT_H_
