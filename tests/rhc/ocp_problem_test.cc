// OCP 2.1 for the commanded vehicles: gradients against central differences, obstacles as
// fixed controls, the functions kept, the margin, and the independent check.
#include "fleetrhc/rhc/ocp_problem.h"

#include <gtest/gtest.h>

#include <random>

#include "fleetrhc/models/builtin_models.h"
#include "fleetrhc/safety/phi3_problem.h"
#include "fleetrhc/testing/gradient_check.h"
#include "rhc/formation.h"
#include "test_util.h"

namespace fleetrhc {
namespace {

using test::FormationSpec;

// Three drones on the 100 m circle and a fourth outside S (an obstacle).
Eigen::VectorXd FourDrones() { return test::FourDrones(-190.0); }

class OcpProblemTest : public ::testing::TestWithParam<Integrator> {};

// Every objective and constraint gradient (restricted to the commanded controls, in the
// solver's scaled variables) against central differences of the values, for both
// objectives, with an obstacle.
TEST_P(OcpProblemTest, GradientsMatchFiniteDifferences) {
  const Fleet fleet = test::MakePaperFleet(4);
  TimeGrid grid(14.0, 70, 7.0);
  grid.set_integrator(GetParam());
  std::mt19937 rng(3);
  const Eigen::VectorXd u = test::RandomControls(fleet, grid.steps(), &rng);
  for (const OcpObjective objective : {OcpObjective::kCost, OcpObjective::kMaxSeparation}) {
    OcpProblem p(fleet, grid, FormationSpec(), {0, 1, 2}, objective, 0.5);
    p.SetInitialState(FourDrones());
    p.SetObstacleControls(u);
    p.SetCostScale(1e-9);
    const Eigen::VectorXd scaling = p.LeverageScaling(u);
    EXPECT_GT(scaling.maxCoeff(), 10.0 * scaling.minCoeff());  // early inputs weigh more
    p.SetVariableScaling(scaling);
    const Eigen::VectorXd x = p.Restrict(u);
    EXPECT_LT((p.Expand(x) - u).norm(), 1e-12 * u.norm());
    Eigen::VectorXd f(p.NumObjectives()), g(p.NumConstraints());
    ASSERT_TRUE(p.Evaluate(x, true, &f, &g));
    const int n = p.NumVariables();
    Eigen::MatrixXd jf(p.NumObjectives(), n), jg(p.NumConstraints(), n);
    for (int j = 0; j < p.NumObjectives(); ++j) {
      Eigen::VectorXd row(n);
      p.ObjectiveGradient(j, row);
      jf.row(j) = row.transpose();
      // The sparse path agrees with the dense one on the support.
      std::vector<int> support;
      p.ObjectiveSupport(j, &support);
      std::vector<double> values(support.size());
      p.ObjectiveGradientOnSupport(j, values.data());
      for (size_t s = 0; s < support.size(); ++s) EXPECT_EQ(values[s], row(support[s]));
    }
    for (int k = 0; k < p.NumConstraints(); ++k) {
      Eigen::VectorXd row(n);
      p.ConstraintGradient(k, row);
      jg.row(k) = row.transpose();
    }
    OcpProblem q(fleet, grid, FormationSpec(), {0, 1, 2}, objective, 0.5);
    q.SetInitialState(FourDrones());
    q.SetObstacleControls(u);
    q.SetCostScale(1e-9);
    q.SetVariableScaling(scaling);
    auto values = [&](bool objectives) {
      return [&, objectives](const Eigen::VectorXd& y, Eigen::VectorXd* out) {
        Eigen::VectorXd fo(q.NumObjectives()), go(q.NumConstraints());
        q.Evaluate(y, false, &fo, &go);
        *out = objectives ? fo : go;
      };
    };
    const GradientCheckResult rf = CheckJacobian(values(true), x, jf, test::ControlCheckOptions());
    EXPECT_TRUE(rf.ok) << "objectives: " << rf.Report();
    const GradientCheckResult rg = CheckJacobian(values(false), x, jg, test::ControlCheckOptions());
    EXPECT_TRUE(rg.ok) << "constraints: " << rg.Report();
  }
}

INSTANTIATE_TEST_SUITE_P(Integrators, OcpProblemTest,
                         ::testing::Values(Integrator::kEuler, Integrator::kRk4));

TEST(OcpProblemStructureTest, ObstaclesAreFixedAndOnlyTheirPairsWithMembersAreKept) {
  const Fleet fleet = test::MakePaperFleet(4);
  const TimeGrid grid(7.0, 35, 7.0);
  std::mt19937 rng(4);
  const Eigen::VectorXd u = test::RandomControls(fleet, grid.steps(), &rng);
  OcpProblem p(fleet, grid, FormationSpec(), {0, 1, 2}, OcpObjective::kCost);
  p.SetInitialState(FourDrones());
  p.SetObstacleControls(u);
  EXPECT_EQ(p.NumVariables(), 3 * 35 * 2);
  EXPECT_EQ(p.NumPairs(), 6);  // all 6 pairs involve a commanded drone
  // Expand keeps the obstacle's predicted controls and round-trips the commanded ones.
  const Eigen::VectorXd x = Eigen::VectorXd::Constant(p.NumVariables(), 0.1);
  const Eigen::VectorXd full = p.Expand(x);
  EXPECT_EQ(full.segment(fleet.control_offset(3, 35), 70), u.segment(fleet.control_offset(3, 35), 70));
  EXPECT_EQ(p.Restrict(full), x);
  // The obstacle is outside S: no constraint of its own (terminal set, speed) is in the
  // problem, so the check of a straight, slow plan reports none of its.
  for (const Violation& v : p.Check(full, 1e-9)) {
    EXPECT_FALSE(v.vehicles.size() == 1 && v.vehicles[0] == 3) << v.constraint;
  }
  // Without obstacles, the problem is the whole fleet's: 4 x 3 / 2 pairs.
  OcpProblem all(fleet, grid, FormationSpec(), {0, 1, 2, 3}, OcpObjective::kCost);
  EXPECT_EQ(all.NumPairs(), 6);
  OcpProblem two(fleet, grid, FormationSpec(), {0, 1}, OcpObjective::kCost);
  EXPECT_EQ(two.NumPairs(), 5);  // (2, 3) involves no commanded drone
}

// The margin tightens the solver's (16)-(17) by exactly margin, and Check stays nominal.
TEST(OcpProblemStructureTest, MarginTightensTheSolverButNotTheCheck) {
  const Fleet fleet = test::MakePaperFleet(2);
  const TimeGrid grid(7.0, 35, 7.0);
  ProblemSpec spec = FormationSpec();
  Eigen::VectorXd zeta(8);
  // Side by side 30 m apart, flying straight north: every distance is 30 m.
  zeta << test::UnicycleState(0.0, 0.0, 14.0, M_PI / 2), test::UnicycleState(30.0, 0.0, 14.0, M_PI / 2);
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(fleet.total_control_dim(35));
  for (double margin : {0.0, 2.0}) {
    OcpProblem p(fleet, grid, spec, {0, 1}, OcpObjective::kCost, margin);
    p.SetInitialState(zeta);
    p.SetObstacleControls(u);
    Eigen::VectorXd f(p.NumObjectives()), g(p.NumConstraints());
    ASSERT_TRUE(p.Evaluate(u, false, &f, &g));
    double terminal = -INFINITY, separation = -INFINITY;
    for (int k = 0; k < p.NumConstraints(); ++k) {
      const std::string name = p.ConstraintName(k);
      if (name.rfind("terminal_separation", 0) == 0) terminal = std::max(terminal, g(k));
      if (name.rfind("min_separation", 0) == 0) separation = std::max(separation, g(k));
    }
    EXPECT_NEAR(terminal, std::pow(26.0 + margin, 2) - 900.0, 1e-9);
    EXPECT_NEAR(separation, std::pow(4.0 + margin, 2) - 900.0, 1e-9);
    EXPECT_TRUE(p.Check(u, 1e-9).empty());
    EXPECT_NEAR(p.SeparationsOf(u).min_distance, 30.0, 1e-9);
  }
}

// With commanded {1, 3} of 4 drones at distinct distances, each kept terminal pair carries
// (r + margin)^2 - d^2 of its own pair, and the pair of two obstacles (0, 2) is dropped.
TEST(OcpProblemStructureTest, TightenedTerminalPairsMatchTheirPairs) {
  const Fleet fleet = test::MakePaperFleet(4);
  const TimeGrid grid(7.0, 35, 7.0);
  Eigen::VectorXd zeta(16);
  const double x[4] = {0.0, 31.0, 75.0, 140.0};  // all flying north at the same speed
  for (int i = 0; i < 4; ++i) zeta.segment(4 * i, 4) = test::UnicycleState(x[i], -50.0, 14.0, M_PI / 2);
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(fleet.total_control_dim(35));
  OcpProblem p(fleet, grid, FormationSpec(), {1, 3}, OcpObjective::kCost, 1.5);
  p.SetPairFilter(false);  // (0, 3), 140 m apart, cannot come within 27.5 m: keep it anyway
  p.SetInitialState(zeta);
  p.SetObstacleControls(u);
  Eigen::VectorXd f(p.NumObjectives()), g(p.NumConstraints());
  ASSERT_TRUE(p.Evaluate(p.Restrict(u), false, &f, &g));
  int terminal = 0;
  for (int k = 0; k < p.NumConstraints(); ++k) {
    const std::string name = p.ConstraintName(k);
    if (name.rfind("terminal_separation[", 0) != 0) continue;
    ++terminal;
    const int i = name[20] - '0', j = name[22] - '0';
    EXPECT_FALSE(i != 1 && i != 3 && j != 1 && j != 3) << name;
    EXPECT_NEAR(g(k), std::pow(26.0 + 1.5, 2) - std::pow(x[j] - x[i], 2), 1e-9) << name;
  }
  EXPECT_EQ(terminal, 5);
}

// phi3's problem (45) and OCP 2.1's max-separation objective with every vehicle commanded
// are the same problem, built from the same function list: at random initial states and
// controls, of both integrators and separations, the same objective pieces and constraint
// values, and the same gradients, entry for entry (the filter off: phi3 keeps every piece).
TEST(OcpProblemStructureTest, MaxSeparationWithEveryVehicleCommandedIsPhi3sProblem) {
  const Fleet fleet = test::MakePaperFleet(3);
  std::mt19937 rng(9);
  for (const Integrator integrator : {Integrator::kEuler, Integrator::kRk4}) {
    for (const SeparationKind kind : {SeparationKind::kGrid, SeparationKind::kContinuous}) {
      TimeGrid grid(7.0, 35, 7.0);
      grid.set_integrator(integrator);
      ProblemSpec spec = test::PaperSafetySpec(26.0, kind);
      Phi3Problem phi3(fleet, grid, spec);
      OcpProblem ocp(fleet, grid, spec, {0, 1, 2}, OcpObjective::kMaxSeparation);
      ocp.SetPairFilter(false);
      ASSERT_EQ(phi3.NumVariables(), ocp.NumVariables());
      ASSERT_EQ(phi3.NumObjectives(), ocp.NumObjectives());
      ASSERT_EQ(phi3.NumConstraints(), ocp.NumConstraints());
      for (int trial = 0; trial < 3; ++trial) {
        const Eigen::VectorXd zeta = test::RandomInitialState(fleet, &rng, 60.0);
        const Eigen::VectorXd u = test::RandomControls(fleet, grid.steps(), &rng);
        phi3.SetInitialState(zeta);
        ocp.SetInitialState(zeta);
        ocp.SetObstacleControls(u);
        Eigen::VectorXd f1(phi3.NumObjectives()), g1(phi3.NumConstraints());
        Eigen::VectorXd f2(ocp.NumObjectives()), g2(ocp.NumConstraints());
        ASSERT_TRUE(phi3.Evaluate(u, true, &f1, &g1));
        ASSERT_TRUE(ocp.Evaluate(ocp.Restrict(u), true, &f2, &g2));
        EXPECT_EQ(f1, f2);
        EXPECT_EQ(g1, g2);
        Eigen::VectorXd a(phi3.NumVariables()), b(ocp.NumVariables());
        for (int j = 0; j < phi3.NumObjectives(); j += 7) {
          EXPECT_EQ(phi3.ObjectiveName(j), ocp.ObjectiveName(j));
          phi3.ObjectiveGradient(j, a);
          ocp.ObjectiveGradient(j, b);
          EXPECT_LE((a - b).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + a.cwiseAbs().maxCoeff()));
        }
        for (int k = 0; k < phi3.NumConstraints(); k += 5) {
          EXPECT_EQ(phi3.ConstraintName(k), ocp.ConstraintName(k));
          phi3.ConstraintGradient(k, a);
          ocp.ConstraintGradient(k, b);
          EXPECT_LE((a - b).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + a.cwiseAbs().maxCoeff()));
        }
      }
    }
  }
}

}  // namespace
}  // namespace fleetrhc
