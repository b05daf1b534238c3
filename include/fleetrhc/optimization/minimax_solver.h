// One contract for every min-max backend, and a registry by name:
//
//   "polak_he"     the paper's first-order Polak-He (metric delta I)
//   "polak_he_gn"  Polak-He with the problem's second-order model in the direction subproblem
//                  (Gauss-Newton for least-squares costs; PolakHeMetric::kProblem), falling
//                  back to delta I where the problem has none
//   "ipopt"        IPOPT on the epigraph NLP (44), limited-memory quasi-Newton
//   "ipopt_gn"     IPOPT with the problem's second-order model as the Lagrangian's Hessian
//                  (IpoptOptions::use_problem_metric), limited-memory where it has none
//
// The same error behaviour for all: a solver never throws for bad input. Options out of range,
// an x0 of the wrong size or with a non-finite entry, NaN or crossed bounds, or a problem with
// no objective piece give a result with status kInvalidInput and a message naming what is
// wrong; a solve that does not converge gives its status (solver.h). Every result carries the
// per-iteration log and BriefReport().
#ifndef FLEETRHC_OPTIMIZATION_MINIMAX_SOLVER_H_
#define FLEETRHC_OPTIMIZATION_MINIMAX_SOLVER_H_

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "fleetrhc/optimization/ipopt_backend.h"
#include "fleetrhc/optimization/minimax_problem.h"
#include "fleetrhc/optimization/polak_he.h"
#include "fleetrhc/optimization/solver.h"

namespace fleetrhc {

// What every backend understands; each maps it onto its own options.
struct SolverLimits {
  int max_iterations = 1000;
  double max_time_s = 0.0;  // wall clock (IPOPT: CPU time); 0 = none
};

class MinimaxSolver {
 public:
  virtual ~MinimaxSolver() = default;
  virtual std::string Name() const = 0;
  // False with a message naming the option, the value found and what was expected.
  virtual bool Validate(std::string* error) const = 0;
  virtual void SetLimits(const SolverLimits& limits) = 0;
  // Solves from x0 (projected onto the bounds). Thread-safe for distinct problem objects.
  MinimaxResult Solve(MinimaxProblem& problem, const Eigen::VectorXd& x0) const;

 protected:
  // Called with validated options and input.
  virtual MinimaxResult DoSolve(MinimaxProblem& problem, const Eigen::VectorXd& x0) const = 0;
};

class PolakHeSolver : public MinimaxSolver {
 public:
  explicit PolakHeSolver(const PolakHeOptions& options = {}, std::string name = "polak_he")
      : options_(options), name_(std::move(name)) {}
  std::string Name() const override { return name_; }
  bool Validate(std::string* error) const override { return options_.Validate(error); }
  void SetLimits(const SolverLimits& limits) override;
  PolakHeOptions& options() { return options_; }
  const PolakHeOptions& options() const { return options_; }

 protected:
  MinimaxResult DoSolve(MinimaxProblem& problem, const Eigen::VectorXd& x0) const override;

 private:
  PolakHeOptions options_;
  std::string name_;
};

class IpoptSolver : public MinimaxSolver {
 public:
  explicit IpoptSolver(const IpoptOptions& options = {}, std::string name = "ipopt")
      : options_(options), name_(std::move(name)) {}
  std::string Name() const override { return name_; }
  bool Validate(std::string* error) const override { return options_.Validate(error); }
  void SetLimits(const SolverLimits& limits) override;
  IpoptOptions& options() { return options_; }

 protected:
  MinimaxResult DoSolve(MinimaxProblem& problem, const Eigen::VectorXd& x0) const override;

 private:
  IpoptOptions options_;
  std::string name_;
};

// The registered names, in the order above.
std::vector<std::string> SolverNames();
// A solver with its default options, or null (and *error says which names exist).
std::unique_ptr<MinimaxSolver> MakeSolver(const std::string& name, std::string* error = nullptr);

}  // namespace fleetrhc

#endif  // FLEETRHC_OPTIMIZATION_MINIMAX_SOLVER_H_
