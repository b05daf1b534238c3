// Tests of the IPOPT backend on small min-max problems with hand-computable answers.
#include "fleetrhc/optimization/ipopt_backend.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Core>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "fleetrhc/optimization/minimax_problem.h"
#include "fleetrhc/optimization/solver.h"
#include "fleetrhc/testing/gradient_check.h"

namespace fleetrhc {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// One piece f_j or g_k: its value, its gradient (written into a zeroed dense vector) and the
// indices it depends on (empty: all of them).
struct Piece {
  std::function<double(const Eigen::VectorXd&)> value;
  std::function<void(const Eigen::VectorXd&, Eigen::Ref<Eigen::VectorXd>)> gradient;
  std::vector<int> support;
};

// A MinimaxProblem made of Pieces. It logs every Evaluate call, checks that gradients are
// requested only after Evaluate(x, true, ...), and can poison the gradient entries outside
// each piece's support with NaN (a backend that reads them fails).
class PieceProblem : public MinimaxProblem {
 public:
  struct Call {
    Eigen::VectorXd x;
    bool with_gradients;
  };

  PieceProblem(int n, std::vector<Piece> objectives, std::vector<Piece> constraints = {})
      : n_(n),
        objectives_(std::move(objectives)),
        constraints_(std::move(constraints)),
        lower_(Eigen::VectorXd::Constant(n, -kInf)),
        upper_(Eigen::VectorXd::Constant(n, kInf)) {}

  int NumVariables() const override { return n_; }
  int NumObjectives() const override { return static_cast<int>(objectives_.size()); }
  int NumConstraints() const override { return static_cast<int>(constraints_.size()); }
  void Bounds(Eigen::VectorXd* lower, Eigen::VectorXd* upper) const override {
    *lower = lower_;
    *upper = upper_;
  }

  bool Evaluate(const Eigen::VectorXd& x, bool with_gradients, Eigen::VectorXd* f,
                Eigen::VectorXd* g) override {
    calls_.push_back({x, with_gradients});
    if (fail_ && fail_(x)) return false;
    f->resize(NumObjectives());
    g->resize(NumConstraints());
    for (int j = 0; j < NumObjectives(); ++j) (*f)[j] = objectives_[j].value(x);
    for (int k = 0; k < NumConstraints(); ++k) (*g)[k] = constraints_[k].value(x);
    if (with_gradients) gradient_x_ = x;
    gradients_ready_ = with_gradients || gradients_ready_;
    return true;
  }
  void ObjectiveGradient(int j, Eigen::Ref<Eigen::VectorXd> grad) override {
    Gradient(objectives_[j], grad);
  }
  void ConstraintGradient(int k, Eigen::Ref<Eigen::VectorXd> grad) override {
    Gradient(constraints_[k], grad);
  }
  void ObjectiveSupport(int j, std::vector<int>* indices) const override {
    Support(objectives_[j], indices);
  }
  void ConstraintSupport(int k, std::vector<int>* indices) const override {
    Support(constraints_[k], indices);
  }
  bool HasSparseGradients() const override { return sparse_; }
  void ObjectiveGradientOnSupport(int j, double* values) override {
    GradientOnSupport(objectives_[j], values);
  }
  void ConstraintGradientOnSupport(int k, double* values) override {
    GradientOnSupport(constraints_[k], values);
  }

  void SetBounds(Eigen::VectorXd lower, Eigen::VectorXd upper) {
    lower_ = std::move(lower);
    upper_ = std::move(upper);
  }
  void set_poison_outside_support(bool poison) { poison_ = poison; }
  // Offer the *OnSupport gradient path; the dense one then fails the test if called.
  void set_sparse_gradients(bool sparse) { sparse_ = sparse; }
  // Evaluate returns false where fail(x) is true.
  void set_fail(std::function<bool(const Eigen::VectorXd&)> fail) { fail_ = std::move(fail); }

  const std::vector<Call>& calls() const { return calls_; }
  int gradient_requests_before_ready() const { return gradient_requests_before_ready_; }
  int dense_requests_while_sparse() const { return dense_requests_while_sparse_; }
  const std::vector<Piece>& objectives() const { return objectives_; }
  const std::vector<Piece>& constraints() const { return constraints_; }

 private:
  void Gradient(const Piece& piece, Eigen::Ref<Eigen::VectorXd> grad) {
    if (!gradients_ready_) ++gradient_requests_before_ready_;
    if (sparse_) ++dense_requests_while_sparse_;
    grad.setZero();
    piece.gradient(gradient_x_, grad);
    if (poison_ && !piece.support.empty()) {
      std::vector<bool> in_support(n_, false);
      for (const int i : piece.support) in_support[i] = true;
      for (int i = 0; i < n_; ++i) {
        if (!in_support[i]) grad[i] = std::numeric_limits<double>::quiet_NaN();
      }
    }
  }
  void GradientOnSupport(const Piece& piece, double* values) {
    if (!gradients_ready_) ++gradient_requests_before_ready_;
    Eigen::VectorXd grad = Eigen::VectorXd::Zero(n_);
    piece.gradient(gradient_x_, grad);
    std::vector<int> support;
    Support(piece, &support);
    for (std::size_t i = 0; i < support.size(); ++i) values[i] = grad[support[i]];
  }
  void Support(const Piece& piece, std::vector<int>* indices) const {
    if (piece.support.empty()) {
      MinimaxProblem::ObjectiveSupport(0, indices);
    } else {
      *indices = piece.support;
    }
  }

  int n_;
  std::vector<Piece> objectives_, constraints_;
  Eigen::VectorXd lower_, upper_;
  bool poison_ = false;
  bool sparse_ = false;
  int dense_requests_while_sparse_ = 0;
  std::function<bool(const Eigen::VectorXd&)> fail_;
  Eigen::VectorXd gradient_x_;
  bool gradients_ready_ = false;
  int gradient_requests_before_ready_ = 0;
  std::vector<Call> calls_;
};

// ---- The test problems ------------------------------------------------------------------

// min max{(x-1)^2, (x+1)^2}: f* = 1 at x = 0, multipliers (1/2, 1/2).
std::unique_ptr<PieceProblem> TwoParabolas() {
  std::vector<Piece> f = {
      {[](const Eigen::VectorXd& x) { return (x[0] - 1) * (x[0] - 1); },
       [](const Eigen::VectorXd& x, Eigen::Ref<Eigen::VectorXd> g) { g[0] = 2 * (x[0] - 1); },
       {}},
      {[](const Eigen::VectorXd& x) { return (x[0] + 1) * (x[0] + 1); },
       [](const Eigen::VectorXd& x, Eigen::Ref<Eigen::VectorXd> g) { g[0] = 2 * (x[0] + 1); },
       {}},
  };
  return std::make_unique<PieceProblem>(1, std::move(f));
}

// CB2 (Charalambous-Bandler): f* = 1.9522245 at (1.1390377, 0.8995599).
std::unique_ptr<PieceProblem> Cb2() {
  std::vector<Piece> f = {
      {[](const Eigen::VectorXd& x) { return x[0] * x[0] + std::pow(x[1], 4); },
       [](const Eigen::VectorXd& x, Eigen::Ref<Eigen::VectorXd> g) {
         g[0] = 2 * x[0];
         g[1] = 4 * std::pow(x[1], 3);
       },
       {}},
      {[](const Eigen::VectorXd& x) { return (2 - x[0]) * (2 - x[0]) + (2 - x[1]) * (2 - x[1]); },
       [](const Eigen::VectorXd& x, Eigen::Ref<Eigen::VectorXd> g) {
         g[0] = -2 * (2 - x[0]);
         g[1] = -2 * (2 - x[1]);
       },
       {}},
      {[](const Eigen::VectorXd& x) { return 2 * std::exp(x[1] - x[0]); },
       [](const Eigen::VectorXd& x, Eigen::Ref<Eigen::VectorXd> g) {
         g[0] = -2 * std::exp(x[1] - x[0]);
         g[1] = 2 * std::exp(x[1] - x[0]);
       },
       {}},
  };
  return std::make_unique<PieceProblem>(2, std::move(f));
}

// min max{x1, x2} s.t. 2 - x1 - x2 <= 0: f* = 1 at (1, 1), mu = (1/2, 1/2), lambda = 1/2.
std::unique_ptr<PieceProblem> LinearWithConstraint() {
  std::vector<Piece> f = {
      {[](const Eigen::VectorXd& x) { return x[0]; },
       [](const Eigen::VectorXd&, Eigen::Ref<Eigen::VectorXd> g) { g[0] = 1; },
       {0}},
      {[](const Eigen::VectorXd& x) { return x[1]; },
       [](const Eigen::VectorXd&, Eigen::Ref<Eigen::VectorXd> g) { g[1] = 1; },
       {1}},
  };
  std::vector<Piece> c = {
      {[](const Eigen::VectorXd& x) { return 2 - x[0] - x[1]; },
       [](const Eigen::VectorXd&, Eigen::Ref<Eigen::VectorXd> g) {
         g[0] = -1;
         g[1] = -1;
       },
       {}},
  };
  return std::make_unique<PieceProblem>(2, std::move(f), std::move(c));
}

// min max{-x, x - 10} s.t. x <= 3 (a bound): the unconstrained minimiser x = 5 is cut off,
// f* = -3 at x = 3 with mu = (1, 0) and upper-bound multiplier 1.
std::unique_ptr<PieceProblem> ActiveBound() {
  std::vector<Piece> f = {
      {[](const Eigen::VectorXd& x) { return -x[0]; },
       [](const Eigen::VectorXd&, Eigen::Ref<Eigen::VectorXd> g) { g[0] = -1; },
       {}},
      {[](const Eigen::VectorXd& x) { return x[0] - 10; },
       [](const Eigen::VectorXd&, Eigen::Ref<Eigen::VectorXd> g) { g[0] = 1; },
       {}},
  };
  auto problem = std::make_unique<PieceProblem>(1, std::move(f));
  problem->SetBounds(Eigen::VectorXd::Constant(1, -kInf), Eigen::VectorXd::Constant(1, 3.0));
  return problem;
}

// min x^2 s.t. x <= 0 and 1 - x <= 0: no feasible point.
std::unique_ptr<PieceProblem> Infeasible() {
  std::vector<Piece> f = {
      {[](const Eigen::VectorXd& x) { return x[0] * x[0]; },
       [](const Eigen::VectorXd& x, Eigen::Ref<Eigen::VectorXd> g) { g[0] = 2 * x[0]; },
       {}},
  };
  std::vector<Piece> c = {
      {[](const Eigen::VectorXd& x) { return x[0]; },
       [](const Eigen::VectorXd&, Eigen::Ref<Eigen::VectorXd> g) { g[0] = 1; },
       {}},
      {[](const Eigen::VectorXd& x) { return 1 - x[0]; },
       [](const Eigen::VectorXd&, Eigen::Ref<Eigen::VectorXd> g) { g[0] = -1; },
       {}},
  };
  return std::make_unique<PieceProblem>(1, std::move(f), std::move(c));
}

// n = 20 with genuinely sparse pieces: f_i = (x_i - 1)^2 + (x_{i+1} - 1)^2 (i = 0..18, support
// {i, i+1}) and g = x_10 <= 0 (support {10}). Every piece but f_9 and f_10 can be zero, and
// those two are >= (x_10 - 1)^2 >= 1, so f* = 1 at x_9 = 1, x_10 = 0, x_11 = 1, with
// mu_9 + mu_10 = 1, every other mu = 0 and lambda = 2.
constexpr int kSparseN = 20;
std::unique_ptr<PieceProblem> SparseChain() {
  std::vector<Piece> f;
  for (int i = 0; i + 1 < kSparseN; ++i) {
    f.push_back({[i](const Eigen::VectorXd& x) {
                   return (x[i] - 1) * (x[i] - 1) + (x[i + 1] - 1) * (x[i + 1] - 1);
                 },
                 [i](const Eigen::VectorXd& x, Eigen::Ref<Eigen::VectorXd> g) {
                   g[i] = 2 * (x[i] - 1);
                   g[i + 1] = 2 * (x[i + 1] - 1);
                 },
                 {i, i + 1}});
  }
  std::vector<Piece> c = {
      {[](const Eigen::VectorXd& x) { return x[10]; },
       [](const Eigen::VectorXd&, Eigen::Ref<Eigen::VectorXd> g) { g[10] = 1; },
       {10}},
  };
  return std::make_unique<PieceProblem>(kSparseN, std::move(f), std::move(c));
}

Eigen::VectorXd Vec(std::initializer_list<double> values) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (const double value : values) v[i++] = value;
  return v;
}

// ---- Checks every converged solution must pass ----------------------------------------

// KKT at result.x with the reported multipliers: mu >= 0 summing to 1, lambda >= 0,
// complementarity, and sum_j mu_j grad f_j + sum_k lambda_k grad g_k = 0 in every coordinate
// away from a bound (there a bound multiplier takes up the rest). Returns the stationarity
// residual so callers can check the signs at active bounds.
Eigen::VectorXd CheckKkt(PieceProblem& problem, const MinimaxResult& result, double tol) {
  const int n = problem.NumVariables();
  EXPECT_EQ(result.objective_multipliers.size(), problem.NumObjectives());
  EXPECT_EQ(result.constraint_multipliers.size(), problem.NumConstraints());
  EXPECT_NEAR(result.objective_multipliers.sum(), 1.0, tol);
  EXPECT_GE(result.objective_multipliers.minCoeff(), -tol);
  if (problem.NumConstraints() > 0) {
    EXPECT_GE(result.constraint_multipliers.minCoeff(), -tol);
  }

  Eigen::VectorXd f, g;
  EXPECT_TRUE(problem.Evaluate(result.x, true, &f, &g));
  Eigen::VectorXd residual = Eigen::VectorXd::Zero(n), grad(n);
  for (int j = 0; j < problem.NumObjectives(); ++j) {
    EXPECT_NEAR(result.objective_multipliers[j] * (f.maxCoeff() - f[j]), 0.0, tol) << "f" << j;
    problem.ObjectiveGradient(j, grad);
    residual += result.objective_multipliers[j] * grad;
  }
  for (int k = 0; k < problem.NumConstraints(); ++k) {
    EXPECT_NEAR(result.constraint_multipliers[k] * g[k], 0.0, tol) << "g" << k;
    problem.ConstraintGradient(k, grad);
    residual += result.constraint_multipliers[k] * grad;
  }
  Eigen::VectorXd lower, upper;
  problem.Bounds(&lower, &upper);
  for (int i = 0; i < n; ++i) {
    const bool at_bound = result.x[i] - lower[i] < 1e-6 || upper[i] - result.x[i] < 1e-6;
    if (!at_bound) {
      EXPECT_NEAR(residual[i], 0.0, tol) << "stationarity in x" << i;
    }
  }
  return residual;
}

// result.objective / max_violation are the problem's own values at result.x.
void CheckRecomputed(PieceProblem& problem, const MinimaxResult& result) {
  Eigen::VectorXd f, g;
  ASSERT_TRUE(problem.Evaluate(result.x, false, &f, &g));
  EXPECT_EQ(result.objective, f.maxCoeff());
  EXPECT_EQ(result.max_violation, g.size() > 0 ? std::max(0.0, g.maxCoeff()) : 0.0);
}

// ---- Tests -------------------------------------------------------------------------------

TEST(IpoptBackendTest, TestProblemGradientsMatchFiniteDifferences) {
  std::vector<std::unique_ptr<PieceProblem>> problems;
  problems.push_back(TwoParabolas());
  problems.push_back(Cb2());
  problems.push_back(LinearWithConstraint());
  problems.push_back(ActiveBound());
  problems.push_back(Infeasible());
  problems.push_back(SparseChain());
  for (auto& problem : problems) {
    const int n = problem->NumVariables();
    Eigen::VectorXd x(n);
    for (int i = 0; i < n; ++i) x[i] = 0.3 + 0.17 * i;
    Eigen::VectorXd f, g, grad(n);
    ASSERT_TRUE(problem->Evaluate(x, true, &f, &g));
    for (int j = 0; j < problem->NumObjectives(); ++j) {
      problem->ObjectiveGradient(j, grad);
      const GradientCheckResult check = CheckGradient(problem->objectives()[j].value, x, grad);
      EXPECT_TRUE(check.ok) << "f" << j << ": " << check.Report();
    }
    for (int k = 0; k < problem->NumConstraints(); ++k) {
      problem->ConstraintGradient(k, grad);
      const GradientCheckResult check = CheckGradient(problem->constraints()[k].value, x, grad);
      EXPECT_TRUE(check.ok) << "g" << k << ": " << check.Report();
    }
  }
}

TEST(IpoptBackendTest, TwoParabolas) {
  auto problem = TwoParabolas();
  const MinimaxResult result = SolveWithIpopt(*problem, Vec({3.0}));
  ASSERT_EQ(result.status, SolverStatus::kConverged) << result.message;
  EXPECT_NEAR(result.objective, 1.0, 1e-6);
  EXPECT_NEAR(result.x[0], 0.0, 1e-6);
  EXPECT_EQ(result.max_violation, 0.0);
  EXPECT_NEAR(result.objective_multipliers[0], 0.5, 1e-6);
  EXPECT_NEAR(result.objective_multipliers[1], 0.5, 1e-6);
  EXPECT_EQ(result.constraint_multipliers.size(), 0);
  EXPECT_GT(result.iterations, 0);
  EXPECT_GT(result.evaluations, 0);
  EXPECT_GT(result.gradient_evaluations, 0);
  EXPECT_GT(result.time_s, 0.0);
  EXPECT_NE(result.message.find("Solve_Succeeded"), std::string::npos) << result.message;
  CheckRecomputed(*problem, result);
  CheckKkt(*problem, result, 1e-6);
}

TEST(IpoptBackendTest, Cb2ReachesPublishedOptimum) {
  auto problem = Cb2();
  const MinimaxResult result = SolveWithIpopt(*problem, Vec({2.0, 2.0}));
  ASSERT_EQ(result.status, SolverStatus::kConverged) << result.message;
  EXPECT_NEAR(result.objective, 1.9522245, 1e-6);
  EXPECT_NEAR(result.x[0], 1.1390377, 1e-6);
  EXPECT_NEAR(result.x[1], 0.8995599, 1e-6);
  // f_1 and f_2 are active; f_3 = 2 exp(x2 - x1) ~ 1.573 is not.
  EXPECT_NEAR(result.objective_multipliers[2], 0.0, 1e-6);
  EXPECT_GT(result.objective_multipliers[0], 0.1);
  EXPECT_GT(result.objective_multipliers[1], 0.1);
  CheckRecomputed(*problem, result);
  CheckKkt(*problem, result, 1e-6);
}

TEST(IpoptBackendTest, LinearPiecesWithActiveConstraint) {
  auto problem = LinearWithConstraint();
  const MinimaxResult result = SolveWithIpopt(*problem, Vec({5.0, -1.0}));
  ASSERT_EQ(result.status, SolverStatus::kConverged) << result.message;
  EXPECT_NEAR(result.objective, 1.0, 1e-6);
  EXPECT_NEAR(result.x[0], 1.0, 1e-6);
  EXPECT_NEAR(result.x[1], 1.0, 1e-6);
  EXPECT_LE(result.max_violation, 1e-8);
  EXPECT_NEAR(result.objective_multipliers[0], 0.5, 1e-6);
  EXPECT_NEAR(result.objective_multipliers[1], 0.5, 1e-6);
  EXPECT_NEAR(result.constraint_multipliers[0], 0.5, 1e-6);
  CheckRecomputed(*problem, result);
  CheckKkt(*problem, result, 1e-6);
}

TEST(IpoptBackendTest, ActiveUpperBound) {
  auto problem = ActiveBound();
  const MinimaxResult result = SolveWithIpopt(*problem, Vec({0.0}));
  ASSERT_EQ(result.status, SolverStatus::kConverged) << result.message;
  EXPECT_NEAR(result.objective, -3.0, 1e-6);
  EXPECT_NEAR(result.x[0], 3.0, 1e-6);
  EXPECT_LE(result.x[0], 3.0);  // honor_original_bounds: never outside the box
  EXPECT_NEAR(result.objective_multipliers[0], 1.0, 1e-6);
  EXPECT_NEAR(result.objective_multipliers[1], 0.0, 1e-6);
  const Eigen::VectorXd residual = CheckKkt(*problem, result, 1e-6);
  // At the upper bound the residual is -z_U with bound multiplier z_U = 1.
  EXPECT_NEAR(residual[0], -1.0, 1e-6);
}

TEST(IpoptBackendTest, StartOutsideTheBoxIsClipped) {
  auto problem = ActiveBound();
  const MinimaxResult result = SolveWithIpopt(*problem, Vec({50.0}));
  ASSERT_EQ(result.status, SolverStatus::kConverged) << result.message;
  EXPECT_NEAR(result.objective, -3.0, 1e-6);
  ASSERT_FALSE(problem->calls().empty());
  EXPECT_EQ(problem->calls().front().x[0], 3.0);  // x0 = 50 clipped to the bound
}

TEST(IpoptBackendTest, InfeasibleConstraintsReportInfeasible) {
  auto problem = Infeasible();
  const MinimaxResult result = SolveWithIpopt(*problem, Vec({0.5}));
  EXPECT_EQ(result.status, SolverStatus::kInfeasible) << result.message;
  // Whatever x IPOPT stopped at, x <= 0 and x >= 1 cannot both hold within 0.5.
  EXPECT_GE(result.max_violation, 0.5 - 1e-6);
  EXPECT_FALSE(result.feasible(1e-3));
  CheckRecomputed(*problem, result);
}

TEST(IpoptBackendTest, SparseChainWithPoisonedGradientsOutsideSupports) {
  // NaN outside each support: the backend must read only the declared sparsity.
  for (const bool poison : {false, true}) {
    SCOPED_TRACE(poison ? "poisoned" : "clean");
    auto problem = SparseChain();
    problem->set_poison_outside_support(poison);
    const MinimaxResult result = SolveWithIpopt(*problem, Eigen::VectorXd::Constant(kSparseN, 2.0));
    ASSERT_EQ(result.status, SolverStatus::kConverged) << result.message;
    EXPECT_NEAR(result.objective, 1.0, 1e-6);
    EXPECT_NEAR(result.x[9], 1.0, 1e-5);
    EXPECT_NEAR(result.x[10], 0.0, 1e-6);
    EXPECT_NEAR(result.x[11], 1.0, 1e-5);
    EXPECT_LE(result.max_violation, 1e-8);
    EXPECT_NEAR(result.objective_multipliers[9] + result.objective_multipliers[10], 1.0, 1e-6);
    EXPECT_NEAR(result.constraint_multipliers[0], 2.0, 1e-5);
    if (!poison) {
      CheckKkt(*problem, result, 1e-6);
    }
  }
}

TEST(IpoptBackendTest, SparseGradientPathGivesTheSameSolution) {
  auto dense = SparseChain();
  auto sparse = SparseChain();
  sparse->set_sparse_gradients(true);
  const Eigen::VectorXd x0 = Eigen::VectorXd::Constant(kSparseN, 2.0);
  const MinimaxResult a = SolveWithIpopt(*dense, x0);
  const MinimaxResult b = SolveWithIpopt(*sparse, x0);
  ASSERT_EQ(b.status, SolverStatus::kConverged) << b.message;
  EXPECT_EQ(sparse->dense_requests_while_sparse(), 0);
  EXPECT_EQ(sparse->gradient_requests_before_ready(), 0);
  // Same Jacobian values in the same order: the same iterates, bit for bit.
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_NEAR(b.objective, 1.0, 1e-6);
}

TEST(IpoptBackendTest, EvaluationsAreCachedAndCounted) {
  auto problem = Cb2();
  const MinimaxResult result = SolveWithIpopt(*problem, Vec({2.0, 2.0}));
  ASSERT_EQ(result.status, SolverStatus::kConverged) << result.message;
  const auto& calls = problem->calls();
  ASSERT_EQ(result.evaluations, static_cast<int>(calls.size()));
  int with_gradients = 0;
  for (std::size_t i = 0; i < calls.size(); ++i) {
    with_gradients += calls[i].with_gradients;
    if (i == 0) continue;
    const bool same_x = calls[i].x == calls[i - 1].x;
    // No repeated value evaluation, and no value evaluation right after gradients at that x.
    EXPECT_FALSE(same_x && !calls[i].with_gradients && i + 1 < calls.size())
        << "call " << i << " repeats values at the previous x";
    EXPECT_FALSE(same_x && calls[i].with_gradients && calls[i - 1].with_gradients)
        << "call " << i << " repeats gradients";
  }
  EXPECT_EQ(result.gradient_evaluations, with_gradients);
  EXPECT_GT(with_gradients, 0);
  EXPECT_EQ(problem->gradient_requests_before_ready(), 0);
  // Gradients are needed at accepted iterates only, not at every trial point.
  EXPECT_LE(result.gradient_evaluations, result.iterations + 2);
}

TEST(IpoptBackendTest, IsSilentByDefault) {
  auto problem = Cb2();
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  const MinimaxResult result = SolveWithIpopt(*problem, Vec({2.0, 2.0}));
  const std::string out = testing::internal::GetCapturedStdout();
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(result.status, SolverStatus::kConverged);
  EXPECT_EQ(out, "");
  EXPECT_EQ(err, "");
}

TEST(IpoptBackendTest, IgnoresIpoptOptFileInWorkingDirectory) {
  const std::filesystem::path old_dir = std::filesystem::current_path();
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("fleetrhc_ipopt_opt_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "ipopt.opt") << "max_iter 0\nprint_level 5\n";
  std::filesystem::current_path(dir);
  auto problem = Cb2();
  testing::internal::CaptureStdout();
  const MinimaxResult result = SolveWithIpopt(*problem, Vec({2.0, 2.0}));
  const std::string out = testing::internal::GetCapturedStdout();
  std::filesystem::current_path(old_dir);
  std::filesystem::remove_all(dir);
  EXPECT_EQ(result.status, SolverStatus::kConverged) << result.message;
  EXPECT_EQ(out, "");
}

TEST(IpoptBackendTest, IterationLimit) {
  auto problem = Cb2();
  IpoptOptions options;
  options.max_iterations = 2;
  const MinimaxResult result = SolveWithIpopt(*problem, Vec({2.0, 2.0}), options);
  EXPECT_EQ(result.status, SolverStatus::kIterationLimit) << result.message;
  EXPECT_EQ(result.iterations, 2);
  EXPECT_TRUE(result.x.allFinite());
  EXPECT_TRUE(std::isfinite(result.objective));
  CheckRecomputed(*problem, result);
}

TEST(IpoptBackendTest, CpuTimeLimitIsATimeLimit) {
  auto problem = SparseChain();
  IpoptOptions options;
  options.max_cpu_time_s = 1e-9;
  const MinimaxResult result =
      SolveWithIpopt(*problem, Eigen::VectorXd::Constant(kSparseN, 2.0), options);
  EXPECT_EQ(result.status, SolverStatus::kTimeLimit) << result.message;
  EXPECT_NE(result.message.find("Maximum_CpuTime_Exceeded"), std::string::npos) << result.message;
}

TEST(IpoptBackendTest, EvaluationFailureAtStartIsNumericalFailure) {
  auto problem = TwoParabolas();
  problem->set_fail([](const Eigen::VectorXd&) { return true; });
  const MinimaxResult result = SolveWithIpopt(*problem, Vec({3.0}));
  EXPECT_EQ(result.status, SolverStatus::kNumericalFailure);
  EXPECT_EQ(result.evaluations, 1);
  EXPECT_EQ(result.x[0], 3.0);
}

TEST(IpoptBackendTest, EvaluationFailuresAwayFromStartNeverConverge) {
  // Evaluate fails everywhere except at x0 itself: no step can be taken. (IPOPT 3.11 keeps
  // cutting the step until max_iter, so the limit is kept small.)
  auto problem = TwoParabolas();
  problem->set_fail([](const Eigen::VectorXd& x) { return x[0] != 3.0; });
  IpoptOptions options;
  options.max_iterations = 50;
  const MinimaxResult result = SolveWithIpopt(*problem, Vec({3.0}), options);
  EXPECT_NE(result.status, SolverStatus::kConverged) << result.message;
  EXPECT_FALSE(result.message.empty());
  EXPECT_EQ(result.x[0], 3.0);
  EXPECT_EQ(result.objective, 16.0);  // recomputed at the only point that evaluates
}

TEST(IpoptBackendTest, EvaluationFailuresInPartOfTheSpaceAreAvoided) {
  // Values fail for x < -0.5; the solution x = 0 lies in the good region.
  auto problem = TwoParabolas();
  problem->set_fail([](const Eigen::VectorXd& x) { return x[0] < -0.5; });
  const MinimaxResult result = SolveWithIpopt(*problem, Vec({3.0}));
  ASSERT_EQ(result.status, SolverStatus::kConverged) << result.message;
  EXPECT_NEAR(result.objective, 1.0, 1e-6);
}

TEST(IpoptBackendTest, ValidateNamesTheField) {
  std::string error;
  EXPECT_TRUE(IpoptOptions{}.Validate(&error));
  const std::vector<std::pair<std::function<void(IpoptOptions*)>, std::string>> cases = {
      {[](IpoptOptions* o) { o->tolerance = 0.0; }, "tolerance"},
      {[](IpoptOptions* o) { o->tolerance = std::nan(""); }, "tolerance"},
      {[](IpoptOptions* o) { o->constraint_tolerance = -1.0; }, "constraint_tolerance"},
      {[](IpoptOptions* o) { o->max_iterations = -1; }, "max_iterations"},
      {[](IpoptOptions* o) { o->max_cpu_time_s = 0.0; }, "max_cpu_time_s"},
      {[](IpoptOptions* o) { o->max_cpu_time_s = kInf; }, "max_cpu_time_s"},
      {[](IpoptOptions* o) { o->print_level = 13; }, "print_level"},
      {[](IpoptOptions* o) { o->print_level = -1; }, "print_level"},
  };
  for (const auto& [mutate, field] : cases) {
    IpoptOptions options;
    mutate(&options);
    error.clear();
    EXPECT_FALSE(options.Validate(&error)) << field;
    EXPECT_NE(error.find("IpoptOptions." + field + " ="), std::string::npos) << error;
    EXPECT_FALSE(options.Validate(nullptr));
    auto problem = TwoParabolas();
    EXPECT_THROW(SolveWithIpopt(*problem, Vec({3.0}), options), std::invalid_argument) << field;
  }
}

TEST(IpoptBackendTest, BadInputThrows) {
  auto problem = Cb2();
  EXPECT_THROW(SolveWithIpopt(*problem, Vec({1.0})), std::invalid_argument);
  EXPECT_THROW(SolveWithIpopt(*problem, Vec({1.0, std::nan("")})), std::invalid_argument);

  auto inverted = ActiveBound();
  inverted->SetBounds(Eigen::VectorXd::Constant(1, 4.0), Eigen::VectorXd::Constant(1, 3.0));
  EXPECT_THROW(SolveWithIpopt(*inverted, Vec({0.0})), std::invalid_argument);

  // A support that is not strictly ascending.
  std::vector<Piece> f = {{[](const Eigen::VectorXd& x) { return x[0] + x[1]; },
                           [](const Eigen::VectorXd&, Eigen::Ref<Eigen::VectorXd> g) {
                             g[0] = 1;
                             g[1] = 1;
                           },
                           {1, 0}}};
  PieceProblem unsorted(2, std::move(f));
  try {
    SolveWithIpopt(unsorted, Vec({0.0, 0.0}));
    ADD_FAILURE() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("support of f0"), std::string::npos) << e.what();
  }
}

struct Outcome {
  SolverStatus status;
  Eigen::VectorXd x;
  double objective;
  int iterations;
  int evaluations;
};

// The i-th problem of the concurrency batch: a mix of the test problems and starts.
Outcome SolveBatchProblem(int i) {
  std::unique_ptr<PieceProblem> problem;
  Eigen::VectorXd x0;
  switch (i % 4) {
    case 0:
      problem = Cb2();
      x0 = Vec({2.0 + 0.1 * i, 2.0 - 0.05 * i});
      break;
    case 1:
      problem = TwoParabolas();
      x0 = Vec({-3.0 + 0.2 * i});
      break;
    case 2:
      problem = LinearWithConstraint();
      x0 = Vec({0.1 * i, -0.1 * i});
      break;
    default:
      problem = ActiveBound();
      x0 = Vec({-2.0 - 0.3 * i});
      break;
  }
  const MinimaxResult result = SolveWithIpopt(*problem, x0);
  return {result.status, result.x, result.objective, result.iterations, result.evaluations};
}

TEST(IpoptBackendTest, ConcurrentSolvesMatchSequentialSolves) {
  constexpr int kThreads = 4;
  constexpr int kPerThread = 20;
  std::vector<Outcome> sequential;
  for (int i = 0; i < kThreads * kPerThread; ++i) sequential.push_back(SolveBatchProblem(i));

  std::vector<Outcome> concurrent(kThreads * kPerThread);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([t, &concurrent] {
      for (int k = 0; k < kPerThread; ++k) {
        const int i = t * kPerThread + k;
        concurrent[static_cast<std::size_t>(i)] = SolveBatchProblem(i);
      }
    });
  }
  for (std::thread& thread : threads) thread.join();

  for (int i = 0; i < kThreads * kPerThread; ++i) {
    const Outcome& a = sequential[static_cast<std::size_t>(i)];
    const Outcome& b = concurrent[static_cast<std::size_t>(i)];
    EXPECT_EQ(a.status, SolverStatus::kConverged) << "problem " << i;
    EXPECT_EQ(a.status, b.status) << "problem " << i;
    EXPECT_EQ(a.x, b.x) << "problem " << i;
    EXPECT_EQ(a.objective, b.objective) << "problem " << i;
    EXPECT_EQ(a.iterations, b.iterations) << "problem " << i;
    EXPECT_EQ(a.evaluations, b.evaluations) << "problem " << i;
  }
}

}  // namespace
}  // namespace fleetrhc
