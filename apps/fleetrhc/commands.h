// Subcommands of the fleetrhc CLI. Each registers its options on the app and returns the
// function that runs it; the CLI stays thin: parse, call the library, print.
#ifndef FLEETRHC_APPS_FLEETRHC_COMMANDS_H_
#define FLEETRHC_APPS_FLEETRHC_COMMANDS_H_

#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "fleetrhc/io/config.h"
#include "fleetrhc/io/json_io.h"
#include "fleetrhc/io/simulation_report.h"
#include "fleetrhc/viz/fleet_snapshot.h"

namespace fleetrhc::cli {

using Runner = std::function<int()>;

// The effective problem (the config plus every command-line override) checked by the
// library's rules (CheckProblemSpec): a broken rule is InputError naming the flag that set the
// key at fault (`flags`: key -> flag, e.g. {"safety.separation", "--separation"}), else the
// config file and the key. `problem`: config.problem with overrides, when not in `config`.
void CheckEffectiveProblem(const Config& config, const std::map<std::string, std::string>& flags,
                           const ProblemSpec* problem = nullptr);

// The terminal separation r in force: --r when given, else ZETA.json's r, else the config's;
// writes it into config->problem, then checks the effective problem (CheckEffectiveProblem;
// `separation_flag`: the --separation given, if any). Returns r.
double ApplyTerminalSeparation(const CLI::Option& r_option, double r_argument,
                               const InitialStates& zeta, const std::string& zeta_path,
                               const std::string& separation_flag, Config* config);

// Creates the output directory `dir` (and its parents) of option `option`; InputError
// naming the option when it cannot.
std::filesystem::path CreateOutputDirectory(const std::string& option, const std::string& dir);

// A CSV table (sweep.csv, montecarlo.csv) kept whole in memory and rewritten atomically as
// rows arrive (common/output_file.h), so a killed run leaves a complete table of what it
// finished; rows are kept in key order (a run's index), whatever order they finish in. The
// rewrites are spaced geometrically (after 1/8 more rows), so the total work stays linear.
class CsvTable {
 public:
  CsvTable(std::string path, std::string header) : path_(std::move(path)), header_(std::move(header)) {}
  void Add(long key, std::string row);  // a checkpoint when enough rows are new
  void Write() const;                   // the whole table; OutputError when it fails

 private:
  std::string path_, header_;
  std::map<long, std::string> rows_;
  size_t written_ = 0;
};

// --duration (s) when given on `option`: a time in (0, 1e7] s, else InputError; returns
// `fallback` (the scenario's) when it was not given.
double DurationOption(const CLI::Option& option, double value, double fallback);


// A rollout as a replay trace (viz/replay.h): every vehicle at every step of the horizon.
RunTrace RolloutTrace(const Config& config, const FleetTrajectory& trajectory,
                      const std::string& title);

Runner RegisterRollout(CLI::App& app);
Runner RegisterPhi3(CLI::App& app);
Runner RegisterPsi(CLI::App& app);
Runner RegisterCertify(CLI::App& app);
Runner RegisterChallenge(CLI::App& app);
Runner RegisterValidate(CLI::App& app);
Runner RegisterModels(CLI::App& app);
Runner RegisterSimulate(CLI::App& app);
Runner RegisterScenario(CLI::App& app);
Runner RegisterSweep(CLI::App& app);
Runner RegisterMonteCarlo(CLI::App& app);

}  // namespace fleetrhc::cli

#endif  // FLEETRHC_APPS_FLEETRHC_COMMANDS_H_
