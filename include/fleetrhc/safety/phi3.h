// phi3(r, zeta) (42): the best minimum pairwise squared distance the fleet can keep over
// [0, Delta] from zeta, subject to the terminal separation r (17), the terminal set S (18)
// and the state bounds (53)-(54); 0 with status kInfeasible where no feasible control was
// found. The inner max is non-convex (each pair may pass on either side), so the solver
// ranks cheap candidate manoeuvres (every vehicle holding each input at its lower bound,
// zero or upper bound) by a quick evaluation and runs local solves from the best few.
// Every answer is re-verified by the independent checker (CheckTrajectory).
#ifndef FLEETRHC_SAFETY_PHI3_H_
#define FLEETRHC_SAFETY_PHI3_H_

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "fleetrhc/optimization/ipopt_backend.h"
#include "fleetrhc/optimization/polak_he.h"
#include "fleetrhc/safety/phi3_problem.h"

namespace fleetrhc {

enum class Phi3Backend { kPolakHe, kIpopt };
std::string ToString(Phi3Backend backend);
bool FromString(const std::string& name, Phi3Backend* backend);  // "polak-he" | "ipopt"

enum class Phi3Status { kOptimal, kInfeasible, kFailed };
std::string ToString(Phi3Status status);  // "optimal" | "infeasible" | "failed"

struct Phi3Options {
  Phi3Backend backend = Phi3Backend::kPolakHe;
  PolakHeOptions polak_he;  // the paper's parameters by default
  IpoptOptions ipopt;
  int max_candidates = 729;  // candidate manoeuvres ranked (all of them when fewer exist)
  int local_solves = 4;      // local solves from the best-ranked candidates
  uint64_t seed = 1;         // picks the candidates when there are more than max_candidates
  double feasibility_tolerance = 1e-6;  // a solution is feasible when every g <= this
  // A local solve stopped early (step failure, iteration limit) still counts as converged when
  // its stationarity measure -theta <= accept_optimality * (1 + |phi3|): Polak-He's Armijo
  // step can stall within ~1e-5 relative of a stationary point (IPOPT then finds at most a
  // few 1e-4 m^2 more), far below what psi is reported to.
  double accept_optimality = 1e-4;
  bool Validate(std::string* error) const;
};

// One local solve of the multi-start.
struct Phi3Start {
  double candidate_separation = 0.0;  // m^2, phi2 of the starting manoeuvre
  double candidate_violation = 0.0;   // its largest constraint value (<= 0 when feasible)
  double value = 0.0;                 // m^2, phi2 at the local solution (if feasible)
  bool feasible = false;
  SolverStatus solver_status = SolverStatus::kNumericalFailure;
  double optimality = 0.0;  // the solver's stationarity measure at its end (-theta)
  int iterations = 0;
  double time_s = 0.0;
};

struct Phi3Result {
  Phi3Status status = Phi3Status::kFailed;
  std::string message;
  double r = 0.0;
  double phi3 = 0.0;  // m^2 (0 when infeasible (42))
  double min_distance = 0.0, min_distance_grid = 0.0, min_distance_continuous = 0.0;  // m
  Eigen::VectorXd controls;  // stacked (fleet.h); the best feasible solution, if any
  // d phi3 / d zeta at the best solution (Phi3Problem::InitialStateGradient); set when the
  // status is kOptimal.
  Eigen::VectorXd zeta_gradient;
  std::vector<Phi3Start> starts;
  int candidates_ranked = 0;
  double spread = 0.0;  // m^2, max - min of the feasible local values
  int iterations = 0, evaluations = 0;
  bool verified = false;  // the checker agrees: feasible and the same min distance
  double time_s = 0.0;
};

// Checks that zeta lies in S^Nv (24), the domain of phi3: finite, every position inside the
// terminal set's disk/ball (grown by spec.safety.initial_region_slack), every model state
// bound satisfied. False with a message naming the vehicle, the quantity, its value and the
// range otherwise. `note` (may be null) is set when zeta is not in I(r) (25) (two vehicles closer than r): phi3 is still defined there.
bool CheckInitialState(const Fleet& fleet, const ProblemSpec& spec, const Eigen::VectorXd& zeta,
                       double r, std::string* error, std::string* note);

// Per-thread solver (it owns the problem workspaces). `fleet` must outlive it; it needs at
// least two vehicles (throws std::invalid_argument otherwise).
class Phi3Solver {
 public:
  Phi3Solver(const Fleet& fleet, const TimeGrid& grid, const ProblemSpec& spec,
             const Phi3Options& options = {});
  // phi3(r, zeta); r > 0 overrides spec.safety.r. A warm start (controls, e.g. the solution
  // at a nearby zeta) is one more local solve, run before the candidates'.
  Phi3Result Solve(const Eigen::VectorXd& zeta, double r = 0.0,
                   const Eigen::VectorXd* warm_start = nullptr);
  // A local solve of (45) from given controls (no multi-start).
  MinimaxResult SolveLocal(const Eigen::VectorXd& zeta, const Eigen::VectorXd& u0, double r = 0.0);
  const Phi3Options& options() const { return options_; }

 private:
  Phi3Problem& ProblemFor(double r);

  const Fleet* fleet_;
  TimeGrid grid_;
  ProblemSpec spec_;
  Phi3Options options_;
  std::map<double, std::unique_ptr<Phi3Problem>> problems_;
};

}  // namespace fleetrhc

#endif  // FLEETRHC_SAFETY_PHI3_H_
