#include "fleetrhc/safety/phi3.h"

#include <array>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "fleetrhc/models/builtin_models.h"
#include "fleetrhc/safety/encounters.h"
#include "fleetrhc/safety/initial_state_sampler.h"
#include "safety/phi3_starts.h"
#include "safety/drone_problem.h"

namespace fleetrhc {
namespace {

// Re-verifies a result with the independent checker: feasible within 1e-6 and the same min
// distance.
void ExpectVerified(const DroneProblem& s, const Eigen::VectorXd& zeta, const Phi3Result& r) {
  ASSERT_EQ(r.controls.size(), s.fleet.total_control_dim(s.grid.steps()));
  FleetTrajectory t(s.fleet, s.grid);
  t.Compute(zeta, r.controls);
  ProblemSpec spec = s.spec;
  spec.safety.r = r.r;
  for (const Violation& v : CheckTrajectory(t, spec, 1e-6)) {
    EXPECT_EQ(v.kind, "min_separation") << v.constraint << " violated by " << v.value;
  }
  // The min distance from the raw positions, not from the library's separation functions:
  // grid points, and for the continuous measure a fine sampling of each straight step.
  const int nd = s.grid.sample_steps();
  double grid_min = INFINITY, fine_min = INFINITY;
  for (int i = 0; i < s.fleet.size(); ++i) {
    for (int j = i + 1; j < s.fleet.size(); ++j) {
      auto rel = [&](int k) {
        return Eigen::Vector2d(t.Position(i, k, 0) - t.Position(j, k, 0),
                               t.Position(i, k, 1) - t.Position(j, k, 1));
      };
      for (int k = 0; k <= nd; ++k) grid_min = std::min(grid_min, rel(k).squaredNorm());
      for (int k = 0; k < nd; ++k) {
        for (int q = 0; q <= 1000; ++q) {
          const double a = q / 1000.0;
          fine_min = std::min(fine_min, ((1 - a) * rel(k) + a * rel(k + 1)).squaredNorm());
        }
      }
    }
  }
  if (s.spec.safety.separation == SeparationKind::kGrid) {
    EXPECT_NEAR(grid_min, r.phi3, 1e-9 * (1 + r.phi3));
  } else {
    // Sampling finds the closest approach from above, within the sampling resolution.
    EXPECT_GE(fine_min, r.phi3 - 1e-9 * (1 + r.phi3));
    EXPECT_LE(fine_min, r.phi3 + 1e-3 * (1 + r.phi3));
  }
  EXPECT_NEAR(std::sqrt(grid_min), r.min_distance_grid, 1e-9);
  EXPECT_LE(r.min_distance_continuous, r.min_distance_grid + 1e-12);
  EXPECT_TRUE(r.verified);
}

TEST(Phi3Test, DronesFlyingApartKeepTheirInitialDistance) {
  // Side by side 30 m apart, headings diverging: the closest moment is t = 0, so
  // phi3 = |p1(0) - p2(0)|^2 = 900 whatever the controls do later.
  DroneProblem s(2);
  const Eigen::VectorXd zeta = States({{-15, 0, 14, M_PI}, {15, 0, 14, 0}});
  Phi3Solver solver(s.fleet, s.grid, s.spec);
  const Phi3Result r = solver.Solve(zeta);
  EXPECT_EQ(r.status, Phi3Status::kOptimal) << r.message;
  EXPECT_NEAR(r.phi3, 900.0, 1e-9);
  ExpectVerified(s, zeta, r);
}

TEST(Phi3Test, NoFeasibleControlGivesZeroAndInfeasible) {
  // r = 400 m cannot hold at Delta inside a disk of radius 150 m.
  DroneProblem s(2, 35, 400.0);
  const Eigen::VectorXd zeta = States({{-15, 0, 14, M_PI}, {15, 0, 14, 0}});
  Phi3Solver solver(s.fleet, s.grid, s.spec);
  const Phi3Result r = solver.Solve(zeta);
  EXPECT_EQ(r.status, Phi3Status::kInfeasible);
  EXPECT_EQ(r.phi3, 0.0);
  ASSERT_FALSE(r.starts.empty());
  int stationary = 0;  // the evidence: local solves at minima of the violation
  for (const Phi3Start& start : r.starts) {
    EXPECT_FALSE(start.feasible);
    stationary += start.solver_status == SolverStatus::kInfeasible;
  }
  EXPECT_GE(stationary, 1);
}

TEST(Phi3Test, SolvesStoppedByLimitsAreFailedNotInfeasible) {
  DroneProblem s(2, 35, 100.0);
  const Eigen::VectorXd zeta = States({{0, 11.5, 16, -M_PI / 2}, {0, -11.5, 16, M_PI / 2}});
  Phi3Options options;
  options.polak_he.max_iterations = 1;
  const Phi3Result r = Phi3Solver(s.fleet, s.grid, s.spec, options).Solve(zeta);
  EXPECT_NE(r.status, Phi3Status::kInfeasible) << r.message;
  EXPECT_NE(r.status, Phi3Status::kOptimal) << r.message;
}

TEST(Phi3Test, InitialStatesOutsideSAreRejected) {
  DroneProblem s(2);
  Phi3Solver solver(s.fleet, s.grid, s.spec);
  const Phi3Result fast = solver.Solve(States({{-15, 0, 16.05, M_PI}, {15, 0, 14, 0}}));
  EXPECT_EQ(fast.status, Phi3Status::kFailed);
  EXPECT_NE(fast.message.find("vehicle 0 speed = 16.05: expected [13, 16]"), std::string::npos)
      << fast.message;
  const Phi3Result far = solver.Solve(States({{-15, 0, 14, M_PI}, {200, 0, 14, 0}}));
  EXPECT_EQ(far.status, Phi3Status::kFailed);
  EXPECT_NE(far.message.find("vehicle 1 is 200 m from the centre of S"), std::string::npos)
      << far.message;
  // Closer than r is allowed (phi3 is defined on S), with a note.
  const Phi3Result close = solver.Solve(States({{-5, 0, 14, M_PI}, {5, 0, 14, 0}}));
  EXPECT_EQ(close.status, Phi3Status::kOptimal) << close.message;
  EXPECT_NE(close.message.find("not in I(r)"), std::string::npos) << close.message;
  EXPECT_THROW(Phi3Solver(DroneProblem(1).fleet, s.grid, s.spec), std::invalid_argument);
}

TEST(Phi3Test, HeadOnPairTurnsAwayAndIsVerified) {
  // Fig. 2's binding pair: 23 m apart, facing each other at full speed.
  for (SeparationKind kind : {SeparationKind::kGrid, SeparationKind::kContinuous}) {
    DroneProblem s(2, 35, 23.0, kind);
    const Eigen::VectorXd zeta = States({{0, 11.5, 16, -M_PI / 2}, {0, -11.5, 16, M_PI / 2}});
    Phi3Solver solver(s.fleet, s.grid, s.spec);
    const Phi3Result r = solver.Solve(zeta);
    EXPECT_EQ(r.status, Phi3Status::kOptimal) << r.message;
    // They cannot keep 23 m (they close at 32 m/s, turning at 30 deg/s), nor collide; the
    // values are those the IPOPT backend's multi-start also finds (docs/solvers.md).
    EXPECT_NEAR(r.phi3, kind == SeparationKind::kGrid ? 20.0873 : 9.9020, 1e-4);
    ExpectVerified(s, zeta, r);
    // Every local solve from a different manoeuvre reports its value; the best is phi3.
    for (const Phi3Start& start : r.starts) {
      if (start.feasible) {
        EXPECT_LE(start.value, r.phi3 + 1e-12);
      }
    }
  }
}

TEST(Phi3Test, ContinuousSeparationIsNeverLargerThanTheGrid) {
  DroneProblem grid(3, 20, 23.0, SeparationKind::kGrid);
  DroneProblem cont(3, 20, 23.0, SeparationKind::kContinuous);
  const Eigen::VectorXd zeta =
      States({{0, 12, 16, -M_PI / 2}, {0, -12, 16, M_PI / 2}, {40, 0, 13, M_PI}});
  const Phi3Result rg = Phi3Solver(grid.fleet, grid.grid, grid.spec).Solve(zeta);
  const Phi3Result rc = Phi3Solver(cont.fleet, cont.grid, cont.spec).Solve(zeta);
  ASSERT_EQ(rg.status, Phi3Status::kOptimal);
  ASSERT_EQ(rc.status, Phi3Status::kOptimal);
  // The continuous problem is the grid problem with more (tighter) pieces.
  EXPECT_LE(rc.phi3, rg.phi3 + 1e-6);
  ExpectVerified(cont, zeta, rc);
}

TEST(Phi3Test, BackendsAgreeFromTheSameStarts) {
  DroneProblem s(3, 15, 12.0);
  const std::vector<Eigen::VectorXd> zetas = {
      States({{0, 8, 15, -M_PI / 2}, {0, -8, 15, M_PI / 2}, {25, 0, 14, M_PI}}),
      States({{-10, 0, 13, 0}, {10, 0, 16, M_PI}, {0, 15, 14, -1.0}}),
      States({{0, 0, 14, 0.3}, {12, 3, 15, 2.5}, {-5, 12, 13, -0.7}}),
  };
  Phi3Options ph, ip;
  ip.backend = Phi3Backend::kIpopt;
  Phi3Solver polak_he(s.fleet, s.grid, s.spec, ph), ipopt(s.fleet, s.grid, s.spec, ip);
  const int N = s.grid.steps();
  const double yaw = UnicycleModel().params().yaw_rate_max;
  for (const Eigen::VectorXd& zeta : zetas) {
    // Starts: every vehicle turning left (or right) at a fraction of its yaw-rate bound.
    // (Symmetric starts, e.g. a head-on pair flying straight, can leave a first-order method
    // on the symmetric saddle where turning helps only at second order; the multi-start of
    // Phi3Solver::Solve is there for that.)
    for (double turn : {-1.0, -0.5, 0.5, 1.0}) {
      Eigen::VectorXd u0 = Eigen::VectorXd::Zero(s.fleet.total_control_dim(N));
      for (int i = 0; i < 3; ++i) {
        for (int k = 0; k < N; ++k) {
          u0(s.fleet.control_offset(i, N) + 2 * k + 1) = turn * yaw;
        }
      }
      const MinimaxResult a = polak_he.SolveLocal(zeta, u0);
      const MinimaxResult b = ipopt.SolveLocal(zeta, u0);
      ASSERT_EQ(a.status, SolverStatus::kConverged) << a.message;
      ASSERT_EQ(b.status, SolverStatus::kConverged) << b.message;
      // Local solutions of a non-convex problem: from the same start both find the same one.
      EXPECT_NEAR(a.objective, b.objective, 1e-6 * std::abs(b.objective)) << "turn " << turn;
      EXPECT_LE(a.max_violation, 1e-6);
      EXPECT_LE(b.max_violation, 1e-6);
    }
  }
}

TEST(Phi3Test, RandomPaperConfigurationsAreAllVerified) {
  // The paper's fleet (4 drones, N = 35) from random zeta in I(23): every returned solution
  // passes the independent checker with the reported min distance.
  DroneProblem s(4);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Phi3Solver solver(s.fleet, s.grid, s.spec);
  int optimal = 0;
  for (int trial = 0; trial < 8; ++trial) {
    Eigen::VectorXd zeta(16);
    bool separated = false;
    while (!separated) {
      for (int i = 0; i < 4; ++i) {
        const double radius = 150.0 * std::sqrt(unit(rng)), angle = 2 * M_PI * unit(rng);
        zeta.segment<4>(4 * i) << radius * std::cos(angle), radius * std::sin(angle),
            13.0 + 3.0 * unit(rng), 2 * M_PI * unit(rng) - M_PI;
      }
      separated = true;
      for (int i = 0; i < 4; ++i) {
        for (int j = i + 1; j < 4; ++j) {
          separated &= (zeta.segment<2>(4 * i) - zeta.segment<2>(4 * j)).norm() >= 23.0;
        }
      }
    }
    const Phi3Result r = solver.Solve(zeta);
    ASSERT_NE(r.status, Phi3Status::kInfeasible) << "trial " << trial;
    optimal += r.status == Phi3Status::kOptimal;
    ExpectVerified(s, zeta, r);
    // phi3 can never exceed the initial closest distance (k = 0 is one of the pieces).
    double closest = INFINITY;
    for (int i = 0; i < 4; ++i) {
      for (int j = i + 1; j < 4; ++j) {
        closest = std::min(closest, (zeta.segment<2>(4 * i) - zeta.segment<2>(4 * j)).squaredNorm());
      }
    }
    EXPECT_LE(r.phi3, closest + 1e-9);
  }
  EXPECT_EQ(optimal, 8);
}

// Wraps a problem and records every gradient request that does not directly follow an
// Evaluate(x, true, ...): per the MinimaxProblem contract such a gradient would belong to
// another point than the solver believes.
class GradientContractSpy : public MinimaxProblem {
 public:
  explicit GradientContractSpy(MinimaxProblem& inner) : inner_(inner) {}
  int NumVariables() const override { return inner_.NumVariables(); }
  int NumObjectives() const override { return inner_.NumObjectives(); }
  int NumConstraints() const override { return inner_.NumConstraints(); }
  void Bounds(Eigen::VectorXd* lower, Eigen::VectorXd* upper) const override {
    inner_.Bounds(lower, upper);
  }
  bool Evaluate(const Eigen::VectorXd& x, bool with_gradients, Eigen::VectorXd* f,
                Eigen::VectorXd* g) override {
    last_with_gradients_ = with_gradients;
    if (with_gradients) ++gradient_evaluations_;
    return inner_.Evaluate(x, with_gradients, f, g);
  }
  void ObjectiveGradient(int j, Eigen::Ref<Eigen::VectorXd> grad) override {
    stale_ += !last_with_gradients_;
    inner_.ObjectiveGradient(j, grad);
  }
  void ConstraintGradient(int k, Eigen::Ref<Eigen::VectorXd> grad) override {
    stale_ += !last_with_gradients_;
    inner_.ConstraintGradient(k, grad);
  }
  void ObjectiveSupport(int j, std::vector<int>* indices) const override {
    inner_.ObjectiveSupport(j, indices);
  }
  void ConstraintSupport(int k, std::vector<int>* indices) const override {
    inner_.ConstraintSupport(k, indices);
  }
  bool HasSparseGradients() const override { return inner_.HasSparseGradients(); }
  void ObjectiveGradientOnSupport(int j, double* values) override {
    stale_ += !last_with_gradients_;
    inner_.ObjectiveGradientOnSupport(j, values);
  }
  void ConstraintGradientOnSupport(int k, double* values) override {
    stale_ += !last_with_gradients_;
    inner_.ConstraintGradientOnSupport(k, values);
  }
  int stale() const { return stale_; }

 private:
  MinimaxProblem& inner_;
  bool last_with_gradients_ = false;
  int stale_ = 0, gradient_evaluations_ = 0;
};

TEST(Phi3Test, PolakHeOnlyUsesGradientsOfTheCurrentPoint) {
  // Random paper configurations from straight and hard-turn starts; these include line
  // searches that fail with the reduced constraint set and are retried (a path that once
  // reused the rejected trial's gradients).
  DroneProblem s(4);
  Phi3Problem problem(s.fleet, s.grid, s.spec);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const int nu = problem.NumVariables();
  for (int trial = 0; trial < 40; ++trial) {
    Eigen::VectorXd zeta(16);
    for (int i = 0; i < 4; ++i) {
      const double radius = 150.0 * std::sqrt(unit(rng)), angle = 2 * M_PI * unit(rng);
      zeta.segment<4>(4 * i) << radius * std::cos(angle), radius * std::sin(angle),
          13.0 + 3.0 * unit(rng), 2 * M_PI * unit(rng) - M_PI;
    }
    problem.SetInitialState(zeta);
    for (double turn : {0.0, 1.0, -1.0}) {
      Eigen::VectorXd u0 = Eigen::VectorXd::Zero(nu);
      for (int c = 0; c < nu; ++c) u0(c) = c % 2 == 0 ? 0.5 * turn : 0.5236 * turn;
      GradientContractSpy spy(problem);
      SolvePolakHe(spy, u0);
      EXPECT_EQ(spy.stale(), 0) << "trial " << trial << " turn " << turn;
    }
  }
}

// The best value two independent multi-starts find (structured and random starts, all run).
double Reference(const DroneProblem& s, const Eigen::VectorXd& zeta) {
  double best = 0.0;
  for (Phi3Starts starts : {Phi3Starts::kStructured, Phi3Starts::kRandom}) {
    Phi3Options o;
    o.starts = starts;
    o.local_solves = 32;
    o.adaptive = false;
    o.prove = false;
    best = std::max(best, Phi3Solver(s.fleet, s.grid, s.spec, o).Solve(zeta).phi3);
  }
  return best;
}

// Exact head-on pairs (the symmetric encounters where a first-order method cannot break the
// tie) at the speed bounds, r to r + one step of closure apart, at the centre of S and at its
// edge (where S limits the evasion): the default multi-start keeps the evasive side, agrees
// with two 32-start runs within 1e-3, and proves it (status optimal, a bound within the gap).
TEST(Phi3Test, HeadOnPairsKeepTheirEvasiveSide) {
  for (double r : {23.0, 25.0}) {
    DroneProblem s(4, 35, r);
    const InitialStateDomain domain(s.fleet, s.spec, r);
    Phi3Solver solver(s.fleet, s.grid, s.spec);
    int cases = 0;
    for (double extra : {0.0, 3.3}) {
      for (const auto& v : {std::array<double, 2>{16.0, 16.0}, std::array<double, 2>{13.0, 16.0}}) {
        const double half = (r + extra) / 2.0;
        for (double offset : {0.0, std::sqrt(150.0 * 150.0 - half * half) - 1e-6}) {
          const PairEncounter e{r + extra, M_PI, 0.0, v[0], v[1]};
          Eigen::VectorXd centre = Eigen::VectorXd::Zero(2);
          centre(0) = offset;
          Eigen::VectorXd zeta;
          // At the edge: moving along it (pi/2); the centre: any heading.
          ASSERT_TRUE(EmbedPair(domain, 0, 1, e, centre, offset > 0 ? M_PI / 2 : 0.3, &zeta))
              << "r " << r << " +" << extra << " v " << v[0] << "/" << v[1] << " at " << offset;
          const Phi3Result res = solver.Solve(zeta);
          const double reference = Reference(s, zeta);
          EXPECT_GE(res.phi3, reference * (1.0 - 1e-3))
              << "r " << r << " +" << extra << " v " << v[0] << "/" << v[1] << " edge "
              << offset << ": " << res.phi3 << " against " << reference;
          EXPECT_EQ(res.status, Phi3Status::kOptimal) << res.message;
          EXPECT_LE(res.upper_bound, res.phi3 * (1.0 + solver.options().optimality_gap));
          ++cases;
        }
      }
    }
    EXPECT_EQ(cases, 8);
  }
}

// The start library offers, for an exact head-on pair, combinations on both sides: each
// vehicle evading (its yaw input at a bound, not zero) and the mirror images of each other
// (left-left and right-right). Losing either side would leave the tie to the local solver.
TEST(Phi3StartsTest, HeadOnPairGetsBothEvasiveSides) {
  DroneProblem s(2, 35, 23.0);
  const Eigen::VectorXd zeta = States({{0, 11.5, 16, -M_PI / 2}, {0, -11.5, 16, M_PI / 2}});
  internal::StartLibrary library(s.fleet, s.grid);
  library.Build(zeta, s.spec, std::numeric_limits<double>::infinity(), 1e-6);
  int visits = 0;
  const std::vector<internal::Combination> best = library.Best(6, 200000, &visits);
  ASSERT_FALSE(best.empty());
  // Describe gives each vehicle's codes "i:(acceleration,yaw)xhold": 0 zero, 1 lower, 2 upper.
  auto yaw = [](const std::string& d, int vehicle) {
    const std::string tag = std::to_string(vehicle) + ":(";
    const size_t at = d.find(tag);
    if (at == std::string::npos) return -1;
    const size_t comma = d.find(',', at);
    return d[comma + 1] - '0';
  };
  bool left_left = false, right_right = false;
  for (const internal::Combination& c : best) {
    const std::string d = library.Describe(c);
    left_left = left_left || (yaw(d, 0) == 2 && yaw(d, 1) == 2);
    right_right = right_right || (yaw(d, 0) == 1 && yaw(d, 1) == 1);
  }
  EXPECT_TRUE(left_left) << "no combination with both turning one way";
  EXPECT_TRUE(right_right) << "no combination with both turning the other way";
  // And the best of them, held and solved, is the pair's phi3 (its evasive side kept).
  Phi3Solver solver(s.fleet, s.grid, s.spec);
  EXPECT_NEAR(solver.Solve(zeta).phi3, 20.0873, 1e-4);
}

// Three drones converging on a triangle (two sides of 27.98 and 27.5 m, all at v_max, each
// turned a little off the centroid) and one far away: an attack's walk ended here (session 13)
// because the structured starts found only 4.0178 m. Every vehicle turning left (a
// roundabout) keeps 5.7234 m; the pair tables score that poorly, since their constant turns
// meet again late in the horizon.
Eigen::VectorXd ConvergingTriangle() {
  return States({{-13.109203603501674, -8.349562802412605, 16.0, 0.6850339967678412},
                 {14.868816506140606, -8.349562802412605, 16.0, 2.641008043222255},
                 {-1.759612902638933, 16.699125604825205, 16.0, -1.5428607244111623},
                 {-100.76271631908304, -100.76271631908301, 13.0, 5.497787143782138}});
}

// The start library offers both roundabouts of a converging cluster: every vehicle in play
// turning one way, then every one the other way.
TEST(Phi3StartsTest, ConvergingClusterGetsBothRoundabouts) {
  DroneProblem s(4, 35, 27.5);
  internal::StartLibrary library(s.fleet, s.grid);
  library.Build(ConvergingTriangle(), s.spec, std::numeric_limits<double>::infinity(), 1e-6);
  int visits = 0;
  const std::vector<internal::Combination> best = library.Best(6, 30000, &visits);
  const std::vector<internal::Combination> rotations = library.Rotations(best);
  ASSERT_EQ(rotations.size(), 2u);
  // Describe: "i:(acceleration,yaw)xhold", yaw code 1 lower bound (right), 2 upper (left).
  for (int r = 0; r < 2; ++r) {
    const std::string d = library.Describe(rotations[r]);
    for (int i = 0; i < 3; ++i) {
      const size_t at = d.find(std::to_string(i) + ":(");
      ASSERT_NE(at, std::string::npos) << d;
      EXPECT_EQ(d[d.find(',', at) + 1], r == 0 ? '2' : '1') << "vehicle " << i << " in " << d;
    }
  }
}

// ... and phi3 at default settings finds the roundabout's value. The reference is a local
// solve from every drone of the triangle turning left at full rate, built here by hand.
TEST(Phi3Test, AConvergingTriangleEscapesByARoundabout) {
  DroneProblem s(4, 35, 27.5);
  const Eigen::VectorXd zeta = ConvergingTriangle();
  Phi3Solver solver(s.fleet, s.grid, s.spec);
  const int N = s.grid.steps();
  Eigen::VectorXd left = Eigen::VectorXd::Zero(s.fleet.total_control_dim(N));
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < N; ++k) {
      left(s.fleet.control_offset(i, N) + 2 * k + 1) = s.fleet.model(i).InputUpper()(1);
    }
  }
  const MinimaxResult roundabout = solver.SolveLocal(zeta, left);
  ASSERT_LE(roundabout.max_violation, 1e-6);
  const double reference = -roundabout.objective;
  EXPECT_NEAR(std::sqrt(reference), 5.7234, 1e-4);
  const Phi3Result res = solver.Solve(zeta);
  ExpectVerified(s, zeta, res);
  EXPECT_GE(res.phi3, reference * (1.0 - 1e-6)) << res.message;
}

// Statuses never overclaim: optimal only with an upper bound within the gap, local with the
// bound found (if any) above it; the bound is never below the value.
TEST(Phi3Test, OptimalOnlyWithAProvingBound) {
  DroneProblem s(4, 35, 24.0);
  InitialStateSampler sampler(s.fleet, s.spec, 24.0, 3);
  Phi3Solver solver(s.fleet, s.grid, s.spec);
  int optimal = 0;
  for (uint64_t k = 0; k < 12; ++k) {
    Eigen::VectorXd zeta;
    ASSERT_TRUE(sampler.Sample(k, &zeta));
    const Phi3Result r = solver.Solve(zeta);
    ASSERT_TRUE(r.status == Phi3Status::kOptimal || r.status == Phi3Status::kLocal) << r.message;
    EXPECT_GE(r.upper_bound, r.phi3 * (1.0 - 1e-12));
    const bool proven = r.upper_bound <= r.phi3 * (1.0 + solver.options().optimality_gap);
    EXPECT_EQ(r.status == Phi3Status::kOptimal, proven) << r.message;
    if (std::isfinite(r.upper_bound)) {
      EXPECT_NEAR(r.gap, std::max(0.0, r.upper_bound / r.phi3 - 1.0), 1e-12);
    }
    optimal += r.status == Phi3Status::kOptimal;
  }
  EXPECT_GE(optimal, 6) << "random configurations are mostly decided by steps 0 and 1";
}

// prove_below: the relaxation runs only while the value is below it. The head-on pair keeps
// 20.0873 m^2 (the relaxation proves it); a threshold under the value leaves only the a-priori
// bound (status local, the same value), a threshold above it proves it as before.
TEST(Phi3Test, ProveBelowRunsTheRelaxationOnlyUnderItsThreshold) {
  DroneProblem s(2, 35, 23.0);
  const Eigen::VectorXd zeta = States({{0, 11.5, 16, -M_PI / 2}, {0, -11.5, 16, M_PI / 2}});
  Phi3Options above;
  above.prove_below = 20.0;
  const Phi3Result skipped = Phi3Solver(s.fleet, s.grid, s.spec, above).Solve(zeta);
  EXPECT_EQ(skipped.status, Phi3Status::kLocal) << skipped.message;
  EXPECT_EQ(skipped.bound.method, "a-priori");
  EXPECT_NEAR(skipped.phi3, 20.0873, 1e-4);
  Phi3Options below;
  below.prove_below = 21.0;
  const Phi3Result proven = Phi3Solver(s.fleet, s.grid, s.spec, below).Solve(zeta);
  EXPECT_EQ(proven.status, Phi3Status::kOptimal) << proven.message;
  EXPECT_NE(proven.bound.method, "a-priori");
  EXPECT_NEAR(proven.phi3, skipped.phi3, 1e-6);  // other local solves, the same maximum
  Phi3Options nan;
  nan.prove_below = std::nan("");
  std::string error;
  EXPECT_FALSE(nan.Validate(&error));
  EXPECT_NE(error.find("prove_below"), std::string::npos);
}

// `enough`: a caller asking only whether phi3 is below some value. Below the head-on pair's
// 20.0873 m^2 the multi-start stops at the first control keeping it: a verified lower bound
// (local, and at most the full value), found with fewer local iterations; at or above the
// value nothing changes, to the bit.
TEST(Phi3Test, EnoughStopsAtTheFirstControlKeepingIt) {
  DroneProblem s(2, 35, 23.0);
  const Eigen::VectorXd zeta = States({{0, 11.5, 16, -M_PI / 2}, {0, -11.5, 16, M_PI / 2}});
  Phi3Options options;
  options.prove = false;
  Phi3Solver solver(s.fleet, s.grid, s.spec, options);
  const Phi3Result full = solver.Solve(zeta);
  ASSERT_NEAR(full.phi3, 20.0873, 1e-4) << full.message;
  const Phi3Result part = solver.Solve(zeta, 0.0, nullptr, 12.0);
  EXPECT_EQ(part.status, Phi3Status::kLocal) << part.message;
  EXPECT_GE(part.phi3, 12.0);
  EXPECT_LE(part.phi3, full.phi3);
  EXPECT_TRUE(part.verified) << "the control keeps what it claims";
  EXPECT_NE(part.message.find("stopped at phi3 >= 12"), std::string::npos) << part.message;
  EXPECT_LT(part.iterations, full.iterations);
  EXPECT_TRUE(part.zeta_gradient.size() == 0) << "not a local maximum: no envelope gradient";
  const Phi3Result same = solver.Solve(zeta, 0.0, nullptr, full.phi3 * 1.5);
  EXPECT_EQ(same.phi3, full.phi3);
  EXPECT_EQ(same.status, full.status);
  EXPECT_EQ(same.controls, full.controls);
  EXPECT_EQ(same.starts.size(), full.starts.size());
}

TEST(Phi3Test, OptionsAreValidated) {
  Phi3Options o;
  o.local_solves = 0;
  std::string error;
  EXPECT_FALSE(o.Validate(&error));
  EXPECT_NE(error.find("local_solves"), std::string::npos);
  o = {};
  o.polak_he.alpha = 2;
  EXPECT_FALSE(o.Validate(&error));
  EXPECT_NE(error.find("polak_he.alpha"), std::string::npos);
}

}  // namespace
}  // namespace fleetrhc
