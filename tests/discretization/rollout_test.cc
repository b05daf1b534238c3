// Forward-Euler rollouts (37): closed-form trajectories for constant inputs, and the exact
// sensitivities against central differences of whole rollouts.
#include "fleetrhc/discretization/rollout.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <functional>
#include <memory>
#include <numbers>
#include <ostream>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "fleetrhc/discretization/fleet.h"
#include "fleetrhc/models/builtin_models.h"
#include "fleetrhc/testing/gradient_check.h"
#include "test_util.h"

namespace fleetrhc {
namespace {

constexpr double kClosedFormTolerance = 1e-9;  // m (and m/s, rad)
constexpr double kNearOrigin = 5.0;            // m, initial positions for derivative checks

// Stacked controls with every vehicle holding `inputs[i]` at every step.
Eigen::VectorXd ConstantControls(const Fleet& fleet, int steps,
                                 const std::vector<Eigen::VectorXd>& inputs) {
  Eigen::VectorXd u(fleet.total_control_dim(steps));
  for (int i = 0; i < fleet.size(); ++i) {
    for (int k = 0; k < steps; ++k) {
      u.segment(fleet.control_offset(i, steps) + k * fleet.input_dim(i), fleet.input_dim(i)) =
          inputs[i];
    }
  }
  return u;
}

Eigen::VectorXd Stack(const std::vector<Eigen::VectorXd>& parts) {
  Eigen::Index size = 0;
  for (const auto& p : parts) size += p.size();
  Eigen::VectorXd out(size);
  Eigen::Index offset = 0;
  for (const auto& p : parts) {
    out.segment(offset, p.size()) = p;
    offset += p.size();
  }
  return out;
}

// sum_{j<k} exp(i (theta0 + j w)) = exp(i theta0) (1 - exp(i k w)) / (1 - exp(i w)), the
// Euler position increments of a constant-rate turn (w = sigma * turn rate, w != 0).
std::complex<double> TurnSum(double theta0, double w, int k) {
  const std::complex<double> i(0.0, 1.0);
  return std::exp(i * theta0) * (1.0 - std::exp(i * (k * w))) / (1.0 - std::exp(i * w));
}

TEST(RolloutTest, StraightFlight) {
  const Fleet fleet = test::MakePaperFleet();
  const TimeGrid grid = test::PaperGrid();
  const double sigma = grid.step();
  const std::vector<Eigen::VectorXd> zeta = {
      test::UnicycleState(10.0, -20.0, 13.0, 0.0), test::UnicycleState(-50.0, 40.0, 16.0, 2.5),
      test::UnicycleState(0.0, 0.0, 14.5, -1.2), test::UnicycleState(120.0, 30.0, 15.0, 3.1)};
  FleetTrajectory t(fleet, grid);
  t.Compute(Stack(zeta), Eigen::VectorXd::Zero(fleet.total_control_dim(grid.steps())));
  for (int i = 0; i < fleet.size(); ++i) {
    const double v = zeta[i](2), th = zeta[i](3);
    for (int k = 0; k <= grid.steps(); ++k) {
      EXPECT_NEAR(t.Position(i, k, 0), zeta[i](0) + k * sigma * v * std::cos(th),
                  kClosedFormTolerance);
      EXPECT_NEAR(t.Position(i, k, 1), zeta[i](1) + k * sigma * v * std::sin(th),
                  kClosedFormTolerance);
      EXPECT_EQ(t.State(i, k)(2), v);
      EXPECT_EQ(t.State(i, k)(3), th);
    }
  }
}

TEST(RolloutTest, ConstantAccelerationOnAStraightLine) {
  const Fleet fleet = test::MakePaperFleet(2);
  const TimeGrid grid = test::PaperGrid();
  const double sigma = grid.step();
  const std::vector<Eigen::VectorXd> zeta = {test::UnicycleState(5.0, 7.0, 13.0, 0.7),
                                             test::UnicycleState(-30.0, 2.0, 16.0, -2.0)};
  const std::vector<double> accel = {0.5, -0.3};
  FleetTrajectory t(fleet, grid);
  t.Compute(Stack(zeta),
            ConstantControls(fleet, grid.steps(),
                             {Eigen::Vector2d(accel[0], 0.0), Eigen::Vector2d(accel[1], 0.0)}));
  for (int i = 0; i < 2; ++i) {
    const double v0 = zeta[i](2), th = zeta[i](3), a = accel[i];
    for (int k = 0; k <= grid.steps(); ++k) {
      // v_k = v0 + k sigma a; p_k = p0 + sigma sum_{j<k} v_j along the heading.
      const double distance = sigma * (k * v0 + sigma * a * k * (k - 1) / 2.0);
      EXPECT_NEAR(t.State(i, k)(2), v0 + k * sigma * a, kClosedFormTolerance);
      EXPECT_NEAR(t.Position(i, k, 0), zeta[i](0) + distance * std::cos(th), kClosedFormTolerance);
      EXPECT_NEAR(t.Position(i, k, 1), zeta[i](1) + distance * std::sin(th), kClosedFormTolerance);
      EXPECT_EQ(t.State(i, k)(3), th);
    }
  }
}

TEST(RolloutTest, ConstantTurnRate) {
  const Fleet fleet = test::MakePaperFleet(2);
  const TimeGrid grid = test::PaperGrid();
  const double sigma = grid.step();
  const double max_rate = 30.0 * std::numbers::pi / 180.0;
  const std::vector<Eigen::VectorXd> zeta = {test::UnicycleState(5.0, 7.0, 15.0, 0.7),
                                             test::UnicycleState(-30.0, 2.0, 13.5, -2.0)};
  const std::vector<double> rate = {max_rate, -0.2};
  FleetTrajectory t(fleet, grid);
  t.Compute(Stack(zeta),
            ConstantControls(fleet, grid.steps(),
                             {Eigen::Vector2d(0.0, rate[0]), Eigen::Vector2d(0.0, rate[1])}));
  for (int i = 0; i < 2; ++i) {
    const double v = zeta[i](2), th0 = zeta[i](3), w = sigma * rate[i];
    for (int k = 0; k <= grid.steps(); ++k) {
      const std::complex<double> p = sigma * v * TurnSum(th0, w, k);
      EXPECT_NEAR(t.State(i, k)(3), th0 + k * w, kClosedFormTolerance);
      EXPECT_NEAR(t.Position(i, k, 0), zeta[i](0) + p.real(), kClosedFormTolerance);
      EXPECT_NEAR(t.Position(i, k, 1), zeta[i](1) + p.imag(), kClosedFormTolerance);
      EXPECT_EQ(t.State(i, k)(2), v);
    }
  }
}

// RK4 follows the exact circle of a constant turn at constant speed (the Euler polygon of
// ConstantTurnRate lags it by metres over Delta): p(t) = p0 + (v / w)(sin(th0 + w t) -
// sin th0, cos th0 - cos(th0 + w t)). The local error is O(sigma^5): ~1e-5 m over 35 steps.
TEST(RolloutTest, Rk4FollowsTheExactCircle) {
  const Fleet fleet = test::MakePaperFleet(1);
  TimeGrid grid = test::PaperGrid();
  grid.set_integrator(Integrator::kRk4);
  const double rate = 30.0 * std::numbers::pi / 180.0;
  const Eigen::VectorXd zeta = test::UnicycleState(5.0, 7.0, 16.0, 0.7);
  FleetTrajectory t(fleet, grid);
  t.Compute(zeta, ConstantControls(fleet, grid.steps(), {Eigen::Vector2d(0.0, rate)}));
  const double v = 16.0, th0 = 0.7;
  for (int k = 0; k <= grid.steps(); ++k) {
    const double th = th0 + rate * k * grid.step();
    EXPECT_NEAR(t.Position(0, k, 0), 5.0 + v / rate * (std::sin(th) - std::sin(th0)), 1e-4);
    EXPECT_NEAR(t.Position(0, k, 1), 7.0 + v / rate * (std::cos(th0) - std::cos(th)), 1e-4);
    EXPECT_NEAR(t.State(0, k)(3), th, 1e-12);
  }
}

TEST(RolloutTest, DoubleIntegratorConstantInput) {
  const Fleet fleet2({test::MakeBuiltinModel("double_integrator_2d")});
  const Fleet fleet3({test::MakeBuiltinModel("double_integrator_3d")});
  const TimeGrid grid(14.0, 70, 7.0);
  const double sigma = grid.step();
  for (const Fleet* fleet : {&fleet2, &fleet3}) {
    const int d = fleet->position_dim();
    Eigen::VectorXd p0(d), v0(d), a(d);
    if (d == 2) {
      p0 << 3.0, -4.0;
      v0 << 1.5, -2.0;
      a << 0.7, -1.0;
    } else {
      p0 << 3.0, -4.0, 10.0;
      v0 << 1.5, -2.0, 0.5;
      a << 0.7, -1.0, 0.25;
    }
    FleetTrajectory t(*fleet, grid);
    t.Compute(Stack({p0, v0}), ConstantControls(*fleet, grid.steps(), {a}));
    for (int k = 0; k <= grid.steps(); ++k) {
      const Eigen::VectorXd v = v0 + k * sigma * a;
      const Eigen::VectorXd p = p0 + sigma * (k * v0 + sigma * a * (k * (k - 1) / 2.0));
      for (int axis = 0; axis < d; ++axis) {
        EXPECT_NEAR(t.Position(0, k, axis), p(axis), kClosedFormTolerance);
        EXPECT_NEAR(t.State(0, k)(d + axis), v(axis), kClosedFormTolerance);
      }
    }
  }
}

TEST(RolloutTest, KinematicBicycleConstantSteer) {
  KinematicBicycleParams params;
  params.wheelbase = 3.0;
  const Fleet fleet({std::make_shared<const KinematicBicycleModel>(params)});
  const TimeGrid grid = test::PaperGrid();
  const double sigma = grid.step();
  const double v = 6.0, th0 = 0.4, steer = 0.3;
  Eigen::VectorXd zeta(4);
  zeta << 1.0, 2.0, th0, v;
  FleetTrajectory t(fleet, grid);
  t.Compute(zeta, ConstantControls(fleet, grid.steps(), {Eigen::Vector2d(0.0, steer)}));
  const double w = sigma * v * std::tan(steer) / params.wheelbase;
  for (int k = 0; k <= grid.steps(); ++k) {
    const std::complex<double> p = sigma * v * TurnSum(th0, w, k);
    EXPECT_NEAR(t.State(0, k)(2), th0 + k * w, kClosedFormTolerance);
    EXPECT_NEAR(t.Position(0, k, 0), 1.0 + p.real(), kClosedFormTolerance);
    EXPECT_NEAR(t.Position(0, k, 1), 2.0 + p.imag(), kClosedFormTolerance);
  }
}

TEST(RolloutTest, FixedWingClimbingTurn) {
  const Fleet fleet({test::MakeBuiltinModel("fixed_wing")});
  const TimeGrid grid = test::PaperGrid();
  const double sigma = grid.step();
  const double v = 14.0, psi0 = -1.0, rate = 0.3, climb = -1.5;
  Eigen::VectorXd zeta(5);
  zeta << 10.0, 20.0, 100.0, v, psi0;
  FleetTrajectory t(fleet, grid);
  t.Compute(zeta, ConstantControls(fleet, grid.steps(), {Eigen::Vector3d(0.0, rate, climb)}));
  for (int k = 0; k <= grid.steps(); ++k) {
    const std::complex<double> p = sigma * v * TurnSum(psi0, sigma * rate, k);
    EXPECT_NEAR(t.Position(0, k, 0), 10.0 + p.real(), kClosedFormTolerance);
    EXPECT_NEAR(t.Position(0, k, 1), 20.0 + p.imag(), kClosedFormTolerance);
    EXPECT_NEAR(t.Position(0, k, 2), 100.0 + k * sigma * climb, kClosedFormTolerance);
  }
}

TEST(RolloutTest, StoresInitialStateAndControls) {
  const Fleet fleet = test::MakeMixed2dFleet();
  const TimeGrid grid = test::PaperGrid();
  const int N = grid.steps();
  std::mt19937 rng(3);
  const Eigen::VectorXd zeta = test::RandomInitialState(fleet, &rng);
  const Eigen::VectorXd u = test::RandomControls(fleet, N, &rng);
  FleetTrajectory t(fleet, grid);
  t.Compute(zeta, u);
  EXPECT_EQ(t.steps(), N);
  EXPECT_EQ(t.sensitivity_steps(), N);
  for (int i = 0; i < fleet.size(); ++i) {
    EXPECT_EQ(t.State(i, 0), zeta.segment(fleet.state_offset(i), fleet.state_dim(i)));
    for (int k = 0; k < N; ++k) {
      const int m = fleet.input_dim(i);
      EXPECT_EQ(t.Control(i, k), u.segment(fleet.control_offset(i, N) + k * m, m));
    }
    for (int a = 0; a < fleet.position_dim(); ++a) {
      EXPECT_EQ(t.Position(i, 7, a), t.State(i, 7)(fleet.position_indices(i)[a]));
    }
  }
}

// Rollouts whose sensitivities are checked: the paper fleet, every 2-D model together, every
// 3-D model together, a fleet with positions stored at other state indices, and one whose
// models keep the default dense StateJacobianPattern() (with diagonal entries).
struct FleetCase {
  std::string name;
  std::function<Fleet()> make;
  friend void PrintTo(const FleetCase& c, std::ostream* os) { *os << c.name; }
};

class RolloutSensitivityTest : public ::testing::TestWithParam<FleetCase> {};

// For every vehicle i and step k: ControlSensitivity(i, k), padded with the zero columns of
// u_i(j), j >= k, against central differences of z_i(k) in u_i.
// Both integrators: Euler (37) and RK4.
TEST_P(RolloutSensitivityTest, ControlSensitivitiesMatchFiniteDifferences) {
  for (const Integrator integrator : {Integrator::kEuler, Integrator::kRk4}) {
    SCOPED_TRACE(ToString(integrator));
    const Fleet fleet = GetParam().make();
    TimeGrid grid = test::PaperGrid();
    grid.set_integrator(integrator);
    const int N = grid.steps();
    std::mt19937 rng(11);
    // Sensitivities do not depend on where the fleet is, and positions near the origin keep the
    // central differences' round-off (~eps |p| / h) well below the tolerance.
    const Eigen::VectorXd zeta = test::RandomInitialState(fleet, &rng, kNearOrigin);
    const Eigen::VectorXd u = test::RandomControls(fleet, N, &rng);
    FleetTrajectory t(fleet, grid);
    t.Compute(zeta, u);
    RolloutOptions plain_options;
    plain_options.control_sensitivities = false;
    FleetTrajectory plain(fleet, grid, plain_options);
    for (int i = 0; i < fleet.size(); ++i) {
      const int n = fleet.state_dim(i), m = fleet.input_dim(i);
      const int offset = fleet.control_offset(i, N);
      const Eigen::VectorXd ui = u.segment(offset, N * m);
      for (int k = 0; k <= N; ++k) {
        const auto sensitivity = t.ControlSensitivity(i, k);
        ASSERT_EQ(sensitivity.rows(), n);
        ASSERT_EQ(sensitivity.cols(), k * m);
        Eigen::MatrixXd analytic = Eigen::MatrixXd::Zero(n, N * m);
        analytic.leftCols(k * m) = sensitivity;
        const auto state_k = [&](const Eigen::VectorXd& x, Eigen::VectorXd* y) {
          Eigen::VectorXd perturbed = u;
          perturbed.segment(offset, N * m) = x;
          plain.Compute(zeta, perturbed);
          *y = plain.State(i, k);
        };
        const GradientCheckResult result =
            CheckJacobian(state_k, ui, analytic, test::ControlCheckOptions());
        EXPECT_TRUE(result.ok) << "vehicle " << i << " (" << fleet.model(i).Name() << ") step " << k
                               << ": " << result.Report();
      }
    }
  }
}

TEST_P(RolloutSensitivityTest, InitialStateSensitivitiesMatchFiniteDifferences) {
  for (const Integrator integrator : {Integrator::kEuler, Integrator::kRk4}) {
    SCOPED_TRACE(ToString(integrator));
    const Fleet fleet = GetParam().make();
    TimeGrid grid = test::PaperGrid();
    grid.set_integrator(integrator);
    const int N = grid.steps();
    std::mt19937 rng(12);
    const Eigen::VectorXd zeta = test::RandomInitialState(fleet, &rng, kNearOrigin);
    const Eigen::VectorXd u = test::RandomControls(fleet, N, &rng);
    for (const bool with_controls : {true, false}) {
      SCOPED_TRACE(with_controls ? "with control sensitivities" : "initial state only");
      RolloutOptions options;
      options.initial_state_sensitivities = true;
      options.control_sensitivities = with_controls;
      FleetTrajectory t(fleet, grid, options);
      t.Compute(zeta, u);
      RolloutOptions plain_options;
      plain_options.control_sensitivities = false;
      FleetTrajectory plain(fleet, grid, plain_options);
      for (int i = 0; i < fleet.size(); ++i) {
        const int n = fleet.state_dim(i);
        const int offset = fleet.state_offset(i);
        EXPECT_EQ(Eigen::MatrixXd(t.InitialStateSensitivity(i, 0)), Eigen::MatrixXd::Identity(n, n));
        for (int k = 1; k <= N; ++k) {
          const auto state_k = [&](const Eigen::VectorXd& x, Eigen::VectorXd* y) {
            Eigen::VectorXd perturbed = zeta;
            perturbed.segment(offset, n) = x;
            plain.Compute(perturbed, u);
            *y = plain.State(i, k);
          };
          const GradientCheckResult result =
              CheckJacobian(state_k, zeta.segment(offset, n), t.InitialStateSensitivity(i, k),
                            test::InitialStateCheckOptions());
          EXPECT_TRUE(result.ok) << "vehicle " << i << " step " << k << ": " << result.Report();
        }
      }
    }
  }
}

// Storing the initial-state columns in the same blocks must not disturb the control ones.
TEST_P(RolloutSensitivityTest, InitialStateColumnsDoNotChangeControlSensitivities) {
  const Fleet fleet = GetParam().make();
  const TimeGrid grid = test::PaperGrid();
  std::mt19937 rng(13);
  const Eigen::VectorXd zeta = test::RandomInitialState(fleet, &rng);
  const Eigen::VectorXd u = test::RandomControls(fleet, grid.steps(), &rng);
  RolloutOptions both;
  both.initial_state_sensitivities = true;
  FleetTrajectory with_zeta(fleet, grid, both), without_zeta(fleet, grid);
  with_zeta.Compute(zeta, u);
  without_zeta.Compute(zeta, u);
  for (int i = 0; i < fleet.size(); ++i) {
    for (int k = 0; k <= grid.steps(); ++k) {
      EXPECT_EQ(Eigen::MatrixXd(with_zeta.ControlSensitivity(i, k)),
                Eigen::MatrixXd(without_zeta.ControlSensitivity(i, k)))
          << "vehicle " << i << " step " << k;
      EXPECT_EQ(with_zeta.State(i, k), without_zeta.State(i, k));
    }
  }
}

// Vehicle i's trajectory depends on zeta_i and u_i only.
TEST_P(RolloutSensitivityTest, VehiclesAreIndependent) {
  const Fleet fleet = GetParam().make();
  const TimeGrid grid = test::PaperGrid();
  const int N = grid.steps();
  std::mt19937 rng(14);
  const Eigen::VectorXd zeta = test::RandomInitialState(fleet, &rng);
  const Eigen::VectorXd u = test::RandomControls(fleet, N, &rng);
  FleetTrajectory reference(fleet, grid);
  reference.Compute(zeta, u);
  for (int changed = 0; changed < fleet.size(); ++changed) {
    Eigen::VectorXd u2 = u;
    const int m = fleet.input_dim(changed);
    u2.segment(fleet.control_offset(changed, N), N * m) =
        test::RandomControls(Fleet({fleet.model_ptr(changed)}), N, &rng);
    Eigen::VectorXd zeta2 = zeta;
    zeta2.segment(fleet.state_offset(changed), fleet.state_dim(changed)) =
        test::RandomState(fleet.model(changed), &rng);
    FleetTrajectory t(fleet, grid);
    t.Compute(zeta2, u2);
    for (int i = 0; i < fleet.size(); ++i) {
      for (int k = 0; k <= N; ++k) {
        if (i == changed) {
          if (k > 0) {
            EXPECT_NE(t.State(i, k), reference.State(i, k));
          }
          continue;
        }
        EXPECT_EQ(t.State(i, k), reference.State(i, k)) << i << " after changing " << changed;
        EXPECT_EQ(Eigen::MatrixXd(t.ControlSensitivity(i, k)),
                  Eigen::MatrixXd(reference.ControlSensitivity(i, k)));
      }
    }
  }
}

// A workspace reused for a second rollout gives the same result as a fresh one (no stale
// buffers).
TEST_P(RolloutSensitivityTest, ReusedWorkspaceEqualsFreshWorkspace) {
  const Fleet fleet = GetParam().make();
  const TimeGrid grid = test::PaperGrid();
  std::mt19937 rng(15);
  RolloutOptions options;
  options.initial_state_sensitivities = true;
  FleetTrajectory reused(fleet, grid, options);
  reused.Compute(test::RandomInitialState(fleet, &rng),
                 test::RandomControls(fleet, grid.steps(), &rng));
  const Eigen::VectorXd zeta = test::RandomInitialState(fleet, &rng);
  const Eigen::VectorXd u = test::RandomControls(fleet, grid.steps(), &rng);
  reused.Compute(zeta, u);
  FleetTrajectory fresh(fleet, grid, options);
  fresh.Compute(zeta, u);
  for (int i = 0; i < fleet.size(); ++i) {
    for (int k = 0; k <= grid.steps(); ++k) {
      EXPECT_EQ(reused.State(i, k), fresh.State(i, k));
      EXPECT_EQ(Eigen::MatrixXd(reused.ControlSensitivity(i, k)),
                Eigen::MatrixXd(fresh.ControlSensitivity(i, k)));
      EXPECT_EQ(Eigen::MatrixXd(reused.InitialStateSensitivity(i, k)),
                Eigen::MatrixXd(fresh.InitialStateSensitivity(i, k)));
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    Fleets, RolloutSensitivityTest,
    ::testing::Values(FleetCase{"PaperFleet", [] { return test::MakePaperFleet(); }},
                      FleetCase{"Mixed2d", test::MakeMixed2dFleet},
                      FleetCase{"Mixed3d", test::MakeMixed3dFleet},
                      FleetCase{"Reordered", test::MakeReorderedFleet},
                      FleetCase{"DensePattern", test::MakeDenseFleet}),
    [](const ::testing::TestParamInfo<FleetCase>& param_info) { return param_info.param.name; });

// The layout of ControlSensitivity: column j*m + c is dz(k)/du(j)_c. For a unicycle flying
// straight (a = delta = 0): dv(k)/da(j) = dtheta(k)/ddelta(j) = sigma for j < k, and
// dp(k)/da(j) = sigma^2 (k-1-j) (cos th, sin th), dp(k)/ddelta(j) = sigma^2 (k-1-j) v
// (-sin th, cos th).
TEST(RolloutTest, ControlSensitivityLayoutForStraightFlight) {
  const Fleet fleet = test::MakePaperFleet(1);
  const TimeGrid grid = test::PaperGrid();
  const double sigma = grid.step();
  const double v = 15.0, th = 0.8;
  FleetTrajectory t(fleet, grid);
  t.Compute(test::UnicycleState(1.0, 2.0, v, th),
            Eigen::VectorXd::Zero(fleet.total_control_dim(grid.steps())));
  for (int k : {1, 2, 10, 35}) {
    const auto s = t.ControlSensitivity(0, k);
    for (int j = 0; j < k; ++j) {
      const double lag = sigma * sigma * (k - 1 - j);
      const int a = 2 * j, delta = 2 * j + 1;
      EXPECT_NEAR(s(0, a), lag * std::cos(th), 1e-12);
      EXPECT_NEAR(s(1, a), lag * std::sin(th), 1e-12);
      EXPECT_NEAR(s(2, a), sigma, 1e-15);
      EXPECT_EQ(s(3, a), 0.0);
      EXPECT_NEAR(s(0, delta), -lag * v * std::sin(th), 1e-12);
      EXPECT_NEAR(s(1, delta), lag * v * std::cos(th), 1e-12);
      EXPECT_EQ(s(2, delta), 0.0);
      EXPECT_NEAR(s(3, delta), sigma, 1e-15);
    }
  }
}

TEST(RolloutTest, SensitivityStepsLimitsTheSensitivities) {
  const Fleet fleet = test::MakePaperFleet();
  const TimeGrid grid(14.0, 70, 7.0);
  std::mt19937 rng(21);
  const Eigen::VectorXd zeta = test::RandomInitialState(fleet, &rng);
  const Eigen::VectorXd u = test::RandomControls(fleet, grid.steps(), &rng);
  FleetTrajectory full(fleet, grid);
  full.Compute(zeta, u);
  RolloutOptions options;
  options.sensitivity_steps = grid.sample_steps();  // N_Delta = 35 of N = 70
  options.initial_state_sensitivities = true;
  FleetTrajectory limited(fleet, grid, options);
  limited.Compute(zeta, u);
  EXPECT_EQ(limited.sensitivity_steps(), 35);
  for (int i = 0; i < fleet.size(); ++i) {
    for (int k = 0; k <= grid.steps(); ++k) {
      EXPECT_EQ(limited.State(i, k), full.State(i, k));  // states always for the whole grid
    }
    for (int k = 0; k <= 35; ++k) {
      EXPECT_EQ(Eigen::MatrixXd(limited.ControlSensitivity(i, k)),
                Eigen::MatrixXd(full.ControlSensitivity(i, k)));
    }
    EXPECT_NO_THROW(limited.InitialStateSensitivity(i, 35));
    EXPECT_THROW(limited.ControlSensitivity(i, 36), std::logic_error);
    EXPECT_THROW(limited.InitialStateSensitivity(i, 36), std::logic_error);
  }

  options.sensitivity_steps = 0;
  FleetTrajectory none(fleet, grid, options);
  none.Compute(zeta, u);
  EXPECT_EQ(none.sensitivity_steps(), 0);
  EXPECT_EQ(none.ControlSensitivity(0, 0).cols(), 0);
  EXPECT_THROW(none.ControlSensitivity(0, 1), std::logic_error);

  options.sensitivity_steps = grid.steps() + 1;
  EXPECT_THROW((FleetTrajectory{fleet, grid, options}), std::invalid_argument);
}

TEST(RolloutTest, SensitivitiesThatWereNotRequestedThrow) {
  const Fleet fleet = test::MakePaperFleet();
  const TimeGrid grid = test::PaperGrid();
  std::mt19937 rng(22);
  RolloutOptions options;
  options.control_sensitivities = false;
  FleetTrajectory t(fleet, grid, options);
  t.Compute(test::RandomInitialState(fleet, &rng), test::RandomControls(fleet, 35, &rng));
  EXPECT_THROW(t.ControlSensitivity(0, 5), std::logic_error);
  EXPECT_THROW(t.InitialStateSensitivity(0, 5), std::logic_error);
  FleetTrajectory defaults(fleet, grid);  // control sensitivities only
  defaults.Compute(test::RandomInitialState(fleet, &rng), test::RandomControls(fleet, 35, &rng));
  EXPECT_THROW(defaults.InitialStateSensitivity(0, 5), std::logic_error);
}

TEST(RolloutTest, SizeMismatchThrows) {
  const Fleet fleet = test::MakeMixed2dFleet();
  const TimeGrid grid = test::PaperGrid();
  FleetTrajectory t(fleet, grid);
  const int nz = fleet.total_state_dim(), nu = fleet.total_control_dim(grid.steps());
  EXPECT_THROW(t.Compute(Eigen::VectorXd::Zero(nz - 1), Eigen::VectorXd::Zero(nu)),
               std::invalid_argument);
  EXPECT_THROW(t.Compute(Eigen::VectorXd::Zero(nz + 1), Eigen::VectorXd::Zero(nu)),
               std::invalid_argument);
  EXPECT_THROW(t.Compute(Eigen::VectorXd::Zero(nz), Eigen::VectorXd::Zero(nu - 1)),
               std::invalid_argument);
  EXPECT_THROW(t.Compute(Eigen::VectorXd::Zero(nz), Eigen::VectorXd::Zero(nu + 2)),
               std::invalid_argument);
  EXPECT_NO_THROW(t.Compute(Eigen::VectorXd::Zero(nz), Eigen::VectorXd::Zero(nu)));
}

// ---------------------------------------------------------------------------------------
// The fleet's layout of the stacked vectors (fleet.h).

TEST(FleetTest, StackedLayout) {
  const Fleet fleet = test::MakeMixed3dFleet();  // fixed_wing (n 5, m 3), di_3d (n 6, m 3)
  EXPECT_EQ(fleet.size(), 2);
  EXPECT_EQ(fleet.position_dim(), 3);
  EXPECT_EQ(fleet.state_offset(0), 0);
  EXPECT_EQ(fleet.state_offset(1), 5);
  EXPECT_EQ(fleet.total_state_dim(), 11);
  EXPECT_EQ(fleet.control_offset(0, 35), 0);
  EXPECT_EQ(fleet.control_offset(1, 35), 105);
  EXPECT_EQ(fleet.total_control_dim(35), 210);
  EXPECT_EQ(fleet.position_indices(1), (std::vector<int>{0, 1, 2}));

  const Fleet mixed = test::MakeMixed2dFleet();
  EXPECT_EQ(mixed.total_state_dim(), 12);
  EXPECT_EQ(mixed.control_offset(2, 10), 40);
  EXPECT_EQ(mixed.total_control_dim(10), 60);
}

TEST(FleetTest, ControlBoundsRepeatEachModelsBox) {
  const Fleet fleet = test::MakeMixed2dFleet();
  const int steps = 4;
  Eigen::VectorXd lower, upper;
  fleet.ControlBounds(steps, &lower, &upper);
  ASSERT_EQ(lower.size(), fleet.total_control_dim(steps));
  ASSERT_EQ(upper.size(), fleet.total_control_dim(steps));
  for (int i = 0; i < fleet.size(); ++i) {
    const int m = fleet.input_dim(i);
    for (int k = 0; k < steps; ++k) {
      const int at = fleet.control_offset(i, steps) + k * m;
      EXPECT_EQ(lower.segment(at, m), fleet.model(i).InputLower());
      EXPECT_EQ(upper.segment(at, m), fleet.model(i).InputUpper());
    }
  }
}

TEST(FleetTest, RejectsInvalidFleets) {
  EXPECT_THROW(Fleet(std::vector<std::shared_ptr<const VehicleModel>>{}), std::invalid_argument);
  EXPECT_THROW(Fleet({test::MakeBuiltinModel("unicycle"), nullptr}), std::invalid_argument);
  try {
    const Fleet mixed({test::MakeBuiltinModel("unicycle"), test::MakeBuiltinModel("fixed_wing")});
    ADD_FAILURE() << "a fleet mixing 2-D and 3-D models was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_TRUE(test::Contains(e.what(), "fixed_wing"));
    EXPECT_TRUE(test::Contains(e.what(), "vehicle 1"));
  }
}

}  // namespace
}  // namespace fleetrhc
