#include "fleetrhc/optimization/minimax_solver.h"

#include <cmath>
#include <chrono>
#include <random>
#include <string>
#include <tuple>

#include <gtest/gtest.h>

#include "fleetrhc/optimization/metric_qp.h"
#include "optimization/test_problems.h"

namespace fleetrhc {
namespace {

using test::AllTestProblems;
using test::MetricTestProblems;
using test::TestProblem;

std::unique_ptr<MinimaxSolver> Make(const std::string& name) {
  std::string error;
  auto solver = MakeSolver(name, &error);
  EXPECT_NE(solver, nullptr) << error;
  SolverLimits limits;
  limits.max_iterations = 5000;
  solver->SetLimits(limits);
  if (auto* ph = dynamic_cast<PolakHeSolver*>(solver.get())) {
    ph->options().epsilon = 1e3;
    ph->options().max_evaluations = 200000;
  }
  return solver;
}

// The published optimum, at a feasible point of the bounds and constraints, with the
// objective the problem's own value there.
void ExpectPublishedOptimum(const TestProblem& tp, MinimaxProblem& problem,
                            const MinimaxResult& r, const std::string& solver) {
  const double f_star = tp.info.optimal_value;
  EXPECT_EQ(r.status, SolverStatus::kConverged) << solver << " on " << tp.info.name << ": "
                                                << r.BriefReport();
  EXPECT_NEAR(r.objective, f_star, 1e-4 * std::max(1.0, std::abs(f_star)))
      << solver << " on " << tp.info.name;
  EXPECT_LE(r.max_violation, 1e-6) << solver << " on " << tp.info.name;
  Eigen::VectorXd f(problem.NumObjectives()), g(problem.NumConstraints());
  ASSERT_TRUE(problem.Evaluate(r.x, false, &f, &g));
  EXPECT_NEAR(f.maxCoeff(), r.objective, 1e-12 * (1.0 + std::abs(r.objective)));
  Eigen::VectorXd lower, upper;
  problem.Bounds(&lower, &upper);
  EXPECT_TRUE(((r.x - lower).array() >= 0).all() && ((upper - r.x).array() >= 0).all());
  EXPECT_FALSE(r.log.empty()) << solver << " on " << tp.info.name;
  EXPECT_NE(r.BriefReport().find(ToString(r.status)), std::string::npos);
}

class BankAgainstEverySolver
    : public ::testing::TestWithParam<std::tuple<std::string, TestProblem>> {};

// Drake's way: one bank of published optima, every registered backend.
TEST_P(BankAgainstEverySolver, ReachesThePublishedOptimum) {
  const auto& [name, tp] = GetParam();
  auto problem = tp.make();
  const MinimaxResult r = Make(name)->Solve(*problem, tp.info.x0);
  ExpectPublishedOptimum(tp, *problem, r, name);
}

INSTANTIATE_TEST_SUITE_P(
    Bank, BankAgainstEverySolver,
    ::testing::Combine(::testing::ValuesIn(SolverNames()), ::testing::ValuesIn(AllTestProblems())),
    [](const auto& param_info) {
      return std::get<0>(param_info.param) + "_" + std::get<1>(param_info.param).info.name;
    });

// The least-squares and quadratic problems with their second-order models: the metric solver
// reaches the optimum in tens of iterations, where the first-order method needs thousands on
// Rosenbrock's valley (or does not get there in 5000). (IPOPT with its limited-memory Hessian
// on Rosenbrock's epigraph form ends in Restoration_Failed: it is not asked here.)
TEST(MetricSolverTest, SecondOrderModelReachesTheOptimaInFewIterations) {
  for (const TestProblem& tp : MetricTestProblems()) {
    auto problem = tp.make();
    const MinimaxResult gn = Make("polak_he_gn")->Solve(*problem, tp.info.x0);
    ExpectPublishedOptimum(tp, *problem, gn, "polak_he_gn");
    EXPECT_LE(gn.iterations, 60) << tp.info.name << ": " << gn.BriefReport();
    EXPECT_GE(gn.metric_iterations, gn.iterations / 2) << tp.info.name;
    auto again = tp.make();
    const MinimaxResult first_order = Make("polak_he")->Solve(*again, tp.info.x0);
    if (tp.info.name == "Rosenbrock") {
      EXPECT_GT(first_order.iterations, 10 * gn.iterations) << first_order.BriefReport();
    }
  }
}

TEST(MinimaxSolverTest, EveryBackendRejectsBadInputWithAStatus) {
  const TestProblem tp = AllTestProblems().front();
  for (const std::string& name : SolverNames()) {
    auto problem = tp.make();
    auto solver = Make(name);
    const Eigen::VectorXd wrong_size = Eigen::VectorXd::Zero(tp.info.x0.size() + 1);
    MinimaxResult r = solver->Solve(*problem, wrong_size);
    EXPECT_EQ(r.status, SolverStatus::kInvalidInput) << name;
    EXPECT_NE(r.message.find("x0 has 3 entries, expected 2"), std::string::npos) << r.message;
    Eigen::VectorXd nan_x0 = tp.info.x0;
    nan_x0(1) = std::nan("");
    r = solver->Solve(*problem, nan_x0);
    EXPECT_EQ(r.status, SolverStatus::kInvalidInput) << name;
    EXPECT_NE(r.message.find("x0[1]"), std::string::npos) << r.message;
  }
  auto problem = tp.make();
  PolakHeSolver polak_he;
  polak_he.options().beta = 2.0;
  MinimaxResult r = polak_he.Solve(*problem, tp.info.x0);
  EXPECT_EQ(r.status, SolverStatus::kInvalidInput);
  EXPECT_NE(r.message.find("beta = 2"), std::string::npos) << r.message;
  IpoptSolver ipopt;
  ipopt.options().tolerance = -1.0;
  r = ipopt.Solve(*problem, tp.info.x0);
  EXPECT_EQ(r.status, SolverStatus::kInvalidInput);
  EXPECT_NE(r.message.find("tolerance"), std::string::npos) << r.message;
}

TEST(MinimaxSolverTest, RegistryNamesItsSolvers) {
  for (const std::string& name : SolverNames()) EXPECT_EQ(Make(name)->Name(), name);
  std::string error;
  EXPECT_EQ(MakeSolver("newton", &error), nullptr);
  EXPECT_NE(error.find("unknown solver 'newton': expected one of polak_he polak_he_gn ipopt "
                       "ipopt_gn"),
            std::string::npos)
      << error;
}

// A deadline that has passed stops MetricQp at its first round, not solved (Polak-He then
// takes the identity step and ends at its time limit); without one the same instance solves.
TEST(MetricQpTest, StopsAtItsDeadline) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int n = 40, p = 60;
  Eigen::MatrixXd G = Eigen::MatrixXd::NullaryExpr(n, p, [&] { return u(rng); });
  std::vector<int> columns(p);
  for (int t = 0; t < p; ++t) columns[t] = t;
  Eigen::VectorXd c = -Eigen::VectorXd::NullaryExpr(p, [&] { return std::abs(u(rng)); });
  c(0) = 0.0;
  const Eigen::VectorXd weights = Eigen::VectorXd::Ones(p);
  std::vector<MinimaxProblem::MetricBlock> blocks(1);
  blocks[0].begin = 0;
  blocks[0].matrix = Eigen::MatrixXd::Identity(n, n);
  const Eigen::VectorXd lower = Eigen::VectorXd::Constant(n, -0.1);
  const Eigen::VectorXd upper = Eigen::VectorXd::Constant(n, 0.1);
  Eigen::VectorXd h(n), mu = Eigen::VectorXd::Zero(p);
  MetricQp late(n, p);
  late.SetDeadline(std::chrono::steady_clock::now() - std::chrono::seconds(1));
  const MetricQpResult stopped =
      late.Solve(G, columns, c, weights, blocks, 0.01, lower, upper, false, h, mu);
  EXPECT_FALSE(stopped.solved);
  EXPECT_EQ(stopped.rounds, 0);
  MetricQp free(n, p);
  mu.setZero();
  EXPECT_TRUE(free.Solve(G, columns, c, weights, blocks, 0.01, lower, upper, false, h, mu).solved);
}

// MetricQp on random instances: its answer satisfies the KKT conditions of the convex QP
//   min_h max_t w_t (c_t + <G_t, h>) + (1/2) h^T (B + delta I) h,  lower <= h <= upper,
// which certify optimality: mu on the simplex, the pieces with mu_t > 0 attain the max, and
// w = sum_t mu_t w_t G_t + H h is 0 on free components, >= 0 at a lower bound, <= 0 at an upper.
// Trials 40 on have 48 to 128 pieces in up to 120 variables (the updated factor's path),
// some exactly repeated (an affinely dependent support); there the conditions are checked
// whether or not the solver claims `exact` (its claim is conservative: the dual's ridge on a
// dependent support can leave a gap just above its 1e-9).
TEST(MetricQpTest, SolutionsSatisfyTheKktConditions) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 60; ++trial) {
    const bool large = trial >= 40;
    const int n = large ? 60 + (trial % 7) * 10 : 6 + trial % 5;
    const int p = large ? 48 + (trial % 5) * 20 : 1 + trial % 4;
    Eigen::MatrixXd G(n, p + 1);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j <= p; ++j) G(i, j) = u(rng);
    }
    std::vector<int> repeated;  // pieces t that repeat piece t - 1 exactly
    if (large) {
      for (int t = 5; t < p; t += 10) repeated.push_back(t);
      for (int t : repeated) G.col(t + 1) = G.col(t);  // piece t is storage column t + 1
    }
    std::vector<int> columns;
    for (int t = 0; t < p; ++t) columns.push_back(t + 1);  // a storage column is skipped
    Eigen::VectorXd c(p), weights(p);
    for (int t = 0; t < p; ++t) {
      c(t) = t == 0 ? 0.0 : -std::abs(u(rng));
      weights(t) = t == 0 ? 1.0 : 1.0 + 50.0 * std::abs(u(rng));
    }
    for (int t : repeated) {  // the same offset and weight too: an affinely dependent pair
      c(t) = c(t - 1);
      weights(t) = weights(t - 1);
    }
    // Two metric blocks with a gap between them; B = A A^T is rank deficient in the first.
    std::vector<MinimaxProblem::MetricBlock> blocks(2);
    blocks[0].begin = 0;
    Eigen::MatrixXd A = Eigen::MatrixXd::NullaryExpr(3, 1, [&] { return u(rng); });
    blocks[0].matrix = 5.0 * A * A.transpose();
    blocks[1].begin = 4;
    Eigen::MatrixXd B = Eigen::MatrixXd::NullaryExpr(2, 2, [&] { return u(rng); });
    blocks[1].matrix = B * B.transpose() + 0.1 * Eigen::Matrix2d::Identity();
    const double delta = 0.05;
    Eigen::VectorXd lower(n), upper(n);
    for (int i = 0; i < n; ++i) {
      lower(i) = trial % 3 == 0 && i == 0 ? 0.0 : -0.2 - std::abs(u(rng));
      upper(i) = 0.2 + std::abs(u(rng));
    }
    MetricQp qp(n, p + 1);
    Eigen::VectorXd h(n), mu = Eigen::VectorXd::Zero(p);
    const MetricQpResult r = qp.Solve(G, columns, c, weights, blocks, delta, lower, upper,
                                      false, h, mu);
    ASSERT_TRUE(r.solved && (r.exact || large))
        << "trial " << trial << ": solved " << r.solved << ", rounds " << r.rounds;
    // H explicitly.
    Eigen::MatrixXd H = delta * Eigen::MatrixXd::Identity(n, n);
    for (const auto& b : blocks) {
      const int size = static_cast<int>(b.matrix.rows());
      H.block(b.begin, b.begin, size, size) += b.matrix;
    }
    EXPECT_NEAR(mu.sum(), 1.0, 1e-9);
    EXPECT_GE(mu.minCoeff(), -1e-12);
    double max_piece = -1e300;
    Eigen::VectorXd values(p);
    for (int t = 0; t < p; ++t) {
      values(t) = weights(t) * (c(t) + G.col(columns[t]).dot(h));
      max_piece = std::max(max_piece, values(t));
    }
    for (int t = 0; t < p; ++t) {
      if (mu(t) > 1e-9) {
        EXPECT_NEAR(values(t), max_piece, 1e-7) << "trial " << trial;
      }
    }
    EXPECT_NEAR(r.primal, max_piece + 0.5 * h.dot(H * h), 1e-9);
    Eigen::VectorXd w = H * h;
    for (int t = 0; t < p; ++t) w += mu(t) * weights(t) * G.col(columns[t]);
    for (int i = 0; i < n; ++i) {
      EXPECT_GE(h(i), lower(i) - 1e-12);
      EXPECT_LE(h(i), upper(i) + 1e-12);
      if (h(i) > lower(i) + 1e-9 && h(i) < upper(i) - 1e-9) {
        EXPECT_NEAR(w(i), 0.0, 1e-7) << "trial " << trial << " free " << i;
      } else if (h(i) <= lower(i) + 1e-9) {
        EXPECT_GE(w(i), -1e-7) << "trial " << trial << " at lower " << i;
      } else {
        EXPECT_LE(w(i), 1e-7) << "trial " << trial << " at upper " << i;
      }
    }
  }
}

}  // namespace
}  // namespace fleetrhc
