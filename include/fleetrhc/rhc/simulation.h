// A closed-loop run of Algorithm 2.1: the plant, the controller, fleet assembly (vehicles
// joining as time goes on, Sect. 1), operator intervention and the safety monitor.
//
// Every vehicle of the fleet is in the plant from t = 0 in one of three roles:
//   member   - under the centralized controller;
//   outsider - flying its own path (piecewise-constant inputs); the controller treats it as
//              a moving obstacle along that path. One that `joins` is admitted at the first
//              sampling time at which it is inside S (position and state bounds) and at
//              least r from every member (then the members stay in I(r));
//   manual   - under an operator's commands for an interval; an obstacle along its
//              commanded path; afterwards it holds the operator's last command until it is
//              re-admitted like a joining vehicle (hand-back).
// A "hold" interval makes the controller fly the safest (phi3-maximising) plan.
#ifndef FLEETRHC_RHC_SIMULATION_H_
#define FLEETRHC_RHC_SIMULATION_H_

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "fleetrhc/rhc/controller.h"
#include "fleetrhc/rhc/plant.h"

namespace fleetrhc {

enum class Role { kMember, kOutsider, kManual };
std::string ToString(Role role);  // "member" | "outsider" | "manual"

// Inputs held from `start` (s) until the next command's start.
struct InputCommand {
  double start = 0.0;
  Eigen::VectorXd input;
};
// The input in force at time t (zero before the first command or without commands).
Eigen::VectorXd InputAt(const std::vector<InputCommand>& commands, double t, int input_dim);

struct ScenarioVehicle {
  Eigen::VectorXd initial_state;
  bool member = true;                 // under the controller at t = 0
  bool joins = true;                  // an outsider that asks to join
  std::vector<InputCommand> path;     // an outsider's own inputs
};

struct OperatorEvent {
  enum class Type { kManual, kHold };
  Type type = Type::kManual;
  double start = 0.0, end = 0.0;      // s
  int vehicle = -1;                   // kManual
  std::vector<InputCommand> commands;  // kManual: the operator's inputs (absolute times)
};

struct FaultInjection {
  int step = 0;  // controller step k (t = k Delta)
  InjectedFault fault = InjectedFault::kFail;
};

struct Scenario {
  std::string name;
  double duration = 0.0;          // s; steps = ceil(duration / Delta)
  std::vector<ScenarioVehicle> vehicles;  // one per fleet vehicle
  std::vector<OperatorEvent> events;
  std::vector<FaultInjection> faults;
  Disturbances disturbances;
  int plant_substeps = 10;        // RK4 steps per sigma
  double trace_step = 0.1;        // s between recorded samples (a multiple of sigma/substeps)
  ControllerOptions controller;
  // false: each step's record goes only to on_step and the trace keeps its last sample, so a
  // long run's memory stays flat (a day is 12 343 steps of 7 s and 864 000 trace samples).
  bool keep_history = true;
};

// Checks a scenario against its fleet and problem: sizes, times, states inside the
// model's bounds, initial members admissible (inside S, pairwise >= r). False with a
// message naming the field ("vehicles[3].state: ...").
bool ValidateScenario(const Scenario& scenario, const Fleet& fleet, const TimeGrid& grid,
                      const ProblemSpec& spec, std::string* error);

// The controller steps a run of `scenario` takes: ceil(duration / Delta).
int ScenarioSteps(const Scenario& scenario, double sample_time);

// Shortens (or lengthens) a scenario to `duration` s: the operator events that start at or
// after it and the faults of steps past its last are dropped (a day's scenario run for its
// first hour). Returns how many were dropped.
int SetScenarioDuration(Scenario* scenario, double duration, double sample_time);

// One controller step, as logged.
struct StepRecord {
  int step = 0;
  double time = 0.0;                 // t_k, s
  std::vector<Role> roles;  // per vehicle
  Eigen::VectorXd measured_state;    // stacked, at t_k
  Eigen::VectorXd true_state;        // stacked, at t_k
  Eigen::VectorXd applied_inputs;    // stacked, first input of the interval
  StepReport report;
  bool hold = false;
  InjectedFault fault = InjectedFault::kNone;
  double min_member_distance_at_sample = 0.0;  // m, true states, members only (+inf if < 2)
  std::vector<std::string> notes;    // admissions, hand-overs
  // The plan's predicted positions over the horizon, per vehicle (empty if not commanded).
  std::vector<std::vector<Eigen::VectorXd>> predicted_positions;
};

// A fine sample of the plant for figures.
struct TraceSample {
  double time = 0.0;
  Eigen::VectorXd state;
  std::vector<Role> roles;
};

struct SimulationResult {
  std::vector<StepRecord> steps;
  std::vector<TraceSample> trace;
  double min_distance = 0.0;          // m, all pairs, continuous plant trajectory
  double min_distance_members = 0.0;  // m, pairs of members
  int min_pair_i = -1, min_pair_j = -1;
  double min_time = 0.0;
  std::vector<SafetyMonitor::Violation> violations;
  int solver_failures = 0, fallbacks = 0;
  double wall_time_s = 0.0;
  bool interrupted = false;           // stopped early by the callback
};

// Runs the scenario. `on_step` (may be empty) is called after each step with its record;
// returning false stops the run (the result then holds the finished steps).
SimulationResult RunSimulation(const Fleet& fleet, const TimeGrid& grid, const ProblemSpec& spec,
                               const Scenario& scenario,
                               const std::function<bool(const StepRecord&)>& on_step = {});

}  // namespace fleetrhc

#endif  // FLEETRHC_RHC_SIMULATION_H_
