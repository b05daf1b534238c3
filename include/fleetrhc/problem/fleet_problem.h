// The problem description shared by phi3 (42), psi (43) and OCP 2.1, and the assembly of its
// functions from the fleet and grid. Also the independent feasibility check of a rollout.
#ifndef FLEETRHC_PROBLEM_FLEET_PROBLEM_H_
#define FLEETRHC_PROBLEM_FLEET_PROBLEM_H_

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "fleetrhc/problem/fleet_function.h"
#include "fleetrhc/problem/separation.h"

namespace fleetrhc {

// The terminal set S (18)/(50): positions in the disk (2-D) or ball (3-D) of `radius` about
// `center`; every model state bound (e.g. the speed range) also holds at N_Delta.
struct TerminalSet {
  Eigen::VectorXd center;  // m, size d
  double radius = 150.0;   // m, rho of (50)
};

// Bounded unknown disturbances (docs/robust.md): each measured position is within
// position_error of the true one, an unknown gust of at most `gust` (m/s) adds to each
// vehicle's velocity, and the model's predicted path (what the separation in force
// measures, e.g. chords between grid points) is within model_error of the path the same
// controls fly. The other state entries evolve exactly as the model says.
struct DisturbanceBound {
  double position_error = 0.0;  // m, eta
  double gust = 0.0;            // m/s, g
  double model_error = 0.0;     // m, epsilon
  bool active() const { return position_error > 0.0 || gust > 0.0 || model_error > 0.0; }
  // e = eta + g Delta + epsilon: a true position's distance from the position the model
  // predicts from the measured state, at any time in [0, Delta] under the same controls.
  double Deviation(double delta) const { return position_error + gust * delta + model_error; }
};

struct SafetySpec {
  double rho_min = 4.0;  // m, minimum separation over [0, Delta] (16)
  double r = 23.0;       // m, separation at Delta (17); r >= rho_min
  SeparationKind separation = SeparationKind::kGrid;
  TerminalSet terminal_set;
  DisturbanceBound disturbance;  // none by default: the paper's nominal problem
};

// The holding-pattern constraint (22)/(38), enforced at every grid point when present.
struct HoldingPattern {
  Eigen::VectorXd center;  // m, x_c
  double radius = 0.0;     // m
};

enum class CostType {
  kNone,         // feasibility only (phi3 needs no cost)
  kFuel,         // (21)
  kArrival,      // (20) at the grid's horizon
  kJoinHolding,  // (23)
  kFormation,    // (55)
};
std::string ToString(CostType type);
bool FromString(const std::string& name, CostType* type);

struct CostSpec {
  CostType type = CostType::kNone;
  double weight = 1.0;       // w of (20) and (23)
  double target_time = 0.0;  // s, T* of (20)
  Eigen::VectorXd center;    // m, x_c of (23) (the origin for (55))
  double radius = 100.0;     // m, rho of (23), r_hat of (55)
};

struct ProblemSpec {
  SafetySpec safety;
  std::optional<HoldingPattern> holding_pattern;
  CostSpec cost;
};

// Where the initial states of phi3 (42) may lie: positions in `region` (S, or S grown by eta
// for measured states), pairs at least `separation` apart (I(r) (25), or its measured
// counterpart), every model state bound satisfied.
struct InitialRegion {
  double separation = 0.0;  // m
  TerminalSet region;
  bool measured = false;  // the states are measurements under a disturbance bound
};
// The region of the initial states of I(r) for `spec`: without a disturbance bound S and r;
// with one, the measured states whose true states are in I(r): pairs at least r - 2 eta
// apart, positions in S grown by eta.
InitialRegion InitialRegionOf(const ProblemSpec& spec, double r);

// The problem the solvers see (docs/robust.md), a nominal problem with no disturbance bound.
// For a bound, a controller that keeps the true states in I(r) at sampling times plans from
// measured states with rho_min + 2e over [0, Delta], r + 2e at Delta and S shrunk by e
// (e = DisturbanceBound::Deviation); the true positions then keep rho_min over [0, Delta]
// and return to I(r) at Delta. Without a bound it is the nominal problem itself. Its initial
// states are those of InitialRegionOf the original spec: the planned S grown by e + eta,
// pairs 2 (e + eta) closer than the planned r.
class PlanningSpec {
 public:
  PlanningSpec(const ProblemSpec& spec, double delta);
  // The tightened nominal problem (its disturbance bound inactive).
  const ProblemSpec& problem() const { return problem_; }
  // True when the original spec had a disturbance bound.
  bool robust() const { return robust_; }
  // m: how far the initial states may lie outside problem()'s S (e + eta; 0 when nominal).
  double initial_region_slack() const { return slack_; }
  // The initial states for a planned terminal separation (problem().safety.r, or an
  // override of it): InitialRegionOf the original spec at the true r.
  InitialRegion InitialRegionFor(double planned_r) const;

 private:
  ProblemSpec problem_;
  bool robust_ = false;
  double slack_ = 0.0;
};

// The functions of one problem instance (42)/(44)/(45)/OCP 2.1.
struct ProblemFunctions {
  // Pieces whose minimum is phi2 (41) (separation kGrid: d^2_ij(k), k = 0..N_Delta) or its
  // continuous counterpart (segments of steps 0..N_Delta-1).
  FunctionList separations;
  // g(u) <= 0: terminal separation (17), the region of the terminal set (18)/(50), state
  // bounds (53)-(54) at k = first_state_step..N (which include S's speed range at N_Delta),
  // and the holding pattern (38) if configured.
  FunctionList constraints;
  // f^0, or null for CostType::kNone.
  std::unique_ptr<FleetFunction> cost;
};

// f^0 of `cost` over `vehicles` (empty: all); null for CostType::kNone.
std::unique_ptr<FleetFunction> MakeCost(const CostSpec& cost, int position_dim,
                                        const std::vector<int>& vehicles = {});

// Assembles the functions. State bounds and the holding pattern start at `first_state_step`:
// 1 for solvers (z(0) = zeta does not depend on the controls), 0 for the checker.
ProblemFunctions BuildProblemFunctions(const Fleet& fleet, const TimeGrid& grid,
                                       const ProblemSpec& spec, int first_state_step = 1);

// A rule a problem breaks: the config key at fault (e.g. "safety.separation") and what was
// found and what was expected. The library owns the rules and their messages; the config
// loader adds the key's file and line, the CLI names the flag that set the key, if one did.
struct SpecViolation {
  std::string key;
  std::string message;
  std::string ToString() const { return key + ": " + message; }
};

// The rules on a problem that do not involve the grid: r >= rho_min > 0, S's radius > 0, the
// disturbance bound's ranges, dimensions. The first rule broken, or nothing.
std::optional<SpecViolation> CheckProblemSpec(const ProblemSpec& spec, int position_dim);
// Every rule on a problem as it will be solved: CheckProblemSpec's, and those tying it to the
// grid: a disturbance bound needs RK4 predictions and the continuous separation, and its
// deviation e = eta + g Delta + epsilon must stay below the radii of S and of the holding
// pattern. Called on the effective problem: after the config is read and again after every
// command-line override.
std::optional<SpecViolation> CheckProblemSpec(const ProblemSpec& spec, const TimeGrid& grid,
                                              int position_dim);
// CheckProblemSpec without the grid, as a message ("key: message").
bool ValidateProblemSpec(const ProblemSpec& spec, int position_dim, std::string* error);

// One violated constraint found by CheckTrajectory.
struct Violation {
  std::string constraint;     // e.g. "terminal_separation[0,1]@35", "min_separation[2,3]@17"
  std::string kind;           // e.g. "terminal_separation"
  std::vector<int> vehicles;
  int step = -1;
  double value = 0.0;         // g > 0 (in the constraint's units, e.g. m^2)
};

// Every constraint of OCP 2.1 on [0, Delta] checked on a rollout, independently of any
// solver: input bounds at every step, rho_min over [0, Delta] (16) by the separation in
// force, terminal separation r (17), terminal set S (18), state bounds (53)-(54) at
// k = 0..N, the holding pattern if configured. A constraint is violated when g > tolerance
// (for the input box: beyond the bound by more than tolerance).
std::vector<Violation> CheckTrajectory(const FleetTrajectory& trajectory,
                                       const ProblemSpec& spec, double tolerance = 1e-9);

}  // namespace fleetrhc

#endif  // FLEETRHC_PROBLEM_FLEET_PROBLEM_H_
