#include "fleetrhc/safety/initial_state_sampler.h"

#include <cmath>

#include <gtest/gtest.h>

#include "fleetrhc/models/builtin_models.h"
#include "fleetrhc/safety/phi3.h"
#include "safety/drone_problem.h"

namespace fleetrhc {
namespace {

ProblemSpec Spec(int d, double radius = 150.0) {
  ProblemSpec spec;
  spec.safety.terminal_set.center = Eigen::VectorXd::Zero(d);
  spec.safety.terminal_set.radius = radius;
  return spec;
}

Fleet Drones(int n) {
  return Fleet(std::vector<std::shared_ptr<const VehicleModel>>(n, std::make_shared<UnicycleModel>()));
}

TEST(InitialStateSamplerTest, EverySampleLiesInIr) {
  FixedWingParams wing;
  wing.altitude_min = -20.0;
  wing.altitude_max = 40.0;
  const Fleet mixed3d({std::make_shared<FixedWingModel>(wing),
                       std::make_shared<DoubleIntegrator3dModel>(),
                       std::make_shared<FixedWingModel>(wing)});
  const Fleet paper = Drones(4);
  for (const Fleet* fleet : {&paper, &mixed3d}) {
    const ProblemSpec spec = Spec(fleet->position_dim());
    const InitialStateSampler sampler(*fleet, spec, 23.0, 7);
    Eigen::VectorXd zeta;
    for (uint64_t i = 0; i < 200; ++i) {
      ASSERT_TRUE(sampler.Sample(i, &zeta));
      std::string error, note;
      EXPECT_TRUE(CheckInitialState(*fleet, InitialRegionOf(spec, 23.0), zeta, &error, &note))
          << error;
      EXPECT_TRUE(note.empty()) << note;  // pairwise >= r: in I(r), not only in S
    }
  }
}

TEST(InitialStateSamplerTest, SamplesDependOnlyOnSeedAndIndex) {
  const Fleet fleet = Drones(4);
  const ProblemSpec spec = Spec(2);
  const InitialStateSampler a(fleet, spec, 23.0, 42), b(fleet, spec, 23.0, 42), c(fleet, spec, 23.0, 43);
  Eigen::VectorXd za, zb, zc;
  // Reverse order in b: the same sample for each index.
  for (uint64_t i = 0; i < 50; ++i) {
    ASSERT_TRUE(a.Sample(i, &za));
    ASSERT_TRUE(b.Sample(49 - i, &zb));
    ASSERT_TRUE(b.Sample(i, &zb));
    EXPECT_EQ(za, zb) << i;  // bitwise
    ASSERT_TRUE(c.Sample(i, &zc));
    EXPECT_NE(za, zc) << i;
  }
  ASSERT_TRUE(a.Sample(0, &za));
  ASSERT_TRUE(a.Sample(1, &zb));
  EXPECT_NE(za, zb);
}

TEST(InitialStateSamplerTest, SamplesAreUniformOverS) {
  // r = 1 m: I(r) is nearly all of S^2; per vehicle the position is uniform in the disk of
  // radius rho (E|p|^2 = rho^2 / 2), the speed uniform in [13, 16], the heading in [-pi, pi).
  const Fleet fleet = Drones(2);
  const double rho = 150.0;
  const InitialStateSampler sampler(fleet, Spec(2, rho), 1.0, 3);
  const int n = 4000;
  double r2 = 0.0, speed = 0.0, cos_heading = 0.0, upper_half = 0.0;
  Eigen::VectorXd zeta;
  for (int i = 0; i < n; ++i) {
    ASSERT_TRUE(sampler.Sample(i, &zeta));
    r2 += zeta.head<2>().squaredNorm() / (rho * rho);
    speed += zeta(2);
    cos_heading += std::cos(zeta(3));
    upper_half += zeta(1) > 0.0;
  }
  // Means within 4 standard errors: Var(|p|^2/rho^2) = 1/12, Var(v) = 9/12, Var(cos) = 1/2.
  EXPECT_NEAR(r2 / n, 0.5, 4 * std::sqrt(1.0 / 12 / n));
  EXPECT_NEAR(speed / n, 14.5, 4 * std::sqrt(0.75 / n));
  EXPECT_NEAR(cos_heading / n, 0.0, 4 * std::sqrt(0.5 / n));
  EXPECT_NEAR(upper_half / n, 0.5, 4 * std::sqrt(0.25 / n));
}

TEST(InitialStateSamplerTest, EmptyAndNearlyEmptyIrAreReported) {
  const Fleet fleet = Drones(4);
  const ProblemSpec spec = Spec(2);
  // 4 disks of radius 200 m cannot sit in a disk of radius 350 m: I(400) is empty.
  const InitialStateSampler empty(fleet, spec, 400.0, 1, 1000);
  Eigen::VectorXd zeta;
  EXPECT_FALSE(empty.Sample(0, &zeta));
  EXPECT_NE(empty.Diagnose().find("I(r) is empty for r = 400 m"), std::string::npos)
      << empty.Diagnose();
  // The paper's r: about 86 % of uniform configurations are in I(23) (1 - 6 (23/150)^2).
  const InitialStateSampler paper(fleet, spec, 23.0, 1);
  EXPECT_EQ(paper.Diagnose(), "");
  EXPECT_NEAR(paper.EstimateAcceptance(20000), 1.0 - 6.0 * std::pow(23.0 / 150.0, 2), 0.03);
  // r = 200 m: not excluded by volume, but almost no configuration qualifies.
  const InitialStateSampler tight(fleet, spec, 200.0, 1, 1000);
  EXPECT_NE(tight.Diagnose().find("nearly empty"), std::string::npos) << tight.Diagnose();
}

// Edge starts put vehicle k mod N_v on the boundary of S at evenly spaced bearings, moving
// straight out (the configurations a wind or current pushes out of S).
TEST(InitialStateSamplerTest, EdgeSamplesSitOnTheBoundaryMovingOut) {
  DroneProblem p(3, 10);
  const InitialStateSampler sampler(p.fleet, p.spec, 23.0, 5);
  for (uint64_t k = 0; k < 12; ++k) {
    Eigen::VectorXd zeta;
    ASSERT_TRUE(sampler.EdgeSample(k, 12, &zeta));
    const int i = static_cast<int>(k % 3);
    const double x = zeta(4 * i), y = zeta(4 * i + 1), theta = zeta(4 * i + 3);
    EXPECT_NEAR(std::hypot(x, y), 150.0, 1e-6);
    EXPECT_NEAR(std::atan2(y, x), std::remainder(2.0 * M_PI * k / 12.0, 2.0 * M_PI), 1e-9);
    // The heading is the best of 32 draws: within ~30 degrees of the outward normal.
    EXPECT_GT(std::cos(theta - std::atan2(y, x)), std::cos(M_PI / 6.0)) << "edge start " << k;
  }
  Eigen::VectorXd a, b;
  ASSERT_TRUE(sampler.EdgeSample(4, 12, &a));
  ASSERT_TRUE(sampler.EdgeSample(4, 12, &b));
  EXPECT_EQ(a, b);  // a function of (seed, index)
}

}  // namespace
}  // namespace fleetrhc
