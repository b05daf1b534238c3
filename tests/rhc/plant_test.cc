// The plant (RK4 of the continuous dynamics, disturbances) and the safety monitor, against
// closed forms.
#include "fleetrhc/rhc/plant.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "test_util.h"

namespace fleetrhc {
namespace {

// A constant turn at constant speed is a circle: the plant follows it to ~1e-9 m.
TEST(PlantTest, ConstantTurnFollowsTheExactCircle) {
  const Fleet fleet = test::MakePaperFleet(1);
  const Eigen::VectorXd zeta = test::UnicycleState(5.0, -3.0, 15.0, 0.3);
  Plant plant(fleet, zeta, 0.2, 10, {});
  const double rate = 0.4, v = 15.0;
  const Eigen::Vector2d input(0.0, rate);
  for (int k = 0; k < 35; ++k) plant.Advance(input, {});
  const double t = plant.time(), th = 0.3 + rate * t;
  EXPECT_NEAR(t, 7.0, 1e-12);
  EXPECT_NEAR(plant.state()(0), 5.0 + v / rate * (std::sin(th) - std::sin(0.3)), 1e-8);
  EXPECT_NEAR(plant.state()(1), -3.0 + v / rate * (std::cos(0.3) - std::cos(th)), 1e-8);
  EXPECT_NEAR(plant.state()(3), th, 1e-12);
}

// A constant wind adds w t to every position and nothing else; pairwise separations are
// unchanged by a uniform wind.
TEST(PlantTest, ConstantWindDriftsEveryVehicleAlike) {
  const Fleet fleet = test::MakePaperFleet(2);
  Eigen::VectorXd zeta(8);
  zeta << test::UnicycleState(0.0, 0.0, 14.0, 0.0), test::UnicycleState(0.0, 50.0, 13.0, 1.0);
  Disturbances wind;
  wind.wind = Eigen::Vector2d(3.0, -1.5);
  Plant still(fleet, zeta, 0.2, 10, {}), windy(fleet, zeta, 0.2, 10, wind);
  const Eigen::Vector4d inputs(0.3, 0.2, -0.5, -0.1);
  for (int k = 0; k < 20; ++k) {
    still.Advance(inputs, {});
    windy.Advance(inputs, {});
  }
  const double t = still.time();
  const Eigen::VectorXd diff = windy.state() - still.state();
  EXPECT_NEAR(diff(0), 3.0 * t, 1e-9);
  EXPECT_NEAR(diff(1), -1.5 * t, 1e-9);
  EXPECT_NEAR(diff(4), 3.0 * t, 1e-9);
  EXPECT_NEAR(diff(5), -1.5 * t, 1e-9);
  EXPECT_NEAR(diff(2), 0.0, 1e-12);
  EXPECT_NEAR(diff(3), 0.0, 1e-12);
}

// Gusts and noise are functions of the seed and time: the same seed repeats them exactly, a
// different one does not, and the sample moments match the stated standard deviations.
TEST(PlantTest, DisturbancesAreSeededAndHaveTheirStatedSpread) {
  const Fleet fleet = test::MakePaperFleet(1);
  Disturbances d;
  d.gust_std = 2.0;
  d.gust_period = 1.0;
  d.position_noise_std = 0.5;
  d.seed = 7;
  const Eigen::VectorXd zeta = test::UnicycleState(0.0, 0.0, 14.0, 0.0);
  Plant a(fleet, zeta, 0.2, 10, d), b(fleet, zeta, 0.2, 10, d);
  Disturbances other = d;
  other.seed = 8;
  Plant c(fleet, zeta, 0.2, 10, other);
  EXPECT_EQ(a.Measure(), b.Measure());
  EXPECT_NE(a.Measure(), c.Measure());
  EXPECT_EQ(a.Measure(), a.Measure());  // a measurement is a function of time, not of calls
  double sum = 0.0, sum2 = 0.0;
  const int periods = 4000;
  for (int p = 0; p < periods; ++p) {
    const double w = a.WindAt(p + 0.5)(0);
    EXPECT_EQ(w, a.WindAt(p + 0.1)(0));  // held over the period
    sum += w;
    sum2 += w * w;
  }
  EXPECT_NEAR(sum / periods, 0.0, 4.0 * 2.0 / std::sqrt(periods));
  EXPECT_NEAR(std::sqrt(sum2 / periods), 2.0, 0.1);
  // Measurement noise touches the position only (no state_noise_std given).
  const Eigen::VectorXd m = a.Measure();
  EXPECT_EQ(m(2), 14.0);
  EXPECT_EQ(m(3), 0.0);
  EXPECT_NE(m(0), 0.0);
}

// Bounded disturbances (the robust certificate's model): each vehicle's own gust, uniform in
// the disk of gust_max, and position errors uniform in the disk of position_noise_max.
TEST(PlantTest, BoundedDisturbancesStayInsideTheirBoundsAndFillThem) {
  const Fleet fleet = test::MakePaperFleet(2);
  Disturbances d;
  d.gust_max = 0.3;
  d.gust_period = 1.0;
  d.position_noise_max = 0.2;
  d.seed = 11;
  Eigen::VectorXd zeta(8);
  zeta << test::UnicycleState(0.0, 0.0, 14.0, 0.0), test::UnicycleState(50.0, 0.0, 14.0, 1.0);
  Plant plant(fleet, zeta, 0.2, 10, d);
  double largest = 0.0, inner = 0.0;
  int differ = 0;
  const int periods = 2000;
  for (int p = 0; p < periods; ++p) {
    const Eigen::VectorXd g0 = plant.GustAt(p + 0.5, 0), g1 = plant.GustAt(p + 0.5, 1);
    EXPECT_EQ(g0, plant.GustAt(p + 0.1, 0));  // held over the period
    EXPECT_LE(g0.norm(), 0.3);
    EXPECT_LE(g1.norm(), 0.3);
    largest = std::max(largest, g0.norm());
    inner += g0.norm() < 0.3 / std::sqrt(2.0);  // uniform in the disk: half inside r/sqrt(2)
    differ += g0 != g1;
  }
  EXPECT_GT(largest, 0.29);
  EXPECT_NEAR(inner / periods, 0.5, 0.05);
  EXPECT_EQ(differ, periods) << "each vehicle has its own gust";
  // A gust drifts a vehicle by at most gust_max per second: 0.3 m over 1 s here.
  Disturbances calm;
  Plant reference(fleet, zeta, 0.2, 10, calm);
  for (int k = 0; k < 35; ++k) {
    const Eigen::VectorXd u = Eigen::VectorXd::Zero(4);
    plant.Advance(u, {});
    reference.Advance(u, {});
    for (int i = 0; i < 2; ++i) {
      const double drift = (plant.state().segment(4 * i, 2) - reference.state().segment(4 * i, 2)).norm();
      EXPECT_LE(drift, 0.3 * plant.time() + 1e-9);
    }
    const Eigen::VectorXd m = plant.Measure();
    for (int i = 0; i < 2; ++i) {
      EXPECT_LE((m.segment(4 * i, 2) - plant.state().segment(4 * i, 2)).norm(), 0.2);
      EXPECT_EQ(m(4 * i + 2), plant.state()(4 * i + 2));  // speed and heading exact
      EXPECT_EQ(m(4 * i + 3), plant.state()(4 * i + 3));
    }
  }
}

// Two drones crossing at right angles between samples: the monitor finds the closest
// approach inside the segment, not at an observation, and counts one violation episode.
TEST(SafetyMonitorTest, FindsTheClosestApproachBetweenObservations) {
  const Fleet fleet = test::MakePaperFleet(2);
  SafetyMonitor monitor(fleet, 4.0);
  const std::vector<bool> members = {true, true};
  // Vehicle 0 moves along x through the origin; vehicle 1 along y, offset so that they are
  // 3 m apart at their closest (t = 1), where neither observation (t = 0, 2) is.
  auto state = [](double t) {
    Eigen::VectorXd x(8);
    x << test::UnicycleState(-10.0 + 10.0 * t, 0.0, 10.0, 0.0),
        test::UnicycleState(3.0 / std::sqrt(2.0), 3.0 / std::sqrt(2.0) - 10.0 + 10.0 * t, 10.0,
                            M_PI / 2);
    return x;
  };
  for (double t : {0.0, 2.0, 4.0}) monitor.Observe(t, state(t), members);
  // q(t) = p0 - p1 = (-10 + 10 t - a, 10 - 10 t - a) with a = 3/sqrt(2): closest at t = 1,
  // |q| = sqrt(2) a = 3 m.
  EXPECT_NEAR(monitor.min_distance(), 3.0, 1e-12);
  EXPECT_NEAR(monitor.min_time(), 1.0, 1e-12);
  EXPECT_NEAR(monitor.min_distance_members(), 3.0, 1e-12);
  ASSERT_EQ(monitor.violations().size(), 1u);
  EXPECT_NEAR(monitor.violations()[0].min_distance, 3.0, 1e-12);
  // |q(t)|^2 = 9 + 200 (t - 1)^2 = 16 at t = 1 -/+ sqrt(7/200): the episode's entry and exit.
  EXPECT_NEAR(monitor.violations()[0].start, 1.0 - std::sqrt(7.0 / 200.0), 1e-12);
  EXPECT_NEAR(monitor.violations()[0].end, 1.0 + std::sqrt(7.0 / 200.0), 1e-12);
  // A pair that is not both members does not count for the members' minimum.
  SafetyMonitor outsiders(fleet, 4.0);
  for (double t : {0.0, 2.0}) outsiders.Observe(t, state(t), {true, false});
  EXPECT_NEAR(outsiders.min_distance(), 3.0, 1e-12);
  EXPECT_TRUE(std::isinf(outsiders.min_distance_members()));
}

}  // namespace
}  // namespace fleetrhc
