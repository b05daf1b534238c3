// Cost terms (20), (21), (23), (55): values by direct summation and closed forms, gradients
// against central differences of whole rollouts.
#include "fleetrhc/problem/costs.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>
#include <random>
#include <string>

#include "test_util.h"

namespace fleetrhc {
namespace {

// weight * sigma * sum_{k=1..N} sum_i (|p_i(k) - c|^2 - radius^2)^2, summed directly.
double DirectCircleTracking(const FleetTrajectory& t, double weight, const Eigen::VectorXd& c,
                            double radius) {
  double sum = 0.0;
  for (int i = 0; i < t.fleet().size(); ++i) {
    for (int k = 1; k <= t.steps(); ++k) {
      double r2 = 0.0;
      for (int a = 0; a < t.fleet().position_dim(); ++a) {
        r2 += std::pow(t.Position(i, k, a) - c(a), 2);
      }
      sum += std::pow(r2 - radius * radius, 2);
    }
  }
  return weight * t.grid().step() * sum;
}

double DirectControlEnergy(const FleetTrajectory& t, double weight) {
  double sum = 0.0;
  for (int i = 0; i < t.fleet().size(); ++i) {
    for (int k = 0; k < t.steps(); ++k) sum += t.Control(i, k).squaredNorm();
  }
  return weight * t.grid().step() * sum;
}

class CostTest : public ::testing::Test {
 protected:
  CostTest()
      : fleet_(test::MakeReorderedFleet()), grid_(test::PaperGrid()), rng_(71), t_(fleet_, grid_) {
    zeta_ = test::RandomInitialState(fleet_, &rng_);
    u_ = test::RandomControls(fleet_, grid_.steps(), &rng_);
    t_.Compute(zeta_, u_);
  }
  Fleet fleet_;
  TimeGrid grid_;
  std::mt19937 rng_;
  FleetTrajectory t_;
  Eigen::VectorXd zeta_, u_;
};

TEST_F(CostTest, ControlEnergyValueAndGradient) {
  const ControlEnergyCost cost(2.5);
  EXPECT_NEAR(cost.Evaluate(t_, nullptr), DirectControlEnergy(t_, 2.5), 1e-12);
  EXPECT_EQ(cost.Kind(), "control_energy");
  EXPECT_EQ(cost.LastStateStep(), 0);
  // The gradient is 2 weight sigma u exactly, and only through the control partials.
  Partials partials;
  Eigen::VectorXd grad(u_.size());
  EvaluateWithGradient(cost, t_, &partials, grad);
  EXPECT_TRUE(partials.state().empty());
  EXPECT_NEAR((grad - 2.0 * 2.5 * grid_.step() * u_).norm(), 0.0, 1e-14);
  EXPECT_TRUE(test::ControlGradientMatches(cost, fleet_, grid_, zeta_, u_));
}

TEST_F(CostTest, ControlEnergyOfConstantInputs) {
  // One paper drone with u = (0.3, -0.4) throughout: weight * T * |u|^2 = 1 * 7 * 0.25.
  const Fleet fleet = test::MakePaperFleet(1);
  FleetTrajectory t(fleet, grid_);
  Eigen::VectorXd u(70);
  for (int k = 0; k < 35; ++k) u.segment<2>(2 * k) = Eigen::Vector2d(0.3, -0.4);
  t.Compute(test::UnicycleState(0, 0, 14, 0), u);
  EXPECT_NEAR(ControlEnergyCost(1.0).Evaluate(t, nullptr), 7.0 * 0.25, 1e-12);
  EXPECT_NEAR(MakeFuelCost()->Evaluate(t, nullptr), 7.0 * 0.25, 1e-12);
}

TEST_F(CostTest, CircleTrackingValueAndGradient) {
  const Eigen::Vector2d center(5.0, -10.0);
  const CircleTrackingCost cost(0.01, center, 80.0);
  EXPECT_NEAR(cost.Evaluate(t_, nullptr), DirectCircleTracking(t_, 0.01, center, 80.0),
              1e-10 * cost.Evaluate(t_, nullptr));
  EXPECT_EQ(cost.LastStateStep(), FleetFunction::kAllSteps);
  Partials partials;
  Eigen::VectorXd grad(u_.size());
  EvaluateWithGradient(cost, t_, &partials, grad);
  EXPECT_TRUE(partials.control().empty());
  for (const Partials::Entry& e : partials.state()) EXPECT_GE(e.step, 1);  // right endpoints
  EXPECT_TRUE(test::ControlGradientMatches(cost, fleet_, grid_, zeta_, u_));
  EXPECT_TRUE(test::InitialStateGradientMatches(cost, fleet_, grid_, zeta_, u_));
}

TEST_F(CostTest, ArrivalTimeValueAndHorizonDerivative) {
  const ArrivalTimeCost cost(3.0, 5.0);
  EXPECT_DOUBLE_EQ(cost.Evaluate(t_, nullptr), 3.0 * (7.0 - 5.0) * (7.0 - 5.0));
  EXPECT_DOUBLE_EQ(cost.HorizonDerivative(7.0), 2.0 * 3.0 * (7.0 - 5.0));
  EXPECT_DOUBLE_EQ(cost.HorizonDerivative(4.0), 2.0 * 3.0 * (4.0 - 5.0));
  // It does not depend on the controls: no partials at all.
  Partials partials;
  Eigen::VectorXd grad(u_.size());
  EvaluateWithGradient(cost, t_, &partials, grad);
  EXPECT_TRUE(partials.state().empty());
  EXPECT_TRUE(partials.control().empty());
  EXPECT_EQ(grad, Eigen::VectorXd::Zero(u_.size()));
  // HorizonDerivative against a central difference over grids with T +- h (N = 35, Delta = T).
  const double h = 1e-4;
  const Fleet fleet = test::MakePaperFleet(1);
  const auto value_at = [&](double horizon) {
    const TimeGrid grid(horizon, 35, horizon);
    FleetTrajectory t(fleet, grid);
    t.Compute(test::UnicycleState(0, 0, 14, 0), Eigen::VectorXd::Zero(70));
    return cost.Evaluate(t, nullptr);
  };
  for (const double horizon : {3.0, 7.0, 11.5}) {
    EXPECT_NEAR((value_at(horizon + h) - value_at(horizon - h)) / (2.0 * h),
                cost.HorizonDerivative(horizon), 1e-8);
  }
}

TEST_F(CostTest, NamedCostsAreSumsOfTheirTerms) {
  const Eigen::Vector2d center(0.0, 20.0);
  struct Case {
    std::string name;
    std::unique_ptr<FleetFunction> cost;
    double expected;
    int last_state_step;
  };
  Case cases[] = {
      {"arrival", MakeArrivalCost(2.0, 6.0), DirectControlEnergy(t_, 1.0) + 2.0 * 1.0, 0},
      {"join_holding", MakeJoinHoldingCost(1e-3, center, 100.0),
       DirectControlEnergy(t_, 1.0) + DirectCircleTracking(t_, 1e-3, center, 100.0),
       FleetFunction::kAllSteps},
      // (55): 1/2 sum_i int (|u_i|^2 + (|p_i|^2 - r_hat^2)^2).
      {"formation", MakeFormationCost(2, 100.0),
       DirectControlEnergy(t_, 0.5) + DirectCircleTracking(t_, 0.5, Eigen::Vector2d::Zero(), 100.0),
       FleetFunction::kAllSteps},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    EXPECT_EQ(c.cost->Kind(), "cost");
    EXPECT_NEAR(c.cost->Evaluate(t_, nullptr), c.expected, 1e-10 * c.expected);
    EXPECT_EQ(c.cost->LastStateStep(), c.last_state_step);
    ASSERT_NE(dynamic_cast<const SumCost*>(c.cost.get()), nullptr);
    EXPECT_EQ(dynamic_cast<const SumCost&>(*c.cost).terms().size(), 2u);
    EXPECT_TRUE(test::ControlGradientMatches(*c.cost, fleet_, grid_, zeta_, u_));
    EXPECT_TRUE(test::InitialStateGradientMatches(*c.cost, fleet_, grid_, zeta_, u_));
  }
}

// Double integrators at rest on the r_hat circle with zero controls stay there: (55) is zero
// and stationary (zero gradient).
TEST(FormationCostTest, ZeroAtRestOnTheCircle) {
  const Fleet fleet({test::MakeBuiltinModel("double_integrator_2d"),
                     test::MakeBuiltinModel("double_integrator_2d"),
                     test::MakeBuiltinModel("double_integrator_2d")});
  const TimeGrid grid = test::PaperGrid();
  Eigen::VectorXd zeta = Eigen::VectorXd::Zero(12);
  for (int i = 0; i < 3; ++i) {
    const double angle = 0.3 + 2.0 * std::numbers::pi * i / 3.0;
    zeta.segment<2>(4 * i) = 100.0 * Eigen::Vector2d(std::cos(angle), std::sin(angle));
  }
  FleetTrajectory t(fleet, grid);
  t.Compute(zeta, Eigen::VectorXd::Zero(fleet.total_control_dim(35)));
  const auto cost = MakeFormationCost(2, 100.0);
  Partials partials;
  Eigen::VectorXd grad(fleet.total_control_dim(35));
  EXPECT_NEAR(EvaluateWithGradient(*cost, t, &partials, grad), 0.0, 1e-12);
  // |p|^2 - r_hat^2 is zero only to rounding (~1e-12 m^2), and the gradient is proportional
  // to it: compare with the gradient at rest 1 m outside the circle.
  Eigen::VectorXd grad_off(grad.size());
  t.Compute(1.01 * zeta, Eigen::VectorXd::Zero(fleet.total_control_dim(35)));
  EvaluateWithGradient(*cost, t, &partials, grad_off);
  EXPECT_GT(grad_off.norm(), 1.0);
  EXPECT_LT(grad.norm(), 1e-9 * grad_off.norm());

  // At rest 10 m outside the circle: 1/2 * T * N_v * (110^2 - 100^2)^2.
  t.Compute(1.1 * zeta, Eigen::VectorXd::Zero(fleet.total_control_dim(35)));
  const double e = 110.0 * 110.0 - 100.0 * 100.0;
  EXPECT_NEAR(cost->Evaluate(t, nullptr), 0.5 * 7.0 * 3.0 * e * e, 1e-6);
}

TEST(FormationCostTest, ThreeDimensionalCircleIsASphere) {
  const Fleet fleet({test::MakeBuiltinModel("double_integrator_3d")});
  const TimeGrid grid = test::PaperGrid();
  Eigen::VectorXd zeta = Eigen::VectorXd::Zero(6);
  zeta.head<3>() = Eigen::Vector3d(60.0, 0.0, 80.0);  // |p| = 100
  FleetTrajectory t(fleet, grid);
  t.Compute(zeta, Eigen::VectorXd::Zero(105));
  EXPECT_NEAR(MakeFormationCost(3, 100.0)->Evaluate(t, nullptr), 0.0, 1e-12);
}

}  // namespace
}  // namespace fleetrhc

namespace fleetrhc {
namespace {

// The Gauss-Newton model of (23)/(55)'s tracking term, 2 w sigma sum_k grad e_k grad e_k^T with
// e_k = |p_i(k) - c|^2 - radius^2, against the same sum built from central differences of e_k
// over whole rollouts (independent of the sensitivities the model uses); the control energy's
// block against central differences of its gradient (it is exact: 2 w sigma I).
TEST_F(CostTest, GaussNewtonBlocksMatchFiniteDifferences) {
  const Eigen::Vector2d center(5.0, -10.0);
  const double weight = 0.01, radius = 80.0;
  const CircleTrackingCost tracking(weight, center, radius);
  const ControlEnergyCost energy(0.5);
  const int N = grid_.steps();
  for (int i = 0; i < fleet_.size(); ++i) {
    const int offset = fleet_.control_offset(i, N), size = fleet_.input_dim(i) * N;
    Eigen::MatrixXd model = Eigen::MatrixXd::Zero(size, size);
    ASSERT_TRUE(tracking.AddGaussNewtonBlock(t_, i, model));
    auto residuals = [&](const Eigen::VectorXd& u) {
      FleetTrajectory t(fleet_, grid_);
      t.Compute(zeta_, u);
      Eigen::VectorXd e(N);
      for (int k = 1; k <= N; ++k) {
        double r2 = 0.0;
        for (int a = 0; a < fleet_.position_dim(); ++a) {
          r2 += std::pow(t.Position(i, k, a) - center(a), 2);
        }
        e(k - 1) = r2 - radius * radius;
      }
      return e;
    };
    Eigen::MatrixXd jacobian(N, size);
    for (int c = 0; c < size; ++c) {
      const double h = 1e-6 * std::max(1.0, std::abs(u_(offset + c)));
      Eigen::VectorXd plus = u_, minus = u_;
      plus(offset + c) += h;
      minus(offset + c) -= h;
      jacobian.col(c) = (residuals(plus) - residuals(minus)) / (2.0 * h);
    }
    const Eigen::MatrixXd reference =
        2.0 * weight * grid_.step() * jacobian.transpose() * jacobian;
    EXPECT_LE((model - reference).norm(), 1e-5 * reference.norm()) << "vehicle " << i;
    EXPECT_LE((model - model.transpose()).norm(), 1e-12 * model.norm());

    Eigen::MatrixXd energy_block = Eigen::MatrixXd::Zero(size, size);
    ASSERT_TRUE(energy.AddGaussNewtonBlock(t_, i, energy_block));
    Eigen::MatrixXd hessian(size, size);
    Partials partials;
    for (int c = 0; c < size; ++c) {
      const double h = 1e-4;
      Eigen::VectorXd plus = u_, minus = u_, gp(u_.size()), gm(u_.size());
      plus(offset + c) += h;
      minus(offset + c) -= h;
      FleetTrajectory tp(fleet_, grid_), tm(fleet_, grid_);
      tp.Compute(zeta_, plus);
      tm.Compute(zeta_, minus);
      EvaluateWithGradient(energy, tp, &partials, gp);
      EvaluateWithGradient(energy, tm, &partials, gm);
      hessian.col(c) = (gp - gm).segment(offset, size) / (2.0 * h);
    }
    EXPECT_LE((energy_block - hessian).norm(), 1e-8 * hessian.norm()) << "vehicle " << i;
  }
  // A cost over other vehicles adds nothing to this one's block; sums add their terms.
  const CircleTrackingCost others(weight, center, radius, {1});
  const int size0 = fleet_.input_dim(0) * N;
  Eigen::MatrixXd block = Eigen::MatrixXd::Zero(size0, size0);
  ASSERT_TRUE(others.AddGaussNewtonBlock(t_, 0, block));
  EXPECT_EQ(block.norm(), 0.0);
  const auto formation = MakeFormationCost(2, radius);
  Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(block.rows(), block.cols()), parts = sum;
  ASSERT_TRUE(formation->AddGaussNewtonBlock(t_, 0, sum));
  ASSERT_TRUE(ControlEnergyCost(0.5).AddGaussNewtonBlock(t_, 0, parts));
  ASSERT_TRUE(CircleTrackingCost(0.5, Eigen::Vector2d::Zero(), radius)
                  .AddGaussNewtonBlock(t_, 0, parts));
  EXPECT_LE((sum - parts).norm(), 1e-12 * sum.norm());
}

}  // namespace
}  // namespace fleetrhc
