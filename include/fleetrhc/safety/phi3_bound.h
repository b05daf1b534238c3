// Proven upper bounds on phi3(r, zeta) (42): phi3 <= U for the exact discrete problem.
//
// A multi-start gives phi3 from below only (a feasible control is a certificate of
// phi3 >= its value). A value below rho_min^2 refutes a separation only with an upper bound at
// the same zeta, and a value is called optimal only when an upper bound meets it. Two bounds,
// both relaxations of (42) (fewer constraints and pieces can only raise the max):
//
// - a-priori: the pieces of steps 0 and 1 alone. Under explicit Euler z(1) does not depend on
//   u, so phi3 <= min over pairs of d^2(0), d^2(1) (and the first segment) exactly.
// - pair relaxation: one pair (i, j) alone over its first K steps, keeping only its own state
//   bounds (speeds) at steps 1..K:  max over u_i(0..K-1), u_j(0..K-1) of the minimum of its
//   separation pieces over steps 0..K. Tight exactly when the pair's early encounter decides
//   phi3 (the configurations that decide psi). Solved to a proven bound by branch and bound
//   over boxes of those controls: enclosures of both rollouts (interval_rollout.h) bound every
//   piece naturally and by a first-order form with an interval remainder; the affine forms of
//   the pieces, and the pair's linearised state bounds as penalty pieces, give a small LP over
//   the box whose dual value at the multipliers of SimplexQp is a valid bound for any
//   multipliers (quadratic convergence at ties between steps); a monotonicity test collapses
//   controls whose every relevant piece grows (and no state bound tightens) toward one face.
// - triple relaxation: the same for the closest pair and the vehicle closest to it, all three
//   pairs' pieces (converging triples, where no pair alone is the binding one).
//
// Every number is an enclosure (interval.h): the bound holds despite rounding. It needs the
// models' EncloseDynamics (every built-in has it); without it the bound is infinite.
#ifndef FLEETRHC_SAFETY_PHI3_BOUND_H_
#define FLEETRHC_SAFETY_PHI3_BOUND_H_

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "fleetrhc/discretization/fleet.h"
#include "fleetrhc/discretization/interval_rollout.h"
#include "fleetrhc/discretization/time_grid.h"
#include "fleetrhc/optimization/simplex_qp.h"
#include "fleetrhc/problem/fleet_problem.h"

namespace fleetrhc {

struct Phi3BoundOptions {
  int max_nodes = 3000;      // boxes per relaxation; twice that in all of one Prove
  int max_variables = 64;    // controls of one relaxation (2 vehicles x K steps x inputs)
  // K = the pair's binding step at the given solution + extra_steps (a segment binding at
  // step k needs z(k + 1)); grown by extra_steps, at most `rounds` times, while the
  // relaxation's own best binds at its last step (the pair still closing).
  int extra_steps = 2;
  int rounds = 3;
  int max_pairs = 2;         // relaxations tried, closest pair at the solution first
  // Then the closest pair with the vehicle closest to it (converging triples), when no pair's
  // relaxation proves the target.
  int max_triples = 1;
  bool Validate(std::string* error) const;
};

struct Phi3Bound {
  // m^2: phi3(r, zeta) <= upper_bound (infinity when nothing was proven).
  double upper_bound = std::numeric_limits<double>::infinity();
  std::string method = "none";  // "a-priori" | "pair relaxation" | "triple relaxation" | "none"
  int vehicle_i = -1, vehicle_j = -1;  // the pair of the relaxation that gave upper_bound
  std::vector<int> vehicles;           // all the vehicles of that relaxation
  int steps = 0;                       // its K
  int nodes = 0;                       // boxes bounded in all
  // m^2: the best value the relaxation itself reached (a lower bound on the relaxation's max,
  // not on phi3); above the target, that relaxation cannot prove it.
  double relaxation_value = -std::numeric_limits<double>::infinity();
  double time_s = 0.0;
};

// One object per thread (it owns the rollouts and the LP workspace). `fleet` must outlive it.
class Phi3BoundSolver {
 public:
  Phi3BoundSolver(const Fleet& fleet, const TimeGrid& grid, const ProblemSpec& spec,
                  const Phi3BoundOptions& options = {});
  ~Phi3BoundSolver();

  // The a-priori bound: every pair's pieces over steps 0..1, enclosed over the whole input box.
  Phi3Bound Apriori(const Eigen::VectorXd& zeta);

  // Tries to prove phi3(zeta) <= target: the a-priori bound, then the relaxations of the pairs
  // closest at `controls` (a feasible solution of (42), stacked), then of a triple. Stops as
  // soon as a bound is <= target; otherwise returns the least bound found. max_nodes > 0
  // overrides the options' boxes per relaxation (more for a refutation, fewer for a first try).
  Phi3Bound Prove(const Eigen::VectorXd& zeta, const Eigen::VectorXd& controls, double target,
                  int max_nodes = 0);

  // The relaxation of pair (i, j) over steps 0..K (1 <= K <= N_Delta), branch and bound until
  // its bound is <= target, its own best exceeds target, or max_nodes.
  Phi3Bound PairRelaxation(const Eigen::VectorXd& zeta, int i, int j, int K, double target);
  // The same for any few vehicles (a triple: every pair's pieces, every member's state bounds).
  Phi3Bound SubsetRelaxation(const Eigen::VectorXd& zeta, const std::vector<int>& vehicles, int K,
                             double target);

 private:
  class Relaxation;
  const Fleet* fleet_;
  TimeGrid grid_;
  ProblemSpec spec_;
  Phi3BoundOptions options_;
  std::vector<std::unique_ptr<IntervalRollout>> apriori_;  // K = 1, per vehicle
  std::unique_ptr<SimplexQp> lp_;
  int budget_ = 0;  // boxes per relaxation in the current Prove (0: the options')
};

}  // namespace fleetrhc

#endif  // FLEETRHC_SAFETY_PHI3_BOUND_H_
