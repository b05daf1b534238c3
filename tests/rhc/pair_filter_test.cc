// The reachability filter of OcpProblem: it never leaves out a pair piece that some rollout
// inside the input box brings within its threshold (random and bang-bang controls over
// mixed fleets, both integrators, both separations), it is tight where the enclosure is (a
// head-on pair at full throttle), and the problem it leaves is the same problem (the max of
// (45) unchanged; the same solution of OCP 2.1).
#include <gtest/gtest.h>

#include <random>
#include <tuple>

#include "fleetrhc/optimization/minimax_solver.h"
#include "fleetrhc/problem/separation.h"
#include "fleetrhc/rhc/ocp_problem.h"
#include "rhc/formation.h"
#include "test_util.h"

namespace fleetrhc {
namespace {

// Six drones; or two each of the 2-D built-ins; or fixed-wings and 3-D double integrators.
Fleet FleetNamed(const std::string& name) {
  if (name == "drones") return test::MakePaperFleet(6);
  const std::vector<std::string> kinds =
      name == "mixed2d" ? std::vector<std::string>{"unicycle", "double_integrator_2d",
                                                   "kinematic_bicycle", "unicycle",
                                                   "double_integrator_2d", "kinematic_bicycle"}
                        : std::vector<std::string>{"fixed_wing", "double_integrator_3d",
                                                   "fixed_wing", "double_integrator_3d",
                                                   "fixed_wing"};
  std::vector<std::shared_ptr<const VehicleModel>> models;
  for (const std::string& kind : kinds) models.push_back(test::MakeBuiltinModel(kind));
  return Fleet(std::move(models));
}

// Controls of the commanded vehicles: uniform in the box, or bang-bang (a random vertex of
// the box held for 5 steps), the extremes where reach is greatest; obstacles keep theirs.
Eigen::VectorXd SampleControls(const Fleet& fleet, int steps, const std::vector<int>& commanded,
                               const Eigen::VectorXd& obstacles, bool bang_bang,
                               std::mt19937* rng) {
  Eigen::VectorXd u = obstacles;
  for (int i : commanded) {
    const VehicleModel& model = fleet.model(i);
    const int m = model.InputDim();
    Eigen::VectorXd held(m);
    for (int k = 0; k < steps; ++k) {
      if (!bang_bang || k % 5 == 0) {
        for (int c = 0; c < m; ++c) {
          const double lo = model.InputLower()(c), hi = model.InputUpper()(c);
          held(c) = bang_bang ? (test::Uniform(0.0, 1.0, rng) < 0.5 ? lo : hi)
                              : test::Uniform(lo, hi, rng);
        }
      }
      u.segment(fleet.control_offset(i, steps) + k * m, m) = held;
    }
  }
  return u;
}

using FilterCase = std::tuple<std::string, Integrator, SeparationKind>;
class PairFilterTest : public ::testing::TestWithParam<FilterCase> {};

// With thresholds 40 m wider than rho_min and r (so that many pieces come within them in a
// few hundred rollouts and many others are provably out of reach over a 300 m spread),
// every piece a rollout brings within its threshold is kept, and pieces are left out.
TEST_P(PairFilterTest, NeverDropsAPieceThatARolloutBringsWithinItsThreshold) {
  const auto& [name, integrator, kind] = GetParam();
  const Fleet fleet = FleetNamed(name);
  // RK4 cases on a horizon of 2 Delta: pieces up to N_Delta < N.
  TimeGrid grid = integrator == Integrator::kRk4 ? TimeGrid(14.0, 70, 7.0) : TimeGrid(7.0, 35, 7.0);
  grid.set_integrator(integrator);
  const int N = grid.steps(), nd = grid.sample_steps();
  ProblemSpec spec = test::FormationSpec();
  spec.safety.separation = kind;
  spec.safety.terminal_set.radius = 2000.0;
  spec.safety.terminal_set.center = Eigen::VectorXd::Zero(fleet.position_dim());
  spec.cost.center = Eigen::VectorXd::Zero(fleet.position_dim());
  const double margin = 40.0;
  const double rho = spec.safety.rho_min + margin, r = spec.safety.r + margin;
  std::vector<int> commanded;
  for (int i = 0; i < fleet.size(); i += 2) commanded.push_back(i);  // the others: obstacles

  std::mt19937 rng(11);
  int dropped_total = 0, close_total = 0, dropped_objectives = 0;
  for (int trial = 0; trial < 4; ++trial) {
    const Eigen::VectorXd zeta = test::RandomInitialState(fleet, &rng, 150.0);
    const Eigen::VectorXd obstacles = test::RandomControls(fleet, N, &rng);
    for (const OcpObjective objective : {OcpObjective::kCost, OcpObjective::kMaxSeparation}) {
      OcpProblem p(fleet, grid, spec, commanded, objective, margin);
      p.SetInitialState(zeta);
      p.SetObstacleControls(obstacles);
      const OcpProblem::FilterStats& stats = p.filter_stats();
      dropped_total += stats.separation_total - stats.separation_kept;
      if (objective == OcpObjective::kCost) {
        dropped_total += stats.terminal_total - stats.terminal_kept;
      } else {
        dropped_objectives += stats.separation_total - stats.separation_kept;
      }
      FleetTrajectory t(fleet, grid, RolloutOptions{false, false, -1});
      for (int sample = 0; sample < 200; ++sample) {
        const Eigen::VectorXd u =
            SampleControls(fleet, N, commanded, obstacles, sample % 2 == 1, &rng);
        t.Compute(zeta, u);
        double least = INFINITY;  // d^2 over the problem's pieces
        for (int i = 0; i < fleet.size(); ++i) {
          for (int j = i + 1; j < fleet.size(); ++j) {
            if (i % 2 == 1 && j % 2 == 1) continue;  // two obstacles: not in the problem
            const int pieces = kind == SeparationKind::kGrid ? nd + 1 : nd;
            for (int k = 0; k < pieces; ++k) {
              const double d2 =
                  kind == SeparationKind::kGrid
                      ? PairDistanceSquared(i, j, k).Evaluate(t, nullptr)
                      : SegmentDistanceSquared(i, j, k).Evaluate(t, nullptr);
              least = std::min(least, d2);
              if (objective == OcpObjective::kCost && d2 <= rho * rho) {
                ++close_total;
                EXPECT_TRUE(p.SeparationKept(i, j, k))
                    << name << " trial " << trial << ": pair (" << i << ", " << j << ") step "
                    << k << " comes to " << std::sqrt(d2) << " m";
              }
            }
            const double terminal = PairDistanceSquared(i, j, nd).Evaluate(t, nullptr);
            if (objective == OcpObjective::kCost && terminal <= r * r) {
              EXPECT_TRUE(p.TerminalKept(i, j)) << "(" << i << ", " << j << ")";
            }
          }
        }
        if (objective == OcpObjective::kMaxSeparation) {
          // The max of (45) over the kept pieces is the least d^2 over every piece.
          Eigen::VectorXd f(p.NumObjectives()), g(p.NumConstraints());
          ASSERT_TRUE(p.Evaluate(p.Restrict(u), false, &f, &g));
          EXPECT_DOUBLE_EQ(-f.maxCoeff(), least) << name << " trial " << trial;
        }
      }
    }
  }
  EXPECT_GT(dropped_total, 0) << "the spread fleet should have pairs out of reach";
  EXPECT_GT(dropped_objectives, 0) << "(45) should lose pieces that are never the minimum";
  EXPECT_GT(close_total, 0) << "the rollouts should bring some pairs within the thresholds";
}

INSTANTIATE_TEST_SUITE_P(
    Fleets, PairFilterTest,
    ::testing::Combine(::testing::Values("drones", "mixed2d", "mixed3d"),
                       ::testing::Values(Integrator::kEuler, Integrator::kRk4),
                       ::testing::Values(SeparationKind::kGrid, SeparationKind::kContinuous)));

// Two drones head-on along the x axis at 16 m/s. Over the input box the farthest each can
// go along x in 7 s is full throttle, straight: sum_k sigma (16 + 0.5 sigma k) = 123.9 m
// under Euler, which the enclosure attains. So the last grid piece is left out exactly when
// the pair starts more than 2 x 123.9 + 4 m apart, and the straight full-throttle rollout
// comes within rho_min when it starts less.
TEST(PairFilterExactTest, HeadOnPairAtFullThrottleIsTheEdgeOfTheFilter) {
  const Fleet fleet = test::MakePaperFleet(2);
  const TimeGrid grid(7.0, 35, 7.0);
  const int nd = grid.sample_steps();
  ProblemSpec spec = test::FormationSpec();
  spec.safety.separation = SeparationKind::kGrid;
  spec.safety.terminal_set.radius = 2000.0;
  double reach = 0.0;
  for (int k = 0; k < nd; ++k) reach += grid.step() * (16.0 + 0.5 * grid.step() * k);
  EXPECT_NEAR(reach, 123.9, 1e-9);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(fleet.total_control_dim(nd));
  for (int k = 0; k < nd; ++k) u(2 * k) = u(2 * nd + 2 * k) = 0.5;  // full throttle, no turn
  for (const double excess : {-1e-3, 1e-3}) {
    const double D = 2.0 * reach + 4.0 + excess;
    Eigen::VectorXd zeta(8);
    zeta << test::UnicycleState(-D / 2, 0.0, 16.0, 0.0),
        test::UnicycleState(D / 2, 0.0, 16.0, M_PI);
    OcpProblem p(fleet, grid, spec, {0, 1}, OcpObjective::kCost);
    p.SetInitialState(zeta);
    p.SetObstacleControls(u);
    FleetTrajectory t(fleet, grid, RolloutOptions{false, false, -1});
    t.Compute(zeta, u);
    const double last = std::sqrt(PairDistanceSquared(0, 1, nd).Evaluate(t, nullptr));
    EXPECT_NEAR(last, 4.0 + excess, 1e-6);
    EXPECT_EQ(p.SeparationKept(0, 1, nd), excess < 0.0) << "excess " << excess;
    EXPECT_TRUE(p.SeparationKept(0, 1, nd - 1) == false);  // one step earlier: 6.4 m more
    EXPECT_TRUE(p.SeparationKept(0, 1, 0) == false);
    EXPECT_TRUE(p.TerminalKept(0, 1));  // 4 m < r = 26 m: (17) can bind
  }
}

// Nine drones on a 3 x 3 grid 130 m apart, flying east: the filter leaves out most pieces, and the
// second-order Polak-He reaches the same plan with and without it, feasible by the check of
// every constraint.
TEST(PairFilterExactTest, SpreadFleetSolvesToTheSamePlan) {
  const Fleet fleet = test::MakePaperFleet(9);
  const TimeGrid grid(7.0, 35, 7.0);
  ProblemSpec spec = test::FormationSpec();
  spec.safety.terminal_set.radius = 1000.0;
  Eigen::VectorXd zeta(36);
  for (int i = 0; i < 9; ++i) {
    zeta.segment(4 * i, 4) =
        test::UnicycleState(130.0 * (i % 3 - 1), 130.0 * (i / 3 - 1), 14.0, 0.0);
  }
  std::vector<int> all(9);
  for (int i = 0; i < 9; ++i) all[i] = i;
  const Eigen::VectorXd u0 = Eigen::VectorXd::Zero(fleet.total_control_dim(35));
  std::vector<Eigen::VectorXd> plans;
  std::vector<double> costs;
  for (const bool filter : {true, false}) {
    OcpProblem p(fleet, grid, spec, all, OcpObjective::kCost);
    p.SetPairFilter(filter);
    p.SetInitialState(zeta);
    p.SetObstacleControls(u0);
    if (filter) {
      EXPECT_LT(p.filter_stats().separation_kept, p.filter_stats().separation_total / 2);
      EXPECT_LT(p.filter_stats().terminal_kept, p.filter_stats().terminal_total);
    } else {
      EXPECT_EQ(p.filter_stats().separation_kept, p.filter_stats().separation_total);
    }
    p.SetCostScale(1.0 / p.Cost(u0));  // as the controller does: |f| ~ 1 at the start
    EXPECT_TRUE(p.Check(u0, 1e-6).empty());  // straight flight is feasible: a fair start
    std::unique_ptr<MinimaxSolver> solver = MakeSolver("polak_he_gn");
    ASSERT_NE(solver, nullptr);
    const MinimaxResult result = solver->Solve(p, p.Restrict(u0));
    EXPECT_TRUE(result.status == SolverStatus::kConverged ||
                result.status == SolverStatus::kIterationLimit)
        << ToString(result.status);
    const Eigen::VectorXd plan = p.Expand(result.x);
    EXPECT_TRUE(p.Check(plan, 1e-6).empty());
    EXPECT_LT(p.Cost(plan), 0.5 * p.Cost(u0));  // the solve did something
    plans.push_back(plan);
    costs.push_back(p.Cost(plan));
  }
  EXPECT_NEAR(costs[0], costs[1], 1e-6 * std::max(1.0, costs[1]));
  EXPECT_LT((plans[0] - plans[1]).norm(), 1e-3 * std::max(1.0, plans[1].norm()));
}

}  // namespace
}  // namespace fleetrhc
