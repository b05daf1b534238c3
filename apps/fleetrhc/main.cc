// fleetrhc: certified-separation receding-horizon control of vehicle fleets.
// Exit codes: 0 success, 2 bad input (message names the file/key/argument), 1 an output that
// could not be written (e.g. a full disk) or an internal error.
#include <fcntl.h>

#include <csignal>
#include <exception>
#include <functional>
#include <iostream>
#include <map>
#include <string>

#include <CLI/CLI.hpp>

#include "commands.h"
#include "distributed.h"
#include "suggest.h"
#include "fleetrhc/io/input_error.h"

namespace {
// Runs the parsed command; under mpirun a failure on any rank ends every rank (with the
// same exit code), since the others would wait for it for ever.
int Run(const std::function<int()>& run) {
  try {
    return run();
  } catch (const fleetrhc::InputError& e) {
    std::cerr << "fleetrhc: error: " << e.what() << "\n";
    fleetrhc::cli::AbortRanks(2);
    return 2;
  } catch (const fleetrhc::OutputError& e) {
    std::cerr << "fleetrhc: error: " << e.what() << "\n";
    fleetrhc::cli::AbortRanks(1);
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "fleetrhc: internal error: " << e.what() << "\n";
    fleetrhc::cli::AbortRanks(1);
    return 1;
  }
}
}  // namespace

int main(int argc, char** argv) {
  // Past a file-size limit a write fails (EFBIG), and into a pipe whose reader has gone it
  // fails (EPIPE): both are reported like a full disk, instead of a signal ending the process
  // without a word.
  std::signal(SIGXFSZ, SIG_IGN);
  std::signal(SIGPIPE, SIG_IGN);
  // A standard descriptor closed by the caller (>&-) would be reused by the next open(), and
  // the summary printed into a store or an output file: hold it with /dev/null.
  for (int fd = 0; fd <= 2; ++fd) {
    if (::fcntl(fd, F_GETFD) < 0) ::open("/dev/null", fd == 0 ? O_RDONLY : O_WRONLY);
  }
  const fleetrhc::cli::Ranks ranks = fleetrhc::cli::StartRanks(&argc, &argv);
  CLI::App app{
      "fleetrhc " FLEETRHC_VERSION
      ": centralized receding-horizon control of vehicle fleets with perpetual collision "
      "avoidance (Gonzalez & Polak, 2010)."};
  app.set_version_flag("--version", "fleetrhc " FLEETRHC_VERSION);
  app.require_subcommand(1);
  std::map<const CLI::App*, fleetrhc::cli::Runner> runners;
  auto add = [&](const char* name, const char* help, auto registrar) {
    CLI::App* sub = app.add_subcommand(name, help);
    runners[sub] = registrar(*sub);
  };
  add("rollout", "Simulate given controls from given initial states and check every constraint "
      "(the independent checker).", fleetrhc::cli::RegisterRollout);
  add("phi3", "Compute phi3(r, zeta) (42): the best minimum separation the fleet can keep over "
      "[0, Delta] from given initial states, with a multi-start of local min-max solves.",
      fleetrhc::cli::RegisterPhi3);
  add("psi", "Compute psi(r) (43), the worst case of phi3 over initial configurations in I(r), "
      "by a parallel, resumable search; certified when psi >= rho_min^2 (Prop. 3.2).",
      fleetrhc::cli::RegisterPsi);
  add("certify", "Find the smallest r with psi(r) >= rho_min^2 by bisection and write a "
      "certificate.", fleetrhc::cli::RegisterCertify);
  add("challenge", "Test a configuration of your own against a certificate: solve phi3 there "
      "and say whether it refutes r* (proven either way, or undecided).",
      fleetrhc::cli::RegisterChallenge);
  add("simulate", "Run Algorithm 2.1 in closed loop on a scenario (plant, joins, operator "
      "events, fallbacks) and write the log, summary.json, snapshots and an animation.",
      fleetrhc::cli::RegisterSimulate);
  add("scenario", "Generate a holding-pattern scenario with random joins (YAML).",
      fleetrhc::cli::RegisterScenario);
  add("sweep", "Certify the separation for every condition of a sweep (wind speed and "
      "direction, any numeric config key): a table and a plot of r* (also under mpirun).",
      fleetrhc::cli::RegisterSweep);
  add("montecarlo", "Seeded closed-loop runs from random initial states of I(r) with random "
      "disturbances: the check of a (robust) certificate.", fleetrhc::cli::RegisterMonteCarlo);
  add("validate", "Read and validate a config, scenario or sweep file; print what it describes.",
      fleetrhc::cli::RegisterValidate);
  add("models", "List the built-in vehicle models with their states, inputs and bounds.",
      fleetrhc::cli::RegisterModels);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // Every rank parses the same arguments, so every rank ends here alike.
    const int code = ranks.worker() ? (e.get_exit_code() == 0 ? 0 : 2) : app.exit(e);
    if (code != 0 && !ranks.worker()) {
      const std::string hint = fleetrhc::cli::SuggestFor(app, argc, argv);
      if (!hint.empty()) std::cerr << "fleetrhc: " << hint << "\n";
    }
    fleetrhc::cli::StopRanks();
    return code == 0 ? 0 : 2;
  }
  int code = 2;
  for (const auto& [sub, run] : runners) {
    if (!sub->parsed()) continue;
    // Only the searches use the other ranks; for any other command they stand by.
    const std::string name = sub->get_name();
    const bool distributed = name == "psi" || name == "certify" || name == "sweep";
    code = ranks.worker() && !distributed ? 0 : Run(run);
  }
  fleetrhc::cli::StopRanks();
  return code;
}
