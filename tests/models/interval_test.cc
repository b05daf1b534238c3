// Interval arithmetic and the models' enclosures: every operation and every built-in model's
// EncloseDynamics / EncloseStateBound must contain the exact values at random points of random
// boxes (a failure here would make a "proven" bound on phi3 wrong), and stay tight where the
// answer is known by hand.
#include "fleetrhc/models/interval.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "fleetrhc/models/builtin_models.h"
#include "test_util.h"

namespace fleetrhc {
namespace {

using std::numbers::pi;

double Uniform(double lo, double hi, std::mt19937* rng) {
  return std::uniform_real_distribution<double>(lo, hi)(*rng);
}

// A random interval inside [-scale, scale] and a random point of it.
Interval RandomInterval(double scale, std::mt19937* rng) {
  const double a = Uniform(-scale, scale, rng), b = Uniform(-scale, scale, rng);
  return {std::min(a, b), std::max(a, b)};
}
double PointOf(const Interval& x, std::mt19937* rng) { return Uniform(x.lo(), x.hi(), rng); }

TEST(IntervalTest, ArithmeticContainsEveryPointResult) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 20000; ++trial) {
    const Interval a = RandomInterval(trial % 2 == 0 ? 3.0 : 1e4, &rng);
    const Interval b = RandomInterval(trial % 3 == 0 ? 0.5 : 50.0, &rng);
    const double x = PointOf(a, &rng), y = PointOf(b, &rng);
    EXPECT_TRUE((a + b).Contains(x + y));
    EXPECT_TRUE((a - b).Contains(x - y));
    EXPECT_TRUE((a * b).Contains(x * y));
    EXPECT_TRUE((a / b).Contains(x / y)) << a << " / " << b;
    EXPECT_TRUE(Square(a).Contains(x * x));
    EXPECT_TRUE(abs(a).Contains(std::abs(x)));
    EXPECT_TRUE(sqrt(Square(a)).Contains(std::abs(x)));
  }
}

TEST(IntervalTest, TrigonometryContainsEveryPointResult) {
  std::mt19937 rng(12);
  for (int trial = 0; trial < 20000; ++trial) {
    // Widths from tiny to several periods, centres far from zero too.
    const double centre = Uniform(-40.0, 40.0, &rng);
    const double half = std::pow(10.0, Uniform(-9.0, 1.0, &rng));
    const Interval a(centre - half, centre + half);
    const double x = PointOf(a, &rng);
    EXPECT_TRUE(cos(a).Contains(std::cos(x))) << a;
    EXPECT_TRUE(sin(a).Contains(std::sin(x))) << a;
    // Endpoints themselves.
    EXPECT_TRUE(cos(a).Contains(std::cos(a.lo())) && cos(a).Contains(std::cos(a.hi())));
    EXPECT_TRUE(sin(a).Contains(std::sin(a.lo())) && sin(a).Contains(std::sin(a.hi())));
    const double end = Uniform(-1.5, 1.5, &rng);
    const Interval steer(std::min(end, 0.0), std::max(end, 0.0));
    EXPECT_TRUE(tan(steer).Contains(std::tan(PointOf(steer, &rng))));
  }
}

TEST(IntervalTest, TrigonometryIsTightWhereKnownByHand) {
  // Extrema inside the argument: cos over [-0.1, 0.1] reaches 1, over [3, 3.3] reaches -1.
  EXPECT_EQ(cos(Interval(-0.1, 0.1)).hi(), 1.0);
  EXPECT_NEAR(cos(Interval(-0.1, 0.1)).lo(), std::cos(0.1), 1e-15);
  EXPECT_EQ(cos(Interval(3.0, 3.3)).lo(), -1.0);
  EXPECT_EQ(sin(Interval(1.5, 1.6)).hi(), 1.0);
  EXPECT_EQ(sin(Interval(-1.6, -1.5)).lo(), -1.0);
  // Monotone pieces: just the endpoints, to rounding.
  const Interval s = sin(Interval(0.1, 0.2));
  EXPECT_NEAR(s.lo(), std::sin(0.1), 1e-15);
  EXPECT_NEAR(s.hi(), std::sin(0.2), 1e-15);
  EXPECT_EQ(cos(Interval(0.0, 7.0)).lo(), -1.0);
  EXPECT_EQ(cos(Interval(0.0, 7.0)).hi(), 1.0);
  // A point stays a point to within the rounding margin.
  const Interval c = cos(Interval(pi / 3));
  EXPECT_LE(c.width(), 1e-15);
  EXPECT_TRUE(c.Contains(0.5));
  // Past +-pi/2 tan is unbounded.
  EXPECT_FALSE(tan(Interval(1.0, 1.6)).IsFinite());
}

TEST(IntervalTest, ZeroTimesInfinityIsTheWholeLine) {
  const double inf = std::numeric_limits<double>::infinity();
  const Interval whole(-inf, inf);
  const Interval zero(0.0);
  const Interval product = whole * zero;
  EXPECT_EQ(product.lo(), -inf);
  EXPECT_EQ(product.hi(), inf);
  EXPECT_FALSE((Interval(1.0) / Interval(-1.0, 1.0)).IsFinite());
}

TEST(IntervalJetTest, DerivativesContainThePointDerivatives) {
  // f(x, y) = x sin(y) + cos(x) / (2 + y^2), checked against its hand-written gradient.
  std::mt19937 rng(13);
  using Jet = IntervalJet<2>;
  for (int trial = 0; trial < 5000; ++trial) {
    const Interval a = RandomInterval(2.0, &rng), b = RandomInterval(2.0, &rng);
    const Jet x = Jet::Variable(a, 0), y = Jet::Variable(b, 1);
    const Jet f = x * sin(y) + cos(x) / (Jet(2.0) + y * y);
    const double px = PointOf(a, &rng), py = PointOf(b, &rng);
    const double den = 2.0 + py * py;
    EXPECT_TRUE(f.value.Contains(px * std::sin(py) + std::cos(px) / den));
    EXPECT_TRUE(f.d[0].Contains(std::sin(py) - std::sin(px) / den));
    EXPECT_TRUE(f.d[1].Contains(px * std::cos(py) - std::cos(px) * 2.0 * py / (den * den)));
  }
}

class ModelEnclosureTest : public ::testing::TestWithParam<std::string> {};

// At random points of random boxes (states around a random state, inputs within the input
// box), h, dh/dx, dh/du and every state bound with its gradient lie in the enclosures.
TEST_P(ModelEnclosureTest, EnclosuresContainValuesAndJacobians) {
  const std::shared_ptr<const VehicleModel> model = test::MakeBuiltinModel(GetParam());
  const VehicleModel& m = *model;
  const int n = m.StateDim(), nu = m.InputDim();
  std::mt19937 rng(21);
  for (int trial = 0; trial < 300; ++trial) {
    const Eigen::VectorXd centre = test::RandomState(m, &rng);
    std::vector<Interval> xb(n), ub(nu), xdot(n), dfdx(n * n), dfdu(n * nu), values_only(n);
    const double spread = std::pow(10.0, Uniform(-6.0, 0.0, &rng));
    for (int i = 0; i < n; ++i) {
      xb[i] = Interval(centre(i) - spread * Uniform(0, 2, &rng), centre(i) + spread * Uniform(0, 2, &rng));
    }
    for (int c = 0; c < nu; ++c) {
      const double a = Uniform(m.InputLower()(c), m.InputUpper()(c), &rng);
      const double b = Uniform(m.InputLower()(c), m.InputUpper()(c), &rng);
      ub[c] = Interval(std::min(a, b), std::max(a, b));
    }
    ASSERT_TRUE(m.EncloseDynamics(xb.data(), ub.data(), xdot.data(), dfdx.data(), dfdu.data()));
    ASSERT_TRUE(m.EncloseDynamics(xb.data(), ub.data(), values_only.data(), nullptr, nullptr));
    for (int sample = 0; sample < 10; ++sample) {
      Eigen::VectorXd x(n), u(nu), f(n);
      for (int i = 0; i < n; ++i) x(i) = PointOf(xb[i], &rng);
      for (int c = 0; c < nu; ++c) u(c) = PointOf(ub[c], &rng);
      m.Dynamics(x, u, f);
      Eigen::MatrixXd jx(n, n), ju(n, nu);
      m.Jacobians(x, u, jx, ju);
      for (int r = 0; r < n; ++r) {
        EXPECT_TRUE(xdot[r].Contains(f(r))) << "h[" << r << "] = " << f(r) << " not in " << xdot[r];
        EXPECT_TRUE(values_only[r].Contains(f(r)));
        for (int c = 0; c < n; ++c) EXPECT_TRUE(dfdx[r * n + c].Contains(jx(r, c)));
        for (int c = 0; c < nu; ++c) EXPECT_TRUE(dfdu[r * nu + c].Contains(ju(r, c)));
      }
      for (int b = 0; b < static_cast<int>(m.StateBounds().size()); ++b) {
        Interval value;
        std::vector<Interval> grad(n);
        ASSERT_TRUE(m.EncloseStateBound(b, xb.data(), &value, grad.data()));
        Eigen::VectorXd g(n);
        const double s = m.EvaluateStateBound(b, x, g.data());
        EXPECT_TRUE(value.Contains(s));
        for (int i = 0; i < n; ++i) EXPECT_TRUE(grad[i].Contains(g(i)));
      }
    }
  }
}

TEST_P(ModelEnclosureTest, PointBoxesGiveNearlyPointEnclosures) {
  const std::shared_ptr<const VehicleModel> model = test::MakeBuiltinModel(GetParam());
  const VehicleModel& m = *model;
  const int n = m.StateDim(), nu = m.InputDim();
  std::mt19937 rng(22);
  const Eigen::VectorXd x = test::RandomState(m, &rng);
  const Eigen::VectorXd u = test::RandomInput(m, &rng);
  std::vector<Interval> xb(n), ub(nu), xdot(n);
  for (int i = 0; i < n; ++i) xb[i] = Interval(x(i));
  for (int c = 0; c < nu; ++c) ub[c] = Interval(u(c));
  ASSERT_TRUE(m.EncloseDynamics(xb.data(), ub.data(), xdot.data(), nullptr, nullptr));
  Eigen::VectorXd f(n);
  m.Dynamics(x, u, f);
  for (int r = 0; r < n; ++r) EXPECT_LE(xdot[r].width(), 1e-12 * (1.0 + std::abs(f(r))));
}

INSTANTIATE_TEST_SUITE_P(AllBuiltins, ModelEnclosureTest, ::testing::ValuesIn(BuiltinModelNames()),
                         [](const ::testing::TestParamInfo<std::string>& param_info) {
                           return param_info.param;
                         });

}  // namespace
}  // namespace fleetrhc
