// fleetrhc simulate / scenario: closed-loop runs of Algorithm 2.1 and the scenario generator.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numeric>

#include "commands.h"
#include "fleetrhc/io/json_io.h"
#include "fleetrhc/io/scenario.h"
#include "fleetrhc/io/simulation_report.h"
#include "fleetrhc/viz/fleet_snapshot.h"
#include "fleetrhc/viz/replay.h"

namespace fleetrhc::cli {

namespace {

// The per-step log, one row per (step, vehicle), flushed each step so that a killed run
// keeps every finished step.
class StepLog {
 public:
  // The log is streamed (not replaced atomically) so that it grows with the run.
  StepLog(const std::string& path, const Config& config)
      : out_((CheckWritable(path, "--out"), path)), path_(path), config_(&config) {
    if (!out_) throw InputError("--out: cannot write '" + path + "'");
    const Fleet& f = *config.fleet;
    bool same = true;
    for (int i = 1; i < f.size(); ++i) same = same && f.model(i).Name() == f.model(0).Name();
    max_n_ = 0;
    max_m_ = 0;
    for (int i = 0; i < f.size(); ++i) {
      max_n_ = std::max(max_n_, f.state_dim(i));
      max_m_ = std::max(max_m_, f.input_dim(i));
    }
    out_ << "step,time_s,vehicle,role";
    for (int e = 0; e < max_n_; ++e) {
      out_ << "," << (same ? f.model(0).StateNames()[e] : "x" + std::to_string(e));
    }
    for (int e = 0; e < max_m_; ++e) {
      out_ << "," << (same ? f.model(0).InputNames()[e] : "u" + std::to_string(e));
    }
    out_ << ",measured_px,measured_py,source,solver_status,solve_s,iterations,fallback,"
            "predicted_min_distance_m,min_member_distance_m\n";
  }

  void Write(const StepRecord& s) {
    const Fleet& f = *config_->fleet;
    for (int i = 0; i < f.size(); ++i) {
      const bool member = s.roles[i] == Role::kMember;
      char buf[64];
      std::snprintf(buf, sizeof buf, "%d,%.3f,", s.step, s.time);
      out_ << buf << config_->vehicle_names[i] << "," << ToString(s.roles[i]);
      const auto x = s.true_state.segment(f.state_offset(i), f.state_dim(i));
      for (int e = 0; e < max_n_; ++e) out_ << "," << (e < x.size() ? Fmt(x(e)) : "");
      const auto u = s.applied_inputs.segment(f.control_offset(i, 1), f.input_dim(i));
      for (int e = 0; e < max_m_; ++e) out_ << "," << (e < u.size() ? Fmt(u(e)) : "");
      const Eigen::VectorXd p = f.PositionOf(s.measured_state, i);
      out_ << "," << Fmt(p(0)) << "," << Fmt(p(1));
      if (member) {
        const StepReport& r = s.report;
        out_ << "," << ToString(r.source) << "," << ToString(r.solver_status) << ","
             << Fmt(r.solve_time_s) << "," << r.iterations << "," << (r.fallback ? 1 : 0) << ","
             << Fmt(r.predicted_min_distance);
      } else {
        out_ << ",,,,,,";
      }
      out_ << "," << (std::isfinite(s.min_member_distance_at_sample)
                          ? Fmt(s.min_member_distance_at_sample)
                          : "")
           << "\n";
    }
    out_.flush();
    if (!out_) throw OutputError(path_ + ": cannot write the step log (e.g. the disk is full)");
  }

 private:
  static std::string Fmt(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", v);
    return buf;
  }
  std::ofstream out_;
  std::string path_;
  const Config* config_;
  int max_n_ = 0, max_m_ = 0;
};

RunTrace MakeRunTrace(const ScenarioFile& file, const SimulationResult& r) {
  const Config& c = file.config;
  const Fleet& f = *c.fleet;
  RunTrace t;
  t.names = c.vehicle_names;
  t.title = file.scenario.name;
  const int nv = f.size();
  t.positions.resize(nv);
  t.headings.resize(nv);
  t.roles.resize(nv);
  for (const TraceSample& s : r.trace) {
    t.times.push_back(s.time);
    for (int i = 0; i < nv; ++i) {
      const Eigen::VectorXd p = f.PositionOf(s.state, i);
      t.positions[i].emplace_back(p(0), p(1));
      t.roles[i].push_back(s.roles[i] == Role::kMember    ? VehicleRole::kMember
                           : s.roles[i] == Role::kManual ? VehicleRole::kManual
                                                         : VehicleRole::kOutsider);
    }
  }
  // Heading: the direction of travel between samples.
  for (int i = 0; i < nv; ++i) {
    const auto& p = t.positions[i];
    for (size_t s = 0; s < p.size(); ++s) {
      const size_t a = s + 1 < p.size() ? s : (s > 0 ? s - 1 : s);
      const size_t b = std::min(a + 1, p.size() - 1);
      const Eigen::Vector2d d = p[b] - p[a];
      t.headings[i].push_back(d.norm() > 0.0 ? std::atan2(d.y(), d.x())
                                             : (s > 0 ? t.headings[i].back() : 0.0));
    }
  }
  for (const StepRecord& s : r.steps) {
    t.plan_times.push_back(s.time);
    std::vector<std::vector<Eigen::Vector2d>> plan(nv);
    for (int i = 0; i < nv; ++i) {
      for (const Eigen::VectorXd& p : s.predicted_positions[i]) plan[i].emplace_back(p(0), p(1));
    }
    t.plans.push_back(std::move(plan));
  }
  const CostSpec& cost = c.problem.cost;
  if (cost.type == CostType::kFormation || cost.type == CostType::kJoinHolding) {
    t.circle_center = cost.type == CostType::kFormation ? Eigen::Vector2d::Zero()
                                                         : Eigen::Vector2d(cost.center(0), cost.center(1));
    t.circle_radius = cost.radius;
  } else if (c.problem.holding_pattern) {
    t.circle_center = Eigen::Vector2d(c.problem.holding_pattern->center(0),
                                      c.problem.holding_pattern->center(1));
    t.circle_radius = c.problem.holding_pattern->radius;
  }
  const TerminalSet& s = c.problem.safety.terminal_set;
  t.terminal_set_center = Eigen::Vector2d(s.center(0), s.center(1));
  t.terminal_set_radius = s.radius;
  t.rho_min = c.problem.safety.rho_min;
  return t;
}

std::string TimeLabel(double t) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06.1f", t);
  return buf;
}

}  // namespace

Runner RegisterSimulate(CLI::App& app) {
  struct Args {
    std::string scenario, out = "simulation", animation;
    double duration = NAN;
    std::vector<double> snapshots;
    bool quiet = false, fail_on_violation = false, no_figures = false;
  };
  auto args = std::make_shared<Args>();
  app.add_option("scenario", args->scenario, "Scenario file (YAML: a config plus `simulation`)")
      ->required();
  app.add_option("--out", args->out,
                 "Output directory: summary.json, steps.csv, snapshots, animation (default "
                 "./simulation)");
  app.add_option("--duration", args->duration, "Simulated time, s (default: the scenario's)");
  app.add_option("--snapshots", args->snapshots,
                 "Snapshot times, s (default: the scenario's output.snapshots)")
      ->delimiter(',');
  app.add_option("--animation", args->animation, "gif | mp4 | none (default: the scenario's)");
  app.add_flag("--no-figures", args->no_figures, "No snapshots and no animation");
  app.add_flag("--quiet", args->quiet, "No per-step lines on stderr");
  app.add_flag("--fail-on-violation", args->fail_on_violation,
               "Exit with code 3 when the fleet came closer than rho_min");
  CLI::Option* duration = app.get_option("--duration");
  return [args, duration]() {
    ScenarioFile file = LoadScenario(args->scenario);
    Scenario& scenario = file.scenario;
    if (duration->count() > 0) {
      const int dropped = SetScenarioDuration(
          &scenario, DurationOption(*duration, args->duration, scenario.duration),
          file.config.grid.sample_time());
      if (dropped > 0 && !args->quiet) {
        std::fprintf(stderr, "--duration %g s: %d events and faults after the end left out\n",
                     scenario.duration, dropped);
      }
    }
    const std::string snapshot_source =
        args->snapshots.empty() ? file.config.source + ": simulation.output.snapshots"
                                : "--snapshots";
    if (!args->snapshots.empty()) file.output.snapshot_times = args->snapshots;
    for (double t : file.output.snapshot_times) {
      if (!args->no_figures && !(t >= 0.0 && t <= scenario.duration)) {
        throw InputError(snapshot_source + ": found " + std::to_string(t) +
                         ": expected times in [0, duration = " + std::to_string(scenario.duration) +
                         "] s");
      }
    }
    {
      std::string error;
      if (!ValidateScenario(scenario, *file.config.fleet, file.config.grid, file.config.problem,
                            &error)) {
        throw InputError("--duration: " + error);
      }
    }
    if (!args->animation.empty()) {
      if (args->animation != "gif" && args->animation != "mp4" && args->animation != "none") {
        throw InputError("--animation: found '" + args->animation + "': expected gif, mp4 or none");
      }
      file.output.animation = args->animation;
    }
    const std::filesystem::path out = CreateOutputDirectory("--out", args->out);
    const std::string summary_path = (out / "summary.json").string();
    CheckWritable(summary_path, "--out");
    StepLog log((out / "steps.csv").string(), file.config);
    const Config& c = file.config;
    const int total = ScenarioSteps(scenario, c.grid.sample_time());
    // Without figures nothing needs the run's history: the records go to the log and the
    // summary, and memory stays flat however long the run.
    scenario.keep_history = !args->no_figures;
    SimulationSummary running(file);
    auto on_step = [&](const StepRecord& s) {
      log.Write(s);
      running.Add(s);
      if (!args->quiet) {
        const StepReport& r = s.report;
        std::fprintf(stderr, "step %4d/%d  t = %7.1f s  %-13s %-16s solve %6.1f ms  min %.2f m%s%s\n",
                     s.step + 1, total, s.time, ToString(r.source).c_str(),
                     ToString(r.solver_status).c_str(), 1e3 * r.solve_time_s,
                     r.predicted_min_distance, r.fallback ? "  FALLBACK: " : "",
                     r.fallback ? r.cause.c_str() : "");
        for (const std::string& n : s.notes) std::fprintf(stderr, "           %s\n", n.c_str());
      }
      // Keep summary.json current so a killed run leaves a truthful partial one (every 10
      // steps, every 100 in long runs: each rewrite summarises every finished step).
      if (s.step % (s.step < 1000 ? 10 : 100) == 9) {
        WriteJsonCheckpoint(summary_path, running.ToJson(nullptr));
      }
      return true;
    };
    SimulationResult result = RunSimulation(*c.fleet, c.grid, c.problem, scenario, on_step);
    const nlohmann::json summary = running.ToJson(&result);
    WriteJsonFile(summary_path, summary);

    std::printf("scenario: %s (%s)\n", scenario.name.c_str(), c.source.c_str());
    std::printf("steps: %d of Delta = %g s (%g s), wall time %.1f s\n", running.steps(),
                c.grid.sample_time(), running.steps() * c.grid.sample_time(), result.wall_time_s);
    std::printf("min separation (continuous plant trajectory): %.3f m (members %.3f m), rho_min = %g m\n",
                result.min_distance, result.min_distance_members, c.problem.safety.rho_min);
    std::printf("violations: %zu, solver failures: %d, fallbacks: %d\n", result.violations.size(),
                result.solver_failures, result.fallbacks);
    if (!args->no_figures) {
      const RunTrace trace = MakeRunTrace(file, result);
      const std::string replay = (out / "replay.html").string();
      nlohmann::json numbers = nlohmann::json::object();
      for (const char* key : {"scenario", "steps", "min_separation", "violations", "fallbacks",
                              "solver_failures", "rho_min", "r"}) {
        numbers[key] = summary.value(key, nlohmann::json());
      }
      WriteTextFile(replay, ReplayHtml(trace, numbers.dump()));
      std::printf("replay: %s (open in a browser)\n", replay.c_str());
      SnapshotOptions snap;
      snap.view = file.output.view;
      std::string error;
      for (double t : file.output.snapshot_times) {
        const std::string base = (out / ("snapshot_t" + TimeLabel(t))).string();
        if (!WriteSnapshot(trace, t, snap, base + ".svg", base + ".png", &error)) {
          throw OutputError(error);
        }
        std::printf("snapshot: %s.png (.svg)\n", base.c_str());
      }
      if (file.output.animation != "none") {
        AnimationOptions anim;
        anim.frame.view = file.output.view;
        // About 30 s of video whatever the run's length.
        anim.speedup = std::max(10.0, std::ceil(scenario.duration / 30.0));
        const std::string path = (out / ("animation." + file.output.animation)).string();
        if (WriteAnimation(trace, anim, path, &error)) {
          std::printf("animation: %s\n", path.c_str());
        } else {
          std::fprintf(stderr, "fleetrhc: warning: no animation: %s\n", error.c_str());
        }
      }
    }
    std::printf("summary: %s\n", summary_path.c_str());
    if (args->fail_on_violation && !result.violations.empty()) return 3;
    return 0;
  };
}

Runner RegisterScenario(CLI::App& app) {
  auto o = std::make_shared<HoldingScenarioOptions>();
  auto out = std::make_shared<std::string>();
  auto seed = std::make_shared<int64_t>(1);
  app.add_option("--vehicles", o->vehicles, "Drones in all (default 4)");
  app.add_option("--joins", o->joins,
                 "Joins over the run (default 1); beyond the drones outside, members leave "
                 "the pattern and fly them");
  app.add_option("--outside", o->outside,
                 "Drones outside S at t = 0 (default: every joiner if joins <= min(8, "
                 "vehicles - 1), else 1: members then leave one at a time to fly the later joins)");
  app.add_option("--duration", o->duration, "Simulated time, s (default 3600)");
  app.add_option("--first-join", o->first_join, "When the first joiner heads in, s (default 30)");
  app.add_option("--join-interval", o->join_interval,
                 "Between joins, s (default: the joins spread over the duration)");
  app.add_option("--override-at", o->override_at,
                 "An operator takes drone_0 for 5 Delta from this time, s (default none)");
  app.add_option("--hold-at", o->hold_at, "A hold of 3 Delta from this time, s (default none)");
  app.add_option("--override-every", o->override_every,
                 "Repeat the override every this many s (default 0: once)");
  app.add_option("--hold-every", o->hold_every, "Repeat the hold every this many s (default 0: once)");
  app.add_option("--r", o->r, "Separation at Delta, m (default 26: certified for the paper's 4 drones in S of radius 150 m; certify other fleets)");
  app.add_option("--formation-radius", o->formation_radius,
                 "r_hat of (55), m (default: 100, larger for big fleets)");
  app.add_option("--gust", o->gust,
                 "Each drone's unknown gust, at most this, m/s; planned for as the bound's g "
                 "(default 0; give the robust certificate's --r)");
  app.add_option("--position-noise", o->position_noise,
                 "Error of every measured position, at most this, m; the bound's eta (default 0)");
  app.add_option("--seed", *seed, "Seed of the random placement and faults (default 1)");
  app.add_option("--fault-rate", o->fault_rate,
                 "Fraction of steps whose solve is made to fail (seeded; default 0)");
  app.add_option("--timeout-rate", o->timeout_rate,
                 "Fraction of steps whose solve is made to time out (seeded; default 0)");
  app.add_option("--out", *out, "Write the scenario here (YAML, - for standard output)")->required();
  return [o, out, seed]() {
    if (*seed < 0) throw InputError("--seed: found " + std::to_string(*seed) + ": expected >= 0");
    o->seed = static_cast<uint64_t>(*seed);
    std::string error;
    if (!o->Validate(&error)) throw InputError("scenario: " + error);
    const std::string text = GenerateHoldingScenario(*o);
    ParseScenario(text, *out);  // what we write must read back
    CheckWritable(*out, "--out");  // "-": the YAML alone on standard output
    WriteTextFile(*out, text);
    std::printf("wrote %s\n", *out == "-" ? "the scenario to standard output" : out->c_str());
    return 0;
  };
}

}  // namespace fleetrhc::cli
