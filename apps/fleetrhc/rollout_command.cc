#include <cmath>
#include <cstdio>
#include <iostream>

#include "commands.h"
#include "fleetrhc/io/config.h"
#include "fleetrhc/io/json_io.h"
#include "fleetrhc/io/scenario.h"
#include "fleetrhc/io/sweep.h"
#include "fleetrhc/models/builtin_models.h"

namespace fleetrhc::cli {

namespace {
void PrintConfigSummary(const Config& c) {
  const Fleet& f = *c.fleet;
  std::printf("config: %s%s%s\n", c.source.c_str(), c.name.empty() ? "" : " — ",
              c.name.c_str());
  std::printf("fleet: %d vehicles, %d-D\n", f.size(), f.position_dim());
  for (int i = 0; i < f.size(); ++i) {
    std::printf("  %-12s %s\n", c.vehicle_names[i].c_str(), f.model(i).Name().c_str());
  }
  const TimeGrid& g = c.grid;
  std::printf("grid: T = %g s, N = %d, sigma = %g s, Delta = %g s, N_Delta = %d\n", g.horizon(),
              g.steps(), g.step(), g.sample_time(), g.sample_steps());
  const SafetySpec& s = c.problem.safety;
  std::printf("safety: rho_min = %g m, r = %g m, separation = %s, S: radius %g m\n", s.rho_min,
              s.r, ToString(s.separation).c_str(), s.terminal_set.radius);
  std::printf("cost: %s\n", ToString(c.problem.cost.type).c_str());
}
}  // namespace

Runner RegisterRollout(CLI::App& app) {
  struct Args {
    std::string config, zeta, controls, json, separation;
    double r = NAN;
    double tolerance = 1e-6;
    bool fail_on_violation = false;
  };
  auto args = std::make_shared<Args>();
  app.add_option("config", args->config, "Config file (YAML)")->required();
  app.add_option("--zeta", args->zeta, "Initial states: {\"states\": [[...], ...]} (JSON)")
      ->required();
  app.add_option("--controls", args->controls,
                 "Controls: {\"controls\": [[[a, delta], ...], ...]}, per vehicle, per step "
                 "k = 0..N-1 (JSON)")
      ->required();
  app.add_option("--json", args->json, "Write the report here (JSON)");
  app.add_option("--separation", args->separation,
                 "grid | continuous (default: the config's safety.separation)");
  CLI::Option* app_r = app.add_option(
      "--r", args->r, "Terminal separation r, m (default: ZETA.json's r, else the config's)");
  app.add_option("--tolerance", args->tolerance,
                 "A constraint g <= 0 counts as violated when g > tolerance (default 1e-6)");
  app.add_flag("--fail-on-violation", args->fail_on_violation,
               "Exit with code 3 when a constraint is violated");
  return [args, app_r]() {
    Config config = LoadConfig(args->config);
    if (!args->separation.empty() &&
        !FromString(args->separation, &config.problem.safety.separation)) {
      throw InputError("--separation: found '" + args->separation +
                       "': expected 'grid' or 'continuous'");
    }
    if (!(args->tolerance >= 0.0) || !std::isfinite(args->tolerance)) {
      throw InputError("--tolerance: found " + std::to_string(args->tolerance) +
                       ": expected a finite number >= 0");
    }
    const Fleet& fleet = *config.fleet;
    const InitialStates zeta = ParseInitialStates(ReadJsonFile(args->zeta), fleet, args->zeta);
    const Eigen::VectorXd u = ParseControls(ReadJsonFile(args->controls), fleet,
                                            config.grid.steps(), args->controls);
    const double r = ApplyTerminalSeparation(*app_r, args->r, zeta, args->zeta, args->separation, &config);
    CheckWritable(args->json, "--json");

    RolloutOptions options;
    options.control_sensitivities = false;
    FleetTrajectory trajectory(fleet, config.grid, options);
    trajectory.Compute(zeta.zeta, u);
    const nlohmann::json report =
        RolloutReport(trajectory, config.problem, config.vehicle_names, args->tolerance);

    std::printf("%d vehicles, N = %d, sigma = %g s, N_Delta = %d, r = %g m, rho_min = %g m\n",
                fleet.size(), config.grid.steps(), config.grid.step(),
                config.grid.sample_steps(), r, config.problem.safety.rho_min);
    if (!report["min_distance"].is_null()) {
      std::printf("min distance over [0, Delta]: %.4f m (grid points), %.4f m (continuous)\n",
                  report["min_distance_grid"].get<double>(),
                  report["min_distance_continuous"].get<double>());
      std::printf("binding (%s): vehicles %d and %d at step %d\n",
                  ToString(config.problem.safety.separation).c_str(),
                  report["binding_pair"][0].get<int>(), report["binding_pair"][1].get<int>(),
                  report["binding_step"].get<int>());
      double min_terminal = INFINITY;
      for (const auto& t : report["terminal_distances"]) {
        min_terminal = std::min(min_terminal, t["distance"].get<double>());
      }
      std::printf("min terminal distance at Delta: %.4f m\n", min_terminal);
    }
    const auto& violations = report["violations"];
    if (violations.empty()) {
      std::printf("violations: none\n");
    } else {
      std::printf("violations: %zu\n", violations.size());
      size_t shown = 0;
      for (const auto& v : violations) {
        if (++shown > 20) {
          std::printf("  ... (%zu more; see the JSON report)\n", violations.size() - 20);
          break;
        }
        std::printf("  %-40s by %.6g\n", v["constraint"].get<std::string>().c_str(),
                    v["value"].is_null() ? NAN : v["value"].get<double>());
      }
    }
    if (!args->json.empty()) WriteJsonFile(args->json, report);
    return (args->fail_on_violation && !violations.empty()) ? 3 : 0;
  };
}

Runner RegisterValidate(CLI::App& app) {
  auto config = std::make_shared<std::string>();
  app.add_option("config", *config, "Config file (YAML)")->required();
  return [config]() {
    switch (DetectInputKind(*config)) {
      case InputKind::kScenario: {
        const ScenarioFile file = LoadScenario(*config);
        PrintConfigSummary(file.config);
        const Scenario& s = file.scenario;
        int members = 0;
        for (const ScenarioVehicle& v : s.vehicles) members += v.member ? 1 : 0;
        std::printf("scenario: %s, %g s; %d members and %zu outside at t = 0, %zu operator "
                    "events, %zu injected faults (fleetrhc simulate)\n",
                    s.name.c_str(), s.duration, members, s.vehicles.size() - members,
                    s.events.size(), s.faults.size());
        break;
      }
      case InputKind::kSweep: {
        const SweepSpec sweep = LoadSweep(*config);
        size_t conditions = 1;
        std::string axes;
        for (const SweepAxis& a : sweep.axes) {
          conditions *= a.values.size();
          axes += (axes.empty() ? "" : " x ") + a.key + " (" + std::to_string(a.values.size()) + ")";
        }
        std::printf("sweep: %s over %s: %zu conditions on %s, certify r in [%g, %g] m by %g m "
                    "(fleetrhc sweep)\n",
                    sweep.source.c_str(), axes.c_str(), conditions, sweep.config_path.c_str(),
                    sweep.r_min, sweep.r_max, sweep.resolution);
        break;
      }
      case InputKind::kConfig:
        PrintConfigSummary(LoadConfig(*config));
        break;
    }
    std::printf("ok\n");
    return 0;
  };
}

Runner RegisterModels(CLI::App& /*app*/) {
  return []() {
    const std::vector<std::shared_ptr<VehicleModel>> models = {
        std::make_shared<UnicycleModel>(), std::make_shared<DoubleIntegrator2dModel>(),
        std::make_shared<DoubleIntegrator3dModel>(), std::make_shared<KinematicBicycleModel>(),
        std::make_shared<FixedWingModel>()};
    for (const auto& m : models) {
      auto join = [](const std::vector<std::string>& v) {
        std::string s;
        for (const auto& e : v) s += (s.empty() ? "" : ", ") + e;
        return s;
      };
      std::string bounds;
      for (const auto& b : m->StateBounds()) bounds += (bounds.empty() ? "" : ", ") + b.name;
      std::printf("%-22s state (%s); input (%s); state bounds: %s\n", m->Name().c_str(),
                  join(m->StateNames()).c_str(), join(m->InputNames()).c_str(),
                  bounds.empty() ? "none" : bounds.c_str());
    }
    std::printf("Parameters per model: see docs/config.md.\n");
    return 0;
  };
}

}  // namespace fleetrhc::cli
