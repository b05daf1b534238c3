// Constraint functions g(u) <= 0: values at hand-placed states, gradients against central
// differences of whole rollouts, and the builders' families.
#include "fleetrhc/problem/constraints.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "fleetrhc/problem/separation.h"
#include "test_util.h"

namespace fleetrhc {
namespace {

using test::UnicycleState;
using Side = StateBoundConstraint::Side;

// A fleet frozen at zeta: zero controls, so z(0) = zeta and values at k = 0 are hand-computable.
struct Frozen {
  explicit Frozen(Fleet f) : fleet(std::move(f)), grid(test::PaperGrid()), t(fleet, grid) {}
  void At(const Eigen::VectorXd& zeta) {
    t.Compute(zeta, Eigen::VectorXd::Zero(fleet.total_control_dim(grid.steps())));
  }
  Fleet fleet;
  TimeGrid grid;
  FleetTrajectory t;
};

TEST(TerminalSeparationConstraintTest, ValueAtKnownPositions) {
  Frozen f(test::MakePaperFleet(2));
  Eigen::VectorXd zeta(8);
  zeta << UnicycleState(0.0, 0.0, 14.0, 0.0), UnicycleState(12.0, 5.0, 14.0, 0.0);
  f.At(zeta);  // parallel flight: |p_0 - p_1| = 13 m at every step
  const TerminalSeparationConstraint g(0, 1, 35, 23.0);
  EXPECT_NEAR(g.Evaluate(f.t, nullptr), 23.0 * 23.0 - 169.0, 1e-9);
  EXPECT_EQ(g.Kind(), "terminal_separation");
  EXPECT_EQ(g.Name(), "terminal_separation[0,1]@35");
  EXPECT_EQ(g.LastStateStep(), 35);
}

// Its partials are exactly minus those of d^2, and adding them leaves earlier entries alone.
TEST(TerminalSeparationConstraintTest, PartialsAreMinusPairPartials) {
  const Fleet fleet = test::MakePaperFleet();
  const TimeGrid grid = test::PaperGrid();
  std::mt19937 rng(61);
  FleetTrajectory t(fleet, grid);
  t.Compute(test::RandomInitialState(fleet, &rng), test::RandomControls(fleet, 35, &rng));
  Partials pair, terminal;
  PairDistanceSquared(1, 3, 35).Evaluate(t, &pair);
  terminal.AddControl(0, 4, 1, 7.0);  // an entry from an earlier function
  terminal.AddState(2, 9, 0, 3.0);
  TerminalSeparationConstraint(1, 3, 35, 23.0).Evaluate(t, &terminal);
  ASSERT_EQ(terminal.state().size(), pair.state().size() + 1);
  EXPECT_EQ(terminal.control().size(), 1u);
  EXPECT_EQ(terminal.control()[0].value, 7.0);
  EXPECT_EQ(terminal.state()[0].value, 3.0);
  for (size_t e = 0; e < pair.state().size(); ++e) {
    const Partials::Entry& a = pair.state()[e];
    const Partials::Entry& b = terminal.state()[e + 1];
    EXPECT_EQ(b.vehicle, a.vehicle);
    EXPECT_EQ(b.step, a.step);
    EXPECT_EQ(b.index, a.index);
    EXPECT_EQ(b.value, -a.value);
  }
}

TEST(RegionConstraintTest, ValueAtKnownPositions) {
  Frozen f(test::MakePaperFleet(2));
  Eigen::VectorXd zeta(8);
  zeta << UnicycleState(100.0, 20.0, 14.0, 1.0), UnicycleState(-3.0, 4.0, 14.0, 0.0);
  f.At(zeta);
  const Eigen::Vector2d center(10.0, -20.0);
  // |(90, 40)|^2 - 150^2 = 9700 - 22500.
  const RegionConstraint g("terminal_region", 0, 0, center, 150.0);
  EXPECT_NEAR(g.Evaluate(f.t, nullptr), 9700.0 - 22500.0, 1e-9);
  EXPECT_EQ(g.Kind(), "terminal_region");
  EXPECT_EQ(g.Name(), "terminal_region[0]@0");
  const RegionConstraint h("holding_pattern", 1, 0, Eigen::Vector2d::Zero(), 4.0);
  EXPECT_NEAR(h.Evaluate(f.t, nullptr), 25.0 - 16.0, 1e-12);
  EXPECT_EQ(h.Kind(), "holding_pattern");
}

TEST(RegionConstraintTest, ValueInThreeDimensions) {
  Frozen f(test::MakeMixed3dFleet());
  Eigen::VectorXd zeta(11);
  zeta << 1.0, 2.0, 3.0, 14.0, 0.0,    // fixed wing at (1, 2, 3)
      -1.0, 0.0, 50.0, 0.0, 0.0, 0.0;  // double integrator at rest at (-1, 0, 50)
  f.At(zeta);
  const Eigen::Vector3d center(0.0, 0.0, 1.0);
  EXPECT_NEAR(RegionConstraint("r", 0, 0, center, 2.0).Evaluate(f.t, nullptr), 9.0 - 4.0, 1e-12);
  EXPECT_NEAR(RegionConstraint("r", 1, 35, center, 2.0).Evaluate(f.t, nullptr),
              1.0 + 49.0 * 49.0 - 4.0, 1e-9);
}

TEST(StateBoundConstraintTest, BothSidesOfTheSpeedBound) {
  const Fleet fleet = test::MakePaperFleet(1);
  const TimeGrid grid = test::PaperGrid();
  FleetTrajectory t(fleet, grid);
  // a = 0.5 m/s^2 throughout: v(k) = 13.5 + 0.1 k.
  Eigen::VectorXd u = Eigen::VectorXd::Zero(70);
  for (int k = 0; k < 35; ++k) u(2 * k) = 0.5;
  t.Compute(UnicycleState(0.0, 0.0, 13.5, 0.0), u);
  for (int k : {0, 10, 35}) {
    const double v = 13.5 + 0.1 * k;
    EXPECT_NEAR(StateBoundConstraint("speed_max", 0, 0, k, Side::kUpper, 16.0).Evaluate(t, nullptr),
                v - 16.0, 1e-12);
    EXPECT_NEAR(StateBoundConstraint("speed_min", 0, 0, k, Side::kLower, 13.0).Evaluate(t, nullptr),
                13.0 - v, 1e-12);
  }
  const StateBoundConstraint g("speed_max", 0, 0, 12, Side::kUpper, 16.0);
  EXPECT_EQ(g.Kind(), "speed_max");
  EXPECT_EQ(g.Name(), "speed_max[0]@12");
  EXPECT_EQ(g.Step(), 12);
  EXPECT_EQ(g.LastStateStep(), 12);
  // dv(12)/da(j) = sigma for j < 12; the lower side has the opposite sign.
  Partials partials;
  Eigen::VectorXd grad(70);
  EvaluateWithGradient(g, t, &partials, grad);
  for (int j = 0; j < 35; ++j) {
    EXPECT_NEAR(grad(2 * j), j < 12 ? 0.2 : 0.0, 1e-15) << j;
    EXPECT_EQ(grad(2 * j + 1), 0.0) << j;
  }
  Eigen::VectorXd lower_grad(70);
  EvaluateWithGradient(StateBoundConstraint("speed_min", 0, 0, 12, Side::kLower, 13.0), t,
                       &partials, lower_grad);
  EXPECT_EQ(lower_grad, -grad);
}

// Gradients of every constraint kind against central differences, on random trajectories of
// the 2-D fleet with reordered positions and of the 3-D fleet (altitude bounds on).
TEST(ConstraintGradientTest, EveryKindMatchesFiniteDifferences) {
  FixedWingParams fixed_wing_params;
  fixed_wing_params.altitude_min = -100.0;
  fixed_wing_params.altitude_max = 400.0;
  const Fleet fleet3({std::make_shared<const FixedWingModel>(fixed_wing_params),
                      test::MakeBuiltinModel("double_integrator_3d")});
  const Fleet fleet2 = test::MakeReorderedFleet();
  const TimeGrid grid = test::PaperGrid();
  std::mt19937 rng(62);
  for (const Fleet* fleet : {&fleet2, &fleet3}) {
    const Eigen::VectorXd zeta = test::RandomInitialState(*fleet, &rng);
    const Eigen::VectorXd u = test::RandomControls(*fleet, 35, &rng);
    const int d = fleet->position_dim();
    const Eigen::VectorXd center = Eigen::VectorXd::LinSpaced(d, -10.0, 20.0);
    FunctionList functions;
    functions.push_back(std::make_unique<TerminalSeparationConstraint>(0, 1, 35, 23.0));
    functions.push_back(std::make_unique<TerminalSeparationConstraint>(1, 0, 17, 23.0));
    functions.push_back(
        std::make_unique<RegionConstraint>("terminal_region", 1, 35, center, 150.0));
    functions.push_back(std::make_unique<RegionConstraint>("holding_pattern", 0, 8, center, 90.0));
    for (auto& f : MakeStateBoundConstraints(*fleet, 20, 20)) functions.push_back(std::move(f));
    for (auto& f : MakeTerminalSetConstraints(*fleet, 35, center, 150.0)) {
      functions.push_back(std::move(f));
    }
    for (const auto& g : functions) {
      EXPECT_TRUE(test::ControlGradientMatches(*g, *fleet, grid, zeta, u));
      EXPECT_TRUE(test::InitialStateGradientMatches(*g, *fleet, grid, zeta, u));
    }
  }
}

TEST(ConstraintBuildersTest, TerminalSeparationForEveryPair) {
  const FunctionList g = MakeTerminalSeparationConstraints(4, 35, 23.0);
  ASSERT_EQ(g.size(), 6u);
  const std::vector<std::vector<int>> pairs = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
  for (size_t p = 0; p < g.size(); ++p) {
    EXPECT_EQ(g[p]->Kind(), "terminal_separation");
    EXPECT_EQ(g[p]->Vehicles(), pairs[p]);
    EXPECT_EQ(g[p]->Step(), 35);
  }
}

TEST(ConstraintBuildersTest, TerminalSetIsRegionPlusStateBounds) {
  const Fleet fleet = test::MakePaperFleet();
  const FunctionList g = MakeTerminalSetConstraints(fleet, 35, Eigen::Vector2d::Zero(), 150.0);
  const std::map<std::string, int> counts = test::CountKinds(g);
  EXPECT_EQ(g.size(), 12u);
  EXPECT_EQ(counts.at("terminal_region"), 4);
  EXPECT_EQ(counts.at("terminal_speed_max"), 4);
  EXPECT_EQ(counts.at("terminal_speed_min"), 4);
  for (const auto& f : g) EXPECT_EQ(f->Step(), 35) << f->Name();
}

TEST(ConstraintBuildersTest, StateBoundsPerVehicleSideAndStep) {
  const Fleet fleet = test::MakePaperFleet();
  const FunctionList g = MakeStateBoundConstraints(fleet, 1, 35);
  ASSERT_EQ(g.size(), 4u * 2u * 35u);
  std::map<std::string, int> counts = test::CountKinds(g);
  EXPECT_EQ(counts.at("speed_max"), 140);
  EXPECT_EQ(counts.at("speed_min"), 140);
  std::vector<std::vector<int>> seen(4, std::vector<int>(36, 0));
  for (const auto& f : g) ++seen[f->Vehicles().at(0)][f->Step()];
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(seen[i][0], 0);
    for (int k = 1; k <= 35; ++k) EXPECT_EQ(seen[i][k], 2) << i << "@" << k;
  }
}

// Infinite limits give no function: the default fixed wing has no altitude bound at all; one
// finite altitude limit gives one side.
TEST(ConstraintBuildersTest, InfiniteLimitsGiveNoFunction) {
  const Fleet unbounded({test::MakeBuiltinModel("fixed_wing")});
  EXPECT_EQ(test::CountKinds(MakeStateBoundConstraints(unbounded, 0, 9)),
            (std::map<std::string, int>{{"speed_max", 10}, {"speed_min", 10}}));
  FixedWingParams params;
  params.altitude_max = 500.0;
  const Fleet ceiling({std::make_shared<const FixedWingModel>(params)});
  EXPECT_EQ(
      test::CountKinds(MakeStateBoundConstraints(ceiling, 0, 9)),
      (std::map<std::string, int>{{"speed_max", 10}, {"speed_min", 10}, {"altitude_max", 10}}));
}

TEST(ConstraintBuildersTest, HoldingPatternForEveryVehicleAndStep) {
  const Fleet fleet = test::MakePaperFleet(3);
  const FunctionList g =
      MakeHoldingPatternConstraints(fleet, 1, 70, Eigen::Vector2d(5.0, 5.0), 120.0);
  ASSERT_EQ(g.size(), 3u * 70u);
  for (const auto& f : g) {
    EXPECT_EQ(f->Kind(), "holding_pattern");
    EXPECT_GE(f->Step(), 1);
    EXPECT_LE(f->Step(), 70);
  }
}

}  // namespace
}  // namespace fleetrhc
