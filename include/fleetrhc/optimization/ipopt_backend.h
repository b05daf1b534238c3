// The IPOPT backend: solves a MinimaxProblem as the equivalent smooth NLP (44)
//
//   minimize_{x, s}  s   subject to  f_j(x) - s <= 0 (all j),  g_k(x) <= 0 (all k),
//                                    lower <= x <= upper,
//
// with exact sparse constraint Jacobians built from the problem's ObjectiveSupport /
// ConstraintSupport and a limited-memory quasi-Newton Hessian (only first derivatives are
// available).
//
// Thread safety: Debian's IPOPT links a sequential MUMPS that is not thread-safe, so every
// SolveWithIpopt call in the process runs behind one process-wide mutex (the problem's callbacks
// during the solve included; the evaluations at x0 and at the final x run outside it).
// Concurrent callers are safe but serialised; for parallel IPOPT solves use several processes.
#ifndef FLEETRHC_OPTIMIZATION_IPOPT_BACKEND_H_
#define FLEETRHC_OPTIMIZATION_IPOPT_BACKEND_H_

#include <Eigen/Core>
#include <string>

#include "fleetrhc/optimization/minimax_problem.h"
#include "fleetrhc/optimization/solver.h"

namespace fleetrhc {

// Options of the IPOPT backend. Fixed choices, not options: hessian_approximation =
// limited-memory (quasi-Newton; "exact" with use_problem_metric), mu_strategy = adaptive,
// no options file is read (a stray ipopt.opt in the working directory is ignored), and the
// banner is suppressed ("sb" = "yes").
struct IpoptOptions {
  // IPOPT "tol": convergence tolerance on the scaled NLP error (dimensionless), > 0.
  double tolerance = 1e-8;
  // IPOPT "constr_viol_tol" and "acceptable_constr_viol_tol": largest unscaled g_k (units of
  // g) at a point reported as converged, > 0. IPOPT's own defaults are 1e-4 and 1e-2.
  double constraint_tolerance = 1e-6;
  // IPOPT "max_iter": interior-point iterations, >= 0; beyond it, kIterationLimit.
  int max_iterations = 3000;
  // IPOPT "max_cpu_time" (seconds, > 0, finite); beyond it, kIterationLimit. IPOPT measures the
  // CPU time of the whole process, so work on other threads counts too.
  double max_cpu_time_s = 1e6;
  // IPOPT "print_level", 0..12 (0 = silent, 5 = IPOPT's usual iteration log on stdout).
  int print_level = 0;
  // For a problem with one objective piece and a second-order model (ObjectiveMetric): give
  // IPOPT the Lagrangian's Hessian lambda_0 B(x) (the Gauss-Newton model; the constraints'
  // curvature left out) in place of the limited-memory approximation.
  bool use_problem_metric = false;

  // True if every field is in range; otherwise false, and *error (if not null) names the field,
  // the value found and the range expected.
  bool Validate(std::string* error) const;
};

// Solves `problem` from x0 (NumVariables() entries; clipped into the bounds before use) with
// IPOPT; s starts at max_j f_j(x0). Does not throw for a failed solve: the status says what
// happened (Solve_Succeeded / Solved_To_Acceptable_Level -> kConverged, Infeasible_Problem_
// Detected -> kInfeasible, Maximum_Iterations_Exceeded / Maximum_CpuTime_Exceeded ->
// kIterationLimit, Restoration_Failed / Error_In_Step_Computation -> kStepFailure, anything else
// -> kNumericalFailure). objective and max_violation are recomputed by the problem at the final
// x (never IPOPT's s); kConverged is never reported with a non-finite value, nor with
// max_violation above options.constraint_tolerance (both become kNumericalFailure).
// objective_multipliers are the multipliers of the rows f_j - s <= 0 (>= 0, summing to 1 at a
// KKT point), constraint_multipliers those of g_k <= 0 (>= 0). iterations are IPOPT's,
// evaluations count Evaluate calls, gradient_evaluations the Evaluate(x, true, ...) calls;
// time_s is wall time excluding the wait for the process-wide IPOPT mutex. optimality stays 0
// and active_set_sizes empty (they are Polak-He notions).
//
// Contract on the problem: the gradient of each piece is zero outside its declared support
// (entries outside it are ignored), and supports are ascending, without repeats. When
// HasSparseGradients() is true the *GradientOnSupport calls are used instead of the dense ones.
//
// Throws std::invalid_argument if the options fail Validate(), x0 has the wrong size or a
// non-finite entry, a bound is NaN or lower > upper, the problem has no objective piece, or a
// support is malformed (out of range or not strictly ascending).
MinimaxResult SolveWithIpopt(MinimaxProblem& problem, const Eigen::VectorXd& x0,
                             const IpoptOptions& options = {});

}  // namespace fleetrhc

#endif  // FLEETRHC_OPTIMIZATION_IPOPT_BACKEND_H_
