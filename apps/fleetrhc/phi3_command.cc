#include <cmath>
#include <cstdio>
#include <filesystem>

#include "commands.h"
#include "fleetrhc/io/config.h"
#include "fleetrhc/io/json_io.h"
#include "fleetrhc/safety/phi3.h"
#include "fleetrhc/viz/replay.h"

namespace fleetrhc::cli {

Runner RegisterPhi3(CLI::App& app) {
  struct Args {
    std::string config, zeta, json, out, separation, backend = "polak-he";
    double r = NAN;
    int starts = -1, random_starts = -1;  // -1: not given
    int combinations = Phi3Options{}.max_combinations;
    bool no_bound = false;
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
  app.add_option("--starts", args->starts,
                 "Exactly N local solves from the best distinct combinations of evasive "
                 "manoeuvres, and a converging cluster's two roundabouts (default: adaptive, at "
                 "most 6 and the roundabouts, stopping once a bound is met or two distinct "
                 "starts agree)");
  app.add_option("--random-starts", args->random_starts,
                 "Instead: N local solves from seeded random piecewise-constant controls (a start "
                 "family independent of the structured one)");
  app.add_flag("--no-bound", args->no_bound,
               "Skip the relaxation's branch and bound (status optimal then needs the a-priori "
               "bound)");
  app.add_option("--combinations", args->combinations,
                 "Nodes of the combination search that picks the starts (default 30000)");
  app.add_option("--json", args->json, "Write the result here (JSON)");
  app.add_option("--out", args->out,
                 "Directory for phi3.html: the interactive replay of the solution");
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
    if (args->starts != -1 && (args->starts < 1 || args->starts > 10000)) {
      throw InputError("--starts: found " + std::to_string(args->starts) +
                       ": expected 1 to 10000");
    }
    if (args->combinations < 1 || args->combinations > 100000000) {
      throw InputError("--combinations: found " + std::to_string(args->combinations) +
                       ": expected 1 to 100000000");
    }
    if (args->random_starts != -1 && (args->random_starts < 1 || args->random_starts > 10000)) {
      throw InputError("--random-starts: found " + std::to_string(args->random_starts) +
                       ": expected 1 to 10000");
    }
    if (args->starts > 0 && args->random_starts > 0) {
      throw InputError("--starts and --random-starts: expected at most one");
    }
    if (args->starts > 0) {
      options.local_solves = args->starts;
      options.adaptive = false;
    }
    if (args->random_starts > 0) {
      options.starts = Phi3Starts::kRandom;
      options.local_solves = args->random_starts;
      options.adaptive = false;
    }
    options.prove = !args->no_bound;
    options.max_combinations = args->combinations;
    const Fleet& fleet = *config.fleet;
    if (fleet.size() < 2) {
      throw InputError(args->config + ": fleet: found " + std::to_string(fleet.size()) +
                       " vehicle: phi3 needs at least 2");
    }
    const InitialStates zeta = ParseInitialStates(ReadJsonFile(args->zeta), fleet, args->zeta);
    const double r = ApplyTerminalSeparation(*app_r, args->r, zeta, args->zeta, args->separation, &config);
    // Under a disturbance bound zeta is a measured state (of InitialRegionOf) and phi3 the
    // robust one (PlanningSpec), as in psi.
    std::string error;
    if (!CheckInitialState(fleet, InitialRegionOf(config.problem, r), zeta.zeta, &error, nullptr)) {
      throw InputError(args->zeta + ": " + error);
    }
    CheckWritable(args->json, "--json");
    const std::filesystem::path out =
        args->out.empty() ? std::filesystem::path() : CreateOutputDirectory("--out", args->out);
    const PlanningSpec planning(config.problem, config.grid.sample_time());
    Phi3Solver solver(fleet, config.grid, planning, options);
    const Phi3Result result = solver.Solve(zeta.zeta);
    const DisturbanceBound& bound = config.problem.safety.disturbance;
    if (bound.active()) {
      const ProblemSpec& planned = planning.problem();
      std::printf("robust phi3 (docs/robust.md): e = %g m; rho_min + 2e = %g m over [0, Delta], "
                  "r + 2e = %g m at Delta, S shrunk to %g m\n",
                  bound.Deviation(config.grid.sample_time()), planned.safety.rho_min,
                  planned.safety.r, planned.safety.terminal_set.radius);
    }
    std::printf("phi3(r = %g m) = %.6f m^2 -> min distance %.4f m (%s separation), status %s%s\n",
                r, result.phi3, std::sqrt(result.phi3),
                ToString(config.problem.safety.separation).c_str(),
                ToString(result.status).c_str(), result.verified ? ", verified" : "");
    if (result.status != Phi3Status::kInfeasible) {
      std::printf("solution: %.4f m at grid points, %.4f m between samples\n",
                  result.min_distance_grid, result.min_distance_continuous);
    }
    if (std::isfinite(result.upper_bound)) {
      std::printf("upper bound: %.6f m^2 (%s), gap %.3g\n", result.upper_bound,
                  result.bound.method.c_str(), result.gap);
    } else {
      std::printf("upper bound: none proven\n");
    }
    std::printf("%s: %d combinations searched, %zu local solves, %d distinct local maxima, "
                "spread %.3g m^2, %d iterations, %.3f s\n",
                ToString(options.backend).c_str(), result.combinations, result.starts.size(),
                result.distinct_maxima, result.spread, result.iterations, result.time_s);
    if (!result.message.empty()) std::printf("%s\n", result.message.c_str());
    const nlohmann::json doc = Phi3ResultToJson(fleet, config.grid.steps(), result,
                                                options.backend, config.problem.safety.separation);
    if (!args->json.empty()) WriteJsonFile(args->json, doc);
    if (!args->out.empty() && result.controls.size() > 0) {
      FleetTrajectory trajectory(fleet, config.grid, RolloutOptions{false, false, -1});
      trajectory.Compute(zeta.zeta, result.controls);
      char title[96];
      std::snprintf(title, sizeof title, ": phi3 at r = %g m", r);
      nlohmann::json numbers = nlohmann::json::object();
      for (const char* key : {"phi3", "min_distance", "min_distance_grid",
                              "min_distance_continuous", "status", "upper_bound", "gap"}) {
        numbers[key] = doc.value(key, nlohmann::json());
      }
      numbers["r"] = r;
      const std::string replay = (out / "phi3.html").string();
      WriteTextFile(replay, ReplayHtml(RolloutTrace(config, trajectory, config.name + title),
                                       numbers.dump()));
      std::printf("replay: %s\n", replay.c_str());
    }
    return 0;
  };
}

}  // namespace fleetrhc::cli
