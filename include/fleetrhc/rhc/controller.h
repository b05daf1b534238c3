// The receding-horizon controller of Algorithm 2.1: at each sampling time, from the measured
// states, solve OCP 2.1 for the commanded vehicles (warm-started from the previous plan
// shifted by Delta) and return the plan whose first Delta seconds are applied (19).
//
// When the solve fails, is infeasible or runs out of time, a fallback chain takes over, and
// every plan returned is checked against (15)-(18) on the controller's model:
//   (a) the phi3 maximiser (42) from the measured state: feasible whenever the commanded
//       vehicles are in I(r) and r is certified (Prop. 3.2); polished on the cost when it
//       is feasible;
//   (b) the previous plan's tail, unless (c) finds a better plan;
//   (c) an emergency manoeuvre: the candidate inputs (each vehicle holding its last input
//       or an input at its bounds) that keep rho_min over [0, Delta] nearest the state
//       bounds and S (a vehicle pushed out of them is steered back, not held there), else
//       maximise the minimum separation.
// The next step warm-starts from whatever plan was applied, so one failure never carries
// over. Solves are deterministic for given inputs unless a wall-clock limit binds (reported
// as a time-out).
#ifndef FLEETRHC_RHC_CONTROLLER_H_
#define FLEETRHC_RHC_CONTROLLER_H_

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "fleetrhc/optimization/minimax_solver.h"
#include "fleetrhc/optimization/polak_he.h"
#include "fleetrhc/rhc/ocp_problem.h"
#include "fleetrhc/safety/phi3.h"

namespace fleetrhc {

struct ControllerOptions {
  // The primary solve's backend, by registry name (optimization/minimax_solver.h):
  // "polak_he_gn" (Polak-He with the cost's Gauss-Newton model; the default), "polak_he" (the
  // paper's first-order Polak-He), or "ipopt". Polak-He backends use `solver` below (its
  // metric is set by the name); IPOPT gets the iteration cap and the time budget.
  std::string solver_name = "polak_he_gn";
  PolakHeOptions solver = DefaultSolverOptions();
  // For benchmarks and audits: after each primary solve, also solve the same OCP (same warm
  // start, margin and cost scale) with this backend and report its cost beside the plan's
  // (StepReport::reference_*). It never changes what is flown. Empty: none.
  std::string reference_solver;
  // Wall-clock budget of the primary solve per step, s; a solve that hits it is a time-out.
  double time_budget_s = 2.0;
  // Wall-clock budget of the fallback chain's solves (phi3's local solves, the
  // max-separation solves, the polish), s. A step takes at most about the two budgets
  // plus phi3's candidate ranking.
  double fallback_budget_s = 2.0;
  Phi3Options phi3;                 // fallback (a) and the hold command
  double feasibility_tolerance = 1e-6;  // m^2 (and each constraint's units)
  // m: the primary solve keeps rho_min + margin over [0, Delta] and r + margin at Delta, room
  // for what the model does not see (the chord of a turn between samples, measurement
  // noise); plans are accepted on the nominal constraints.
  double separation_margin = 0.0;
  bool polish_fallback = true;          // improve the cost from a feasible phi3 plan
  // Condition the primary solve by OcpProblem::LeverageScaling, with 10 x solver.delta:
  // the plans track the cost far better (a formation settles) at several times the time
  // per step for large fleets (docs/results.md).
  bool scale_variables = false;
  // Leave out of the solves the (16)/(17) pieces of pairs that cannot come within rho_min
  // (r) over the horizon whatever the inputs (OcpProblem::SetPairFilter): the same problem,
  // smaller for a spread fleet. Plans are still checked on every pair.
  bool pair_filter = true;
  static PolakHeOptions DefaultSolverOptions();
  bool Validate(std::string* error) const;
};

// Where the applied plan came from.
enum class PlanSource {
  kSolve,         // OCP 2.1 solved (converged, or stopped at an iteration limit while feasible)
  kPhi3,          // fallback (a), or the hold command
  kPreviousPlan,  // fallback (b)
  kEmergency,     // fallback (c)
};
std::string ToString(PlanSource source);  // "solve" | "phi3" | "previous_plan" | "emergency"

// Faults injected into the primary solve (tests and drills).
enum class InjectedFault { kNone, kFail, kTimeout };
std::string ToString(InjectedFault fault);
bool FromString(const std::string& name, InjectedFault* fault);  // "none" | "fail" | "timeout"

struct StepRequest {
  bool hold = false;  // operator's hold: fly the phi3-maximising (safest) plan
  InjectedFault fault = InjectedFault::kNone;
};

struct StepReport {
  PlanSource source = PlanSource::kSolve;
  bool fallback = false;           // source != kSolve because the primary solve was not usable
  std::string cause;               // why (empty when the primary solve was used)
  SolverStatus solver_status = SolverStatus::kConverged;  // of the primary solve
  bool solver_failed = false;      // the primary solve failed, was infeasible or timed out
  int iterations = 0;              // of the primary solve
  double solve_time_s = 0.0;       // the primary solve
  double total_time_s = 0.0;       // everything this step
  double cost = 0.0;               // f^0 of the applied plan (unscaled)
  bool feasible = false;           // the applied plan satisfies (15)-(18) on the model
  std::vector<std::string> violations;  // names of the constraints it violates (first few)
  double predicted_min_distance = 0.0;     // m, over [0, Delta], on the model
  double predicted_terminal_distance = 0.0;  // m, at Delta
  // The reference solve (ControllerOptions::reference_solver): f^0 of its plan (unscaled),
  // NaN when it found no plan passing the same check; its status and time.
  double reference_cost = 0.0;
  SolverStatus reference_status = SolverStatus::kConverged;
  double reference_time_s = 0.0;
  double solve_cost = 0.0;  // f^0 of the primary solve's plan (NaN if it gave none)
  // The reachability filter on the primary solve: (16) pieces in the problem of all that
  // involve a commanded vehicle (pair x step), and the same for (17).
  int separation_pieces = 0, separation_pieces_kept = 0;
  int terminal_pairs = 0, terminal_pairs_kept = 0;
};

class RhcController {
 public:
  // `fleet` (every vehicle that may be commanded or be an obstacle) must outlive it. Under a
  // disturbance bound (spec.safety.disturbance) it plans and checks PlanningSpec(spec):
  // the robust problem of docs/robust.md, from the measured states it is given.
  RhcController(const Fleet& fleet, const TimeGrid& grid, const ProblemSpec& spec,
                const ControllerOptions& options = {});

  // One pass of Steps 3-4: `zeta` are the measured states of every vehicle (stacked),
  // `commanded` the fleet indices under the controller (ascending, non-empty), and
  // `obstacle_controls` the full stacked controls over the horizon whose entries for the
  // other vehicles are their predicted inputs. Writes the plan (full stacked controls; the
  // obstacles' entries copied from obstacle_controls) to *plan.
  StepReport Step(const Eigen::VectorXd& zeta, const std::vector<int>& commanded,
                  const Eigen::VectorXd& obstacle_controls, const StepRequest& request,
                  Eigen::VectorXd* plan);

  // Forgets the previous plan (the next step warm-starts from the obstacle controls).
  void Reset() { previous_plan_.resize(0); }
  const ControllerOptions& options() const { return options_; }

 private:
  struct Problems {
    // The primary solve (with the margin); its Check() is the nominal (15)-(18).
    std::unique_ptr<OcpProblem> cost;
    std::unique_ptr<OcpProblem> max_separation;  // fallback (a) with obstacles
  };
  Problems& ProblemsFor(const std::vector<int>& commanded);
  // The primary solve's backend with a wall-clock budget, and the Polak-He options of a name.
  std::unique_ptr<MinimaxSolver> PrimarySolver(double budget_s) const;
  PolakHeOptions PolakHeFor(const std::string& name) const;
  Eigen::VectorXd WarmStart(const std::vector<int>& commanded,
                            const Eigen::VectorXd& obstacle_controls) const;
  // Fallback (a): the best feasible max-separation plan (full controls), or empty.
  Eigen::VectorXd SafestPlan(Problems& problems, const Eigen::VectorXd& zeta,
                             const std::vector<int>& commanded, const Eigen::VectorXd& warm,
                             std::string* note);
  Eigen::VectorXd EmergencyPlan(OcpProblem& problem, const std::vector<int>& commanded,
                                const Eigen::VectorXd& warm);
  // Sum of the plan's violations of every constraint but the separations: the state (speed)
  // and input bounds and S at Delta.
  double BoundExcess(OcpProblem& problem, const Eigen::VectorXd& plan);
  bool Usable(OcpProblem& problem, const Eigen::VectorXd& controls,
              std::vector<Violation>* violations);
  const ProblemSpec& spec() const { return planning_.problem(); }

  const Fleet* fleet_;
  TimeGrid grid_;
  PlanningSpec planning_;  // what it plans with and checks
  ControllerOptions options_;
  std::map<std::vector<int>, Problems> problems_;
  std::map<std::vector<int>, uint64_t> last_used_;  // of each cached commanded set
  uint64_t use_clock_ = 0;
  // Sub-fleets of the commanded vehicles and their phi3 solvers (when no obstacle is near).
  std::map<std::vector<int>, std::pair<std::unique_ptr<Fleet>, std::unique_ptr<Phi3Solver>>>
      phi3_;
  Eigen::VectorXd previous_plan_;
  std::vector<int> previous_commanded_;
};

}  // namespace fleetrhc

#endif  // FLEETRHC_RHC_CONTROLLER_H_
