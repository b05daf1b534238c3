#include <algorithm>
#include <cmath>
#include <string>
#include <system_error>

#include "commands.h"

namespace fleetrhc::cli {

std::filesystem::path CreateOutputDirectory(const std::string& option, const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) {
    throw InputError(option + ": cannot create directory '" + dir + "'" +
                     (ec ? ": " + ec.message() : ""));
  }
  return dir;
}

double DurationOption(const CLI::Option& option, double value, double fallback) {
  if (option.count() == 0) return fallback;
  if (!(value > 0.0) || !(value <= 1e7)) {
    throw InputError("--duration: found " + std::to_string(value) +
                     ": expected a time in (0, 1e7] s");
  }
  return value;
}

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (pos - lo) * (v[hi] - v[lo]);
}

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
