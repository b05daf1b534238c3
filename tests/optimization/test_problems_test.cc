// Checks the bank itself: every piece's gradient against central finite differences, and every
// transcription against the published optimum (value at x*, feasibility of x*, local minimality).
#include "optimization/test_problems.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "fleetrhc/testing/gradient_check.h"

namespace fleetrhc::test {
namespace {

constexpr double kGradientTolerance = 1e-6;     // relative, as CheckGradient defines it
constexpr double kFeasibilityTolerance = 1e-9;  // on g_k(x*) and the bounds at x*

struct Values {
  Eigen::VectorXd f, g;
};

Values EvaluateValues(MinimaxProblem* problem, const Eigen::VectorXd& x) {
  Values v;
  EXPECT_TRUE(problem->Evaluate(x, false, &v.f, &v.g)) << "at x = " << x.transpose();
  return v;
}

double MaxObjective(MinimaxProblem* problem, const Eigen::VectorXd& x) {
  return EvaluateValues(problem, x).f.maxCoeff();
}

// Largest violation of g <= 0 and of the bounds at x.
double MaxViolation(MinimaxProblem* problem, const Eigen::VectorXd& x) {
  const Values v = EvaluateValues(problem, x);
  double violation = v.g.size() > 0 ? std::max(0.0, v.g.maxCoeff()) : 0.0;
  Eigen::VectorXd lower, upper;
  problem->Bounds(&lower, &upper);
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    violation = std::max({violation, lower(i) - x(i), x(i) - upper(i)});
  }
  return violation;
}

class TestProblemBankTest : public ::testing::TestWithParam<TestProblem> {
 protected:
  void SetUp() override { problem_ = GetParam().make(); }

  const TestProblemInfo& info() const { return GetParam().info; }

  // x0, x* (if published) and random points around x0: x0_i + U(-1, 1) max(1, |x0_i|).
  std::vector<Eigen::VectorXd> CheckPoints() const {
    std::vector<Eigen::VectorXd> points = {info().x0};
    if (info().x_star.size() > 0) points.push_back(info().x_star);
    std::mt19937 rng(20240611);
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    for (int p = 0; p < 5; ++p) {
      Eigen::VectorXd x = info().x0;
      for (Eigen::Index i = 0; i < x.size(); ++i) {
        x(i) += unit(rng) * std::max(1.0, std::abs(x(i)));
      }
      points.push_back(x);
    }
    return points;
  }

  std::unique_ptr<MinimaxProblem> problem_;
};

TEST_P(TestProblemBankTest, SizesAreConsistent) {
  const int n = problem_->NumVariables();
  ASSERT_GE(n, 1);
  EXPECT_GE(problem_->NumObjectives(), 1);
  EXPECT_GE(problem_->NumConstraints(), 0);
  Eigen::VectorXd lower, upper;
  problem_->Bounds(&lower, &upper);
  ASSERT_EQ(lower.size(), n);
  ASSERT_EQ(upper.size(), n);
  EXPECT_TRUE((lower.array() <= upper.array()).all())
      << "lower " << lower.transpose() << ", upper " << upper.transpose();
  EXPECT_FALSE(lower.array().isNaN().any() || upper.array().isNaN().any());

  ASSERT_EQ(info().x0.size(), n);
  EXPECT_TRUE((info().x0.array() >= lower.array()).all() &&
              (info().x0.array() <= upper.array()).all())
      << "x0 outside the bounds: " << info().x0.transpose();
  EXPECT_TRUE(info().x_star.size() == 0 || info().x_star.size() == n);
  EXPECT_TRUE(std::isfinite(info().optimal_value));
  EXPECT_GT(info().value_tolerance, 0.0);
  EXPECT_FALSE(info().source.empty());

  Eigen::VectorXd f, g;
  ASSERT_TRUE(problem_->Evaluate(info().x0, true, &f, &g));
  EXPECT_EQ(f.size(), problem_->NumObjectives());
  EXPECT_EQ(g.size(), problem_->NumConstraints());
  EXPECT_TRUE(f.allFinite() && g.allFinite());
  for (int j = 0; j < problem_->NumObjectives(); ++j) {
    std::vector<int> support;
    problem_->ObjectiveSupport(j, &support);
    EXPECT_TRUE(std::is_sorted(support.begin(), support.end()));
    for (int i : support) EXPECT_TRUE(i >= 0 && i < n);
  }
}

TEST_P(TestProblemBankTest, GradientsMatchCentralDifferences) {
  const int n = problem_->NumVariables();
  const int num_f = problem_->NumObjectives(), num_g = problem_->NumConstraints();
  GradientCheckOptions options;
  options.tolerance = kGradientTolerance;
  for (const Eigen::VectorXd& x : CheckPoints()) {
    SCOPED_TRACE("x = " + ::testing::PrintToString(std::vector<double>(x.data(), x.data() + n)));
    Eigen::VectorXd f, g;
    ASSERT_TRUE(problem_->Evaluate(x, true, &f, &g));
    std::vector<Eigen::VectorXd> df(num_f, Eigen::VectorXd(n)), dg(num_g, Eigen::VectorXd(n));
    for (int j = 0; j < num_f; ++j) problem_->ObjectiveGradient(j, df[j]);
    for (int k = 0; k < num_g; ++k) problem_->ConstraintGradient(k, dg[k]);

    // All pieces stacked, f then g, so that the error floor (a fraction of the largest entry)
    // covers the difference noise of pieces whose gradient vanishes at x. The differences
    // evaluate values only, on the same object: by the MinimaxProblem contract that leaves the
    // gradients at x, which is checked below.
    Eigen::MatrixXd jacobian(num_f + num_g, n);
    for (int j = 0; j < num_f; ++j) jacobian.row(j) = df[j].transpose();
    for (int k = 0; k < num_g; ++k) jacobian.row(num_f + k) = dg[k].transpose();
    const VectorFunction pieces = [&](const Eigen::VectorXd& xv, Eigen::VectorXd* y) {
      const Values v = EvaluateValues(problem_.get(), xv);
      y->resize(num_f + num_g);
      *y << v.f, v.g;
    };
    const GradientCheckResult r = CheckJacobian(pieces, x, jacobian, options);
    const std::string worst = r.worst_row < num_f ? problem_->ObjectiveName(r.worst_row)
                                                  : problem_->ConstraintName(r.worst_row - num_f);
    EXPECT_TRUE(r.ok) << "worst piece " << worst << ": " << r.Report();

    Eigen::VectorXd grad(n);
    for (int j = 0; j < num_f; ++j) {
      problem_->ObjectiveGradient(j, grad);
      EXPECT_TRUE(grad == df[j]) << "gradient changed by a value-only Evaluate";
    }
    for (int k = 0; k < num_g; ++k) {
      problem_->ConstraintGradient(k, grad);
      EXPECT_TRUE(grad == dg[k]) << "gradient changed by a value-only Evaluate";
    }
  }
}

TEST_P(TestProblemBankTest, PublishedMinimizerGivesPublishedValue) {
  if (info().x_star.size() == 0) GTEST_SKIP() << "no published x*";
  const double value = MaxObjective(problem_.get(), info().x_star);
  EXPECT_NEAR(value, info().optimal_value, info().value_tolerance)
      << "max_j f_j(x*) = " << ::testing::PrintToString(value);
  EXPECT_LE(MaxViolation(problem_.get(), info().x_star), kFeasibilityTolerance);
}

// No feasible point near x* is better than f* (up to the published precision): catches a
// transcription error that leaves the value at x* right but moves the minimizer.
TEST_P(TestProblemBankTest, PublishedMinimizerIsLocallyOptimal) {
  if (info().x_star.size() == 0) GTEST_SKIP() << "no published x*";
  const Eigen::VectorXd& x_star = info().x_star;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  int feasible = 0;
  for (double radius : {1e-4, 1e-2}) {
    for (int sample = 0; sample < 400; ++sample) {
      Eigen::VectorXd x = x_star;
      for (Eigen::Index i = 0; i < x.size(); ++i) {
        x(i) += radius * unit(rng) * std::max(1.0, std::abs(x_star(i)));
      }
      if (MaxViolation(problem_.get(), x) > 0.0) continue;
      ++feasible;
      const double value = MaxObjective(problem_.get(), x);
      EXPECT_GE(value, info().optimal_value - info().value_tolerance)
          << "at x = " << x.transpose() << " (radius " << radius << ")";
    }
  }
  EXPECT_GE(feasible, 50) << "too few feasible samples near x*";
}

std::string ProblemName(const ::testing::TestParamInfo<TestProblem>& param) {
  return param.param.info.name;
}

INSTANTIATE_TEST_SUITE_P(Bank, TestProblemBankTest, ::testing::ValuesIn(AllTestProblems()),
                         ProblemName);

TEST(TestProblemBank, NamesAreUniqueAndFindable) {
  std::set<std::string> names;
  for (const TestProblem& problem : AllTestProblems()) {
    EXPECT_TRUE(names.insert(problem.info.name).second) << "duplicate " << problem.info.name;
    EXPECT_EQ(FindTestProblem(problem.info.name).info.name, problem.info.name);
  }
  for (const char* required : {"CB2", "CB3", "DEM", "QL", "LQ", "Mifflin1", "Mifflin2", "Wong1",
                               "RosenSuzuki", "RosenSuzukiHS43"}) {
    EXPECT_EQ(names.count(required), 1u) << required;
  }
  EXPECT_THROW(FindTestProblem("NoSuchProblem"), std::invalid_argument);
}

// The bank must exercise constraints and bounds that are active at the solution.
TEST(TestProblemBank, HasActiveConstraintsAndActiveBounds) {
  int with_active_constraint = 0, with_active_bound = 0;
  for (const TestProblem& test_problem : AllTestProblems()) {
    const Eigen::VectorXd& x_star = test_problem.info.x_star;
    if (x_star.size() == 0) continue;
    std::unique_ptr<MinimaxProblem> problem = test_problem.make();
    const Values v = EvaluateValues(problem.get(), x_star);
    if (v.g.size() > 0 && v.g.cwiseAbs().minCoeff() <= kFeasibilityTolerance) {
      ++with_active_constraint;
    }
    Eigen::VectorXd lower, upper;
    problem->Bounds(&lower, &upper);
    if (((x_star - lower).cwiseAbs().array() <= kFeasibilityTolerance).any() ||
        ((upper - x_star).cwiseAbs().array() <= kFeasibilityTolerance).any()) {
      ++with_active_bound;
    }
  }
  EXPECT_GE(with_active_constraint, 2);
  EXPECT_GE(with_active_bound, 2);
}

TEST(TestProblemBank, MisuseThrows) {
  std::unique_ptr<MinimaxProblem> problem = FindTestProblem("RosenSuzukiHS43").make();
  Eigen::VectorXd grad(4), f, g;
  EXPECT_THROW(problem->ObjectiveGradient(0, grad), std::logic_error);
  EXPECT_THROW(problem->Evaluate(Eigen::VectorXd::Zero(3), true, &f, &g), std::invalid_argument);
  // Value-only evaluations never provide gradients.
  ASSERT_TRUE(problem->Evaluate(Eigen::VectorXd::Zero(4), false, &f, &g));
  EXPECT_THROW(problem->ConstraintGradient(0, grad), std::logic_error);
  ASSERT_TRUE(problem->Evaluate(Eigen::VectorXd::Zero(4), true, &f, &g));
  EXPECT_THROW(problem->ObjectiveGradient(1, grad), std::out_of_range);
  EXPECT_THROW(problem->ConstraintGradient(3, grad), std::out_of_range);
  Eigen::VectorXd short_grad(3);
  EXPECT_THROW(problem->ConstraintGradient(0, short_grad), std::invalid_argument);
}

}  // namespace
}  // namespace fleetrhc::test
