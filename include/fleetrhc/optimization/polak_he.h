// The Polak-He method with epsilon-active sets for constrained min-max problems (Polak,
// "Optimization: Algorithms and Consistent Approximations", Sect. 2.6; the paper's solver
// for phi3). At x, with psi0 = max_j f_j, psi = max_k g_k, psi+ = max(0, psi), the search
// direction h solves
//
//   theta(x) = min_h max{ max_{j in J_eps} f_j - psi0 - gamma psi+ + <grad f_j, h>,
//                         max_{k in K_eps} g_k - psi+ + <grad g_k, h> } + (delta/2) |h|^2
//
// subject to lower <= x + h <= upper, over the epsilon-active pieces
// J_eps = {j : f_j >= psi0 - eps}, K_eps = {k : g_k >= psi+ - eps}. theta <= 0, with
// theta = 0 exactly at stationary points; the step is the largest beta^l that passes an
// Armijo test with parameter alpha (on psi0 keeping psi <= 0 when feasible, on psi+ when not).
#ifndef FLEETRHC_OPTIMIZATION_POLAK_HE_H_
#define FLEETRHC_OPTIMIZATION_POLAK_HE_H_

#include <limits>
#include <string>

#include "fleetrhc/optimization/minimax_problem.h"
#include "fleetrhc/optimization/simplex_qp.h"
#include "fleetrhc/optimization/solver.h"

namespace fleetrhc {

// The metric of the direction subproblem: the paper's delta I, or the problem's second-order
// model B + delta_B I (MinimaxProblem::ObjectiveMetric, e.g. Gauss-Newton) solved by MetricQp.
// An iteration where the model is unavailable, or its subproblem fails, or its step fails the
// line search, falls back to delta I, so kProblem keeps the first-order method's convergence.
enum class PolakHeMetric { kIdentity, kProblem };

struct PolakHeOptions {
  double delta = 1.0;        // weight of (1/2)|h|^2 in theta (paper: 1)
  double gamma = 10.0;       // weight of the violation psi+ on the objective pieces (paper: 10)
  double alpha = 0.1;        // Armijo sufficient-decrease fraction, in (0, 1) (paper: 0.1)
  double beta = 0.85;        // step reduction factor, in (0, 1) (paper: 0.85)
  double epsilon = 1000.0;   // epsilon-active threshold, units of f (paper: 1000 m^2)
  // Threshold for the constraints, units of g; < 0 means `epsilon` (the paper's rule). A
  // strictly feasible constraint in the subproblem floors theta at its margin g_k when the
  // box keeps its linearisation from decreasing (e.g. a speed bound 0.37 m/s away whose
  // acceleration is at its bound): the paper's 1000 makes every speed bound (m/s) active and
  // the method creep at that margin per iteration. 0.1 took ~90x fewer iterations on the
  // paper's fleet (docs/solvers.md). A step that fails with the reduced set is retried
  // with `epsilon`.
  double constraint_epsilon = 0.1;
  // Converged when -theta <= optimality_tolerance * (1 + |psi0|) at a feasible point.
  double optimality_tolerance = 1e-9;
  // A point is feasible when psi <= feasibility_tolerance (the line search keeps psi <= this).
  double feasibility_tolerance = 0.0;
  int max_iterations = 1000;
  int max_evaluations = 20000;  // Evaluate() calls, including line-search trials
  int max_step_reductions = 80;  // beta^80 ~ 2e-6
  double max_time_s = 0.0;       // wall-clock limit; 0 = none
  // Stop (kTargetReached) at the first feasible iterate with psi0 <= target: a caller that
  // only needs to know whether the optimum is below some value (-inf: never).
  double target = -std::numeric_limits<double>::infinity();
  SimplexQpOptions qp;
  PolakHeMetric metric = PolakHeMetric::kIdentity;
  // Levenberg-Marquardt regularisation of the metric: (1 + r) B on the diagonal plus
  // 1e-10 max diag(B) I, r = metric_regularization: relative to each variable's own curvature.
  double metric_regularization = 1e-6;
  // The metric's subproblem weighs each constraint piece by W: its linearisation must then
  // fall by theta / W, not by theta, so a step that cuts the objective by much more than a
  // constraint's slack is not cut to that slack (the objective and the constraints have
  // their own units). W -> inf gives the SQP subproblem's linearised constraints.
  double metric_constraint_weight = 100.0;
  // gamma of the metric's subproblem (the weight of psi+ on the objective pieces).
  double metric_gamma = 1.0;

  // False with a message naming the field when an option is out of range.
  bool Validate(std::string* error) const;
};

// Solves from x0 (projected onto the bounds). Thread-safe: all state is local to the call
// (the problem object must not be shared between concurrent solves). Buffers are allocated
// once per call, none in the iteration loop.
MinimaxResult SolvePolakHe(MinimaxProblem& problem, const Eigen::VectorXd& x0,
                           const PolakHeOptions& options = {});

}  // namespace fleetrhc

#endif  // FLEETRHC_OPTIMIZATION_POLAK_HE_H_
