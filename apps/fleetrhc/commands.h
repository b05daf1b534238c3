// Subcommands of the fleetrhc CLI. Each registers its options on the app and returns the
// function that runs it; the CLI stays thin: parse, call the library, print.
#ifndef FLEETRHC_APPS_FLEETRHC_COMMANDS_H_
#define FLEETRHC_APPS_FLEETRHC_COMMANDS_H_

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "fleetrhc/io/config.h"
#include "fleetrhc/io/json_io.h"

namespace fleetrhc::cli {

using Runner = std::function<int()>;

// The terminal separation r in force: --r when given (validated), else ZETA.json's r, else
// the config's; writes it into config->problem and validates the problem, naming the source
// of a bad value. Returns r.
double ApplyTerminalSeparation(const CLI::Option& r_option, double r_argument,
                               const InitialStates& zeta, const std::string& zeta_path,
                               Config* config);

// Creates the output directory `dir` (and its parents) of option `option`; InputError
// naming the option when it cannot.
std::filesystem::path CreateOutputDirectory(const std::string& option, const std::string& dir);

// --duration (s) when given on `option`: a time in (0, 1e7] s, else InputError; returns
// `fallback` (the scenario's) when it was not given.
double DurationOption(const CLI::Option& option, double value, double fallback);

// The q-quantile of v (linear interpolation); 0 for an empty v.
double Quantile(std::vector<double> v, double q);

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
