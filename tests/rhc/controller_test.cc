// The controller of Algorithm 2.1: plans re-verified by the independent checker, faults
// that engage the fallback chain, recovery, and the last-resort manoeuvre.
#include "fleetrhc/rhc/controller.h"

#include <gtest/gtest.h>

#include "fleetrhc/io/scenario.h"
#include "fleetrhc/problem/separation.h"
#include "rhc/formation.h"
#include "test_util.h"

namespace fleetrhc {
namespace {

using test::FormationSpec;

TimeGrid Rk4Grid() {
  TimeGrid grid(14.0, 70, 7.0);
  grid.set_integrator(Integrator::kRk4);
  return grid;
}

Eigen::VectorXd FourDronesInside() { return test::FourDrones(-120.0); }

// The checker of the problem layer, independent of the controller's OCP assembly: every
// constraint of (15)-(18) on a fresh rollout of the plan.
std::vector<Violation> IndependentCheck(const Fleet& fleet, const TimeGrid& grid,
                                        const ProblemSpec& spec, const Eigen::VectorXd& zeta,
                                        const Eigen::VectorXd& plan) {
  RolloutOptions options;
  options.control_sensitivities = false;
  FleetTrajectory t(fleet, grid, options);
  t.Compute(zeta, plan);
  return CheckTrajectory(t, spec, 1e-6);
}

TEST(ControllerTest, SolvesAFeasiblePlanThatLowersTheCost) {
  const Fleet fleet = test::MakePaperFleet(4);
  const TimeGrid grid = Rk4Grid();
  const ProblemSpec spec = FormationSpec();
  RhcController controller(fleet, grid, spec);
  const Eigen::VectorXd zeta = FourDronesInside();
  const Eigen::VectorXd straight = Eigen::VectorXd::Zero(fleet.total_control_dim(grid.steps()));
  Eigen::VectorXd plan;
  const StepReport r = controller.Step(zeta, {0, 1, 2, 3}, straight, {}, &plan);
  EXPECT_EQ(r.source, PlanSource::kSolve) << r.cause;
  EXPECT_FALSE(r.fallback);
  EXPECT_TRUE(r.feasible);
  EXPECT_TRUE(IndependentCheck(fleet, grid, spec, zeta, plan).empty());
  OcpProblem ocp(fleet, grid, spec, {0, 1, 2, 3}, OcpObjective::kCost);
  ocp.SetInitialState(zeta);
  ocp.SetObstacleControls(straight);
  EXPECT_LT(ocp.Cost(plan), 0.5 * ocp.Cost(straight));
  EXPECT_NEAR(r.cost, ocp.Cost(plan), 1e-9 * ocp.Cost(plan));
  EXPECT_GE(r.predicted_min_distance, spec.safety.rho_min);
  EXPECT_GE(r.predicted_terminal_distance, spec.safety.r - 1e-6);
}

// A failed or timed-out solve engages fallback (a), whose plan is feasible (the fleet is in
// I(r) and r = 26 m is certified), and the next step solves normally again.
TEST(ControllerTest, InjectedFaultsFallBackToPhi3AndRecover) {
  const Fleet fleet = test::MakePaperFleet(4);
  const TimeGrid grid = Rk4Grid();
  const ProblemSpec spec = FormationSpec();
  const Eigen::VectorXd zeta = FourDronesInside();
  const Eigen::VectorXd straight = Eigen::VectorXd::Zero(fleet.total_control_dim(grid.steps()));
  for (const InjectedFault fault : {InjectedFault::kFail, InjectedFault::kTimeout}) {
    SCOPED_TRACE(ToString(fault));
    RhcController controller(fleet, grid, spec);
    Eigen::VectorXd plan;
    StepRequest request;
    request.fault = fault;
    const StepReport failed = controller.Step(zeta, {0, 1, 2, 3}, straight, request, &plan);
    EXPECT_TRUE(failed.solver_failed);
    EXPECT_TRUE(failed.fallback);
    EXPECT_EQ(failed.source, PlanSource::kPhi3) << failed.cause;
    EXPECT_NE(failed.cause.find("injected " + ToString(fault)), std::string::npos) << failed.cause;
    EXPECT_NE(failed.cause.find("fallback (a)"), std::string::npos) << failed.cause;
    EXPECT_TRUE(failed.feasible);
    EXPECT_TRUE(IndependentCheck(fleet, grid, spec, zeta, plan).empty());
    if (fault == InjectedFault::kTimeout) {
      EXPECT_EQ(failed.solver_status, SolverStatus::kTimeLimit);
    }
    // Recovery: the next step from the state the plan reaches at Delta solves normally.
    RolloutOptions options;
    options.control_sensitivities = false;
    FleetTrajectory t(fleet, grid, options);
    t.Compute(zeta, plan);
    Eigen::VectorXd next(16);
    for (int i = 0; i < 4; ++i) next.segment(4 * i, 4) = t.State(i, grid.sample_steps());
    Eigen::VectorXd plan2;
    const StepReport ok = controller.Step(next, {0, 1, 2, 3}, straight, {}, &plan2);
    EXPECT_EQ(ok.source, PlanSource::kSolve) << ok.cause;
    EXPECT_FALSE(ok.fallback);
    EXPECT_TRUE(IndependentCheck(fleet, grid, spec, next, plan2).empty());
  }
}

// Where nothing satisfies (17)-(18) (an S too small for r), the chain ends at (b) or (c) with
// its cause; the emergency manoeuvre keeps a pair in S that the previous plan would fly
// out of, and separates a head-on pair that straight flight would collide.
TEST(ControllerTest, LastResortsWhenNoPlanIsFeasible) {
  const Fleet fleet = test::MakePaperFleet(2);
  const TimeGrid grid(7.0, 35, 7.0);
  ProblemSpec spec = FormationSpec();
  spec.cost.type = CostType::kFuel;
  spec.safety.terminal_set.radius = 20.0;  // diameter 40 m < r = 45 m: (17)-(18) infeasible
  spec.safety.r = 45.0;
  ControllerOptions options;
  options.phi3.max_combinations = 2000;
  const Eigen::VectorXd straight = Eigen::VectorXd::Zero(fleet.total_control_dim(grid.steps()));
  {  // Parallel, 10 m apart: the previous plan (straight on) keeps 10 m but leaves S by
     // 78 m; constant turns keep them as safe and nearer S: fallback (c), not (b).
    RhcController controller(fleet, grid, spec, options);
    Eigen::VectorXd zeta(8);
    zeta << test::UnicycleState(0.0, 0.0, 14.0, 0.0), test::UnicycleState(0.0, 10.0, 14.0, 0.0);
    Eigen::VectorXd plan;
    const StepReport r = controller.Step(zeta, {0, 1}, straight, {}, &plan);
    EXPECT_EQ(r.source, PlanSource::kEmergency) << r.cause;
    EXPECT_TRUE(r.fallback);
    EXPECT_FALSE(r.feasible);
    EXPECT_FALSE(r.violations.empty());
    EXPECT_NE(r.cause.find("fallback (c): previous plan keeps 10 m outside the state bounds or S"),
              std::string::npos) << r.cause;
    EXPECT_GE(r.predicted_min_distance, spec.safety.rho_min);
    RolloutOptions ro;
    ro.control_sensitivities = false;
    FleetTrajectory t(fleet, grid, ro), s(fleet, grid, ro);
    t.Compute(zeta, plan);
    s.Compute(zeta, straight);
    const int last = grid.sample_steps();
    for (int i = 0; i < 2; ++i) {
      const double planned = std::hypot(t.Position(i, last, 0), t.Position(i, last, 1));
      const double tail = std::hypot(s.Position(i, last, 0), s.Position(i, last, 1));
      EXPECT_LT(planned, tail - 20.0) << i;
    }
  }
  {  // Head-on, 60 m apart at 14 m/s: straight on they meet at 2.1 s: fallback (c).
    RhcController controller(fleet, grid, spec, options);
    Eigen::VectorXd zeta(8);
    zeta << test::UnicycleState(-30.0, 0.0, 14.0, 0.0), test::UnicycleState(30.0, 0.0, 14.0, M_PI);
    Eigen::VectorXd plan;
    const StepReport r = controller.Step(zeta, {0, 1}, straight, {}, &plan);
    EXPECT_EQ(r.source, PlanSource::kEmergency) << r.cause;
    EXPECT_NE(r.cause.find("fallback (c)"), std::string::npos) << r.cause;
    // Both turning away at full rate keeps them far beyond rho_min.
    EXPECT_GT(r.predicted_min_distance, 10.0);
    RolloutOptions ro;
    ro.control_sensitivities = false;
    FleetTrajectory t(fleet, grid, ro);
    t.Compute(zeta, plan);
    const SeparationSummary s = SummarizeSeparation(t, grid.sample_steps(), SeparationKind::kContinuous);
    EXPECT_NEAR(std::sqrt(s.distance_squared), r.predicted_min_distance, 1e-9);
  }
}

// A vehicle pushed below v_min (by an earlier emergency manoeuvre, or a gust) is outside
// the model's bounds: the solve and phi3 cannot start from it, and the previous plan
// (braking) would hold it there. The fallback steers it back: it accelerates.
TEST(ControllerTest, FallbackSteersAVehicleBackIntoItsSpeedBounds) {
  const Fleet fleet = test::MakePaperFleet(2);
  const TimeGrid grid(7.0, 35, 7.0);
  const ProblemSpec spec = FormationSpec();
  RhcController controller(fleet, grid, spec, {});
  Eigen::VectorXd zeta(8);
  zeta << test::UnicycleState(100.0, 0.0, 12.0, M_PI / 2.0),
      test::UnicycleState(-100.0, 0.0, 14.0, -M_PI / 2.0);
  Eigen::VectorXd braking = Eigen::VectorXd::Zero(fleet.total_control_dim(grid.steps()));
  for (int k = 0; k < grid.steps(); ++k) braking(2 * k) = -0.5;  // vehicle 0's acceleration
  StepRequest fail;
  fail.fault = InjectedFault::kFail;
  Eigen::VectorXd plan;
  // Seed the previous plan with the braking one: a first step whose plan is then replaced.
  controller.Step(zeta, {0, 1}, braking, fail, &plan);
  const StepReport r = controller.Step(zeta, {0, 1}, braking, fail, &plan);
  EXPECT_TRUE(r.fallback);
  EXPECT_GT(plan(0), 0.0) << ToString(r.source) << ": " << r.cause;  // speeds up
  EXPECT_GE(r.predicted_min_distance, spec.safety.rho_min);
}

// The soak day's limit cycle: a drone just below v_min (12.69 m/s, v_min = 13) whose only
// emergency options were a whole horizon of full acceleration (16.19 m/s at Delta, above
// v_max = 16) or none, and back. The fallback now ends each step inside the speed bounds.
TEST(ControllerTest, FallbackBringsASpeedBackWithoutOvershootingTheOtherBound) {
  const Fleet fleet = test::MakePaperFleet(2);
  const TimeGrid grid(7.0, 35, 7.0);
  const ProblemSpec spec = FormationSpec();
  for (const double v0 : {12.69, 16.19}) {
    RhcController controller(fleet, grid, spec, {});
    Eigen::VectorXd zeta(8);
    zeta << test::UnicycleState(100.0, 0.0, v0, M_PI / 2.0),
        test::UnicycleState(-100.0, 0.0, 14.0, -M_PI / 2.0);
    const Eigen::VectorXd straight = Eigen::VectorXd::Zero(fleet.total_control_dim(grid.steps()));
    StepRequest fail;
    fail.fault = InjectedFault::kFail;
    Eigen::VectorXd plan;
    const StepReport r = controller.Step(zeta, {0, 1}, straight, fail, &plan);
    EXPECT_TRUE(r.fallback);
    // Vehicle 0's speed along the plan (forward Euler, v_{k+1} = v_k + sigma a_k).
    double v = v0;
    for (int k = 0; k < grid.sample_steps(); ++k) v += grid.step() * plan(2 * k);
    EXPECT_GE(v, 13.0) << "v0 = " << v0 << ", " << ToString(r.source) << ": " << r.cause;
    EXPECT_LE(v, 16.0) << "v0 = " << v0 << ", " << ToString(r.source) << ": " << r.cause;
    EXPECT_GE(r.predicted_min_distance, spec.safety.rho_min);
  }
}

// The budgets bound a step: with the primary solve timed out, the fallback chain of 16
// drones stays within its budget (without one it took 7.6 s here).
TEST(ControllerTest, FallbackBudgetBoundsTheStep) {
  HoldingScenarioOptions o;
  o.vehicles = 16;
  o.joins = 0;
  o.duration = 7.0;
  const ScenarioFile file = ParseScenario(GenerateHoldingScenario(o), "<generated>");
  const Config& c = file.config;
  ControllerOptions options;
  options.time_budget_s = 0.05;
  options.fallback_budget_s = 0.3;
  RhcController controller(*c.fleet, c.grid, c.problem, options);
  Eigen::VectorXd zeta(c.fleet->total_state_dim());
  std::vector<int> all;
  for (int i = 0; i < c.fleet->size(); ++i) {
    zeta.segment(c.fleet->state_offset(i), 4) = file.scenario.vehicles[i].initial_state;
    all.push_back(i);
  }
  const Eigen::VectorXd straight = Eigen::VectorXd::Zero(c.fleet->total_control_dim(c.grid.steps()));
  StepRequest request;
  request.fault = InjectedFault::kTimeout;
  Eigen::VectorXd plan;
  const StepReport r = controller.Step(zeta, all, straight, request, &plan);
  EXPECT_TRUE(r.fallback);
  EXPECT_LT(r.total_time_s, 2.0) << r.cause;
  EXPECT_EQ(plan.size(), straight.size());
}

}  // namespace
}  // namespace fleetrhc
