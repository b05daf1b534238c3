// phi3(r, zeta) (42): the best minimum pairwise squared distance the fleet can keep over
// [0, Delta] from zeta, subject to the terminal separation r (17), the terminal set S (18)
// and the state bounds (53)-(54); 0 (42) where no feasible control exists.
//
// The inner max is non-convex: at every close encounter each vehicle may evade to either side
// (or not at all), and a first-order method started on a symmetric line cannot break the tie.
// So the solver starts from the problem's structure (phi3_starts.h): a library of evasive
// manoeuvres per vehicle (each input level held for an encounter's duration, then a return
// into S), pairwise tables of their separations (a fleet's phi3 is at most each pair's), and a
// branch and bound over the combinations for the best *distinct* ones (distinct evasive sides).
// Local solves run from those, the early (evasive) part pinned while a late violation is
// repaired; it stops when the a-priori bound is met, or when two distinct starts agree on the
// best value, or after local_solves. Every answer is re-verified by the independent checker
// (CheckTrajectory).
//
// What the result knows (Phi3Status): a feasible control proves phi3 >= its value; `optimal`
// only when a proven upper bound (phi3_bound.h) meets it within optimality_gap; `local` the
// best of the multi-start otherwise, with the distinct local maxima it saw and the bound if one
// was computed.
#ifndef FLEETRHC_SAFETY_PHI3_H_
#define FLEETRHC_SAFETY_PHI3_H_

#include <chrono>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "fleetrhc/optimization/ipopt_backend.h"
#include "fleetrhc/optimization/polak_he.h"
#include "fleetrhc/safety/phi3_bound.h"
#include "fleetrhc/safety/phi3_problem.h"

namespace fleetrhc {

enum class Phi3Backend { kPolakHe, kIpopt };
std::string ToString(Phi3Backend backend);
bool FromString(const std::string& name, Phi3Backend* backend);  // "polak-he" | "ipopt"

// Where the local solves start: the structured combinations of evasive manoeuvres (the
// default), or seeded random piecewise-constant controls, a start family independent of the
// structured one (the verifiers use it: a search drawn to where one family misses the best
// manoeuvre is checked by another).
enum class Phi3Starts { kStructured, kRandom };
std::string ToString(Phi3Starts starts);  // "structured" | "random"

enum class Phi3Status {
  kOptimal,     // a proven upper bound meets the value (upper_bound, gap)
  kLocal,       // the best local maximum of the multi-start: phi3 >= value, not proven optimal
  kInfeasible,  // no feasible control found, and local solves ended at minima of the violation
                // (phi3 = 0 by (42); evidence, not a proof)
  kFailed,      // nothing known: no feasible control and no such evidence, or an invalid zeta
};
std::string ToString(Phi3Status status);  // "optimal" | "local" | "infeasible" | "failed"
bool FromString(const std::string& name, Phi3Status* status);

struct Phi3Options {
  Phi3Backend backend = Phi3Backend::kPolakHe;
  PolakHeOptions polak_he;  // the paper's parameters by default
  IpoptOptions ipopt;
  // Local solves: at most local_solves, from the best distinct combinations of evasive
  // manoeuvres, and after the first of them a converging cluster's two roundabouts (every
  // vehicle of the cluster turning the same way; phi3_starts.h). With `adaptive` the
  // multi-start stops early once the a-priori upper bound is met or, after min_local_solves,
  // when two distinct starts reached the best value within `agreement` (relative); otherwise
  // all of them run (when that many distinct combinations exist).
  int local_solves = 6;
  int min_local_solves = 3;
  bool adaptive = true;
  double agreement = 1e-6;
  int max_combinations = 30000;  // combination-search nodes visited (start selection)
  Phi3Starts starts = Phi3Starts::kStructured;
  // After the structured starts, unless a bound already proves the value: this many random
  // starts (the multi-body encounters the combinations of one-vehicle manoeuvres can miss).
  int random_starts = 8;
  uint64_t seed = 1;  // of the random starts
  double feasibility_tolerance = 1e-6;  // a solution is feasible when every g <= this
  // s, wall-clock budget of one Solve (0: none): no local solve starts after it, and each one
  // is limited to what is left of it (a controller's fallback budget).
  double max_time_s = 0.0;
  // Prove optimality: after the multi-start, the pair relaxation's branch and bound
  // (phi3_bound.h) tries to bound phi3 within optimality_gap of the value; `optimal` needs it.
  // (The a-priori bound is always tried: it costs a few microseconds.)
  bool prove = true;
  double optimality_gap = 1e-3;  // relative: upper_bound <= phi3 (1 + gap) is optimal
  // m^2: with `prove`, the relaxation runs only while the best value is below this; above it
  // the a-priori bound alone is tried and the multi-start ends as without `prove`. A psi
  // search's confirmations set it to rho_min^2: a value that refutes nothing needs no proof,
  // and the relaxation costs seconds where it cannot be tight (converging clusters).
  double prove_below = std::numeric_limits<double>::infinity();
  // Adaptive with `prove`: after the first feasible local solve the bound is tried with this
  // many boxes per relaxation, and a value it proves ends the multi-start there (the early
  // encounters that a pair relaxation settles need no second start); 0: off.
  int first_bound_nodes = 200;
  // m^2 (0: none): when the value is below it and not proven optimal, a second, larger branch
  // and bound (refutation_nodes boxes per relaxation) tries to prove phi3 < it: a refutation
  // of r when it is rho_min^2.
  double refutation_threshold = 0.0;
  int refutation_nodes = 30000;
  Phi3BoundOptions bound;
  bool Validate(std::string* error) const;

};

// One local solve of the multi-start.
struct Phi3Start {
  std::string origin;                 // "warm start" | the combination's evasive levels
  double candidate_separation = 0.0;  // m^2, phi2 of the starting manoeuvre
  double candidate_violation = 0.0;   // its largest constraint value (<= 0 when feasible)
  bool repaired = false;              // a late violation was repaired with the start pinned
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
  double phi3 = 0.0;  // m^2: the best verified feasible value (0 when infeasible (42))
  // m^2: proven phi3 <= upper_bound (infinity when nothing was proven), and how: the bound's
  // method, pair and K. gap = upper_bound / phi3 - 1 (infinity without a bound).
  double upper_bound = std::numeric_limits<double>::infinity();
  double gap = std::numeric_limits<double>::infinity();
  Phi3Bound bound;
  double min_distance = 0.0, min_distance_grid = 0.0, min_distance_continuous = 0.0;  // m
  Eigen::VectorXd controls;  // stacked (fleet.h); the best feasible solution, if any
  // d phi3 / d zeta at the best solution (Phi3Problem::InitialStateGradient), when its local
  // solve converged (or stalled at stationarity): a search direction for psi.
  Eigen::VectorXd zeta_gradient;
  std::vector<Phi3Start> starts;
  int combinations = 0;     // combination-search nodes visited
  int distinct_maxima = 0;  // distinct local maxima among the feasible local solves
  double spread = 0.0;      // m^2, max - min of the feasible local values
  int iterations = 0, evaluations = 0;
  bool verified = false;  // the checker agrees: feasible and the same min distance
  double time_s = 0.0;
};

// Checks that zeta lies in the domain of phi3, S^Nv (24) (or, for measured states, S grown by
// eta): finite, every position inside region.region's disk/ball, every model state bound
// satisfied. False with a message naming the vehicle, the quantity, its value and the range
// otherwise. `note` (may be null) is set when zeta is not in I(r) (25) (two vehicles closer
// than region.separation): phi3 is still defined there.
bool CheckInitialState(const Fleet& fleet, const InitialRegion& region, const Eigen::VectorXd& zeta,
                       std::string* error, std::string* note);

// Per-thread solver (it owns the problem workspaces). `fleet` must outlive it; it needs at
// least two vehicles (throws std::invalid_argument otherwise).
namespace internal {
class StartLibrary;
}

class Phi3Solver {
 public:
  // phi3 of the problem the solvers see: `planning`'s nominal problem, from initial states of
  // its InitialRegionFor.
  // `shared`: descriptions of (45) for the same fleet, grid and planning problem that other
  // threads' solvers use too (null: this solver builds its own).
  Phi3Solver(const Fleet& fleet, const TimeGrid& grid, const PlanningSpec& planning,
             const Phi3Options& options = {}, std::shared_ptr<Phi3Descriptions> shared = nullptr);
  // phi3 of `spec` with its disturbance bound, if any: of PlanningSpec(spec, Delta).
  Phi3Solver(const Fleet& fleet, const TimeGrid& grid, const ProblemSpec& spec,
             const Phi3Options& options = {});
  ~Phi3Solver();
  // phi3(r, zeta); r > 0 overrides spec.safety.r. A warm start (controls, e.g. the solution
  // at a nearby zeta) is one more local solve, run before the combinations'. `enough` (m^2):
  // the caller only needs to know whether phi3 is below it (a search comparing with the best
  // so far), so the multi-start, and each local solve, ends at the first feasible control
  // keeping it; the value is then that control's, `local`, a lower bound >= enough.
  Phi3Result Solve(const Eigen::VectorXd& zeta, double r = 0.0,
                   const Eigen::VectorXd* warm_start = nullptr,
                   double enough = std::numeric_limits<double>::infinity());
  // A local solve of (45) from given controls (no multi-start).
  MinimaxResult SolveLocal(const Eigen::VectorXd& zeta, const Eigen::VectorXd& u0, double r = 0.0);
  // Tries to prove phi3(r, zeta) <= target with the a-priori bound and the relaxations of the
  // pairs closest at `controls` (a feasible solution).
  Phi3Bound Bound(const Eigen::VectorXd& zeta, const Eigen::VectorXd& controls, double r,
                  double target);
  const Phi3Options& options() const { return options_; }

 private:
  Phi3Problem& ProblemFor(double r);
  Phi3BoundSolver& BoundFor(double r);
  // A local solve from u (in place), the first `pinned[i]` steps of vehicle i held fixed while
  // the rest repairs a violation; true when it ended feasible.
  bool Repair(Phi3Problem& problem, const std::vector<int>& pinned, Eigen::VectorXd* u);
  // Random start `index` (Phi3Starts::kRandom).
  void RandomControls(int index, Eigen::VectorXd* u) const;
  // One local solve of `problem` within what is left of the Solve's time budget.
  MinimaxResult LocalSolve(Phi3Problem& problem, const Eigen::VectorXd& u0);
  double Seconds() const;  // since the current Solve started

  const ProblemSpec& spec() const { return planning_.problem(); }

  const Fleet* fleet_;
  TimeGrid grid_;
  PlanningSpec planning_;
  Phi3Options options_;
  std::shared_ptr<Phi3Descriptions> descriptions_;
  std::map<double, std::unique_ptr<Phi3Problem>> problems_;  // this solver's workspaces
  std::map<double, std::unique_ptr<Phi3BoundSolver>> bounds_;
  std::unique_ptr<internal::StartLibrary> starts_;
  std::chrono::steady_clock::time_point solve_start_;
  double deadline_s_ = 0.0;  // s after solve_start_; 0: none
  double enough_ = std::numeric_limits<double>::infinity();  // of the current Solve, m^2
};

}  // namespace fleetrhc

#endif  // FLEETRHC_SAFETY_PHI3_H_
