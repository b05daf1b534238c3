#include "fleetrhc/io/scenario.h"

#include <cmath>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <random>
#include <sstream>

#include "io/config_sections.h"
#include "io/yaml_reader.h"

namespace fleetrhc {

namespace {
using internal::YamlReader;

std::string Num(double v) {
  std::ostringstream out;
  out << std::setprecision(10) << v;
  return out.str();
}

// A member that leaves the holding pattern (GenerateHoldingScenario) is vectored out: a
// quarter turn away from the centre, straight out of S, a loiter of whole turns, a
// procedure turn back onto the straight leg's line; handed back outside S at its join time.
constexpr double kTurnOutRate = 0.3;    // rad/s
constexpr double kLoiterRate = 0.2;     // rad/s, at most
constexpr double kTurnBackRate = 0.5;   // rad/s, below the 30 deg/s bound
constexpr double kMinTimeAway = 180.0;  // s: room for all four legs in any S the generator makes

int VehicleIndex(const YamlReader& r, const std::string& key, const Config& config) {
  const std::string name = r.String(key);
  for (size_t i = 0; i < config.vehicle_names.size(); ++i) {
    if (config.vehicle_names[i] == name) return static_cast<int>(i);
  }
  std::string names;
  for (const auto& n : config.vehicle_names) names += (names.empty() ? "" : ", ") + n;
  r.FailKey(key, "found '" + name + "': expected a vehicle of the fleet (" + names + ")");
}

Eigen::VectorXd Vector(const YamlReader& r, const std::string& key, int size,
                       const std::string& what) {
  const std::vector<double> v = r.NumberList(key);
  if (static_cast<int>(v.size()) != size) {
    r.FailKey(key, "found " + std::to_string(v.size()) + " entries: expected " +
                       std::to_string(size) + " (" + what + ")");
  }
  return Eigen::Map<const Eigen::VectorXd>(v.data(), size);
}

std::string Joined(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

std::vector<InputCommand> Commands(const YamlReader& r, const std::string& key,
                                   const VehicleModel& model) {
  std::vector<InputCommand> out;
  for (const YamlReader& c : r.MapList(key)) {
    c.RequireOnlyKeys({"at", "input"});
    out.push_back({c.Number("at"),
                   Vector(c, "input", model.InputDim(), Joined(model.InputNames()))});
  }
  return out;
}

double PositiveNumber(const YamlReader& r, const std::string& key, double fallback) {
  const double v = r.Number(key, fallback);
  if (v <= 0.0) r.FailKey(key, "found " + Num(v) + ": expected a number > 0");
  return v;
}

void ParseVehicles(const YamlReader& sim, const Config& config, Scenario* s) {
  const Fleet& fleet = *config.fleet;
  s->vehicles.assign(fleet.size(), ScenarioVehicle{});
  std::vector<bool> seen(fleet.size(), false);
  for (const YamlReader& v : sim.MapList("vehicles")) {
    v.RequireOnlyKeys({"name", "state", "member", "joins", "path"});
    const int i = VehicleIndex(v, "name", config);
    if (seen[i]) v.FailKey("name", "vehicle '" + config.vehicle_names[i] + "' is listed twice");
    seen[i] = true;
    ScenarioVehicle& out = s->vehicles[i];
    const VehicleModel& model = fleet.model(i);
    out.initial_state = Vector(v, "state", model.StateDim(), Joined(model.StateNames()));
    out.member = v.Boolean("member", true);
    out.joins = v.Boolean("joins", true);
    if (v.Has("path")) {
      if (out.member) v.FailKey("path", "a member at t = 0 has no own path: expected member: false");
      out.path = Commands(v, "path", model);
    }
  }
  for (int i = 0; i < fleet.size(); ++i) {
    if (!seen[i]) {
      sim.FailKey("vehicles", "vehicle '" + config.vehicle_names[i] +
                                  "' has no entry: expected one per fleet vehicle");
    }
  }
}

void ParseEvents(const YamlReader& sim, const Config& config, Scenario* s) {
  if (!sim.Has("events")) return;
  for (const YamlReader& e : sim.MapList("events")) {
    OperatorEvent ev;
    const std::string type = e.String("type");
    if (type == "manual") {
      e.RequireOnlyKeys({"type", "vehicle", "start", "end", "commands"});
      ev.type = OperatorEvent::Type::kManual;
      ev.vehicle = VehicleIndex(e, "vehicle", config);
      ev.commands = Commands(e, "commands", config.fleet->model(ev.vehicle));
    } else if (type == "hold") {
      e.RequireOnlyKeys({"type", "start", "end"});
      ev.type = OperatorEvent::Type::kHold;
    } else {
      e.FailKey("type", "found '" + type + "': expected manual or hold");
    }
    ev.start = e.Number("start");
    ev.end = e.Number("end");
    if (ev.end <= ev.start) {
      e.FailKey("end", "found " + Num(ev.end) + ": expected a time after start = " +
                           Num(ev.start));
    }
    s->events.push_back(std::move(ev));
  }
}

void ParseController(const YamlReader& c, ControllerOptions* o) {
  c.RequireOnlyKeys({"solver", "time_budget_s", "fallback_budget_s", "max_iterations",
                     "optimality_tolerance", "feasibility_tolerance", "separation_margin",
                     "polish_fallback", "scale_variables", "pair_filter", "phi3_local_solves",
                     "phi3_max_combinations"});
  if (c.Has("solver")) {
    o->solver_name = c.String("solver");
    std::string error;
    if (MakeSolver(o->solver_name, &error) == nullptr) c.FailKey("solver", error);
  }
  o->fallback_budget_s = PositiveNumber(c, "fallback_budget_s", o->fallback_budget_s);
  o->scale_variables = c.Boolean("scale_variables", o->scale_variables);
  o->pair_filter = c.Boolean("pair_filter", o->pair_filter);
  o->separation_margin = c.NonNegative("separation_margin", o->separation_margin);
  o->time_budget_s = PositiveNumber(c, "time_budget_s", o->time_budget_s);
  if (c.Has("max_iterations")) {
    o->solver.max_iterations = c.Integer("max_iterations");
    if (o->solver.max_iterations < 1 || o->solver.max_iterations > 1000000) {
      c.FailKey("max_iterations", "found " + std::to_string(o->solver.max_iterations) +
                                      ": expected 1 to 1000000");
    }
    o->solver.max_evaluations = std::max(o->solver.max_evaluations,
                                         40 * o->solver.max_iterations);
  }
  o->solver.optimality_tolerance =
      PositiveNumber(c, "optimality_tolerance", o->solver.optimality_tolerance);
  o->feasibility_tolerance = c.NonNegative("feasibility_tolerance", o->feasibility_tolerance);
  o->polish_fallback = c.Boolean("polish_fallback", o->polish_fallback);
  if (c.Has("phi3_local_solves")) {
    o->phi3.local_solves = c.Integer("phi3_local_solves");
    if (o->phi3.local_solves < 1 || o->phi3.local_solves > 1000) {
      c.FailKey("phi3_local_solves", "found " + std::to_string(o->phi3.local_solves) +
                                         ": expected 1 to 1000");
    }
  }
  if (c.Has("phi3_max_combinations")) {
    o->phi3.max_combinations = c.Integer("phi3_max_combinations");
    if (o->phi3.max_combinations < 1 || o->phi3.max_combinations > 100000000) {
      c.FailKey("phi3_max_combinations", "found " + std::to_string(o->phi3.max_combinations) +
                                             ": expected 1 to 100000000");
    }
  }
}

void ParseSimulation(const YamlReader& sim, const Config& config, ScenarioFile* out) {
  sim.RequireOnlyKeys({"duration", "vehicles", "events", "faults", "disturbances", "plant",
                       "controller", "output"});
  Scenario& s = out->scenario;
  s.name = config.name;
  s.duration = PositiveNumber(sim, "duration", 0.0);
  ParseVehicles(sim, config, &s);
  ParseEvents(sim, config, &s);
  if (sim.Has("faults")) {
    for (const YamlReader& f : sim.MapList("faults")) {
      f.RequireOnlyKeys({"step", "kind"});
      FaultInjection fault;
      fault.step = f.Integer("step");
      if (fault.step < 0) f.FailKey("step", "found " + std::to_string(fault.step) + ": expected >= 0");
      const std::string kind = f.String("kind");
      if (!FromString(kind, &fault.fault) || fault.fault == InjectedFault::kNone) {
        f.FailKey("kind", "found '" + kind + "': expected fail or timeout");
      }
      s.faults.push_back(fault);
    }
  }
  const int d = config.fleet->position_dim();
  if (const auto dist = sim.OptionalMap("disturbances")) {
    dist->RequireOnlyKeys({"wind", "gust_std", "gust_max", "gust_period", "position_noise_std",
                           "position_noise_max",
                           "state_noise_std", "seed"});
    Disturbances& w = s.disturbances;
    if (dist->Has("wind")) w.wind = Vector(*dist, "wind", d, "m/s per axis");
    w.gust_std = dist->NonNegative("gust_std", 0.0);
    w.gust_period = PositiveNumber(*dist, "gust_period", w.gust_period);
    w.position_noise_std = dist->NonNegative("position_noise_std", 0.0);
    w.gust_max = dist->NonNegative("gust_max", 0.0);
    w.position_noise_max = dist->NonNegative("position_noise_max", 0.0);
    if (dist->Has("state_noise_std")) {
      const int n = config.fleet->state_dim(0);
      for (int i = 1; i < config.fleet->size(); ++i) {
        if (config.fleet->state_dim(i) != n) {
          dist->FailKey("state_noise_std", "the fleet mixes state dimensions: expected no "
                                           "state_noise_std (use position_noise_std)");
        }
      }
      w.state_noise_std = Vector(*dist, "state_noise_std", n, "one per state entry");
      if (w.state_noise_std.minCoeff() < 0.0) {
        dist->FailKey("state_noise_std", "expected standard deviations >= 0");
      }
    }
    if (dist->Has("seed")) {
      const double seed = dist->Number("seed");
      if (seed < 0 || seed != std::floor(seed) || seed > 9.007199254740992e15) {
        dist->FailKey("seed", "found " + Num(seed) + ": expected an integer >= 0");
      }
      w.seed = static_cast<uint64_t>(seed);
    }
  }
  if (const auto plant = sim.OptionalMap("plant")) {
    plant->RequireOnlyKeys({"substeps"});
    s.plant_substeps = plant->Integer("substeps");
    if (s.plant_substeps < 1 || s.plant_substeps > 1000) {
      plant->FailKey("substeps", "found " + std::to_string(s.plant_substeps) +
                                     ": expected 1 to 1000 RK4 steps per sigma");
    }
  }
  if (const auto c = sim.OptionalMap("controller")) ParseController(*c, &s.controller);
  if (const auto o = sim.OptionalMap("output")) {
    o->RequireOnlyKeys({"snapshots", "animation", "trace_step", "view"});
    out->output.snapshot_times = o->NumberList("snapshots", {});
    for (double t : out->output.snapshot_times) {
      if (t < 0.0 || t > s.duration) {
        o->FailKey("snapshots", "found " + Num(t) + ": expected times in [0, duration = " +
                                    Num(s.duration) + "] s");
      }
    }
    out->output.animation = o->String("animation", "gif");
    if (out->output.animation != "gif" && out->output.animation != "mp4" &&
        out->output.animation != "none") {
      o->FailKey("animation", "found '" + out->output.animation + "': expected gif, mp4 or none");
    }
    s.trace_step = PositiveNumber(*o, "trace_step", s.trace_step);
    if (o->Has("view")) {
      const Eigen::VectorXd v = Vector(*o, "view", 4, "x_min, x_max, y_min, y_max in m");
      if (!(v(0) < v(1) && v(2) < v(3))) {
        o->FailKey("view", "expected x_min < x_max and y_min < y_max");
      }
      out->output.view = Eigen::Vector4d(v(0), v(1), v(2), v(3));
    }
  }
  std::string error;
  if (!ValidateScenario(s, *config.fleet, config.grid, config.problem, &error)) {
    // The message starts with the key path below `simulation`.
    const std::string key = error.substr(0, error.find_first_of(".[: "));
    throw InputError(config.source + ":" + std::to_string(sim.LineOf(key) + 1) +
                     ": simulation." + error);
  }
}
}  // namespace

ScenarioFile ParseScenario(const std::string& text, const std::string& source) {
  ScenarioFile out;
  out.config.source = source;
  try {
    const YamlReader root = internal::ParseYamlRoot(text, source);
    std::vector<std::string> keys = internal::ConfigKeys();
    keys.push_back("simulation");
    root.RequireOnlyKeys(keys);
    internal::ParseConfigSections(root, &out.config);
    ParseSimulation(root.Map("simulation"), out.config, &out);
  } catch (const YAML::Exception& e) {
    throw InputError(source + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  return out;
}

ScenarioFile LoadScenario(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw InputError(path + ": cannot read the scenario file: expected an existing regular file");
  }
  std::ifstream in(path);
  std::stringstream buffer;
  buffer << in.rdbuf();
  if (!in) throw InputError(path + ": cannot read the scenario file");
  return ParseScenario(buffer.str(), path);
}

bool HoldingScenarioOptions::Validate(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error != nullptr) *error = m;
    return false;
  };
  if (vehicles < 2 || vehicles > 64) {
    return fail("vehicles = " + std::to_string(vehicles) + ": expected 2 to 64");
  }
  if (joins < 0 || joins > 100000) {
    return fail("joins = " + std::to_string(joins) + ": expected 0 to 100000");
  }
  const int out = OutsideAtStart();
  if (out < 0 || out > std::min(8, vehicles - 1) || out > joins) {
    return fail("outside = " + std::to_string(out) + ": expected 0 to min(8, vehicles - 1, joins) " +
                "(at least one member at t = 0)");
  }
  if (!(duration > 0.0 && duration <= 1e6)) {
    return fail("duration = " + Num(duration) + ": expected a time in (0, 1e6] s");
  }
  if (!(first_join >= 0.0) || !(join_interval >= 0.0)) {
    return fail("first_join and join_interval: expected times >= 0 s");
  }
  if (joins > out) {
    // Members leave to fly the later joins. One drone is away at a time, so that the paths
    // flown outside the controller never meet; one must be in the pattern besides drone_0;
    // and the time away, (outside - 1/2) intervals, must hold the flight out of S, a loiter
    // of at least one turn and the turn back in (kMinTimeAway).
    if (out != 1 || vehicles - out < 2) {
      return fail("joins = " + std::to_string(joins) + " with " + std::to_string(out) +
                  " outside of " + std::to_string(vehicles) + " vehicles: more joins than " +
                  "drones outside need exactly 1 outside (one away at a time) and 2 members " +
                  "(drone_0 never leaves)");
    }
    const double away = (out - 0.5) * JoinInterval();
    if (!(away >= kMinTimeAway)) {
      return fail("join_interval = " + Num(JoinInterval()) + " s with " + std::to_string(out) +
                  " outside: a member that leaves is away (outside - 1/2) intervals = " +
                  Num(away) + " s: expected at least " + Num(kMinTimeAway) + " s");
    }
  }
  // Each override lasts 5 Delta and is re-admitted after; each hold lasts 3 Delta.
  if (!(override_every == 0.0 || override_every >= 70.0) ||
      !(hold_every == 0.0 || hold_every >= 28.0)) {
    return fail("override_every = " + Num(override_every) + " s, hold_every = " +
                Num(hold_every) + " s: expected 0 (once) or at least 70 s and 28 s (10 and 4 " +
                "Delta: each one over before the next)");
  }
  if (!(gust >= 0.0 && gust <= 2.0)) return fail("gust = " + Num(gust) + ": expected 0 to 2 m/s");
  if (!(position_noise >= 0.0 && position_noise <= 5.0)) {
    return fail("position_noise = " + Num(position_noise) + ": expected 0 to 5 m");
  }
  if (!(r >= 4.0 && r <= 200.0)) return fail("r = " + Num(r) + ": expected 4 to 200 m");
  if (!(formation_radius >= 0.0)) return fail("formation_radius: expected >= 0 m");
  if (!(fault_rate >= 0.0 && fault_rate <= 1.0)) {
    return fail("fault_rate = " + Num(fault_rate) + ": expected a fraction of steps in [0, 1]");
  }
  if (!(timeout_rate >= 0.0 && timeout_rate <= 1.0 - fault_rate)) {
    return fail("timeout_rate = " + Num(timeout_rate) + ": expected a fraction in [0, 1 - " +
                "fault_rate] = [0, " + Num(1.0 - fault_rate) + "]");
  }
  return true;
}

int HoldingScenarioOptions::OutsideAtStart() const {
  if (outside >= 0) return outside;
  return joins <= std::min(8, vehicles - 1) ? joins : 1;
}

double HoldingScenarioOptions::JoinInterval() const {
  if (join_interval > 0.0 || joins == 0) return join_interval;
  return std::max(0.0, duration - first_join) / joins;
}

std::string GenerateHoldingScenario(const HoldingScenarioOptions& o) {
  std::string error;
  if (!o.Validate(&error)) throw std::invalid_argument(error);
  // The paper's drones (Sect. 5); the circle leaves each member at least 1.5 r of arc.
  const double v_min = 13.0, v_max = 16.0, yaw_max = 30.0 * M_PI / 180.0;
  const int outside = o.OutsideAtStart();
  const int members = o.vehicles - outside;
  const double interval = o.JoinInterval();
  const double r_hat = o.formation_radius > 0.0
                           ? o.formation_radius
                           : std::max(100.0, std::ceil(1.5 * o.vehicles * o.r / (2.0 * M_PI)));
  const double rho = r_hat + 50.0;  // S: room to manoeuvre around the circle
  const double delta = 7.0;
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const bool disturbed = o.gust > 0.0 || o.position_noise > 0.0;

  std::ostringstream y;
  y << "# Generated by `fleetrhc scenario`: " << o.vehicles << " drones, " << outside
    << " outside S at t = 0, " << o.joins << " joins, seed " << o.seed << ".\n";
  y << "name: holding_" << o.vehicles << "_join_" << o.joins << "_seed_" << o.seed << "\n";
  y << "fleet:\n  - model: unicycle\n    name: drone\n    count: " << o.vehicles
    << "\n    v_min: " << v_min << "\n    v_max: " << v_max
    << "\n    accel_max: 0.5\n    yaw_rate_max_deg_s: 30\n";
  y << "grid:\n  horizon: 7.0\n  steps: 35\n  sample_time: 7.0\n  integrator: rk4\n";
  y << "safety:\n  rho_min: 4.0\n  r: " << Num(o.r)
    << "\n  separation: continuous\n  terminal_set:\n    radius: " << Num(rho) << "\n";
  if (disturbed) {
    // The bound the controller plans for; epsilon: the chord of a turn between grid points,
    // v_max sigma^2 delta_max / 8 = 0.042 m.
    y << "  disturbance:\n    position_error: " << Num(o.position_noise)
      << "\n    gust: " << Num(o.gust) << "\n    model_error: 0.05\n";
  }
  y << "cost:\n  type: formation\n  radius: " << Num(r_hat) << "\n";
  y << "simulation:\n  duration: " << Num(o.duration) << "\n  vehicles:\n";
  const double phase = 2.0 * M_PI * unit(rng);
  for (int i = 0; i < members; ++i) {
    const double a = phase + 2.0 * M_PI * i / members;
    const double speed = 13.5 + 2.0 * unit(rng);
    y << "    - name: drone_" << i << "\n      state: [" << Num(r_hat * std::cos(a)) << ", "
      << Num(r_hat * std::sin(a)) << ", " << Num(speed) << ", " << Num(a + M_PI / 2.0) << "]\n";
  }
  // Joiners loiter outside S on a circle through their start, for a whole number of turns
  // (back at the start, facing the centre), then fly straight in.
  const double bearing0 = 2.0 * M_PI * unit(rng);
  for (int j = 0; j < outside; ++j) {
    const int i = members + j;
    const double bearing = bearing0 + 2.0 * M_PI * j / std::max(1, outside) + 0.2 * unit(rng);
    const double speed = 13.5 + 2.0 * unit(rng);
    const double t_in = o.first_join + j * interval;
    const int turns = static_cast<int>(std::floor(t_in * kLoiterRate / (2.0 * M_PI)));
    const double omega = turns > 0 ? 2.0 * M_PI * turns / t_in : 0.0;
    const double loiter_radius = turns > 0 ? speed / omega : 0.0;
    // Far enough that the loiter circle stays 20 m outside S.
    double dist = rho + 20.0;
    while (std::hypot(dist, loiter_radius) - loiter_radius < rho + 20.0) dist += 5.0;
    y << "    - name: drone_" << i << "\n      state: [" << Num(dist * std::cos(bearing)) << ", "
      << Num(dist * std::sin(bearing)) << ", " << Num(speed) << ", " << Num(bearing + M_PI)
      << "]\n      member: false\n      path:\n";
    if (turns > 0 && omega <= yaw_max) {
      y << "        - {at: 0.0, input: [0.0, " << Num(omega) << "]}\n";
      y << "        - {at: " << Num(t_in) << ", input: [0.0, 0.0]}\n";
    } else {
      y << "        - {at: 0.0, input: [0.0, 0.0]}\n";
    }
  }
  if (disturbed) {
    y << "  disturbances:\n    gust_max: " << Num(o.gust)
      << "\n    gust_period: 1.0\n    position_noise_max: " << Num(o.position_noise)
      << "\n    seed: " << o.seed << "\n";
  }
  bool events = false;
  auto begin_events = [&]() {
    if (!events) y << "  events:\n";
    events = true;
  };
  // The operator's interventions, once or every override_every / hold_every seconds.
  auto times = [&](double first, double every) {
    std::vector<double> t;
    for (double at = first; at >= 0.0 && at < o.duration; at += every) {
      t.push_back(delta * std::round(at / delta));
      if (!(every > 0.0)) break;
    }
    return t;
  };
  for (double t0 : times(o.override_at, o.override_every)) {
    begin_events();
    // The operator turns drone_0 tightly inwards, then back onto a wide orbit (held after
    // the hand-back until it is re-admitted).
    y << "    - type: manual\n      vehicle: drone_0\n      start: " << Num(t0)
      << "\n      end: " << Num(t0 + 5 * delta) << "\n      commands:\n"
      << "        - {at: " << Num(t0) << ", input: [0.0, 0.25]}\n"
      << "        - {at: " << Num(t0 + 2 * delta) << ", input: [0.0, 0.14]}\n";
  }
  for (double t0 : times(o.hold_at, o.hold_every)) {
    begin_events();
    y << "    - type: hold\n      start: " << Num(t0) << "\n      end: " << Num(t0 + 3 * delta)
      << "\n";
  }
  // Joins beyond the drones outside: the member longest in the pattern leaves half an
  // interval after join d and flies join d + outside. Its commands are relative to wherever
  // the controller left it; the legs assume only that it is within 30 m of the circle.
  std::deque<int> pattern;  // members by time in the pattern, drone_0 never leaves
  for (int i = 1; i < members; ++i) pattern.push_back(i);
  std::vector<int> flown_by(o.joins, -1);
  for (int j = 0; j < outside; ++j) flown_by[j] = members + j;
  int next_in = 0;  // joins that have happened by the departure being planned
  for (int d = 0; d + outside < o.joins; ++d) {
    const int j = d + outside;
    const double t_out = delta * std::ceil((o.first_join + d * interval + 0.5 * interval) / delta);
    const double t_back = delta * std::round((o.first_join + j * interval) / delta);
    if (t_out >= o.duration) break;
    for (; next_in <= d; ++next_in) pattern.push_back(flown_by[next_in]);
    const int i = pattern.front();
    pattern.pop_front();
    flown_by[j] = i;
    // Legs: a quarter turn out at kTurnOutRate; straight until a loiter circle of radius at
    // most v_max / (kLoiterRate / 2) is 20 m outside S; whole turns; a procedure turn (90
    // degrees right, 270 left at kTurnBackRate: for any speed it ends on the straight leg's
    // line, reversed), so the drone flies back towards where it left S whatever its heading
    // when it left.
    // Durations (s): the quarter turn out, and the procedure turn (360 degrees in all).
    const double quarter = 0.5 * M_PI / kTurnOutRate;
    const double procedure_turn = 2.0 * M_PI / kTurnBackRate;
    const double loiter_radius_max = v_max / (0.5 * kLoiterRate);
    double reach = rho + 20.0;
    while (std::hypot(reach, loiter_radius_max) - loiter_radius_max < rho + 20.0) reach += 5.0;
    const double straight = (reach - (r_hat - 30.0)) / v_min;
    const double loiter = t_back - t_out - quarter - straight - procedure_turn;
    const int turns = static_cast<int>(std::floor(loiter * kLoiterRate / (2.0 * M_PI)));
    if (turns < 1) {
      throw std::logic_error("GenerateHoldingScenario: a member away for " +
                             Num(t_back - t_out) + " s has no time to loiter (Validate)");
    }
    const double omega = 2.0 * M_PI * turns / loiter;  // in [kLoiterRate / 2, kLoiterRate]
    const double t1 = t_out + quarter, t2 = t1 + straight, t3 = t2 + loiter;
    begin_events();
    y << "    - type: manual  # drone_" << i << " leaves the pattern; join " << j << "\n"
      << "      vehicle: drone_" << i << "\n      start: " << Num(t_out)
      << "\n      end: " << Num(t_back) << "\n      commands:\n"
      << "        - {at: " << Num(t_out) << ", input: [0.0, " << Num(-kTurnOutRate) << "]}\n"
      << "        - {at: " << Num(t1) << ", input: [0.0, 0.0]}\n"
      << "        - {at: " << Num(t2) << ", input: [0.0, " << Num(omega) << "]}\n"
      << "        - {at: " << Num(t3) << ", input: [0.0, " << Num(-kTurnBackRate) << "]}\n"
      << "        - {at: " << Num(t3 + 0.25 * procedure_turn) << ", input: [0.0, " << Num(kTurnBackRate)
      << "]}\n"
      << "        - {at: " << Num(t3 + procedure_turn) << ", input: [0.0, 0.0]}\n";
  }
  if (o.fault_rate > 0.0 || o.timeout_rate > 0.0) {
    std::mt19937_64 faults(o.seed ^ 0x9e3779b97f4a7c15ULL);  // a stream of their own
    const int steps = static_cast<int>(std::ceil(o.duration / delta - 1e-9));
    bool any = false;
    for (int k = 0; k < steps; ++k) {
      const double u = unit(faults);
      const char* kind = u < o.fault_rate                    ? "fail"
                         : u < o.fault_rate + o.timeout_rate ? "timeout"
                                                             : nullptr;
      if (kind == nullptr) continue;
      if (!any) y << "  faults:\n";
      any = true;
      y << "    - {step: " << k << ", kind: " << kind << "}\n";
    }
  }
  // The chord of a turn between samples: 2 x v_max sigma^2 delta_max / 8 = 0.084 m.
  y << "  controller:\n    separation_margin: 0.1\n";
  y << "  output:\n    animation: gif\n";
  return y.str();
}

}  // namespace fleetrhc
