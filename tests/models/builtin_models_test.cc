// Every built-in model, Crocoddyl-style: one parameterised suite over BuiltinModelNames()
// checks dimensions, bounds, Jacobians (against central differences), the sparsity pattern
// the rollout relies on, and the state-bound gradients; then per-model hand-computed values
// and parameter validation.
#include "fleetrhc/models/builtin_models.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>

#include "fleetrhc/testing/gradient_check.h"
#include "test_util.h"

namespace fleetrhc {
namespace {

using test::Contains;
using test::MakeBuiltinModel;

constexpr int kRandomPoints = 20;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

class BuiltinModelTest : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override { model_ = MakeBuiltinModel(GetParam()); }
  std::shared_ptr<const VehicleModel> model_;
};

TEST_P(BuiltinModelTest, NameMatchesFactoryName) { EXPECT_EQ(model_->Name(), GetParam()); }

TEST_P(BuiltinModelTest, DimensionsAndNamesAreConsistent) {
  const VehicleModel& m = *model_;
  EXPECT_GT(m.StateDim(), 0);
  EXPECT_GT(m.InputDim(), 0);
  EXPECT_EQ(static_cast<int>(m.StateNames().size()), m.StateDim());
  EXPECT_EQ(static_cast<int>(m.InputNames().size()), m.InputDim());
  const std::vector<int> position = m.PositionIndices();
  EXPECT_EQ(m.PositionDim(), static_cast<int>(position.size()));
  ASSERT_TRUE(m.PositionDim() == 2 || m.PositionDim() == 3) << m.PositionDim();
  // The position entries are distinct state entries named px, py(, pz) in that order.
  const char* axis_names[] = {"px", "py", "pz"};
  std::set<int> distinct(position.begin(), position.end());
  EXPECT_EQ(distinct.size(), position.size());
  for (int a = 0; a < m.PositionDim(); ++a) {
    ASSERT_GE(position[a], 0);
    ASSERT_LT(position[a], m.StateDim());
    EXPECT_EQ(m.StateNames()[position[a]], axis_names[a]);
  }
  // No other state is called a position coordinate.
  for (int r = 0; r < m.StateDim(); ++r) {
    if (distinct.count(r) > 0) continue;
    const std::string name = m.StateNames()[r];  // a copy: StateNames() returns by value
    EXPECT_TRUE(name != "px" && name != "py" && name != "pz") << name;
  }
}

TEST_P(BuiltinModelTest, InputBoxIsConsistent) {
  const VehicleModel& m = *model_;
  ASSERT_EQ(m.InputLower().size(), m.InputDim());
  ASSERT_EQ(m.InputUpper().size(), m.InputDim());
  for (int c = 0; c < m.InputDim(); ++c) {
    EXPECT_TRUE(std::isfinite(m.InputLower()(c)));
    EXPECT_TRUE(std::isfinite(m.InputUpper()(c)));
    EXPECT_LT(m.InputLower()(c), m.InputUpper()(c)) << m.InputNames()[c];
    EXPECT_EQ(m.InputLower()(c), -m.InputUpper()(c)) << m.InputNames()[c];  // symmetric boxes
  }
}

TEST_P(BuiltinModelTest, IsListedInBuiltinModelNames) {
  const std::vector<std::string> names = BuiltinModelNames();
  EXPECT_EQ(std::count(names.begin(), names.end(), GetParam()), 1);
}

// [dh/dx dh/du] against central differences of Dynamics() in (x, u), at random states and
// inputs inside the bounds. The output matrices are prefilled with NaN: Jacobians() must
// write every entry.
TEST_P(BuiltinModelTest, JacobiansMatchFiniteDifferences) {
  const VehicleModel& m = *model_;
  const int n = m.StateDim(), nu = m.InputDim();
  std::mt19937 rng(1234);
  for (int trial = 0; trial < kRandomPoints; ++trial) {
    const Eigen::VectorXd x = test::RandomState(m, &rng);
    const Eigen::VectorXd u = test::RandomInput(m, &rng);
    Eigen::MatrixXd dfdx = Eigen::MatrixXd::Constant(n, n, kNaN);
    Eigen::MatrixXd dfdu = Eigen::MatrixXd::Constant(n, nu, kNaN);
    m.Jacobians(x, u, dfdx, dfdu);
    Eigen::MatrixXd jacobian(n, n + nu);
    jacobian << dfdx, dfdu;
    Eigen::VectorXd xu(n + nu);
    xu << x, u;
    const auto dynamics = [&](const Eigen::VectorXd& v, Eigen::VectorXd* y) {
      y->resize(n);
      m.Dynamics(v.head(n), v.tail(nu), *y);
    };
    const GradientCheckResult result = CheckJacobian(dynamics, xu, jacobian);
    EXPECT_TRUE(result.ok) << "trial " << trial << ": " << result.Report();
    EXPECT_LE(result.max_relative_error, 1e-6);
  }
}

// The rollout propagates sensitivities through StateJacobianPattern() only, so it must
// contain every entry of dh/dx that is nonzero somewhere; checked on the analytic Jacobian
// and on the finite-difference one (which does not trust Jacobians()).
TEST_P(BuiltinModelTest, StateJacobianPatternCoversEveryNonzero) {
  const VehicleModel& m = *model_;
  const int n = m.StateDim(), nu = m.InputDim();
  const std::vector<std::pair<int, int>> pattern = m.StateJacobianPattern();
  const std::set<std::pair<int, int>> entries(pattern.begin(), pattern.end());
  EXPECT_EQ(entries.size(), pattern.size()) << "duplicate pattern entries";
  for (const auto& [r, c] : pattern) {
    EXPECT_TRUE(r >= 0 && r < n && c >= 0 && c < n) << r << "," << c;
  }
  std::mt19937 rng(99);
  for (int trial = 0; trial < kRandomPoints; ++trial) {
    const Eigen::VectorXd x = test::RandomState(m, &rng);
    const Eigen::VectorXd u = test::RandomInput(m, &rng);
    Eigen::MatrixXd dfdx(n, n), dfdu(n, nu);
    m.Jacobians(x, u, dfdx, dfdu);
    const Eigen::MatrixXd numeric = NumericJacobian(
        [&](const Eigen::VectorXd& v, Eigen::VectorXd* y) {
          y->resize(n);
          m.Dynamics(v, u, *y);
        },
        x);
    for (int r = 0; r < n; ++r) {
      for (int c = 0; c < n; ++c) {
        if (dfdx(r, c) != 0.0 || std::abs(numeric(r, c)) > 1e-9) {
          EXPECT_EQ(entries.count({r, c}), 1u)
              << "dh/dx(" << r << "," << c << ") = " << dfdx(r, c) << " outside the pattern";
        }
      }
    }
  }
}

TEST_P(BuiltinModelTest, StateBoundGradientsMatchFiniteDifferences) {
  const VehicleModel& m = *model_;
  const std::vector<StateBound> bounds = m.StateBounds();
  ASSERT_FALSE(bounds.empty());  // every built-in has a speed bound
  std::mt19937 rng(7);
  for (int b = 0; b < static_cast<int>(bounds.size()); ++b) {
    EXPECT_FALSE(bounds[b].name.empty());
    EXPECT_LE(bounds[b].lower, bounds[b].upper);
    for (int trial = 0; trial < kRandomPoints; ++trial) {
      const Eigen::VectorXd x = test::RandomState(m, &rng);
      Eigen::VectorXd grad = Eigen::VectorXd::Constant(m.StateDim(), kNaN);
      const double value = m.EvaluateStateBound(b, x, grad.data());
      EXPECT_EQ(value, m.EvaluateStateBound(b, x, nullptr));
      const GradientCheckResult result = CheckGradient(
          [&](const Eigen::VectorXd& v) { return m.EvaluateStateBound(b, v, nullptr); }, x, grad);
      EXPECT_TRUE(result.ok) << bounds[b].name << ": " << result.Report();
    }
  }
}

TEST_P(BuiltinModelTest, EvaluateStateBoundRejectsUnknownIndex) {
  const VehicleModel& m = *model_;
  const Eigen::VectorXd x = Eigen::VectorXd::Zero(m.StateDim());
  const int past_end = static_cast<int>(m.StateBounds().size());
  EXPECT_THROW(m.EvaluateStateBound(past_end, x, nullptr), std::out_of_range);
  EXPECT_THROW(m.EvaluateStateBound(-1, x, nullptr), std::out_of_range);
}

// A state built with a velocity moves with that velocity at zero input, keeps the state
// bounds, and sits at the given position (the psi search's structured configurations rely
// on all three).
TEST_P(BuiltinModelTest, StateWithVelocityMovesWithIt) {
  const VehicleModel& m = *model_;
  double lo = 0.0, hi = 0.0;
  ASSERT_TRUE(m.SpeedRange(&lo, &hi));
  ASSERT_LE(lo, hi);
  const int d = m.PositionDim();
  std::mt19937 rng(31);
  for (int trial = 0; trial < kRandomPoints; ++trial) {
    Eigen::VectorXd position(d), velocity = Eigen::VectorXd::Zero(d);
    for (int a = 0; a < d; ++a) position(a) = test::Uniform(-50.0, 50.0, &rng);
    const double speed = trial == 0 ? lo : (trial == 1 ? hi : test::Uniform(lo, hi, &rng));
    const double angle = test::Uniform(-M_PI, M_PI, &rng);
    velocity(0) = speed * std::cos(angle);  // horizontal: a climb is an input
    velocity(1) = speed * std::sin(angle);
    Eigen::VectorXd x(m.StateDim());
    ASSERT_TRUE(m.StateWithVelocity(position, velocity, x));
    const std::vector<int> p = m.PositionIndices();
    for (int a = 0; a < d; ++a) EXPECT_DOUBLE_EQ(x(p[a]), position(a));
    Eigen::VectorXd zero = Eigen::VectorXd::Zero(m.InputDim()), xdot(m.StateDim());
    m.Dynamics(x, zero, xdot);
    for (int a = 0; a < d; ++a) EXPECT_NEAR(xdot(p[a]), velocity(a), 1e-12) << a;
    const std::vector<StateBound> bounds = m.StateBounds();
    for (int b = 0; b < static_cast<int>(bounds.size()); ++b) {
      if (bounds[b].name == "altitude") continue;
      const double s = m.EvaluateStateBound(b, x, nullptr);
      EXPECT_GE(s, bounds[b].lower - 1e-9) << bounds[b].name;
      EXPECT_LE(s, bounds[b].upper + 1e-9) << bounds[b].name;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AllBuiltins, BuiltinModelTest, ::testing::ValuesIn(BuiltinModelNames()),
                         [](const ::testing::TestParamInfo<std::string>& param_info) {
                           return param_info.param;
                         });

// The checker the other tests rely on must catch a wrong entry, even a small one.
TEST(GradientCheckTest, CatchesAWrongJacobianEntry) {
  const UnicycleModel model;
  Eigen::VectorXd xu(6);
  xu << 1.0, 2.0, 14.0, 0.3, 0.1, -0.2;
  Eigen::MatrixXd dfdx(4, 4), dfdu(4, 2);
  model.Jacobians(xu.head(4), xu.tail(2), dfdx, dfdu);
  Eigen::MatrixXd jacobian(4, 6);
  jacobian << dfdx, dfdu;
  const auto dynamics = [&](const Eigen::VectorXd& v, Eigen::VectorXd* y) {
    y->resize(4);
    model.Dynamics(v.head(4), v.tail(2), *y);
  };
  const GradientCheckResult good = CheckJacobian(dynamics, xu, jacobian);
  EXPECT_TRUE(good.ok) << good.Report();
  EXPECT_LT(good.max_relative_error, 1e-8);
  jacobian(1, 3) *= 1.0 + 1e-5;  // d(v sin theta)/dtheta off by 10 ppm
  const GradientCheckResult bad = CheckJacobian(dynamics, xu, jacobian);
  EXPECT_FALSE(bad.ok);
  EXPECT_EQ(bad.worst_row, 1);
  EXPECT_EQ(bad.worst_col, 3);
  EXPECT_TRUE(test::Contains(bad.Report(), "FAILED"));
}

// ---------------------------------------------------------------------------------------
// Hand-computed dynamics and bounds.

TEST(UnicycleModelTest, DynamicsAreThePapersDrone) {
  const UnicycleModel model;  // (46)-(48)
  Eigen::VectorXd x(4), u(2), xdot(4);
  x << 1.0, 2.0, 15.0, 0.3;
  u << 0.2, -0.1;
  model.Dynamics(x, u, xdot);
  EXPECT_DOUBLE_EQ(xdot(0), 15.0 * std::cos(0.3));
  EXPECT_DOUBLE_EQ(xdot(1), 15.0 * std::sin(0.3));
  EXPECT_DOUBLE_EQ(xdot(2), 0.2);
  EXPECT_DOUBLE_EQ(xdot(3), -0.1);
}

TEST(UnicycleModelTest, DefaultsAreSection5) {
  const UnicycleModel model;
  EXPECT_EQ(model.PositionIndices(), (std::vector<int>{0, 1}));
  EXPECT_DOUBLE_EQ(model.InputUpper()(0), 0.5);                              // |a| <= 0.5 m/s^2
  EXPECT_DOUBLE_EQ(model.InputUpper()(1), 30.0 * std::numbers::pi / 180.0);  // |delta| <= 30 deg/s
  EXPECT_DOUBLE_EQ(model.InputLower()(0), -0.5);
  EXPECT_DOUBLE_EQ(model.InputLower()(1), -30.0 * std::numbers::pi / 180.0);
  ASSERT_EQ(model.StateBounds().size(), 1u);
  EXPECT_EQ(model.StateBounds()[0].name, "speed");
  EXPECT_EQ(model.StateBounds()[0].lower, 13.0);
  EXPECT_EQ(model.StateBounds()[0].upper, 16.0);
  EXPECT_EQ(model.EvaluateStateBound(0, test::UnicycleState(1, 2, 14.5, 3), nullptr), 14.5);
}

TEST(UnicycleModelTest, InputBoxFollowsParams) {
  UnicycleParams params;
  params.accel_max = 2.0;
  params.yaw_rate_max = 0.25;
  const UnicycleModel model(params);
  EXPECT_EQ(model.InputUpper(), Eigen::Vector2d(2.0, 0.25));
  EXPECT_EQ(model.InputLower(), Eigen::Vector2d(-2.0, -0.25));
}

// The hand-written fast path and the AutoDiff Jacobians are the same derivative.
TEST(UnicycleModelTest, HandWrittenJacobiansEqualAutoDiff) {
  const UnicycleModel model;
  std::mt19937 rng(5);
  for (int trial = 0; trial < kRandomPoints; ++trial) {
    const Eigen::VectorXd x = test::RandomState(model, &rng);
    const Eigen::VectorXd u = test::RandomInput(model, &rng);
    Eigen::MatrixXd ax = Eigen::MatrixXd::Constant(4, 4, kNaN);
    Eigen::MatrixXd au = Eigen::MatrixXd::Constant(4, 2, kNaN);
    Eigen::MatrixXd hx = Eigen::MatrixXd::Constant(4, 4, kNaN);
    Eigen::MatrixXd hu = Eigen::MatrixXd::Constant(4, 2, kNaN);
    model.AutoDiffJacobians(x, u, ax, au);
    model.Jacobians(x, u, hx, hu);
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) EXPECT_NEAR(hx(r, c), ax(r, c), 1e-14) << r << "," << c;
      for (int c = 0; c < 2; ++c) EXPECT_NEAR(hu(r, c), au(r, c), 1e-14) << r << "," << c;
    }
  }
}

TEST(DoubleIntegratorModelTest, DynamicsAndSpeedSquaredBound2d) {
  const DoubleIntegrator2dModel model;
  EXPECT_EQ(model.StateDim(), 4);
  EXPECT_EQ(model.InputDim(), 2);
  Eigen::VectorXd x(4), u(2), xdot(4);
  x << 1.0, 2.0, 3.0, 4.0;
  u << 0.5, -0.25;
  model.Dynamics(x, u, xdot);
  EXPECT_EQ(xdot, (Eigen::Vector4d(3.0, 4.0, 0.5, -0.25)));
  ASSERT_EQ(model.StateBounds().size(), 1u);
  EXPECT_EQ(model.StateBounds()[0].name, "speed_squared");
  EXPECT_EQ(model.StateBounds()[0].upper, 100.0);  // v_max = 10 m/s, squared
  EXPECT_DOUBLE_EQ(model.EvaluateStateBound(0, x, nullptr), 25.0);
  EXPECT_EQ(model.InputUpper(), Eigen::Vector2d(1.0, 1.0));
}

TEST(DoubleIntegratorModelTest, DynamicsAndSpeedSquaredBound3d) {
  DoubleIntegratorParams params;
  params.v_min = 2.0;
  params.v_max = 12.0;
  params.accel_max = 3.0;
  const DoubleIntegrator3dModel model(params);
  EXPECT_EQ(model.StateDim(), 6);
  EXPECT_EQ(model.InputDim(), 3);
  EXPECT_EQ(model.PositionIndices(), (std::vector<int>{0, 1, 2}));
  Eigen::VectorXd x(6), u(3), xdot(6);
  x << 1.0, 2.0, 3.0, 2.0, -3.0, 6.0;
  u << 0.5, -0.25, 1.0;
  model.Dynamics(x, u, xdot);
  Eigen::VectorXd expected(6);
  expected << 2.0, -3.0, 6.0, 0.5, -0.25, 1.0;
  EXPECT_EQ(xdot, expected);
  EXPECT_EQ(model.StateBounds()[0].lower, 4.0);
  EXPECT_EQ(model.StateBounds()[0].upper, 144.0);
  EXPECT_DOUBLE_EQ(model.EvaluateStateBound(0, x, nullptr), 49.0);
  EXPECT_EQ(model.InputUpper(), Eigen::Vector3d(3.0, 3.0, 3.0));
}

TEST(KinematicBicycleModelTest, Dynamics) {
  KinematicBicycleParams params;
  params.wheelbase = 2.0;
  const KinematicBicycleModel model(params);
  Eigen::VectorXd x(4), u(2), xdot(4);
  x << 1.0, 2.0, 0.3, 5.0;  // (px, py, theta, v)
  u << 0.2, 0.1;            // (a, steer)
  model.Dynamics(x, u, xdot);
  EXPECT_DOUBLE_EQ(xdot(0), 5.0 * std::cos(0.3));
  EXPECT_DOUBLE_EQ(xdot(1), 5.0 * std::sin(0.3));
  EXPECT_DOUBLE_EQ(xdot(2), 5.0 * std::tan(0.1) / 2.0);
  EXPECT_DOUBLE_EQ(xdot(3), 0.2);
  EXPECT_EQ(model.EvaluateStateBound(0, x, nullptr), 5.0);  // speed is x(3)
  EXPECT_EQ(model.InputUpper(), Eigen::Vector2d(1.0, 0.5));
}

TEST(FixedWingModelTest, DynamicsAndBounds) {
  const FixedWingModel model;
  Eigen::VectorXd x(5), u(3), xdot(5);
  x << 1.0, 2.0, 3.0, 14.0, 0.3;  // (px, py, pz, v, psi)
  u << 0.1, 0.2, -1.0;            // (a, yaw_rate, climb_rate)
  model.Dynamics(x, u, xdot);
  EXPECT_DOUBLE_EQ(xdot(0), 14.0 * std::cos(0.3));
  EXPECT_DOUBLE_EQ(xdot(1), 14.0 * std::sin(0.3));
  EXPECT_DOUBLE_EQ(xdot(2), -1.0);
  EXPECT_DOUBLE_EQ(xdot(3), 0.1);
  EXPECT_DOUBLE_EQ(xdot(4), 0.2);
  // Infinite altitude limits: only the speed bound.
  ASSERT_EQ(model.StateBounds().size(), 1u);
  EXPECT_EQ(model.StateBounds()[0].name, "speed");
  EXPECT_EQ(model.EvaluateStateBound(0, x, nullptr), 14.0);
  EXPECT_THROW(model.EvaluateStateBound(1, x, nullptr), std::out_of_range);
}

TEST(FixedWingModelTest, FiniteAltitudeLimitAddsAltitudeBound) {
  FixedWingParams params;
  params.altitude_min = 10.0;  // altitude_max stays +inf
  const FixedWingModel model(params);
  const std::vector<StateBound> bounds = model.StateBounds();
  ASSERT_EQ(bounds.size(), 2u);
  EXPECT_EQ(bounds[1].name, "altitude");
  EXPECT_EQ(bounds[1].lower, 10.0);
  EXPECT_EQ(bounds[1].upper, kInf);
  Eigen::VectorXd x(5);
  x << 1.0, 2.0, 33.0, 14.0, 0.3;
  double grad[5];
  EXPECT_EQ(model.EvaluateStateBound(1, x, grad), 33.0);
  EXPECT_EQ(Eigen::Map<Eigen::VectorXd>(grad, 5), (Eigen::VectorXd::Unit(5, 2)));
}

// ---------------------------------------------------------------------------------------
// Parameter validation: Validate() fails with a message "<field> = <value>: ...", and the
// constructor throws std::invalid_argument "<model>: <same message>".

template <class Model, class Params>
void ExpectRejected(const Params& params, const std::string& model_name,
                    const std::string& field_and_value) {
  SCOPED_TRACE(model_name + " " + field_and_value);
  std::string error;
  EXPECT_FALSE(params.Validate(&error));
  EXPECT_TRUE(Contains(error, field_and_value));
  EXPECT_FALSE(params.Validate(nullptr));  // a null error pointer is allowed
  try {
    const Model model(params);
    ADD_FAILURE() << "constructor accepted invalid params";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), model_name + ": " + error);
  }
}

TEST(ParamsValidationTest, DefaultsAreValid) {
  std::string error;
  EXPECT_TRUE(UnicycleParams{}.Validate(&error)) << error;
  EXPECT_TRUE(DoubleIntegratorParams{}.Validate(&error)) << error;
  EXPECT_TRUE(KinematicBicycleParams{}.Validate(&error)) << error;
  EXPECT_TRUE(FixedWingParams{}.Validate(&error)) << error;
}

TEST(ParamsValidationTest, Unicycle) {
  auto with = [](auto mutate) {
    UnicycleParams p;
    mutate(p);
    return p;
  };
  ExpectRejected<UnicycleModel>(with([](auto& p) { p.v_min = 17.0; }), "unicycle",
                                "v_min = 17 exceeds v_max = 16");
  ExpectRejected<UnicycleModel>(with([](auto& p) { p.v_min = kNaN; }), "unicycle", "v_min = nan");
  ExpectRejected<UnicycleModel>(with([](auto& p) { p.v_max = kNaN; }), "unicycle", "v_max = nan");
  ExpectRejected<UnicycleModel>(with([](auto& p) { p.v_max = kInf; }), "unicycle", "v_max = inf");
  ExpectRejected<UnicycleModel>(with([](auto& p) { p.accel_max = -0.5; }), "unicycle",
                                "accel_max = -0.5");
  ExpectRejected<UnicycleModel>(with([](auto& p) { p.accel_max = 0.0; }), "unicycle",
                                "accel_max = 0");
  ExpectRejected<UnicycleModel>(with([](auto& p) { p.accel_max = kNaN; }), "unicycle",
                                "accel_max = nan");
  ExpectRejected<UnicycleModel>(with([](auto& p) { p.yaw_rate_max = -0.1; }), "unicycle",
                                "yaw_rate_max = -0.1");
  ExpectRejected<UnicycleModel>(with([](auto& p) { p.yaw_rate_max = kNaN; }), "unicycle",
                                "yaw_rate_max = nan");
}

TEST(ParamsValidationTest, DoubleIntegrator) {
  auto with = [](auto mutate) {
    DoubleIntegratorParams p;
    mutate(p);
    return p;
  };
  for (const char* name : {"double_integrator_2d", "double_integrator_3d"}) {
    const auto check = [&](const DoubleIntegratorParams& p, const std::string& message) {
      if (std::string(name) == "double_integrator_2d") {
        ExpectRejected<DoubleIntegrator2dModel>(p, name, message);
      } else {
        ExpectRejected<DoubleIntegrator3dModel>(p, name, message);
      }
    };
    check(with([](auto& p) { p.v_min = 11.0; }), "v_min = 11 exceeds v_max = 10");
    check(with([](auto& p) { p.v_min = -1.0; }), "v_min = -1");
    check(with([](auto& p) { p.v_min = kNaN; }), "v_min = nan");
    check(with([](auto& p) { p.v_max = kNaN; }), "v_max = nan");
    check(with([](auto& p) { p.accel_max = -1.0; }), "accel_max = -1");
    check(with([](auto& p) { p.accel_max = kNaN; }), "accel_max = nan");
  }
}

TEST(ParamsValidationTest, KinematicBicycle) {
  auto with = [](auto mutate) {
    KinematicBicycleParams p;
    mutate(p);
    return p;
  };
  const std::string name = "kinematic_bicycle";
  ExpectRejected<KinematicBicycleModel>(with([](auto& p) { p.wheelbase = -2.5; }), name,
                                        "wheelbase = -2.5");
  ExpectRejected<KinematicBicycleModel>(with([](auto& p) { p.wheelbase = kNaN; }), name,
                                        "wheelbase = nan");
  ExpectRejected<KinematicBicycleModel>(with([](auto& p) { p.v_min = 12.0; }), name,
                                        "v_min = 12 exceeds v_max = 10");
  ExpectRejected<KinematicBicycleModel>(with([](auto& p) { p.accel_max = -1.0; }), name,
                                        "accel_max = -1");
  ExpectRejected<KinematicBicycleModel>(with([](auto& p) { p.steer_max = -0.5; }), name,
                                        "steer_max = -0.5");
  ExpectRejected<KinematicBicycleModel>(with([](auto& p) { p.steer_max = kNaN; }), name,
                                        "steer_max = nan");
  ExpectRejected<KinematicBicycleModel>(with([](auto& p) { p.steer_max = 1.6; }), name,
                                        "steer_max = 1.6");
  // Reversing is allowed: v_min < 0 is valid.
  EXPECT_TRUE(with([](auto& p) { p.v_min = -2.0; }).Validate(nullptr));
}

TEST(ParamsValidationTest, FixedWing) {
  auto with = [](auto mutate) {
    FixedWingParams p;
    mutate(p);
    return p;
  };
  const std::string name = "fixed_wing";
  ExpectRejected<FixedWingModel>(with([](auto& p) { p.v_min = 20.0; }), name,
                                 "v_min = 20 exceeds v_max = 16");
  ExpectRejected<FixedWingModel>(with([](auto& p) { p.v_max = kNaN; }), name, "v_max = nan");
  ExpectRejected<FixedWingModel>(with([](auto& p) { p.accel_max = -0.5; }), name,
                                 "accel_max = -0.5");
  ExpectRejected<FixedWingModel>(with([](auto& p) { p.yaw_rate_max = kNaN; }), name,
                                 "yaw_rate_max = nan");
  ExpectRejected<FixedWingModel>(with([](auto& p) { p.climb_rate_max = -2.0; }), name,
                                 "climb_rate_max = -2");
  ExpectRejected<FixedWingModel>(with([](auto& p) {
                                   p.altitude_min = 100.0;
                                   p.altitude_max = 50.0;
                                 }),
                                 name, "altitude_min = 100, altitude_max = 50");
  ExpectRejected<FixedWingModel>(with([](auto& p) { p.altitude_min = kNaN; }), name,
                                 "altitude_min = nan");
  ExpectRejected<FixedWingModel>(with([](auto& p) { p.altitude_max = -kInf; }), name,
                                 "altitude_max = -inf");
}

}  // namespace
}  // namespace fleetrhc
