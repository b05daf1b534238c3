#include "fleetrhc/optimization/polak_he.h"

#include <algorithm>
#include <cmath>
#include <thread>

#include <gtest/gtest.h>

#include "optimization/test_problems.h"

namespace fleetrhc {
namespace {

using test::AllTestProblems;
using test::TestProblem;

class PolakHeBankTest : public ::testing::TestWithParam<TestProblem> {};

// Lukšan & Vlček's problems (and the others of the bank) from their standard starting points:
// the published optimum within 1e-4 relative, at a feasible point, with a certificate.
TEST_P(PolakHeBankTest, ReachesThePublishedOptimum) {
  const TestProblem& tp = GetParam();
  auto problem = tp.make();
  PolakHeOptions options;
  options.epsilon = 1e3;
  options.max_iterations = 5000;
  options.max_evaluations = 200000;
  const MinimaxResult r = SolvePolakHe(*problem, tp.info.x0, options);
  const double f_star = tp.info.optimal_value;
  EXPECT_EQ(r.status, SolverStatus::kConverged) << tp.info.name << ": " << r.message;
  EXPECT_NEAR(r.objective, f_star, 1e-4 * std::max(1.0, std::abs(f_star))) << tp.info.name;
  EXPECT_LE(r.max_violation, 1e-9) << tp.info.name;
  // The reported objective is the problem's own value at the reported x.
  Eigen::VectorXd f(problem->NumObjectives()), g(problem->NumConstraints());
  ASSERT_TRUE(problem->Evaluate(r.x, false, &f, &g));
  EXPECT_DOUBLE_EQ(f.maxCoeff(), r.objective);
  if (g.size() > 0) {
    EXPECT_LE(g.maxCoeff(), 1e-9);
  }
  Eigen::VectorXd lower, upper;
  problem->Bounds(&lower, &upper);
  EXPECT_TRUE(((r.x - lower).array() >= 0).all() && ((upper - r.x).array() >= 0).all());
  // Multipliers: on the objectives they sum to 1; all are >= 0.
  EXPECT_NEAR(r.objective_multipliers.sum(), 1.0, 1e-9);
  EXPECT_GE(r.objective_multipliers.minCoeff(), 0.0);
  if (r.constraint_multipliers.size() > 0) {
    EXPECT_GE(r.constraint_multipliers.minCoeff(), 0.0);
  }
  EXPECT_EQ(static_cast<int>(r.active_set_sizes.size()), r.iterations + 1);
}

INSTANTIATE_TEST_SUITE_P(Bank, PolakHeBankTest, ::testing::ValuesIn(AllTestProblems()),
                         [](const auto& param_info) { return param_info.param.info.name; });

TEST(PolakHeTest, KktStationarityHoldsAtTheSolution) {
  // At a converged point with no active bound, sum_j mu_j grad f_j + sum_k lambda_k grad g_k = 0.
  for (const TestProblem& tp : AllTestProblems()) {
    auto problem = tp.make();
    PolakHeOptions options;
    options.max_iterations = 5000;
    options.max_evaluations = 200000;
    const MinimaxResult r = SolvePolakHe(*problem, tp.info.x0, options);
    ASSERT_EQ(r.status, SolverStatus::kConverged) << tp.info.name;
    Eigen::VectorXd lower, upper;
    problem->Bounds(&lower, &upper);
    const double gap = std::min((r.x - lower).minCoeff(), (upper - r.x).minCoeff());
    if (gap < 1e-6) continue;  // an active bound carries its own multiplier
    const int n = problem->NumVariables();
    Eigen::VectorXd f(problem->NumObjectives()), g(problem->NumConstraints());
    problem->Evaluate(r.x, true, &f, &g);
    Eigen::VectorXd stationarity = Eigen::VectorXd::Zero(n), grad(n);
    double scale = 1.0;
    for (int j = 0; j < f.size(); ++j) {
      problem->ObjectiveGradient(j, grad);
      stationarity += r.objective_multipliers(j) * grad;
      scale = std::max(scale, grad.norm());
    }
    for (int k = 0; k < g.size(); ++k) {
      problem->ConstraintGradient(k, grad);
      stationarity += r.constraint_multipliers(k) * grad;
    }
    EXPECT_LT(stationarity.norm(), 1e-3 * scale) << tp.info.name;
  }
}

TEST(PolakHeTest, OptionsAreValidatedWithTheFieldName) {
  std::string error;
  EXPECT_TRUE(PolakHeOptions{}.Validate(&error));
  PolakHeOptions o;
  o.beta = 1.0;
  EXPECT_FALSE(o.Validate(&error));
  EXPECT_NE(error.find("beta = 1: expected a number in (0, 1)"), std::string::npos) << error;
  o = {};
  o.delta = -1;
  EXPECT_FALSE(o.Validate(&error));
  EXPECT_EQ(error.rfind("delta", 0), 0u);
  // An invalid option is a returned status, not an exception.
  auto problem = AllTestProblems().front().make();
  const MinimaxResult r = SolvePolakHe(*problem, AllTestProblems().front().info.x0, o);
  EXPECT_EQ(r.status, SolverStatus::kInvalidInput);
}

TEST(PolakHeTest, LimitsAreReportedAsStatuses) {
  const TestProblem tp = test::FindTestProblem("CB2");
  auto problem = tp.make();
  PolakHeOptions options;
  options.max_iterations = 2;
  const MinimaxResult r = SolvePolakHe(*problem, tp.info.x0, options);
  EXPECT_EQ(r.status, SolverStatus::kIterationLimit);
  EXPECT_EQ(r.iterations, 2);
  EXPECT_TRUE(std::isfinite(r.objective));
  options.max_iterations = 1000;
  options.max_evaluations = 3;
  EXPECT_EQ(SolvePolakHe(*problem, tp.info.x0, options).status, SolverStatus::kEvaluationLimit);
}

// A target between the start's value and the optimum: the solve stops at the first feasible
// iterate at or below it, an iterate of the untargeted run (the same path up to there), with
// fewer iterations; a target below the optimum changes nothing.
TEST(PolakHeTest, ATargetStopsAtTheFirstFeasibleIterateReachingIt) {
  for (const char* name : {"CB2", "RosenSuzuki"}) {
    const TestProblem tp = test::FindTestProblem(name);
    auto problem = tp.make();
    PolakHeOptions options;
    options.max_iterations = 5000;
    options.max_evaluations = 200000;
    const MinimaxResult full = SolvePolakHe(*problem, tp.info.x0, options);
    ASSERT_EQ(full.status, SolverStatus::kConverged) << name;
    // The first logged feasible objective more than a tenth of the way from the optimum.
    double target = NAN;
    int at = -1;
    for (size_t i = 0; i < full.log.size(); ++i) {
      if (full.log[i].violation <= 0.0 && full.log[i].objective > full.objective + 1e-3) {
        target = full.log[i].objective;
        at = static_cast<int>(i);
      }
    }
    ASSERT_GE(at, 0) << name << ": no feasible iterate before the optimum";
    options.target = target;
    const MinimaxResult stopped = SolvePolakHe(*problem, tp.info.x0, options);
    EXPECT_EQ(stopped.status, SolverStatus::kTargetReached) << name << ": " << stopped.message;
    EXPECT_LE(stopped.objective, target) << name;
    EXPECT_LE(stopped.max_violation, 0.0) << name;
    EXPECT_LT(stopped.iterations, full.iterations) << name;
    const auto reached = std::find_if(full.log.begin(), full.log.end(), [&](const auto& e) {
      return e.violation <= 0.0 && e.objective <= target;
    });
    ASSERT_NE(reached, full.log.end());
    EXPECT_EQ(stopped.objective, reached->objective) << name << ": the untargeted path";
    options.target = full.objective - 1.0;
    const MinimaxResult below = SolvePolakHe(*problem, tp.info.x0, options);
    EXPECT_EQ(below.status, SolverStatus::kConverged) << name;
    EXPECT_EQ(below.objective, full.objective) << name;
  }
  PolakHeOptions nan;
  nan.target = NAN;
  std::string error;
  EXPECT_FALSE(nan.Validate(&error));
  EXPECT_EQ(error.rfind("target", 0), 0u) << error;
}

TEST(PolakHeTest, ConcurrentSolvesGiveTheSequentialResults) {
  const std::vector<TestProblem> bank = AllTestProblems();
  std::vector<MinimaxResult> sequential, parallel(bank.size());
  for (const TestProblem& tp : bank) {
    auto p = tp.make();
    sequential.push_back(SolvePolakHe(*p, tp.info.x0));
  }
  std::vector<std::thread> threads;
  for (size_t i = 0; i < bank.size(); ++i) {
    threads.emplace_back([&, i] {
      auto p = bank[i].make();
      parallel[i] = SolvePolakHe(*p, bank[i].info.x0);
    });
  }
  for (auto& t : threads) t.join();
  for (size_t i = 0; i < bank.size(); ++i) {
    EXPECT_EQ(parallel[i].x, sequential[i].x) << bank[i].info.name;  // bitwise
    EXPECT_EQ(parallel[i].iterations, sequential[i].iterations);
  }
}

}  // namespace
}  // namespace fleetrhc
