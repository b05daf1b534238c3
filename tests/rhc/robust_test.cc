// The robust certificate (docs/robust.md) by simulation: a plan made from measured states
// with PlanningSpec keeps the true fleet rho_min apart over [0, Delta] and brings it back
// into I(r) at Delta, whatever the disturbances inside the bound.
#include <cmath>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "fleetrhc/problem/fleet_problem.h"
#include "fleetrhc/rhc/plant.h"
#include "fleetrhc/safety/initial_state_sampler.h"
#include "fleetrhc/safety/phi3.h"
#include "test_util.h"

namespace fleetrhc {
namespace {

struct Outcome {
  double min_distance = 0.0;              // m, the true trajectory over [0, Delta]
  double terminal_separation = INFINITY;  // m, the true states at Delta
  double terminal_radius = 0.0;           // m, the farthest from S's centre at Delta
  bool InIr(double rho_min, double r) const {
    return min_distance >= rho_min && terminal_separation >= r && terminal_radius <= 150.0;
  }
};

// Flies `controls` for Delta from the true state `zeta` on the RK4 plant, each vehicle i
// drifting at the constant gust `gusts.col(i)`: the gust enters only the position's velocity,
// so the true position is the undisturbed one plus gust * t.
Outcome Fly(const Fleet& fleet, const TimeGrid& grid, const Eigen::VectorXd& zeta,
            const Eigen::VectorXd& controls, const Eigen::MatrixXd& gusts, double rho_min) {
  Plant plant(fleet, zeta, grid.step(), 10, Disturbances{});
  SafetyMonitor monitor(fleet, rho_min);
  const std::vector<bool> all(fleet.size(), true);
  auto drifted = [&](double t, const Eigen::VectorXd& x) {
    Eigen::VectorXd y = x;
    for (int i = 0; i < fleet.size(); ++i) fleet.SetPositionOf(i, fleet.PositionOf(x, i) + t * gusts.col(i), &y);
    return y;
  };
  monitor.Observe(0.0, zeta, all);
  Eigen::VectorXd inputs(fleet.total_control_dim(1));
  const int N = grid.steps();
  for (int j = 0; j < grid.sample_steps(); ++j) {
    for (int i = 0; i < fleet.size(); ++i) {
      const int m = fleet.input_dim(i);
      inputs.segment(fleet.control_offset(i, 1), m) = controls.segment(fleet.control_offset(i, N) + j * m, m);
    }
    plant.Advance(inputs, [&](double t, const Eigen::VectorXd& x) { monitor.Observe(t, drifted(t, x), all); });
  }
  Outcome o;
  o.min_distance = monitor.min_distance();
  const Eigen::VectorXd x = drifted(grid.sample_time(), plant.state());
  for (int i = 0; i < fleet.size(); ++i) {
    o.terminal_radius = std::max(o.terminal_radius, fleet.PositionOf(x, i).norm());
    for (int j = i + 1; j < fleet.size(); ++j) {
      o.terminal_separation =
          std::min(o.terminal_separation, (fleet.PositionOf(x, i) - fleet.PositionOf(x, j)).norm());
    }
  }
  return o;
}

// Unit vectors from each vehicle to its nearest neighbour (columns).
Eigen::MatrixXd TowardNearest(const Fleet& fleet, const Eigen::VectorXd& zeta) {
  Eigen::MatrixXd u(fleet.position_dim(), fleet.size());
  for (int i = 0; i < fleet.size(); ++i) {
    double best = INFINITY;
    for (int j = 0; j < fleet.size(); ++j) {
      const Eigen::VectorXd d = fleet.PositionOf(zeta, j) - fleet.PositionOf(zeta, i);
      if (j != i && d.norm() < best) {
        best = d.norm();
        u.col(i) = d / d.norm();
      }
    }
  }
  return u;
}

// Adversarial disturbances at the bound: each measurement eta off the truth and each gust g
// constant, pointed (mode 0) so that pairs look farther apart than they are and then close
// in, or (mode 1) so that the fleet looks farther inside S than it is and then drifts out.
// The robust plan keeps the truth in I(r) in every trial; plans with half the margins, or
// none, do not.
TEST(RobustCertificateTest, PlansFromMeasuredStatesKeepTheTrueFleetInIr) {
  const Fleet fleet = test::MakePaperFleet(3);
  TimeGrid grid(7.0, 35, 7.0);
  grid.set_integrator(Integrator::kRk4);
  const ProblemSpec spec = test::PaperSafetySpec(30.0, SeparationKind::kContinuous);
  // Large on purpose, so the margins matter: e = 1 + 0.3 * 7 + 0.05 = 3.15 m.
  const DisturbanceBound bound{1.0, 0.3, 0.05};
  auto planner = [&](const DisturbanceBound& assumed) {
    ProblemSpec s = spec;
    s.safety.disturbance = assumed;
    return std::make_unique<Phi3Solver>(fleet, grid, PlanningSpec(s, 7.0));
  };
  struct Planner {
    std::unique_ptr<Phi3Solver> solver;
    double e;
    int failures = 0, flown = 0;
  };
  std::vector<Planner> planners;
  planners.push_back({planner(bound), bound.Deviation(7.0)});
  const DisturbanceBound half{0.5 * bound.position_error, 0.5 * bound.gust, 0.5 * bound.model_error};
  planners.push_back({planner(half), half.Deviation(7.0)});
  planners.push_back({planner(DisturbanceBound{}), 0.0});
  // True initial states: I(r) itself; its sampler puts pairs at every distance from r up.
  const InitialStateSampler sampler(fleet, spec, spec.safety.r, 3);
  for (uint64_t k = 0; k < 8; ++k) {
    Eigen::VectorXd zeta;
    ASSERT_TRUE(sampler.Sample(k, &zeta));
    for (int mode = 0; mode < 2; ++mode) {
      Eigen::MatrixXd toward(2, 3);  // where the truth goes relative to what is measured
      if (mode == 0) {
        toward = TowardNearest(fleet, zeta);
      } else {
        for (int i = 0; i < 3; ++i) toward.col(i) = fleet.PositionOf(zeta, i).normalized();
      }
      Eigen::VectorXd measured = zeta;
      for (int i = 0; i < 3; ++i) {
        fleet.SetPositionOf(i, fleet.PositionOf(zeta, i) - bound.position_error * toward.col(i), &measured);
      }
      const Eigen::MatrixXd gusts = bound.gust * toward;
      for (size_t p = 0; p < planners.size(); ++p) {
        Planner& plan = planners[p];
        const Phi3Result result = plan.solver->Solve(measured, spec.safety.r + 2.0 * plan.e);
        // Each planner vouches only for measured states where it keeps rho_min + 2e.
        if (result.status != Phi3Status::kOptimal ||
            result.phi3 < std::pow(spec.safety.rho_min + 2.0 * plan.e, 2)) {
          continue;
        }
        ++plan.flown;
        const Outcome o = Fly(fleet, grid, zeta, result.controls, gusts, spec.safety.rho_min);
        if (!o.InIr(spec.safety.rho_min, spec.safety.r)) ++plan.failures;
        if (p == 0) {
          EXPECT_GE(o.min_distance, spec.safety.rho_min) << "trial " << k << " mode " << mode;
          EXPECT_GE(o.terminal_separation, spec.safety.r) << "trial " << k << " mode " << mode;
          EXPECT_LE(o.terminal_radius, 150.0) << "trial " << k << " mode " << mode;
        }
      }
    }
  }
  EXPECT_GE(planners[0].flown, 12) << "the check must not be vacuous";
  EXPECT_EQ(planners[0].failures, 0);
  // The margins are what keeps the truth in I(r): half of them, or none, are not enough.
  EXPECT_GT(planners[1].failures, 0) << "of " << planners[1].flown;
  EXPECT_GT(planners[2].failures, 0) << "of " << planners[2].flown;
}

// A spec with a bound is solved as its planning spec, from measured states: outside S by up to
// eta and pairs up to 2 eta closer than r. The nominal problem refuses those states.
TEST(RobustCertificateTest, ASpecWithABoundIsSolvedAsItsPlanningSpecFromMeasuredStates) {
  const Fleet fleet = test::MakePaperFleet(3);
  TimeGrid grid(7.0, 35, 7.0);
  grid.set_integrator(Integrator::kRk4);
  const ProblemSpec nominal = test::PaperSafetySpec(30.0, SeparationKind::kContinuous);
  ProblemSpec robust = nominal;
  robust.safety.disturbance = DisturbanceBound{1.0, 0.1, 0.05};  // e = 1.75 m
  // Vehicle 0 is 0.5 m outside S; vehicles 1 and 2 are 29 m apart (>= r - 2 eta = 28 m).
  Eigen::VectorXd zeta(12);
  zeta << test::UnicycleState(150.5, 0.0, 14.0, M_PI / 2), test::UnicycleState(0.0, 0.0, 14.0, 0.0),
      test::UnicycleState(0.0, 29.0, 14.0, M_PI);
  const Phi3Result from_spec = Phi3Solver(fleet, grid, robust).Solve(zeta);
  const Phi3Result from_planning = Phi3Solver(fleet, grid, PlanningSpec(robust, 7.0)).Solve(zeta);
  ASSERT_NE(from_spec.status, Phi3Status::kFailed) << from_spec.message;
  EXPECT_EQ(from_spec.status, from_planning.status);
  EXPECT_EQ(from_spec.phi3, from_planning.phi3);
  EXPECT_NEAR(from_spec.r, 30.0 + 2.0 * 1.75, 1e-12);  // the planned r + 2e
  const Phi3Result refused = Phi3Solver(fleet, grid, nominal).Solve(zeta);
  EXPECT_EQ(refused.status, Phi3Status::kFailed);
  EXPECT_TRUE(test::Contains(refused.message, "vehicle 0 is 150.5 m from the centre of S"));
}

}  // namespace
}  // namespace fleetrhc
