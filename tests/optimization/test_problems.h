// A bank of classic min-max test problems with published optimal values, for testing every
// MinimaxProblem backend the way Drake tests its solvers: loop over AllTestProblems(), solve
// from info.x0, compare with info.optimal_value (and info.x_star where published).
//
// Each problem is transcribed from its source (cited per problem in test_problems.cc) with exact
// analytic gradients; test_problems_test.cc checks the gradients against finite differences and
// the transcription against the published optimum.
#ifndef FLEETRHC_TESTS_OPTIMIZATION_TEST_PROBLEMS_H_
#define FLEETRHC_TESTS_OPTIMIZATION_TEST_PROBLEMS_H_

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "fleetrhc/optimization/minimax_problem.h"

namespace fleetrhc::test {

// Base of the bank's problems: closed-form pieces whose values and gradients come from one
// Compute(). Gradients are cached on Evaluate(x, true, ...) only, so a value-only evaluation at
// a trial point leaves the gradients at the last x evaluated with gradients (the contract of
// MinimaxProblem). Misuse by a solver (a gradient before any Evaluate(x, true, ...), an index out
// of range, a wrong x size) throws std::logic_error / std::out_of_range / std::invalid_argument.
class AnalyticMinimaxProblem : public MinimaxProblem {
 public:
  int NumVariables() const override { return num_variables_; }
  int NumObjectives() const override { return num_objectives_; }
  int NumConstraints() const override { return num_constraints_; }
  void Bounds(Eigen::VectorXd* lower, Eigen::VectorXd* upper) const override;
  bool Evaluate(const Eigen::VectorXd& x, bool with_gradients, Eigen::VectorXd* f,
                Eigen::VectorXd* g) override;
  void ObjectiveGradient(int j, Eigen::Ref<Eigen::VectorXd> grad) override;
  void ConstraintGradient(int k, Eigen::Ref<Eigen::VectorXd> grad) override;

  // Call counts since construction, for solver tests that bound the work done.
  int num_evaluations() const { return num_evaluations_; }
  int num_gradient_evaluations() const { return num_gradient_evaluations_; }

 protected:
  // All bounds infinite; a derived class may tighten lower_ / upper_ in its constructor.
  AnalyticMinimaxProblem(int num_variables, int num_objectives, int num_constraints);

  // Fills f (NumObjectives()) and g (NumConstraints()), already sized, at x; if df / dg are not
  // null, also their Jacobians (one row per piece, already sized and zeroed).
  virtual void Compute(const Eigen::VectorXd& x, Eigen::VectorXd* f, Eigen::VectorXd* g,
                       Eigen::MatrixXd* df, Eigen::MatrixXd* dg) const = 0;

  Eigen::VectorXd lower_, upper_;

 private:
  int num_variables_, num_objectives_, num_constraints_;
  Eigen::MatrixXd df_, dg_;  // Jacobians at the last Evaluate(x, true, ...)
  bool have_gradients_ = false;
  int num_evaluations_ = 0, num_gradient_evaluations_ = 0;
};

struct TestProblemInfo {
  std::string name;        // a valid GoogleTest parameter name (letters and digits)
  Eigen::VectorXd x0;      // the source's standard starting point
  double optimal_value;    // the published f* = min max_j f_j (subject to g <= 0, bounds)
  Eigen::VectorXd x_star;  // a published minimizer; empty if none is published
  std::string source;      // where definition, x0, f* and x* come from
  // Absolute tolerance on |max_j f_j(x_star) - optimal_value|: half a unit in the last published
  // digit of f*, plus the change of max_j f_j from rounding x_star to its published digits.
  double value_tolerance;
};

struct TestProblem {
  TestProblemInfo info;
  // A fresh problem object (problems hold evaluation state: one per concurrent solve).
  std::function<std::unique_ptr<MinimaxProblem>()> make;
};

// Prints the problem's name (for GoogleTest parameters; otherwise they print as bytes).
void PrintTo(const TestProblem& problem, std::ostream* os);

// Every problem of the bank, in a fixed order.
std::vector<TestProblem> AllTestProblems();

// Smooth problems with one objective piece and a second-order model (ObjectiveMetric): the
// Gauss-Newton Rosenbrock, and HS3 (a singular Hessian, an active bound), HS21 and HS35 (of
// the bank) with their exact Hessians. The first-order method needs thousands of iterations
// on Rosenbrock; a solver with the metric needs tens.
std::vector<TestProblem> MetricTestProblems();

// The bank's problem called `name`; throws std::invalid_argument if there is none.
TestProblem FindTestProblem(const std::string& name);

}  // namespace fleetrhc::test

#endif  // FLEETRHC_TESTS_OPTIMIZATION_TEST_PROBLEMS_H_
