// The fleet's min-max problem shared between workspaces and threads: a workspace's results
// never depend on what another workspace of the same problem did, and solves that share one
// problem are those of solves that each build their own, bit for bit.
#include "fleetrhc/safety/fleet_minimax.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <thread>

#include "drone_problem.h"
#include "fleetrhc/optimization/polak_he.h"
#include "fleetrhc/safety/phi3.h"
#include "fleetrhc/safety/phi3_problem.h"
#include "test_util.h"

namespace fleetrhc {
namespace {

// Values and every gradient of a workspace at its last Evaluate(x, true).
struct Evaluation {
  Eigen::VectorXd f, g;
  Eigen::MatrixXd objective_gradients, constraint_gradients;
};

Evaluation Evaluate(FleetMinimaxWorkspace& w, const Eigen::VectorXd& x) {
  Evaluation e;
  e.f.resize(w.NumObjectives());
  e.g.resize(w.NumConstraints());
  EXPECT_TRUE(w.Evaluate(x, true, &e.f, &e.g));
  return e;
}

void ReadGradients(FleetMinimaxWorkspace& w, Evaluation* e) {
  e->objective_gradients.resize(w.NumVariables(), w.NumObjectives());
  e->constraint_gradients.resize(w.NumVariables(), w.NumConstraints());
  for (int j = 0; j < w.NumObjectives(); ++j) w.ObjectiveGradient(j, e->objective_gradients.col(j));
  for (int k = 0; k < w.NumConstraints(); ++k) {
    w.ConstraintGradient(k, e->constraint_gradients.col(k));
  }
}

// Two workspaces of one problem, at different initial states, obstacle controls, scalings
// and filters, evaluated in interleaved order: each gives what a problem of its own gives.
// Fails if any evaluation state (rollouts, the filter's kept pieces, the initial state)
// lived in the shared problem.
TEST(FleetMinimaxTest, WorkspacesOfOneProblemDoNotShareState) {
  const Fleet fleet = test::MakePaperFleet(4);
  const TimeGrid grid(7.0, 35, 7.0);
  const ProblemSpec spec = test::PaperSafetySpec(25.0, SeparationKind::kContinuous);
  std::mt19937 rng(5);
  for (const OcpObjective objective : {OcpObjective::kMaxSeparation, OcpObjective::kCost}) {
    const std::vector<int> commanded = {0, 2, 3};
    auto shared = FleetMinimax::Create(fleet, grid, spec, commanded, objective, 0.5);
    auto a = shared->CreateWorkspace(true);
    auto b = shared->CreateWorkspace(false);
    auto own_a = FleetMinimax::Create(fleet, grid, spec, commanded, objective, 0.5)
                     ->CreateWorkspace(true);
    auto own_b = FleetMinimax::Create(fleet, grid, spec, commanded, objective, 0.5)
                     ->CreateWorkspace(false);
    const Eigen::VectorXd zeta_a = test::RandomInitialState(fleet, &rng, 40.0);
    const Eigen::VectorXd zeta_b = test::RandomInitialState(fleet, &rng, 90.0);
    const Eigen::VectorXd u_a = test::RandomControls(fleet, grid.steps(), &rng);
    const Eigen::VectorXd u_b = test::RandomControls(fleet, grid.steps(), &rng);
    for (auto* w : {a.get(), own_a.get()}) {
      w->SetInitialState(zeta_a);
      w->SetObstacleControls(u_a);
      w->SetCostScale(1e-8);
    }
    for (auto* w : {b.get(), own_b.get()}) {
      w->SetInitialState(zeta_b);
      w->SetObstacleControls(u_b);
      w->SetCostScale(3e-9);
      w->SetVariableScaling(w->LeverageScaling(u_b));
    }
    // The filter keeps a different set of pieces in each workspace.
    ASSERT_NE(a->NumConstraints() + a->NumObjectives(), b->NumConstraints() + b->NumObjectives());
    Evaluation ea = Evaluate(*a, a->Restrict(u_a));
    Evaluation eb = Evaluate(*b, b->Restrict(u_b));  // between a's values and a's gradients
    ReadGradients(*a, &ea);
    ReadGradients(*b, &eb);
    Evaluation ref_a = Evaluate(*own_a, own_a->Restrict(u_a));
    ReadGradients(*own_a, &ref_a);
    Evaluation ref_b = Evaluate(*own_b, own_b->Restrict(u_b));
    ReadGradients(*own_b, &ref_b);
    EXPECT_EQ(ea.f, ref_a.f);
    EXPECT_EQ(ea.g, ref_a.g);
    EXPECT_EQ(ea.objective_gradients, ref_a.objective_gradients);
    EXPECT_EQ(ea.constraint_gradients, ref_a.constraint_gradients);
    EXPECT_EQ(eb.f, ref_b.f);
    EXPECT_EQ(eb.g, ref_b.g);
    EXPECT_EQ(eb.objective_gradients, ref_b.objective_gradients);
    EXPECT_EQ(eb.constraint_gradients, ref_b.constraint_gradients);
    EXPECT_EQ(a->Check(u_a, 1e-9).size(), own_a->Check(u_a, 1e-9).size());
  }
}

// Polak-He solves of phi3's (45) on four threads that share one problem, each with its own
// workspace, at different initial states: the same iterates as solves that each build their
// own problem, bit for bit.
TEST(FleetMinimaxTest, ThreadsSharingOneProblemSolveAsIfAlone) {
  const DroneProblem d(4, 35, 25.0);
  std::mt19937 rng(11);
  constexpr int kThreads = 4;
  std::vector<Eigen::VectorXd> zetas, starts;
  for (int t = 0; t < kThreads; ++t) {
    // Four drones on a square of side 26 m, each heading near the centre.
    Eigen::VectorXd zeta(16);
    for (int i = 0; i < 4; ++i) {
      const double bearing = 0.5 * M_PI * i + 0.25 * M_PI;
      const double heading = bearing + M_PI + test::Uniform(-0.3, 0.3, &rng);
      zeta.segment<4>(4 * i) << 13.0 * std::sqrt(2.0) * std::cos(bearing),
          13.0 * std::sqrt(2.0) * std::sin(bearing), test::Uniform(13.0, 16.0, &rng), heading;
    }
    zetas.push_back(zeta);
    starts.push_back(test::RandomControls(d.fleet, d.grid.steps(), &rng, 0.5));
  }
  PolakHeOptions options;
  options.max_iterations = 60;
  std::vector<MinimaxResult> alone(kThreads), shared_results(kThreads);
  for (int t = 0; t < kThreads; ++t) {
    Phi3Problem own(d.fleet, d.grid, d.spec);
    own.SetInitialState(zetas[t]);
    alone[t] = SolvePolakHe(own, starts[t], options);
  }
  const auto shared = Phi3Problem::Describe(d.fleet, d.grid, d.spec);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      Phi3Problem workspace(shared);
      workspace.SetInitialState(zetas[t]);
      shared_results[t] = SolvePolakHe(workspace, starts[t], options);
    });
  }
  for (std::thread& thread : threads) thread.join();
  for (int t = 0; t < kThreads; ++t) {
    EXPECT_GT(alone[t].iterations, 3);
    EXPECT_EQ(shared_results[t].status, alone[t].status);
    EXPECT_EQ(shared_results[t].iterations, alone[t].iterations);
    EXPECT_EQ(shared_results[t].x, alone[t].x);
    EXPECT_EQ(shared_results[t].objective, alone[t].objective);
  }
}

// Phi3Solvers that share their descriptions of (45) return what solvers with their own do,
// at two terminal separations (one description each); a description of another fleet, or a
// problem that is not (45), is refused.
TEST(FleetMinimaxTest, Phi3SolversShareDescriptions) {
  const DroneProblem d(3, 35, 24.0);
  const PlanningSpec planning(d.spec, d.grid.sample_time());
  auto descriptions = std::make_shared<Phi3Descriptions>(d.fleet, d.grid, planning.problem());
  Phi3Options options;
  options.local_solves = 3;
  options.random_starts = 0;
  Phi3Solver own(d.fleet, d.grid, planning, options);
  Phi3Solver first(d.fleet, d.grid, planning, options, descriptions);
  Phi3Solver second(d.fleet, d.grid, planning, options, descriptions);
  const Eigen::VectorXd zeta =
      States({{-12.0, 0.0, 16.0, 0.0}, {12.0, 0.0, 16.0, 3.14159}, {0.0, 60.0, 13.0, -1.5}});
  for (const double r : {24.0, 30.0}) {
    const Phi3Result reference = own.Solve(zeta, r);
    const Phi3Result a = first.Solve(zeta, r);
    const Phi3Result b = second.Solve(zeta, r);
    EXPECT_EQ(a.phi3, reference.phi3) << r;
    EXPECT_EQ(b.phi3, reference.phi3) << r;
    EXPECT_EQ(a.controls, reference.controls) << r;
  }
  EXPECT_EQ(descriptions->At(24.0), descriptions->At(24.0));
  EXPECT_NE(descriptions->At(24.0), descriptions->At(30.0));
  const DroneProblem other(3, 35, 24.0);
  EXPECT_THROW(Phi3Solver(other.fleet, d.grid, planning, options, descriptions),
               std::invalid_argument);
  const TimeGrid finer(7.0, 70, 7.0);
  EXPECT_THROW(Phi3Solver(d.fleet, finer, planning, options, descriptions),
               std::invalid_argument);
  ProblemSpec wider = d.spec;
  wider.safety.rho_min = 5.0;
  EXPECT_THROW(Phi3Solver(d.fleet, d.grid, PlanningSpec(wider, 7.0), options, descriptions),
               std::invalid_argument);
  EXPECT_THROW(Phi3Problem(std::shared_ptr<const FleetMinimax>()), std::invalid_argument);
  EXPECT_THROW(Phi3Problem(FleetMinimax::Create(d.fleet, d.grid, d.spec, {0, 1},
                                                OcpObjective::kMaxSeparation)),
               std::invalid_argument);
  EXPECT_THROW(Phi3Problem(FleetMinimax::Create(d.fleet, d.grid, d.spec, {0, 1, 2},
                                                OcpObjective::kCost)),
               std::invalid_argument);
}

}  // namespace
}  // namespace fleetrhc
