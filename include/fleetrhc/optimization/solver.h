// What every min-max backend returns (Polak-He, IPOPT): a status, never an exception for not
// converging.
#ifndef FLEETRHC_OPTIMIZATION_SOLVER_H_
#define FLEETRHC_OPTIMIZATION_SOLVER_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "fleetrhc/optimization/minimax_problem.h"

namespace fleetrhc {

enum class SolverStatus {
  kConverged,         // optimality measure below tolerance at a feasible point
  kIterationLimit,    // max_iterations reached; x is the best feasible iterate if any
  kEvaluationLimit,   // max_evaluations reached
  kTimeLimit,         // the wall-clock limit was reached
  kStepFailure,       // the line search found no acceptable step
  kInfeasible,        // converged to a point that violates a constraint (a local minimum of
                      // the constraint violation): no feasible point was found
  kNumericalFailure,  // non-finite values, or the subproblem could not be solved
  kInvalidInput,      // options out of range, or an x0 / problem the solver cannot take
  kTargetReached,     // a feasible iterate reached the caller's target (PolakHeOptions::target)
};
std::string ToString(SolverStatus status);

// One iteration of a solve, for logs and plots.
struct IterationLog {
  int iteration = 0;
  double objective = 0.0;   // psi0 after the step (IPOPT: its objective, the epigraph s)
  double violation = 0.0;   // psi+ after the step (IPOPT: inf_pr)
  double optimality = 0.0;  // Polak-He: -theta of the step's subproblem (IPOPT: inf_du)
  double step = 0.0;        // accepted step length (IPOPT: alpha_pr)
  int active = 0;           // Polak-He: epsilon-active pieces of the subproblem
  bool metric = false;      // Polak-He: the direction came from the problem's metric
};

struct MinimaxResult {
  SolverStatus status = SolverStatus::kNumericalFailure;
  std::string message;
  Eigen::VectorXd x;          // final iterate
  double objective = 0.0;     // psi0(x) = max_j f_j(x)
  double max_violation = 0.0; // psi+(x) = max(0, max_k g_k(x))
  double optimality = 0.0;    // -theta(x) for Polak-He (>= 0, 0 at a stationary point)
  int iterations = 0;
  int evaluations = 0;        // value evaluations (Evaluate calls)
  int gradient_evaluations = 0;
  // Multipliers of the last direction subproblem solved (at the final iterate when the solve
  // converged; at the previous one when a limit stopped it): on each f_j (sum to 1) and on
  // each g_k (>= 0).
  Eigen::VectorXd objective_multipliers, constraint_multipliers;
  std::vector<int> active_set_sizes;  // epsilon-active pieces per iteration
  // Polak-He: iterations whose direction came from the problem's metric / from delta I.
  int metric_iterations = 0, identity_iterations = 0;
  double time_s = 0.0;
  std::vector<IterationLog> log;  // one entry per accepted iteration

  bool feasible(double tolerance) const { return max_violation <= tolerance; }
  // One paragraph: status and message, objective, violation, optimality, iterations,
  // evaluations and time.
  std::string BriefReport() const;
};

}  // namespace fleetrhc

#endif  // FLEETRHC_OPTIMIZATION_SOLVER_H_
