// The generic constrained min-max problem that every backend solves:
//
//   minimize_x  psi0(x) = max_j f_j(x)   subject to  g_k(x) <= 0,  lower <= x <= upper,
//
// given as values and gradients of each piece. Nothing here knows about vehicles: the
// safety layer assembles phi3 (45) as such a problem, and the test bank assembles the classic
// minimax problems.
//
// A problem object may hold evaluation state (e.g. a rollout workspace), so it is used by one
// solve at a time; parallel solves use one problem object each.
#ifndef FLEETRHC_OPTIMIZATION_MINIMAX_PROBLEM_H_
#define FLEETRHC_OPTIMIZATION_MINIMAX_PROBLEM_H_

#include <string>
#include <vector>

#include <Eigen/Core>

namespace fleetrhc {

class MinimaxProblem {
 public:
  virtual ~MinimaxProblem() = default;

  virtual int NumVariables() const = 0;
  virtual int NumObjectives() const = 0;   // pieces f_j, j = 0..J-1 (J >= 1)
  virtual int NumConstraints() const = 0;  // pieces g_k, k = 0..K-1 (K >= 0)
  // Box on x; entries may be -inf / +inf.
  virtual void Bounds(Eigen::VectorXd* lower, Eigen::VectorXd* upper) const = 0;

  // Evaluates every f_j and g_k at x. `with_gradients` tells the problem that gradients at
  // this x will be requested next (it may then prepare them, e.g. roll out sensitivities);
  // otherwise only values are needed (a line-search trial point). Returns false if the
  // values cannot be computed (the solver reports a numerical failure).
  virtual bool Evaluate(const Eigen::VectorXd& x, bool with_gradients, Eigen::VectorXd* f,
                        Eigen::VectorXd* g) = 0;
  // Gradients at the x of the last Evaluate(x, true, ...). Only the pieces the solver needs
  // are requested (the epsilon-active ones). `grad` has NumVariables() entries.
  virtual void ObjectiveGradient(int j, Eigen::Ref<Eigen::VectorXd> grad) = 0;
  virtual void ConstraintGradient(int k, Eigen::Ref<Eigen::VectorXd> grad) = 0;

  // Indices of x that f_j / g_k can depend on (the gradient's sparsity), ascending. Sparse
  // backends (IPOPT) use it; the default is every index.
  virtual void ObjectiveSupport(int j, std::vector<int>* indices) const;
  virtual void ConstraintSupport(int k, std::vector<int>* indices) const;

  // Optional sparse path. When HasSparseGradients() is true, solvers may call the *OnSupport
  // versions instead, which write only the gradient entries on the support, in the order of
  // ObjectiveSupport / ConstraintSupport (same preconditions as the dense versions).
  virtual bool HasSparseGradients() const { return false; }
  virtual void ObjectiveGradientOnSupport(int j, double* values);
  virtual void ConstraintGradientOnSupport(int k, double* values);

  // Optional second-order model, for solvers with a metric (PolakHeOptions::metric). For a
  // problem with one objective piece (J = 1): a block-diagonal positive-semidefinite matrix
  // B ~ the Hessian of f_0 at the x of the last Evaluate(x, true, ...) (e.g. the Gauss-Newton
  // matrix of a sum of squares). Each block covers the variables begin .. begin + size - 1;
  // blocks are disjoint and ascending; variables outside every block have no model (0).
  struct MetricBlock {
    int begin = 0;
    Eigen::MatrixXd matrix;  // symmetric, size x size
  };
  virtual bool HasObjectiveMetric() const { return false; }
  // Writes the blocks (reusing their storage); false when no model is available at this x.
  virtual bool ObjectiveMetric(std::vector<MetricBlock>* /*blocks*/) { return false; }

  // Optional names for logs.
  virtual std::string ObjectiveName(int j) const { return "f" + std::to_string(j); }
  virtual std::string ConstraintName(int k) const { return "g" + std::to_string(k); }
};

}  // namespace fleetrhc

#endif  // FLEETRHC_OPTIMIZATION_MINIMAX_PROBLEM_H_
