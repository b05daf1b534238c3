// SolveWithIpopt in a build without IPOPT (FLEETRHC_WITH_IPOPT=OFF, or no coinor-libipopt-dev):
// the same contract on bad input, and a failed status for every solve.
#include <cmath>
#include <stdexcept>
#include <string>

#include "fleetrhc/optimization/ipopt_backend.h"

namespace fleetrhc {

MinimaxResult SolveWithIpopt(MinimaxProblem& problem, const Eigen::VectorXd& x0,
                             const IpoptOptions& options) {
  std::string error;
  if (!options.Validate(&error)) throw std::invalid_argument("SolveWithIpopt: " + error);
  if (x0.size() != problem.NumVariables()) {
    throw std::invalid_argument("SolveWithIpopt: x0 has " + std::to_string(x0.size()) +
                                " entries; expected NumVariables() = " +
                                std::to_string(problem.NumVariables()));
  }
  MinimaxResult result;
  result.status = SolverStatus::kNumericalFailure;
  result.message = "fleetrhc was built without IPOPT (install coinor-libipopt-dev and rebuild "
                   "with FLEETRHC_WITH_IPOPT=ON)";
  result.x = x0;
  result.objective = INFINITY;
  result.max_violation = INFINITY;
  return result;
}

}  // namespace fleetrhc
