// Scenario files for `fleetrhc simulate`: a config (fleet, grid, safety, cost) plus a
// `simulation` section with the vehicles' initial states and roles, operator events,
// injected faults, disturbances, plant, controller and output settings (docs/config.md).
// And the generator of holding-pattern scenarios with random joins.
#ifndef FLEETRHC_IO_SCENARIO_H_
#define FLEETRHC_IO_SCENARIO_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "fleetrhc/io/config.h"
#include "fleetrhc/rhc/simulation.h"

namespace fleetrhc {

struct SimulationOutputSpec {
  std::vector<double> snapshot_times;     // s, figures like Figs. 3-6
  std::string animation = "gif";          // gif | mp4 | none
  std::optional<Eigen::Vector4d> view;    // x_min, x_max, y_min, y_max (m) of every figure
};

struct ScenarioFile {
  Config config;
  Scenario scenario;
  SimulationOutputSpec output;
};

// Reads and validates a scenario (also against its fleet: ValidateScenario). Throws
// InputError naming the file, line and key.
ScenarioFile LoadScenario(const std::string& path);
ScenarioFile ParseScenario(const std::string& text, const std::string& source);

// A holding pattern of `vehicles` drones (the paper's model and bounds). `outside` of them
// start outside S and loiter; joiner j heads in at first_join + j * join_interval and is
// admitted inside S. Joins beyond the drones outside are flown by members that leave, one
// away at a time (so the paths flown outside the controller never meet): half an interval
// after each join the member longest in the pattern (never drone_0, the operator's) is
// vectored out of S, loiters and heads back in at the next join time (an operator `manual`
// event, handed back outside S, re-admitted like a joiner). A day of joins thus keeps
// vehicles - 1 drones in the pattern, vehicles between a join and the next departure. One
// operator override of drone_0 (`override_at` s, for 5 Delta) and one hold (`hold_at` s,
// for 3 Delta) when those are >= 0, repeated every override_every and hold_every s if given.
// With `gust` or `position_noise` the scenario flies under that disturbance (each drone its
// own gust, uniform in the disk, redrawn every second; a uniform error on every measured
// position) and plans for it as its bound (docs/robust.md): give it the robust
// certificate's r. Returns the scenario's YAML text (LoadScenario reads it back).
struct HoldingScenarioOptions {
  int vehicles = 4;
  int joins = 1;
  int outside = -1;             // drones outside S at t = 0; -1: every joiner if
                                // joins <= min(8, vehicles - 1), else 1
  double duration = 3600.0;     // s
  double first_join = 30.0;     // s: joiner j heads in at first_join + j * join_interval
  double join_interval = 0.0;   // s; 0: the joins spread over the duration,
                                // (duration - first_join) / joins
  double override_at = -1.0;    // s
  double hold_at = -1.0;        // s
  double override_every = 0.0;  // s: repeat the override (0: once)
  double hold_every = 0.0;      // s: repeat the hold (0: once)
  double r = 26.0;  // m, at Delta: certified for the paper's 4 drones in S of 150 m; others: certify
  double formation_radius = 0.0;  // m, r_hat of (55); 0: chosen for the fleet size
  double gust = 0.0;            // m/s, g of the bound and of the flown gusts
  double position_noise = 0.0;  // m, eta of the bound and of the measurement errors
  uint64_t seed = 1;
  // Injected controller faults (simulation.faults): each step k < ceil(duration / Delta) is a
  // solver failure with probability fault_rate, else a time-out with timeout_rate; drawn from
  // a stream of their own, so the rates do not move the vehicles.
  double fault_rate = 0.0;
  double timeout_rate = 0.0;
  bool Validate(std::string* error) const;
  int OutsideAtStart() const;   // `outside` resolved
  double JoinInterval() const;  // `join_interval` resolved
};
std::string GenerateHoldingScenario(const HoldingScenarioOptions& options);

}  // namespace fleetrhc

#endif  // FLEETRHC_IO_SCENARIO_H_
