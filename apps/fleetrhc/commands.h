// Subcommands of the fleetrhc CLI. Each registers its options on the app and returns the
// function that runs it; the CLI stays thin: parse, call the library, print.
#ifndef FLEETRHC_APPS_FLEETRHC_COMMANDS_H_
#define FLEETRHC_APPS_FLEETRHC_COMMANDS_H_

#include <functional>

#include <CLI/CLI.hpp>

namespace fleetrhc::cli {

using Runner = std::function<int()>;

Runner RegisterRollout(CLI::App& app);
Runner RegisterPhi3(CLI::App& app);
Runner RegisterValidate(CLI::App& app);
Runner RegisterModels(CLI::App& app);

}  // namespace fleetrhc::cli

#endif  // FLEETRHC_APPS_FLEETRHC_COMMANDS_H_
