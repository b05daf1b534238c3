#include "fleetrhc/optimization/solver.h"

#include <numeric>
#include <sstream>
#include <stdexcept>

namespace fleetrhc {

std::string ToString(SolverStatus status) {
  switch (status) {
    case SolverStatus::kConverged: return "converged";
    case SolverStatus::kIterationLimit: return "iteration_limit";
    case SolverStatus::kEvaluationLimit: return "evaluation_limit";
    case SolverStatus::kTimeLimit: return "time_limit";
    case SolverStatus::kStepFailure: return "step_failure";
    case SolverStatus::kInfeasible: return "infeasible";
    case SolverStatus::kNumericalFailure: return "numerical_failure";
    case SolverStatus::kInvalidInput: return "invalid_input";
    case SolverStatus::kTargetReached: return "target_reached";
  }
  return "unknown";
}

std::string MinimaxResult::BriefReport() const {
  std::ostringstream out;
  out << ToString(status);
  if (!message.empty()) out << " (" << message << ")";
  out << ": objective " << objective << ", violation " << max_violation << ", optimality "
      << optimality << " after " << iterations << " iterations";
  if (metric_iterations > 0) out << " (" << metric_iterations << " with the problem's metric)";
  out << ", " << evaluations << " evaluations (" << gradient_evaluations << " gradients) in "
      << time_s << " s.";
  return out.str();
}

void MinimaxProblem::ObjectiveSupport(int /*j*/, std::vector<int>* indices) const {
  indices->resize(NumVariables());
  std::iota(indices->begin(), indices->end(), 0);
}

void MinimaxProblem::ConstraintSupport(int /*k*/, std::vector<int>* indices) const {
  indices->resize(NumVariables());
  std::iota(indices->begin(), indices->end(), 0);
}

void MinimaxProblem::ObjectiveGradientOnSupport(int /*j*/, double* /*values*/) {
  throw std::logic_error("MinimaxProblem: ObjectiveGradientOnSupport is not implemented");
}

void MinimaxProblem::ConstraintGradientOnSupport(int /*k*/, double* /*values*/) {
  throw std::logic_error("MinimaxProblem: ConstraintGradientOnSupport is not implemented");
}

}  // namespace fleetrhc
