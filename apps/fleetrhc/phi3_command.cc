#include <cmath>
#include <cstdio>

#include "commands.h"
#include "fleetrhc/io/config.h"
#include "fleetrhc/io/json_io.h"
#include "fleetrhc/safety/phi3.h"

namespace fleetrhc::cli {

Runner RegisterPhi3(CLI::App& app) {
  struct Args {
    std::string config, zeta, json, separation, backend = "polak-he";
    double r = NAN;
    int starts = 4;
    int candidates = 729;
  };
  auto args = std::make_shared<Args>();
  app.add_option("config", args->config, "Config file (YAML)")->required();
  app.add_option("--zeta", args->zeta, "Initial states: {\"r\": R, \"states\": [[...], ...]}")
      ->required();
  CLI::Option* app_r = app.add_option(
      "--r", args->r, "Terminal separation r, m (default: ZETA.json's r, else the config's "
                      "safety.r)");
  app.add_option("--backend", args->backend, "polak-he (default) | ipopt");
  app.add_option("--separation", args->separation,
                 "grid | continuous (default: the config's safety.separation)");
  app.add_option("--starts", args->starts, "Local solves from the best candidates (default 4)");
  app.add_option("--candidates", args->candidates,
                 "Candidate manoeuvres to rank (default 729)");
  app.add_option("--json", args->json, "Write the result here (JSON)");
  return [args, app_r]() {
    Config config = LoadConfig(args->config);
    Phi3Options options;
    if (!FromString(args->backend, &options.backend)) {
      throw InputError("--backend: found '" + args->backend + "': expected 'polak-he' or 'ipopt'");
    }
    if (!args->separation.empty() &&
        !FromString(args->separation, &config.problem.safety.separation)) {
      throw InputError("--separation: found '" + args->separation +
                       "': expected 'grid' or 'continuous'");
    }
    if (args->starts < 1) {
      throw InputError("--starts: found " + std::to_string(args->starts) + ": expected >= 1");
    }
    if (args->candidates < 1) {
      throw InputError("--candidates: found " + std::to_string(args->candidates) +
                       ": expected >= 1");
    }
    if (args->candidates > 1000000) {
      throw InputError("--candidates: found " + std::to_string(args->candidates) +
                       ": expected <= 1000000");
    }
    options.local_solves = args->starts;
    options.max_candidates = args->candidates;
    const Fleet& fleet = *config.fleet;
    if (fleet.size() < 2) {
      throw InputError(args->config + ": fleet: found " + std::to_string(fleet.size()) +
                       " vehicle: phi3 needs at least 2");
    }
    const InitialStates zeta = ParseInitialStates(ReadJsonFile(args->zeta), fleet, args->zeta);
    const double r = ApplyTerminalSeparation(*app_r, args->r, zeta, args->zeta, &config);
    // Under a disturbance bound zeta is a measured state (of InitialRegionOf) and phi3 the
    // robust one (PlanningSpec), as in psi.
    ProblemSpec domain = config.problem;
    const InitialRegion region = InitialRegionOf(config.problem, r);
    domain.safety.terminal_set = region.region;
    std::string error;
    if (!CheckInitialState(fleet, domain, zeta.zeta, region.separation, &error, nullptr)) {
      throw InputError(args->zeta + ": " + error);
    }
    CheckWritable(args->json);
    Phi3Solver solver(fleet, config.grid, PlanningSpec(config.problem, config.grid.sample_time()),
                      options);
    const Phi3Result result = solver.Solve(zeta.zeta);
    const DisturbanceBound& bound = config.problem.safety.disturbance;
    if (bound.active()) {
      const ProblemSpec planning = PlanningSpec(config.problem, config.grid.sample_time());
      std::printf("robust phi3 (docs/robust.md): e = %g m; rho_min + 2e = %g m over [0, Delta], "
                  "r + 2e = %g m at Delta, S shrunk to %g m\n",
                  bound.Deviation(config.grid.sample_time()), planning.safety.rho_min,
                  planning.safety.r, planning.safety.terminal_set.radius);
    }
    std::printf("phi3(r = %g m) = %.6f m^2 -> min distance %.4f m (%s separation), status %s%s\n",
                r, result.phi3, std::sqrt(result.phi3),
                ToString(config.problem.safety.separation).c_str(),
                ToString(result.status).c_str(), result.verified ? ", verified" : "");
    if (result.status != Phi3Status::kInfeasible) {
      std::printf("solution: %.4f m at grid points, %.4f m between samples\n",
                  result.min_distance_grid, result.min_distance_continuous);
    }
    std::printf("%s: %d candidates ranked, %zu local solves, spread %.3g m^2, %d iterations, "
                "%.3f s\n",
                ToString(options.backend).c_str(), result.candidates_ranked,
                result.starts.size(), result.spread, result.iterations, result.time_s);
    if (!result.message.empty()) std::printf("%s\n", result.message.c_str());
    if (!args->json.empty()) {
      WriteJsonFile(args->json, Phi3ResultToJson(fleet, config.grid.steps(), result,
                                                 options.backend,
                                                 config.problem.safety.separation));
    }
    return 0;
  };
}

}  // namespace fleetrhc::cli
