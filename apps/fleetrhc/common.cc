#include <cmath>
#include <string>

#include "commands.h"

namespace fleetrhc::cli {

double ApplyTerminalSeparation(const CLI::Option& r_option, double r_argument,
                               const InitialStates& zeta, const std::string& zeta_path,
                               Config* config) {
  const bool given = r_option.count() > 0;
  if (given && !(std::isfinite(r_argument) && r_argument > 0.0)) {
    throw InputError("--r: found " + std::to_string(r_argument) + ": expected a distance > 0 m");
  }
  double& r = config->problem.safety.r;
  if (given) {
    r = r_argument;
  } else if (zeta.r) {
    r = *zeta.r;
  }
  std::string error;
  if (!ValidateProblemSpec(config->problem, config->fleet->position_dim(), &error)) {
    throw InputError((given ? "--r: " : zeta_path + ": ") + error);
  }
  return r;
}

}  // namespace fleetrhc::cli
