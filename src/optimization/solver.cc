#include "fleetrhc/optimization/solver.h"

#include <numeric>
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
  }
  return "unknown";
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
