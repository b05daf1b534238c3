#include "fleetrhc/optimization/minimax_solver.h"

#include <cmath>
#include <stdexcept>

namespace fleetrhc {

namespace {

MinimaxResult Invalid(std::string message) {
  MinimaxResult result;
  result.status = SolverStatus::kInvalidInput;
  result.message = std::move(message);
  return result;
}

// The checks every backend shares, so that all reject the same input the same way.
bool CheckInput(MinimaxProblem& problem, const Eigen::VectorXd& x0, std::string* error) {
  const int n = problem.NumVariables();
  if (problem.NumObjectives() < 1) {
    *error = "the problem has no objective piece (expected at least 1)";
    return false;
  }
  if (x0.size() != n) {
    *error = "x0 has " + std::to_string(x0.size()) + " entries, expected " + std::to_string(n);
    return false;
  }
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(x0(i))) {
      *error = "x0[" + std::to_string(i) + "] = " + std::to_string(x0(i)) +
               ": expected a finite number";
      return false;
    }
  }
  Eigen::VectorXd lower, upper;
  problem.Bounds(&lower, &upper);
  if (lower.size() != n || upper.size() != n) {
    *error = "the problem's bounds have " + std::to_string(lower.size()) + " and " +
             std::to_string(upper.size()) + " entries, expected " + std::to_string(n);
    return false;
  }
  for (int i = 0; i < n; ++i) {
    if (std::isnan(lower(i)) || std::isnan(upper(i)) || lower(i) > upper(i)) {
      *error = "bounds of x[" + std::to_string(i) + "] are [" + std::to_string(lower(i)) + ", " +
               std::to_string(upper(i)) + "]: expected lower <= upper, neither NaN";
      return false;
    }
  }
  return true;
}

}  // namespace

MinimaxResult MinimaxSolver::Solve(MinimaxProblem& problem, const Eigen::VectorXd& x0) const {
  std::string error;
  if (!Validate(&error)) return Invalid(Name() + ": " + error);
  if (!CheckInput(problem, x0, &error)) return Invalid(Name() + ": " + error);
  return DoSolve(problem, x0);
}

void PolakHeSolver::SetLimits(const SolverLimits& limits) {
  options_.max_iterations = limits.max_iterations;
  options_.max_time_s = limits.max_time_s;
}

MinimaxResult PolakHeSolver::DoSolve(MinimaxProblem& problem, const Eigen::VectorXd& x0) const {
  return SolvePolakHe(problem, x0, options_);
}

void IpoptSolver::SetLimits(const SolverLimits& limits) {
  options_.max_iterations = limits.max_iterations;
  options_.max_cpu_time_s = limits.max_time_s > 0.0 ? limits.max_time_s : 1e6;
}

MinimaxResult IpoptSolver::DoSolve(MinimaxProblem& problem, const Eigen::VectorXd& x0) const {
  try {
    return SolveWithIpopt(problem, x0, options_);
  } catch (const std::invalid_argument& e) {  // e.g. a malformed gradient support
    return Invalid(std::string("ipopt: ") + e.what());
  }
}

std::vector<std::string> SolverNames() {
  return {"polak_he", "polak_he_gn", "ipopt", "ipopt_gn"};
}

std::unique_ptr<MinimaxSolver> MakeSolver(const std::string& name, std::string* error) {
  if (name == "polak_he") return std::make_unique<PolakHeSolver>();
  if (name == "polak_he_gn") {
    PolakHeOptions o;
    o.metric = PolakHeMetric::kProblem;
    return std::make_unique<PolakHeSolver>(o, "polak_he_gn");
  }
  if (name == "ipopt") return std::make_unique<IpoptSolver>();
  if (name == "ipopt_gn") {
    IpoptOptions o;
    o.use_problem_metric = true;
    return std::make_unique<IpoptSolver>(o, "ipopt_gn");
  }
  if (error != nullptr) {
    *error = "unknown solver '" + name + "': expected one of";
    for (const std::string& n : SolverNames()) *error += " " + n;
  }
  return nullptr;
}

}  // namespace fleetrhc
