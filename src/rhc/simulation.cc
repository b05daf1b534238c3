#include "fleetrhc/rhc/simulation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "fleetrhc/discretization/rollout.h"

namespace fleetrhc {

namespace {
std::string Num(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

// Time comparisons on multiples of sigma tolerate rounding.
constexpr double kTimeEps = 1e-9;

bool InsideBounds(const VehicleModel& model, const Eigen::VectorXd& x, std::string* why) {
  const std::vector<StateBound> bounds = model.StateBounds();
  for (size_t b = 0; b < bounds.size(); ++b) {
    const double s = model.EvaluateStateBound(static_cast<int>(b), x, nullptr);
    if (!(s >= bounds[b].lower - 1e-9 && s <= bounds[b].upper + 1e-9)) {
      if (why != nullptr) {
        *why = bounds[b].name + " " + Num(s) + " outside [" + Num(bounds[b].lower) + ", " +
               Num(bounds[b].upper) + "]";
      }
      return false;
    }
  }
  return true;
}

bool InsideS(const Fleet& fleet, const ProblemSpec& spec, const Eigen::VectorXd& zeta, int i,
             std::string* why) {
  const Eigen::VectorXd p = fleet.PositionOf(zeta, i);
  const double d = (p - spec.safety.terminal_set.center).norm();
  if (!(d <= spec.safety.terminal_set.radius)) {
    if (why != nullptr) {
      *why = "position " + Num(d) + " m from the centre of S, radius " +
             Num(spec.safety.terminal_set.radius) + " m";
    }
    return false;
  }
  return InsideBounds(fleet.model(i), zeta.segment(fleet.state_offset(i), fleet.state_dim(i)),
                      why);
}

bool ValidCommands(const std::vector<InputCommand>& commands, const VehicleModel& model,
                   const std::string& where, std::string* error) {
  double last = -std::numeric_limits<double>::infinity();
  for (size_t c = 0; c < commands.size(); ++c) {
    const InputCommand& cmd = commands[c];
    const std::string at = where + "[" + std::to_string(c) + "]";
    if (!std::isfinite(cmd.start) || cmd.start < 0.0 || cmd.start <= last) {
      *error = at + ".at: found " + Num(cmd.start) + ": expected times >= 0, increasing";
      return false;
    }
    last = cmd.start;
    if (cmd.input.size() != model.InputDim() || !cmd.input.allFinite()) {
      *error = at + ".input: expected " + std::to_string(model.InputDim()) +
               " finite entries (the model's inputs)";
      return false;
    }
    for (int e = 0; e < model.InputDim(); ++e) {
      if (cmd.input(e) < model.InputLower()(e) - 1e-12 ||
          cmd.input(e) > model.InputUpper()(e) + 1e-12) {
        *error = at + ".input[" + std::to_string(e) + "]: found " + Num(cmd.input(e)) +
                 ": expected within [" + Num(model.InputLower()(e)) + ", " +
                 Num(model.InputUpper()(e)) + "] (" + model.InputNames()[e] + ")";
        return false;
      }
    }
  }
  return true;
}
}  // namespace

std::string ToString(Role role) {
  switch (role) {
    case Role::kMember: return "member";
    case Role::kOutsider: return "outsider";
    case Role::kManual: return "manual";
  }
  return "unknown";
}

Eigen::VectorXd InputAt(const std::vector<InputCommand>& commands, double t, int input_dim) {
  Eigen::VectorXd u = Eigen::VectorXd::Zero(input_dim);
  for (const InputCommand& c : commands) {
    if (c.start > t + kTimeEps) break;
    u = c.input;
  }
  return u;
}

bool ValidateScenario(const Scenario& s, const Fleet& fleet, const TimeGrid& grid,
                      const ProblemSpec& spec, std::string* error) {
  std::string e;
  auto fail = [&](const std::string& m) {
    if (error != nullptr) *error = m;
    return false;
  };
  if (!std::isfinite(s.duration) || s.duration <= 0.0 || s.duration > 1e7) {
    return fail("duration: found " + Num(s.duration) + ": expected a time in (0, 1e7] s");
  }
  if (s.plant_substeps < 1 || s.plant_substeps > 1000) {
    return fail("plant.substeps: found " + std::to_string(s.plant_substeps) +
                ": expected 1 to 1000 RK4 steps per sigma");
  }
  const double h = grid.step() / s.plant_substeps;
  if (!std::isfinite(s.trace_step) || s.trace_step < h * (1 - 1e-9) ||
      s.trace_step > s.duration) {
    return fail("trace_step: found " + Num(s.trace_step) + ": expected from the plant step " +
                Num(h) + " s to the duration");
  }
  const double delta = grid.sample_time();
  const int steps = ScenarioSteps(s, delta);
  auto on_sample = [&](double t) {
    return std::abs(t / delta - std::round(t / delta)) <= 1e-9 * std::max(1.0, t / delta);
  };
  if (static_cast<int>(s.vehicles.size()) != fleet.size()) {
    return fail("vehicles: found " + std::to_string(s.vehicles.size()) +
                " entries: expected one per fleet vehicle (" + std::to_string(fleet.size()) + ")");
  }
  Eigen::VectorXd zeta(fleet.total_state_dim());
  for (int i = 0; i < fleet.size(); ++i) {
    const ScenarioVehicle& v = s.vehicles[i];
    const std::string at = "vehicles[" + std::to_string(i) + "]";
    if (v.initial_state.size() != fleet.state_dim(i) || !v.initial_state.allFinite() ||
        v.initial_state.cwiseAbs().maxCoeff() > 1e7) {
      return fail(at + ".state: expected " + std::to_string(fleet.state_dim(i)) +
                  " finite entries of at most 1e7 in magnitude (the model's state)");
    }
    zeta.segment(fleet.state_offset(i), fleet.state_dim(i)) = v.initial_state;
    if (!InsideBounds(fleet.model(i), v.initial_state, &e)) return fail(at + ".state: " + e);
    if (v.member && !InsideS(fleet, spec, zeta, i, &e)) {
      return fail(at + ".state: a member at t = 0 must be inside S: " + e);
    }
    if (!ValidCommands(v.path, fleet.model(i), at + ".path", &e)) return fail(e);
  }
  for (int i = 0; i < fleet.size(); ++i) {
    for (int j = i + 1; j < fleet.size(); ++j) {
      if (!s.vehicles[i].member || !s.vehicles[j].member) continue;
      const double d = (fleet.PositionOf(zeta, i) - fleet.PositionOf(zeta, j)).norm();
      if (d < spec.safety.r) {
        return fail("vehicles[" + std::to_string(i) + "] and vehicles[" + std::to_string(j) +
                    "]: members " + Num(d) + " m apart at t = 0: expected at least r = " +
                    Num(spec.safety.r) + " m (the initial fleet must be in I(r))");
      }
    }
  }
  if (std::none_of(s.vehicles.begin(), s.vehicles.end(),
                   [](const ScenarioVehicle& v) { return v.member; })) {
    return fail("vehicles: expected at least one member at t = 0");
  }
  for (size_t k = 0; k < s.events.size(); ++k) {
    const OperatorEvent& ev = s.events[k];
    const std::string at = "events[" + std::to_string(k) + "]";
    if (!std::isfinite(ev.start) || !std::isfinite(ev.end) || ev.start < 0.0 ||
        ev.end <= ev.start || ev.start >= s.duration) {
      return fail(at + ": found start " + Num(ev.start) + ", end " + Num(ev.end) +
                  ": expected 0 <= start < end, start before the duration " + Num(s.duration) +
                  " s");
    }
    // The controller acts at sampling times; an event between them would silently move.
    if (!on_sample(ev.start) || !on_sample(ev.end)) {
      return fail(at + ": found start " + Num(ev.start) + ", end " + Num(ev.end) +
                  ": expected multiples of Delta = " + Num(delta) + " s (sampling times)");
    }
    if (ev.type == OperatorEvent::Type::kManual) {
      if (ev.vehicle < 0 || ev.vehicle >= fleet.size()) {
        return fail(at + ".vehicle: expected a vehicle of the fleet");
      }
      if (!ValidCommands(ev.commands, fleet.model(ev.vehicle), at + ".commands", &e)) {
        return fail(e);
      }
      if (ev.commands.empty() || ev.commands.front().start > ev.start + kTimeEps) {
        return fail(at + ".commands: expected a first command at or before start = " +
                    Num(ev.start) + " s");
      }
    }
  }
  for (size_t k = 0; k < s.faults.size(); ++k) {
    if (s.faults[k].step < 0 || s.faults[k].step >= steps) {
      return fail("faults[" + std::to_string(k) + "].step: found " +
                  std::to_string(s.faults[k].step) + ": expected a step from 0 to " +
                  std::to_string(steps - 1) + " (the run has " + std::to_string(steps) +
                  " steps)");
    }
  }
  if (!s.disturbances.Validate(fleet.position_dim(), &e)) return fail("disturbances." + e);
  if (!s.controller.Validate(&e)) return fail("controller." + e);
  return true;
}

int ScenarioSteps(const Scenario& scenario, double sample_time) {
  return static_cast<int>(std::ceil(scenario.duration / sample_time - kTimeEps));
}

int SetScenarioDuration(Scenario* scenario, double duration, double sample_time) {
  scenario->duration = duration;
  const int steps = ScenarioSteps(*scenario, sample_time);
  const size_t before = scenario->events.size() + scenario->faults.size();
  std::erase_if(scenario->events,
                [&](const OperatorEvent& ev) { return ev.start >= duration - kTimeEps; });
  std::erase_if(scenario->faults, [&](const FaultInjection& f) { return f.step >= steps; });
  return static_cast<int>(before - scenario->events.size() - scenario->faults.size());
}

SimulationResult RunSimulation(const Fleet& fleet, const TimeGrid& grid, const ProblemSpec& spec,
                               const Scenario& scenario,
                               const std::function<bool(const StepRecord&)>& on_step) {
  std::string error;
  if (!ValidateScenario(scenario, fleet, grid, spec, &error)) {
    throw std::invalid_argument("scenario: " + error);
  }
  const auto wall_start = std::chrono::steady_clock::now();
  const int nv = fleet.size(), N = grid.steps(), nd = grid.sample_steps();
  const double sigma = grid.step(), delta = grid.sample_time();
  const int steps = ScenarioSteps(scenario, delta);
  const double h = sigma / scenario.plant_substeps;
  const int trace_stride = std::max(1, static_cast<int>(std::lround(scenario.trace_step / h)));

  Eigen::VectorXd zeta0(fleet.total_state_dim());
  std::vector<Role> roles(nv);
  std::vector<bool> joins(nv);
  // Each non-member's inputs: its own path, the operator's commands, or straight flight
  // after a hand-back.
  std::vector<std::vector<InputCommand>> own(nv);
  std::vector<bool> rejoin(nv, false);  // taken from the fleet (or joining): back after manual
  for (int i = 0; i < nv; ++i) {
    const ScenarioVehicle& v = scenario.vehicles[i];
    zeta0.segment(fleet.state_offset(i), fleet.state_dim(i)) = v.initial_state;
    roles[i] = v.member ? Role::kMember : Role::kOutsider;
    joins[i] = v.member || v.joins;
    own[i] = v.path;
  }
  Plant plant(fleet, zeta0, sigma, scenario.plant_substeps, scenario.disturbances);
  SafetyMonitor monitor(fleet, spec.safety.rho_min);
  // Under a disturbance bound the controller plans the robust problem (docs/robust.md) from
  // the measured states; the monitor judges the true ones against the nominal rho_min.
  RhcController controller(fleet, grid, spec, scenario.controller);
  // A joiner is admitted when its true state is surely in I(r): measured inside S shrunk by
  // eta and r + 2 eta from every measured member.
  ProblemSpec admission = spec;
  const double eta = spec.safety.disturbance.position_error;
  admission.safety.terminal_set.radius -= eta;
  admission.safety.r += 2.0 * eta;
  RolloutOptions values_only;
  values_only.control_sensitivities = false;
  FleetTrajectory prediction(fleet, grid, values_only);

  SimulationResult result;
  auto members_mask = [&]() {
    std::vector<bool> mask(nv);
    for (int i = 0; i < nv; ++i) mask[i] = roles[i] == Role::kMember;
    return mask;
  };
  std::vector<bool> mask = members_mask();
  monitor.Observe(0.0, plant.state(), mask);
  result.trace.push_back({0.0, plant.state(), roles});
  int64_t substep_count = 0;

  // A non-member's input at `time`: the operator's command while a manual event is on,
  // else its own path (straight flight after a hand-back).
  // The manual event of vehicle i in force at `time`, or null.
  auto manual_event = [&](int i, double time) -> const OperatorEvent* {
    for (const OperatorEvent& ev : scenario.events) {
      if (ev.type == OperatorEvent::Type::kManual && ev.vehicle == i &&
          time + kTimeEps >= ev.start && time < ev.end - kTimeEps) {
        return &ev;
      }
    }
    return nullptr;
  };
  auto scheduled_input = [&](int i, double time) -> Eigen::VectorXd {
    const OperatorEvent* ev = manual_event(i, time);
    return InputAt(ev != nullptr ? ev->commands : own[i], time, fleet.input_dim(i));
  };

  for (int k = 0; k < steps; ++k) {
    const double t = k * delta;
    StepRecord record;
    record.step = k;
    record.time = t;
    record.true_state = plant.state();
    record.measured_state = plant.Measure();
    const Eigen::VectorXd& zeta = record.measured_state;

    // Operator intervention: take over / hand back.
    for (int i = 0; i < nv; ++i) {
      const bool manual_now = manual_event(i, t) != nullptr;
      if (manual_now && roles[i] != Role::kManual) {
        record.notes.push_back("operator takes " + std::to_string(i) + " (was " +
                               ToString(roles[i]) + ")");
        rejoin[i] = roles[i] == Role::kMember || joins[i];
        roles[i] = Role::kManual;
      } else if (!manual_now && roles[i] == Role::kManual) {
        // It keeps the operator's last command until it is re-admitted.
        Eigen::VectorXd last = Eigen::VectorXd::Zero(fleet.input_dim(i));
        for (const OperatorEvent& ev : scenario.events) {
          if (ev.type == OperatorEvent::Type::kManual && ev.vehicle == i && ev.end <= t + kTimeEps &&
              !ev.commands.empty()) {
            last = InputAt(ev.commands, ev.end, fleet.input_dim(i));
          }
        }
        record.notes.push_back("operator hands " + std::to_string(i) + " back: holding the last " +
                               "command" + (rejoin[i] ? " until re-admitted" : ""));
        roles[i] = Role::kOutsider;
        joins[i] = rejoin[i];
        own[i] = {InputCommand{t, last}};
      }
    }
    // Fleet assembly: admit joining outsiders inside S and at least r from every member.
    for (int i = 0; i < nv; ++i) {
      if (roles[i] != Role::kOutsider || !joins[i]) continue;
      if (!InsideS(fleet, admission, zeta, i, nullptr)) continue;
      bool clear = true;
      for (int j = 0; j < nv && clear; ++j) {
        if (roles[j] == Role::kMember &&
            (fleet.PositionOf(zeta, i) - fleet.PositionOf(zeta, j)).norm() < admission.safety.r) {
          clear = false;
        }
      }
      if (clear) {
        roles[i] = Role::kMember;
        record.notes.push_back("admitted " + std::to_string(i));
      }
    }
    mask = members_mask();
    record.roles = roles;
    std::vector<int> commanded;
    for (int i = 0; i < nv; ++i) {
      if (roles[i] == Role::kMember) commanded.push_back(i);
    }
    // The obstacles' predicted inputs over the horizon: their schedules.
    Eigen::VectorXd controls = Eigen::VectorXd::Zero(fleet.total_control_dim(N));
    for (int i = 0; i < nv; ++i) {
      if (roles[i] == Role::kMember) continue;
      const int m = fleet.input_dim(i), offset = fleet.control_offset(i, N);
      for (int j = 0; j < N; ++j) controls.segment(offset + j * m, m) = scheduled_input(i, t + j * sigma);
    }
    for (const OperatorEvent& ev : scenario.events) {
      if (ev.type == OperatorEvent::Type::kHold && t + kTimeEps >= ev.start &&
          t < ev.end - kTimeEps) {
        record.hold = true;
      }
    }
    for (const FaultInjection& f : scenario.faults) {
      if (f.step == k) record.fault = f.fault;
    }
    Eigen::VectorXd plan = controls;
    if (!commanded.empty()) {
      StepRequest request;
      request.hold = record.hold;
      request.fault = record.fault;
      record.report = controller.Step(zeta, commanded, controls, request, &plan);
      if (record.report.solver_failed) ++result.solver_failures;
      if (record.report.fallback) ++result.fallbacks;
    }
    // Predicted positions of the commanded vehicles (the plan on the controller's model).
    prediction.Compute(zeta, plan);
    record.predicted_positions.resize(nv);
    for (int i : commanded) {
      for (int j = 0; j <= N; ++j) {
        Eigen::VectorXd p(fleet.position_dim());
        for (int a = 0; a < fleet.position_dim(); ++a) p(a) = prediction.Position(i, j, a);
        record.predicted_positions[i].push_back(p);
      }
    }
    record.min_member_distance_at_sample = std::numeric_limits<double>::infinity();
    for (size_t a = 0; a < commanded.size(); ++a) {
      for (size_t b = a + 1; b < commanded.size(); ++b) {
        record.min_member_distance_at_sample =
            std::min(record.min_member_distance_at_sample,
                     (fleet.PositionOf(record.true_state, commanded[a]) -
                      fleet.PositionOf(record.true_state, commanded[b]))
                         .norm());
      }
    }
    // Step 5: apply the first Delta seconds (19) to the plant.
    Eigen::VectorXd inputs(fleet.total_control_dim(1));
    for (int j = 0; j < nd; ++j) {
      const double tj = t + j * sigma;
      for (int i = 0; i < nv; ++i) {
        const int m = fleet.input_dim(i);
        inputs.segment(fleet.control_offset(i, 1), m) =
            roles[i] == Role::kMember ? Eigen::VectorXd(plan.segment(fleet.control_offset(i, N) + j * m, m))
                                      : scheduled_input(i, tj);
      }
      if (j == 0) record.applied_inputs = inputs;
      plant.Advance(inputs, [&](double time, const Eigen::VectorXd& state) {
        monitor.Observe(time, state, mask);
        if (++substep_count % trace_stride != 0) return;
        if (scenario.keep_history || result.trace.empty()) {
          result.trace.push_back({time, state, roles});
        } else {
          result.trace.back() = {time, state, roles};
        }
      });
    }
    if (!scenario.keep_history) result.steps.clear();
    result.steps.push_back(std::move(record));
    if (on_step && !on_step(result.steps.back())) {
      result.interrupted = true;
      break;
    }
  }
  result.min_distance = monitor.min_distance();
  result.min_distance_members = monitor.min_distance_members();
  result.min_pair_i = monitor.min_pair_i();
  result.min_pair_j = monitor.min_pair_j();
  result.min_time = monitor.min_time();
  result.violations = monitor.violations();
  result.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return result;
}

}  // namespace fleetrhc
