// YAML configs: the fleet (a model per vehicle, with its bounds), the grid, the safety
// parameters and the cost. The schema is documented in docs/config.md; every bad value
// throws InputError naming the file, line, key, the value found and what was expected.
#ifndef FLEETRHC_IO_CONFIG_H_
#define FLEETRHC_IO_CONFIG_H_

#include <memory>
#include <string>
#include <vector>

#include "fleetrhc/discretization/fleet.h"
#include "fleetrhc/discretization/time_grid.h"
#include "fleetrhc/io/input_error.h"
#include "fleetrhc/problem/fleet_problem.h"

namespace fleetrhc {

struct Config {
  std::string source;  // file name (or "<string>") for messages
  std::string name;
  std::vector<std::string> vehicle_names;  // one per vehicle
  std::unique_ptr<Fleet> fleet;
  TimeGrid grid{1.0, 1, 1.0};
  ProblemSpec problem;
};

// Reads and validates a config file. Throws InputError.
Config LoadConfig(const std::string& path);
// Same, from text; `source` names it in messages.
Config ParseConfig(const std::string& text, const std::string& source);

// What a YAML input file is, from its top-level keys: a scenario has `simulation`, a sweep
// has `axes`, anything else is read as a config (whose loader then names what is wrong).
enum class InputKind { kConfig, kScenario, kSweep };
InputKind DetectInputKind(const std::string& path);

}  // namespace fleetrhc

#endif  // FLEETRHC_IO_CONFIG_H_
