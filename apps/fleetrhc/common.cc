#include <algorithm>
#include <cmath>
#include <fstream>
#include <unistd.h>
#include <string>
#include <system_error>

#include "commands.h"
#include "fleetrhc/common/output_file.h"

namespace fleetrhc::cli {

std::filesystem::path CreateOutputDirectory(const std::string& option, const std::string& dir) {
  if (dir == "-") {
    throw InputError(option + ": found '-': expected a directory (standard output is only for "
                     "--json)");
  }
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) {
    throw InputError(option + ": cannot create directory '" + dir + "'" +
                     (ec ? ": " + ec.message() : ""));
  }
  return dir;
}

void CsvTable::Add(long key, std::string row) {
  rows_[key] = std::move(row);
  if (rows_.size() - written_ >= std::max<size_t>(1, written_ / 8) && AcceptsCheckpoints(path_)) {
    Write();
    written_ = rows_.size();
  }
}

void CsvTable::Write() const {
  std::string text = header_;
  for (const auto& [key, row] : rows_) text += row;
  WriteTextFile(path_, text);
}

double DurationOption(const CLI::Option& option, double value, double fallback) {
  if (option.count() == 0) return fallback;
  if (!(value > 0.0) || !(value <= 1e7)) {
    throw InputError("--duration: found " + std::to_string(value) +
                     ": expected a time in (0, 1e7] s");
  }
  return value;
}

void CheckEffectiveProblem(const Config& config, const std::map<std::string, std::string>& flags,
                           const ProblemSpec* problem) {
  const std::optional<SpecViolation> v = CheckProblemSpec(
      problem != nullptr ? *problem : config.problem, config.grid, config.fleet->position_dim());
  if (!v) return;
  const auto flag = flags.find(v->key);
  throw InputError(flag != flags.end() ? flag->second + ": " + v->message
                                       : config.source + ": " + v->ToString());
}

double ApplyTerminalSeparation(const CLI::Option& r_option, double r_argument,
                               const InitialStates& zeta, const std::string& zeta_path,
                               const std::string& separation_flag, Config* config) {
  const bool given = r_option.count() > 0;
  double& r = config->problem.safety.r;
  if (given) {
    r = r_argument;
  } else if (zeta.r) {
    r = *zeta.r;
  }
  std::map<std::string, std::string> flags;
  if (given || zeta.r) flags["safety.r"] = given ? "--r" : zeta_path + ": r";
  if (!separation_flag.empty()) flags["safety.separation"] = "--separation";
  CheckEffectiveProblem(*config, flags);
  return r;
}

RunTrace RolloutTrace(const Config& c, const FleetTrajectory& trajectory, const std::string& title) {
  RunTrace trace;
  trace.names = c.vehicle_names;
  trace.title = title;
  const int nv = c.fleet->size(), steps = c.grid.steps();
  trace.positions.resize(nv);
  trace.headings.resize(nv);
  trace.roles.assign(nv, std::vector<VehicleRole>(steps + 1, VehicleRole::kMember));
  for (int k = 0; k <= steps; ++k) trace.times.push_back(k * c.grid.step());
  for (int i = 0; i < nv; ++i) {
    for (int k = 0; k <= steps; ++k) {
      trace.positions[i].emplace_back(trajectory.Position(i, k, 0), trajectory.Position(i, k, 1));
    }
    for (int k = 0; k <= steps; ++k) {  // the direction of travel
      const int a = k < steps ? k : k - 1;
      const Eigen::Vector2d d = trace.positions[i][a + 1] - trace.positions[i][a];
      trace.headings[i].push_back(std::atan2(d.y(), d.x()));
    }
  }
  const TerminalSet& set = c.problem.safety.terminal_set;
  trace.terminal_set_center = Eigen::Vector2d(set.center(0), set.center(1));
  trace.terminal_set_radius = set.radius;
  trace.rho_min = c.problem.safety.rho_min;
  return trace;
}

}  // namespace fleetrhc::cli
