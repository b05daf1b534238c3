// fleetrhc montecarlo: seeded closed-loop runs of a scenario from random initial states of
// I(r) with random disturbances, to check a (robust) certificate (docs/robust.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <mutex>
#include <sstream>

#include "commands.h"
#include "fleetrhc/common/parallel_for.h"
#include "fleetrhc/io/json_io.h"
#include "fleetrhc/io/scenario.h"
#include "fleetrhc/safety/initial_state_sampler.h"

namespace fleetrhc::cli {

namespace {

struct RunOutcome {
  int run = 0;
  uint64_t disturbance_seed = 0;
  Eigen::VectorXd initial_state;  // the true zeta of I(r) the run started from
  double min_distance = 0.0;  // m, continuous plant trajectory, all pairs
  int violations = 0, solver_failures = 0, fallbacks = 0, steps = 0;
  std::map<std::string, int> plan_sources;  // steps flown by each source of plan
  double median_solve_s = 0.0;
};

}  // namespace

Runner RegisterMonteCarlo(CLI::App& app) {
  struct Args {
    std::string scenario, out = "montecarlo";
    int runs = 100;
    int64_t seed = 1;
    int threads = 0;
    double duration = NAN;
    bool quiet = false;
  };
  auto args = std::make_shared<Args>();
  app.add_option("scenario", args->scenario,
                 "Scenario file: every vehicle a member; its states are replaced by random "
                 "vectors of I(r)")
      ->required();
  app.add_option("--runs", args->runs, "Closed-loop runs (default 100, at most 1000000)");
  app.add_option("--seed", args->seed,
                 "Seed of the initial states and of each run's disturbances (default 1)");
  app.add_option("--threads", args->threads, "Runs at a time (default: all cores)");
  app.add_option("--duration", args->duration, "Simulated time per run, s (default: the scenario's)");
  app.add_option("--out", args->out, "Output directory: montecarlo.csv, montecarlo.json");
  app.add_flag("--quiet", args->quiet, "No per-run lines on stderr");
  CLI::Option* duration = app.get_option("--duration");
  return [args, duration]() {
    ScenarioFile file = LoadScenario(args->scenario);
    const Config& c = file.config;
    Scenario& base = file.scenario;
    if (args->runs < 1 || args->runs > 1000000) {
      throw InputError("--runs: found " + std::to_string(args->runs) + ": expected 1 to 1000000");
    }
    if (args->seed < 0 || args->seed > 1000000000000LL) {
      throw InputError("--seed: found " + std::to_string(args->seed) + ": expected 0 to 1e12");
    }
    if (args->threads < 0 || args->threads > 1024) {
      throw InputError("--threads: found " + std::to_string(args->threads) +
                       ": expected 0 (all cores) to 1024");
    }
    if (duration->count() > 0) {
      SetScenarioDuration(&base, DurationOption(*duration, args->duration, base.duration),
                          c.grid.sample_time());
    }
    // The wall-clock budgets bound a real controller's step; here they would make a run depend
    // on the machine's load and the number of runs at a time. The iteration caps still hold.
    base.controller.time_budget_s = 3600.0;
    base.controller.fallback_budget_s = 3600.0;
    for (size_t i = 0; i < base.vehicles.size(); ++i) {
      if (!base.vehicles[i].member) {
        throw InputError(c.source + ": simulation.vehicles[" + std::to_string(i) +
                         "]: found member: false: expected every vehicle a member (the runs "
                         "start from random vectors of I(r))");
      }
    }
    {
      std::string error;
      if (!ValidateScenario(base, *c.fleet, c.grid, c.problem, &error)) {
        throw InputError(args->scenario + ": " + error);
      }
    }
    const std::filesystem::path out = CreateOutputDirectory("--out", args->out);
    const std::string json_path = (out / "montecarlo.json").string();
    CheckWritable(json_path, "--out");
    const std::string csv_path = (out / "montecarlo.csv").string();
    CheckWritable(csv_path, "--out");
    CsvTable csv(csv_path,
                 "run,disturbance_seed,min_separation_m,violations,solver_failures,fallbacks,"
                 "steps,median_solve_s\n");

    // The true initial states: I(r) itself (the nominal region, whatever the bound).
    ProblemSpec nominal = c.problem;
    nominal.safety.disturbance = DisturbanceBound{};
    const InitialStateSampler sampler(*c.fleet, nominal, c.problem.safety.r,
                                      static_cast<uint64_t>(args->seed));
    const int runs = args->runs;
    const int threads = std::min(runs, args->threads > 0 ? args->threads : HardwareThreads());
    std::vector<RunOutcome> outcomes(runs);
    std::vector<bool> done(runs, false);
    std::mutex mutex;
    ParallelFor(runs, threads, [&](int k, int) {
      Scenario scenario = base;
      Eigen::VectorXd zeta;
      if (!sampler.Sample(static_cast<uint64_t>(k), &zeta)) {
        throw InputError(c.source + ": no vector of I(r) for r = " +
                         std::to_string(c.problem.safety.r) + " m could be drawn: " +
                         sampler.Diagnose());
      }
      for (int i = 0; i < c.fleet->size(); ++i) {
        scenario.vehicles[i].initial_state = zeta.segment(c.fleet->state_offset(i), c.fleet->state_dim(i));
      }
      RunOutcome o;
      o.run = k;
      o.initial_state = zeta;
      // Run k's disturbances: seed x 10^6 + k (the plant hashes it). With its initial state
      // (per_run in the JSON) a run replays alone through `simulate`.
      o.disturbance_seed = static_cast<uint64_t>(args->seed) * 1000000ULL + static_cast<uint64_t>(k);
      scenario.disturbances.seed = o.disturbance_seed;
      const SimulationResult r = RunSimulation(*c.fleet, c.grid, c.problem, scenario);
      o.min_distance = r.min_distance;
      o.violations = static_cast<int>(r.violations.size());
      o.solver_failures = r.solver_failures;
      o.fallbacks = r.fallbacks;
      o.steps = static_cast<int>(r.steps.size());
      std::vector<double> solves;
      for (const StepRecord& s : r.steps) {
        solves.push_back(s.report.solve_time_s);
        ++o.plan_sources[ToString(s.report.source)];
      }
      o.median_solve_s = Quantile(solves, 0.5);
      std::lock_guard<std::mutex> lock(mutex);
      outcomes[k] = o;
      done[k] = true;
      // Rows as runs finish (a killed job keeps them), in the order of `run`.
      std::ostringstream row;
      row << o.run << "," << o.disturbance_seed << "," << o.min_distance << "," << o.violations
          << "," << o.solver_failures << "," << o.fallbacks << "," << o.steps << ","
          << o.median_solve_s << "\n";
      csv.Add(k, row.str());
      if (!args->quiet) {
        std::fprintf(stderr, "run %4d: min separation %.3f m, %d violations, %d fallbacks\n",
                     k, o.min_distance, o.violations, o.fallbacks);
      }
    });

    int violations = 0, with_violation = 0, failures = 0, fallbacks = 0;
    std::map<std::string, int> sources;
    double min_distance = std::numeric_limits<double>::infinity();
    int worst_run = -1;
    for (const RunOutcome& o : outcomes) {
      violations += o.violations;
      with_violation += o.violations > 0;
      failures += o.solver_failures;
      fallbacks += o.fallbacks;
      for (const auto& [source, count] : o.plan_sources) sources[source] += count;
      if (o.min_distance < min_distance) {
        min_distance = o.min_distance;
        worst_run = o.run;
      }
    }
    const DisturbanceBound& b = c.problem.safety.disturbance;
    const Disturbances& d = base.disturbances;
    // Inside the bound: only bounded gusts and position errors, within the certificate's.
    // A plant-only wind is unknown to the controller: it counts against the gust bound.
    const double wind = d.wind.size() > 0 ? d.wind.norm() : 0.0;
    const bool inside = d.gust_std == 0.0 && d.position_noise_std == 0.0 &&
                        (d.state_noise_std.size() == 0 || d.state_noise_std.maxCoeff() == 0.0) &&
                        wind + d.gust_max <= b.gust && d.position_noise_max <= b.position_error;
    nlohmann::json per_run = nlohmann::json::array();
    for (const RunOutcome& o : outcomes) {
      nlohmann::json states = nlohmann::json::array();
      for (int i = 0; i < c.fleet->size(); ++i) {
        const Eigen::VectorXd x = o.initial_state.segment(c.fleet->state_offset(i), c.fleet->state_dim(i));
        states.push_back(std::vector<double>(x.data(), x.data() + x.size()));
      }
      per_run.push_back({{"run", o.run},
                         {"disturbance_seed", o.disturbance_seed},
                         {"initial_state", states},
                         {"min_separation", o.min_distance},
                         {"violations", o.violations},
                         {"fallbacks", o.fallbacks}});
    }
    nlohmann::json doc = {
        {"scenario", args->scenario},
        {"runs", runs},
        {"seed", args->seed},
        {"r", c.problem.safety.r},
        {"rho_min", c.problem.safety.rho_min},
        {"bound", {{"position_error", b.position_error},
                   {"gust", b.gust},
                   {"model_error", b.model_error},
                   {"deviation", b.Deviation(c.grid.sample_time())}}},
        {"disturbances", {{"wind", wind},
                          {"gust_max", d.gust_max},
                          {"gust_period", d.gust_period},
                          {"position_noise_max", d.position_noise_max},
                          {"gust_std", d.gust_std},
                          {"position_noise_std", d.position_noise_std}}},
        {"inside_bound", inside},
        {"violations", violations},
        {"runs_with_violation", with_violation},
        {"solver_failures", failures},
        {"fallbacks", fallbacks},
        {"plan_sources", sources},
        {"min_separation", min_distance},
        {"worst_run", worst_run},
        {"per_run", per_run},
        {"software", std::string("fleetrhc ") + FLEETRHC_VERSION}};
    csv.Write();
    WriteJsonFile(json_path, doc);
    std::printf("%d runs of %s: %d violations (%d runs), min separation %.3f m (run %d), "
                "rho_min = %g m; %d solver failures, %d fallbacks; disturbances %s the bound\n",
                runs, base.name.c_str(), violations, with_violation, min_distance, worst_run,
                c.problem.safety.rho_min, failures, fallbacks, inside ? "inside" : "OUTSIDE");
    std::printf("table: %s; summary: %s\n", (out / "montecarlo.csv").string().c_str(),
                json_path.c_str());
    return violations > 0 ? 3 : 0;
  };
}

}  // namespace fleetrhc::cli
