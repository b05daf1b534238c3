// Assembly of the paper's problem (42)/(45) and the independent trajectory checker.
#include "fleetrhc/problem/fleet_problem.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "fleetrhc/problem/constraints.h"
#include "fleetrhc/problem/costs.h"
#include "test_util.h"

namespace fleetrhc {
namespace {

using test::Contains;
using test::UnicycleState;

constexpr double kPi = std::numbers::pi;

// Sect. 5: rho_min = 4 m, r = 23 m, S centred at the origin with rho = 150 m, grid separation.
ProblemSpec PaperSpec() { return test::PaperSafetySpec(23.0, SeparationKind::kGrid); }

// The robust problem's margins, by hand: eta = 0.25 m, g = 0.1 m/s, epsilon = 0.05 m over
// Delta = 7 s give e = 1 m.
TEST(PlanningSpecTest, TightensByTheDeviationAndIsTheIdentityWithoutABound) {
  ProblemSpec spec = test::PaperSafetySpec(30.0, SeparationKind::kGrid);
  const PlanningSpec nominal(spec, 7.0);
  const ProblemSpec& same = nominal.problem();
  EXPECT_FALSE(nominal.robust());
  EXPECT_EQ(same.safety.rho_min, 4.0);
  EXPECT_EQ(same.safety.r, 30.0);
  EXPECT_EQ(same.safety.terminal_set.radius, 150.0);
  EXPECT_EQ(nominal.initial_region_slack(), 0.0);
  EXPECT_EQ(InitialRegionOf(spec, 30.0).separation, 30.0);
  EXPECT_EQ(InitialRegionOf(spec, 30.0).region.radius, 150.0);
  EXPECT_FALSE(InitialRegionOf(spec, 30.0).measured);
  EXPECT_EQ(nominal.InitialRegionFor(30.0).separation, 30.0);
  EXPECT_EQ(nominal.InitialRegionFor(30.0).region.radius, 150.0);

  spec.safety.disturbance = DisturbanceBound{0.25, 0.1, 0.05};
  EXPECT_NEAR(spec.safety.disturbance.Deviation(7.0), 1.0, 1e-15);
  const PlanningSpec planning(spec, 7.0);
  const ProblemSpec& robust = planning.problem();
  EXPECT_TRUE(planning.robust());
  EXPECT_NEAR(robust.safety.rho_min, 6.0, 1e-12);             // rho_min + 2e
  EXPECT_NEAR(robust.safety.r, 32.0, 1e-12);                  // r + 2e
  EXPECT_NEAR(robust.safety.terminal_set.radius, 149.0, 1e-12);  // S shrunk by e
  EXPECT_NEAR(planning.initial_region_slack(), 1.25, 1e-12);  // back out to S grown by eta
  EXPECT_FALSE(robust.safety.disturbance.active());
  const InitialRegion measured = InitialRegionOf(spec, 30.0);
  EXPECT_TRUE(measured.measured);
  EXPECT_NEAR(measured.separation, 29.5, 1e-12);      // r - 2 eta
  EXPECT_NEAR(measured.region.radius, 150.25, 1e-12);  // S grown by eta
  // The planning problem's initial region, at the planned r + 2e, is the same set of measured
  // states.
  const InitialRegion planned = planning.InitialRegionFor(32.0);
  EXPECT_TRUE(planned.measured);
  EXPECT_NEAR(planned.separation, 29.5, 1e-12);
  EXPECT_NEAR(planned.region.radius, 150.25, 1e-12);
  std::string error;
  EXPECT_TRUE(ValidateProblemSpec(spec, 2, &error)) << error;
  spec.safety.disturbance.position_error = 2.0;
  EXPECT_FALSE(ValidateProblemSpec(spec, 2, &error));
  EXPECT_NE(error.find("disturbance.position_error"), std::string::npos) << error;
}

TEST(BuildProblemFunctionsTest, PaperSpecCounts) {
  const Fleet fleet = test::MakePaperFleet();
  const ProblemFunctions p = BuildProblemFunctions(fleet, test::PaperGrid(), PaperSpec());
  EXPECT_EQ(p.separations.size(), 6u * 36u);  // d^2_ij(k), 6 pairs, k = 0..35
  for (const auto& f : p.separations) EXPECT_EQ(f->Kind(), "pair_distance_sq");
  // 6 terminal separation + 4 terminal region + 4 x 2 x 35 speed bounds at k = 1..35 (those
  // at k = 35 are also S's speed range, not repeated).
  EXPECT_EQ(p.constraints.size(), 6u + 4u + 280u);
  EXPECT_EQ(test::CountKinds(p.constraints), (std::map<std::string, int>{{"terminal_separation", 6},
                                                                   {"terminal_region", 4},
                                                                   {"speed_max", 140},
                                                                   {"speed_min", 140}}));
  int first_bound_step = 1000;
  for (const auto& g : p.constraints) {
    if (g->Kind() == "speed_max" || g->Kind() == "speed_min") {
      first_bound_step = std::min(first_bound_step, g->Step());
    } else {
      EXPECT_EQ(g->Step(), 35) << g->Name();  // terminal constraints at N_Delta
    }
  }
  EXPECT_EQ(first_bound_step, 1);
  EXPECT_EQ(p.cost, nullptr);  // CostType::kNone
}

TEST(BuildProblemFunctionsTest, ContinuousSeparationAndCheckerSteps) {
  const Fleet fleet = test::MakePaperFleet();
  ProblemSpec spec = PaperSpec();
  spec.safety.separation = SeparationKind::kContinuous;
  const ProblemFunctions p = BuildProblemFunctions(fleet, test::PaperGrid(), spec);
  EXPECT_EQ(p.separations.size(), 6u * 35u);
  for (const auto& f : p.separations) EXPECT_EQ(f->Kind(), "segment_distance_sq");
  // first_state_step = 0 (the checker): state bounds at k = 0..35.
  const ProblemFunctions checker = BuildProblemFunctions(fleet, test::PaperGrid(), spec, 0);
  EXPECT_EQ(test::CountKinds(checker.constraints).at("speed_max"), 4 * 36);
}

TEST(BuildProblemFunctionsTest, HorizonBeyondSampleTime) {
  const Fleet fleet = test::MakePaperFleet();
  const TimeGrid grid(14.0, 70, 7.0);  // N = 70, N_Delta = 35
  ProblemSpec spec = PaperSpec();
  spec.holding_pattern = HoldingPattern{Eigen::Vector2d(1.0, 2.0), 200.0};
  const ProblemFunctions p = BuildProblemFunctions(fleet, grid, spec);
  EXPECT_EQ(p.separations.size(), 6u * 36u);  // separations over [0, Delta] only
  const std::map<std::string, int> counts = test::CountKinds(p.constraints);
  EXPECT_EQ(counts.at("speed_max"), 4 * 70);        // k = 1..N
  EXPECT_EQ(counts.at("holding_pattern"), 4 * 70);  // k = 1..N
  for (const auto& g : p.constraints) {
    if (g->Kind().rfind("terminal", 0) == 0) {
      EXPECT_EQ(g->Step(), 35) << g->Name();
    }
  }
}

TEST(BuildProblemFunctionsTest, CostTypes) {
  const Fleet fleet = test::MakePaperFleet();
  const TimeGrid grid = test::PaperGrid();
  std::mt19937 rng(81);
  FleetTrajectory t(fleet, grid);
  t.Compute(test::RandomInitialState(fleet, &rng), test::RandomControls(fleet, 35, &rng));
  ProblemSpec spec = PaperSpec();
  spec.cost.weight = 2.0;
  spec.cost.target_time = 5.0;
  spec.cost.center = Eigen::Vector2d(10.0, 0.0);
  spec.cost.radius = 100.0;
  const std::vector<std::pair<CostType, std::unique_ptr<FleetFunction>>> expected = [&] {
    std::vector<std::pair<CostType, std::unique_ptr<FleetFunction>>> e;
    e.emplace_back(CostType::kFuel, MakeFuelCost());
    e.emplace_back(CostType::kArrival, MakeArrivalCost(2.0, 5.0));
    e.emplace_back(CostType::kJoinHolding,
                   MakeJoinHoldingCost(2.0, Eigen::Vector2d(10.0, 0.0), 100.0));
    e.emplace_back(CostType::kFormation, MakeFormationCost(2, 100.0));
    return e;
  }();
  for (const auto& [type, reference] : expected) {
    spec.cost.type = type;
    const ProblemFunctions p = BuildProblemFunctions(fleet, grid, spec);
    ASSERT_NE(p.cost, nullptr) << ToString(type);
    EXPECT_EQ(p.cost->Evaluate(t, nullptr), reference->Evaluate(t, nullptr)) << ToString(type);
  }
}

TEST(BuildProblemFunctionsTest, RejectsInvalidSpec) {
  ProblemSpec spec = PaperSpec();
  spec.safety.r = 3.0;
  EXPECT_THROW(BuildProblemFunctions(test::MakePaperFleet(), test::PaperGrid(), spec),
               std::invalid_argument);
}

TEST(CostTypeTest, StringRoundTrip) {
  for (const CostType type : {CostType::kNone, CostType::kFuel, CostType::kArrival,
                              CostType::kJoinHolding, CostType::kFormation}) {
    CostType parsed = type == CostType::kNone ? CostType::kFuel : CostType::kNone;
    ASSERT_TRUE(FromString(ToString(type), &parsed)) << ToString(type);
    EXPECT_EQ(parsed, type);
  }
  EXPECT_EQ(ToString(CostType::kJoinHolding), "join_holding");
  CostType unchanged = CostType::kFuel;
  EXPECT_FALSE(FromString("Formation", &unchanged));
  EXPECT_EQ(unchanged, CostType::kFuel);
}

// ---------------------------------------------------------------------------------------
// ValidateProblemSpec names the field it rejects.

std::string SpecError(const ProblemSpec& spec, int position_dim = 2) {
  std::string error;
  if (ValidateProblemSpec(spec, position_dim, &error)) return "";
  EXPECT_FALSE(error.empty());
  return error;
}

TEST(ValidateProblemSpecTest, PaperSpecIsValid) {
  EXPECT_EQ(SpecError(PaperSpec()), "");
  ProblemSpec spec = PaperSpec();
  spec.safety.terminal_set.center = Eigen::Vector3d::Zero();
  EXPECT_EQ(SpecError(spec, 3), "");
  spec.safety.r = spec.safety.rho_min;  // r = rho_min is allowed
  EXPECT_EQ(SpecError(spec, 3), "");
}

TEST(ValidateProblemSpecTest, RejectsEachField) {
  struct Case {
    std::string expected;
    void (*mutate)(ProblemSpec*);
  };
  const Case cases[] = {
      {"safety.r: found 3 m", [](ProblemSpec* s) { s->safety.r = 3.0; }},  // r < rho_min
      {"safety.r: found nan", [](ProblemSpec* s) { s->safety.r = std::nan(""); }},
      {"safety.rho_min: found 0", [](ProblemSpec* s) { s->safety.rho_min = 0.0; }},
      {"safety.rho_min: found -4", [](ProblemSpec* s) { s->safety.rho_min = -4.0; }},
      {"safety.terminal_set.radius: found -150", [](ProblemSpec* s) { s->safety.terminal_set.radius = -150; }},
      {"safety.terminal_set.radius: found 0", [](ProblemSpec* s) { s->safety.terminal_set.radius = 0.0; }},
      {"safety.terminal_set.radius: found inf",
       [](ProblemSpec* s) { s->safety.terminal_set.radius = INFINITY; }},
      {"safety.terminal_set.center: expected 2",
       [](ProblemSpec* s) { s->safety.terminal_set.center = Eigen::Vector3d::Zero(); }},
      {"safety.terminal_set.center: expected 2",
       [](ProblemSpec* s) { s->safety.terminal_set.center = Eigen::VectorXd(); }},
      {"safety.terminal_set.center: expected 2",
       [](ProblemSpec* s) { s->safety.terminal_set.center(1) = std::nan(""); }},
      {"holding_pattern.radius: found -1",
       [](ProblemSpec* s) {
         s->holding_pattern = HoldingPattern{Eigen::Vector2d::Zero(), -1};
       }},
      {"holding_pattern.center: expected 2",
       [](ProblemSpec* s) {
         s->holding_pattern = HoldingPattern{Eigen::Vector3d::Zero(), 10};
       }},
      {"cost.weight: found -1", [](ProblemSpec* s) { s->cost.weight = -1.0; }},
      {"cost.radius: found 0",
       [](ProblemSpec* s) {
         s->cost.type = CostType::kFormation;
         s->cost.radius = 0.0;
       }},
      {"cost.center: expected 2",
       [](ProblemSpec* s) {
         s->cost.type = CostType::kJoinHolding;
         s->cost.center = Eigen::Vector3d::Zero();
       }},
  };
  for (const Case& c : cases) {
    ProblemSpec spec = PaperSpec();
    c.mutate(&spec);
    EXPECT_TRUE(Contains(SpecError(spec), c.expected)) << SpecError(spec);
  }
}

// The rules that tie a problem to its grid, each reported at the key at fault.
TEST(CheckProblemSpecTest, ADisturbanceBoundNeedsRk4ContinuousAndRoomInSAndThePattern) {
  TimeGrid grid = test::PaperGrid();
  grid.set_integrator(Integrator::kRk4);
  ProblemSpec spec = PaperSpec();
  spec.safety.separation = SeparationKind::kContinuous;
  spec.safety.disturbance = DisturbanceBound{0.25, 0.1, 0.05};  // e = 1 m at Delta = 7 s
  spec.holding_pattern = HoldingPattern{Eigen::Vector2d::Zero(), 100.0};
  EXPECT_FALSE(CheckProblemSpec(spec, grid, 2).has_value());
  const struct {
    std::string key, says;
    void (*mutate)(ProblemSpec*, TimeGrid*);
  } cases[] = {
      {"grid.integrator", "found euler",
       [](ProblemSpec*, TimeGrid* g) { g->set_integrator(Integrator::kEuler); }},
      {"safety.separation", "found 'grid' with a disturbance bound",
       [](ProblemSpec* s, TimeGrid*) { s->safety.separation = SeparationKind::kGrid; }},
      {"safety.disturbance", "e = position_error + gust * Delta + model_error = 210.3",
       [](ProblemSpec* s, TimeGrid*) { s->safety.disturbance.gust = 30.0; }},
      {"holding_pattern.radius", "expected more than the disturbance bound's e = 1",
       [](ProblemSpec* s, TimeGrid*) { s->holding_pattern->radius = 1.0; }},
      {"safety.r", "expected r >= rho_min = 4",
       [](ProblemSpec* s, TimeGrid*) { s->safety.r = 3.5; }},
  };
  for (const auto& c : cases) {
    ProblemSpec bad = spec;
    TimeGrid bad_grid = grid;
    c.mutate(&bad, &bad_grid);
    const std::optional<SpecViolation> v = CheckProblemSpec(bad, bad_grid, 2);
    ASSERT_TRUE(v.has_value()) << c.key;
    EXPECT_EQ(v->key, c.key) << v->ToString();
    EXPECT_TRUE(Contains(v->message, c.says)) << v->ToString();
  }
  // Without a bound none of the grid rules apply: the paper's nominal problem under Euler.
  EXPECT_FALSE(CheckProblemSpec(PaperSpec(), test::PaperGrid(), 2).has_value());
}

// ---------------------------------------------------------------------------------------
// CheckTrajectory: a feasible case, then one constructed violation of each kind, each found
// with the right kind, vehicles and step and nothing else.

class CheckTrajectoryTest : public ::testing::Test {
 protected:
  CheckTrajectoryTest() : grid_(test::PaperGrid()) {}
  // Rolls out `zeta` on `fleet` with `controls` (zero when empty) and checks it.
  std::vector<Violation> Check(const Fleet& fleet, const Eigen::VectorXd& zeta,
                               Eigen::VectorXd controls, const ProblemSpec& spec) {
    if (controls.size() == 0) controls = Eigen::VectorXd::Zero(fleet.total_control_dim(35));
    FleetTrajectory t(fleet, grid_);
    t.Compute(zeta, controls);
    return CheckTrajectory(t, spec);
  }
  static std::string Describe(const std::vector<Violation>& violations) {
    std::string out;
    for (const Violation& v : violations)
      out += v.constraint + " (" + std::to_string(v.value) + ") ";
    return out;
  }
  TimeGrid grid_;
};

// Four drones 60 m apart in a square, flying east at 14 m/s: 98 m in 7 s, ending at most
// |(108, 30)| = 112 m from the origin.
Eigen::VectorXd SquareFormation() {
  Eigen::VectorXd zeta(16);
  zeta << UnicycleState(-50, -30, 14, 0), UnicycleState(-50, 30, 14, 0),
      UnicycleState(10, -30, 14, 0), UnicycleState(10, 30, 14, 0);
  return zeta;
}

TEST_F(CheckTrajectoryTest, FeasibleCaseHasNoViolations) {
  const Fleet fleet = test::MakePaperFleet();
  EXPECT_TRUE(Check(fleet, SquareFormation(), {}, PaperSpec()).empty());
  ProblemSpec spec = PaperSpec();
  spec.safety.separation = SeparationKind::kContinuous;
  spec.holding_pattern = HoldingPattern{Eigen::Vector2d::Zero(), 120.0};
  const std::vector<Violation> v = Check(fleet, SquareFormation(), {}, spec);
  EXPECT_TRUE(v.empty()) << Describe(v);
}

TEST_F(CheckTrajectoryTest, InputBound) {
  const Fleet fleet = test::MakePaperFleet();
  Eigen::VectorXd u = Eigen::VectorXd::Zero(fleet.total_control_dim(35));
  u(fleet.control_offset(2, 35) + 2 * 5) = 0.6;       // a_2(5) > 0.5
  u(fleet.control_offset(1, 35) + 2 * 9 + 1) = -0.6;  // delta_1(9) < -30 deg/s
  const std::vector<Violation> v = Check(fleet, SquareFormation(), u, PaperSpec());
  ASSERT_EQ(v.size(), 2u) << Describe(v);
  EXPECT_EQ(v[0].constraint, "input_bound[1]@9:delta");
  EXPECT_EQ(v[0].kind, "input_bound");
  EXPECT_EQ(v[0].vehicles, std::vector<int>{1});
  EXPECT_EQ(v[0].step, 9);
  EXPECT_NEAR(v[0].value, 0.6 - kPi / 6.0, 1e-12);
  EXPECT_EQ(v[1].constraint, "input_bound[2]@5:a");
  EXPECT_EQ(v[1].vehicles, std::vector<int>{2});
  EXPECT_EQ(v[1].step, 5);
  EXPECT_NEAR(v[1].value, 0.1, 1e-12);
}

TEST_F(CheckTrajectoryTest, NonFiniteControlsAreViolations) {
  const Fleet fleet = test::MakePaperFleet();
  Eigen::VectorXd u = Eigen::VectorXd::Zero(fleet.total_control_dim(35));
  u(fleet.control_offset(0, 35) + 2 * 3) = std::numeric_limits<double>::quiet_NaN();
  const std::vector<Violation> v = Check(fleet, SquareFormation(), u, PaperSpec());
  ASSERT_FALSE(v.empty());
  EXPECT_EQ(v[0].constraint, "input_bound[0]@3:a");
  // The NaN reaches vehicle 0's states: its terminal constraints are reported too, not passed.
  EXPECT_TRUE(std::any_of(v.begin(), v.end(), [](const Violation& x) {
    return x.kind == "terminal_region" && x.vehicles == std::vector<int>{0};
  })) << Describe(v);
}

// Two drones head-on at 16 m/s on lines 2 m apart, 23 m apart along x (see separation_test):
// the grid distance dips below rho_min = 4 m only at k = 4 (3.28 m); the segments also at
// step 3 (closest approach 2 m) and step 4 (whose closest point is k = 4).
TEST_F(CheckTrajectoryTest, MinSeparationGridAndContinuous) {
  const Fleet fleet = test::MakePaperFleet(2);
  Eigen::VectorXd zeta(8);
  zeta << UnicycleState(-11.5, -1.0, 16.0, 0.0), UnicycleState(11.5, 1.0, 16.0, kPi);
  const std::vector<Violation> grid = Check(fleet, zeta, {}, PaperSpec());
  ASSERT_EQ(grid.size(), 1u) << Describe(grid);
  EXPECT_EQ(grid[0].constraint, "min_separation[0,1]@4");
  EXPECT_EQ(grid[0].kind, "min_separation");
  EXPECT_EQ(grid[0].vehicles, (std::vector<int>{0, 1}));
  EXPECT_EQ(grid[0].step, 4);
  EXPECT_NEAR(grid[0].value, 16.0 - (2.6 * 2.6 + 4.0), 1e-9);

  ProblemSpec spec = PaperSpec();
  spec.safety.separation = SeparationKind::kContinuous;
  const std::vector<Violation> continuous = Check(fleet, zeta, {}, spec);
  ASSERT_EQ(continuous.size(), 2u) << Describe(continuous);
  EXPECT_EQ(continuous[0].constraint, "min_separation[0,1]@3");
  EXPECT_NEAR(continuous[0].value, 16.0 - 4.0, 1e-9);
  EXPECT_EQ(continuous[1].constraint, "min_separation[0,1]@4");
  EXPECT_NEAR(continuous[1].value, 16.0 - (2.6 * 2.6 + 4.0), 1e-9);
}

TEST_F(CheckTrajectoryTest, TerminalSeparation) {
  const Fleet fleet = test::MakePaperFleet(2);
  Eigen::VectorXd zeta(8);  // parallel, 10 m apart: above rho_min, below r = 23 m
  zeta << UnicycleState(-50, -5, 14, 0), UnicycleState(-50, 5, 14, 0);
  const std::vector<Violation> v = Check(fleet, zeta, {}, PaperSpec());
  ASSERT_EQ(v.size(), 1u) << Describe(v);
  EXPECT_EQ(v[0].constraint, "terminal_separation[0,1]@35");
  EXPECT_EQ(v[0].kind, "terminal_separation");
  EXPECT_EQ(v[0].vehicles, (std::vector<int>{0, 1}));
  EXPECT_EQ(v[0].step, 35);
  EXPECT_NEAR(v[0].value, 23.0 * 23.0 - 100.0, 1e-9);
}

TEST_F(CheckTrajectoryTest, TerminalRegion) {
  const Fleet fleet = test::MakePaperFleet(2);
  Eigen::VectorXd zeta(8);  // vehicle 0 ends at (198, 0), vehicle 1 at (0, 148)
  zeta << UnicycleState(100, 0, 14, 0), UnicycleState(0, 50, 14, kPi / 2);
  const std::vector<Violation> v = Check(fleet, zeta, {}, PaperSpec());
  ASSERT_EQ(v.size(), 1u) << Describe(v);
  EXPECT_EQ(v[0].constraint, "terminal_region[0]@35");
  EXPECT_EQ(v[0].kind, "terminal_region");
  EXPECT_EQ(v[0].vehicles, std::vector<int>{0});
  EXPECT_EQ(v[0].step, 35);
  EXPECT_NEAR(v[0].value, 198.0 * 198.0 - 150.0 * 150.0, 1e-6);
}

// Vehicle 0 at 15.9 m/s accelerates for two steps and brakes for two: 16.1 m/s at k = 2 only.
// Vehicle 1 starts at 12.9 m/s and accelerates once: below v_min at k = 0 only (the checker
// includes z(0)).
TEST_F(CheckTrajectoryTest, SpeedBoundsAtSingleSteps) {
  const Fleet fleet = test::MakePaperFleet(2);
  Eigen::VectorXd zeta(8);
  zeta << UnicycleState(-50, -30, 15.9, 0), UnicycleState(-50, 30, 12.9, 0);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(fleet.total_control_dim(35));
  u(0) = u(2) = 0.5;
  u(4) = u(6) = -0.5;
  u(fleet.control_offset(1, 35)) = 0.5;
  const std::vector<Violation> v = Check(fleet, zeta, u, PaperSpec());
  ASSERT_EQ(v.size(), 2u) << Describe(v);
  std::set<std::tuple<std::string, std::vector<int>, int>> found;
  for (const Violation& x : v) {
    found.insert({x.kind, x.vehicles, x.step});
    EXPECT_NEAR(x.value, 0.1, 1e-9) << x.constraint;
  }
  EXPECT_EQ(found, (std::set<std::tuple<std::string, std::vector<int>, int>>{
                       {"speed_max", {0}, 2}, {"speed_min", {1}, 0}}));
}

// State bounds hold over the whole horizon, k = 0..N, also beyond N_Delta.
TEST_F(CheckTrajectoryTest, SpeedBoundBeyondSampleTime) {
  const Fleet fleet = test::MakePaperFleet(1);
  const TimeGrid grid(14.0, 70, 7.0);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(140);
  u(2 * 50) = 0.5;  // v(51..70) = 16.1
  FleetTrajectory t(fleet, grid);
  t.Compute(UnicycleState(0, 0, 16.0, 0), u);
  const std::vector<Violation> v = CheckTrajectory(t, PaperSpec());
  ASSERT_EQ(v.size(), 20u) << Describe(v);
  for (int k = 51; k <= 70; ++k) {
    EXPECT_EQ(v[k - 51].constraint, "speed_max[0]@" + std::to_string(k));
  }
}

// With the holding circle of radius 100 m, vehicles 2 and 3 (at |(10 + 2.8 k, 30)|) leave it
// from k = 31 (|(96.8, 30)| = 101.3 m) on; vehicles 0 and 1 never do.
TEST_F(CheckTrajectoryTest, HoldingPattern) {
  const Fleet fleet = test::MakePaperFleet();
  ProblemSpec spec = PaperSpec();
  spec.holding_pattern = HoldingPattern{Eigen::Vector2d::Zero(), 100.0};
  const std::vector<Violation> v = Check(fleet, SquareFormation(), {}, spec);
  std::set<std::pair<int, int>> found;
  for (const Violation& x : v) {
    EXPECT_EQ(x.kind, "holding_pattern") << x.constraint;
    ASSERT_EQ(x.vehicles.size(), 1u);
    found.insert({x.vehicles[0], x.step});
    const double px = (x.vehicles[0] < 2 ? -50.0 : 10.0) + 2.8 * x.step;
    EXPECT_NEAR(x.value, px * px + 900.0 - 10000.0, 1e-6) << x.constraint;
  }
  std::set<std::pair<int, int>> expected;
  for (int i : {2, 3}) {
    for (int k = 31; k <= 35; ++k) expected.insert({i, k});
  }
  EXPECT_EQ(found, expected);
}

TEST_F(CheckTrajectoryTest, ToleranceIsApplied) {
  const Fleet fleet = test::MakePaperFleet(2);
  Eigen::VectorXd zeta(8);  // 22.99 m apart at the end: 0.46 m^2 short of r^2
  zeta << UnicycleState(-50, 0, 14, 0), UnicycleState(-50, 22.99, 14, 0);
  FleetTrajectory t(fleet, grid_);
  t.Compute(zeta, Eigen::VectorXd::Zero(140));
  EXPECT_EQ(CheckTrajectory(t, PaperSpec()).size(), 1u);
  EXPECT_TRUE(CheckTrajectory(t, PaperSpec(), 0.5).empty());
}

}  // namespace
}  // namespace fleetrhc
