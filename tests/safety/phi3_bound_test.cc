// Proven upper bounds on phi3: they must never fall below any feasible value (checked against
// the multi-start and against thousands of sampled manoeuvres of the relaxation itself, on
// several models, both integrators and both separations), be exact where the answer is
// known by hand, and meet the multi-start where the relaxation is tight (early head-on
// encounters, the configurations that decide psi).
#include "fleetrhc/safety/phi3_bound.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "fleetrhc/discretization/rollout.h"
#include "fleetrhc/problem/separation.h"
#include "fleetrhc/safety/initial_state_sampler.h"
#include "fleetrhc/safety/phi3.h"
#include "safety/drone_problem.h"

namespace fleetrhc {
namespace {

using std::numbers::pi;

// Two drones `distance` apart, exactly head-on at `v1` and `v2`; the others far away.
Eigen::VectorXd HeadOn(double distance, double v1, double v2, int vehicles = 4) {
  std::vector<std::array<double, 4>> rows = {{0.0, -distance / 2, v1, pi / 2},
                                             {0.0, distance / 2, v2, -pi / 2},
                                             {-100.0, 60.0, 14.0, 0.0},
                                             {100.0, -60.0, 14.0, pi}};
  Eigen::VectorXd z(4 * vehicles);
  for (int i = 0; i < vehicles; ++i) {
    for (int c = 0; c < 4; ++c) z(4 * i + c) = rows[i][c];
  }
  return z;
}

// The relaxation's objective at given controls of the pair (i, j) (steps 0..K), or NaN when
// a state bound of the pair fails at some step 1..K: computed from a plain rollout and the raw
// positions, independently of the bound's code.
double RelaxationValue(const Fleet& fleet, const TimeGrid& grid, SeparationKind kind,
                       const Eigen::VectorXd& zeta, const Eigen::VectorXd& controls, int i, int j,
                       int K) {
  FleetTrajectory t(fleet, grid, RolloutOptions{false, false, -1});
  t.Compute(zeta, controls);
  for (int v : {i, j}) {
    const VehicleModel& m = fleet.model(v);
    const std::vector<StateBound> bounds = m.StateBounds();
    for (int k = 1; k <= K; ++k) {
      for (int b = 0; b < static_cast<int>(bounds.size()); ++b) {
        const double s = m.EvaluateStateBound(b, t.State(v, k), nullptr);
        if (s < bounds[b].lower || s > bounds[b].upper) return NAN;
      }
    }
  }
  const int d = fleet.position_dim();
  auto rel = [&](int k) {
    Eigen::VectorXd q(d);
    for (int a = 0; a < d; ++a) q(a) = t.Position(i, k, a) - t.Position(j, k, a);
    return q;
  };
  double best = INFINITY;
  if (kind == SeparationKind::kGrid) {
    for (int k = 0; k <= K; ++k) best = std::min(best, rel(k).squaredNorm());
  } else {
    for (int k = 0; k < K; ++k) {
      const Eigen::VectorXd q0 = rel(k), e = rel(k + 1) - rel(k);
      const double s = e.squaredNorm() > 0 ? std::clamp(-q0.dot(e) / e.squaredNorm(), 0.0, 1.0)
                                           : 0.0;
      best = std::min(best, (q0 + s * e).squaredNorm());
    }
  }
  return best;
}

TEST(Phi3BoundTest, AprioriIsExactWhenTheClosestMomentIsTheStart) {
  // Side by side 30 m apart, headings diverging: phi3 = 900 m^2 exactly, and under Euler
  // z(1) does not depend on the controls, so steps 0 and 1 prove it.
  DroneProblem s(2);
  const Eigen::VectorXd zeta = States({{0.0, 0.0, 14.0, pi / 2 + 0.3}, {30.0, 0.0, 14.0, pi / 2 - 0.3}});
  Phi3BoundSolver bound(s.fleet, s.grid, s.spec);
  const Phi3Bound b = bound.Apriori(zeta);
  EXPECT_EQ(b.method, "a-priori");
  // d^2(1): each moves 2.8 m along its heading.
  const double dx = 30.0 + 2.8 * (std::cos(pi / 2 - 0.3) - std::cos(pi / 2 + 0.3));
  const double dy = 2.8 * (std::sin(pi / 2 - 0.3) - std::sin(pi / 2 + 0.3));
  EXPECT_NEAR(b.upper_bound, std::min(900.0, dx * dx + dy * dy), 1e-9);
  EXPECT_GE(b.upper_bound, std::min(900.0, dx * dx + dy * dy));
  Phi3Solver phi3(s.fleet, s.grid, s.spec);
  const Phi3Result r = phi3.Solve(zeta);
  EXPECT_NEAR(r.phi3, b.upper_bound, 1e-9 * b.upper_bound);
}

TEST(Phi3BoundTest, TheIssuesHeadOnPairRefutesTwentyFivePointFive) {
  // Two drones exactly 25.5 m apart, head-on at v_max: the multi-start keeps 3.9962 m, and
  // the pair's relaxation proves no control keeps 4 m, so r = 25.5 m is refuted.
  DroneProblem s(4, 35, 25.5);
  const Eigen::VectorXd zeta = HeadOn(25.5, 16.0, 16.0);
  Phi3Options options;
  options.local_solves = 16;
  Phi3Solver phi3(s.fleet, s.grid, s.spec, options);
  const Phi3Result r = phi3.Solve(zeta);
  ASSERT_FALSE(r.controls.size() == 0);
  EXPECT_NEAR(r.phi3, 15.969783, 1e-5);
  Phi3BoundSolver bound(s.fleet, s.grid, s.spec);
  const Phi3Bound b = bound.Prove(zeta, r.controls, r.phi3 * (1.0 + 1e-3));
  EXPECT_EQ(b.method, "pair relaxation");
  EXPECT_EQ(b.vehicle_i, 0);
  EXPECT_EQ(b.vehicle_j, 1);
  EXPECT_GE(b.upper_bound, r.phi3);
  EXPECT_LE(b.upper_bound, r.phi3 * (1.0 + 1e-3));
  EXPECT_LT(b.upper_bound, 16.0);
}

struct Family {
  std::string name;
  std::shared_ptr<const VehicleModel> model;
  Integrator integrator;
  SeparationKind kind;
  double r, radius, step;
};

std::vector<Family> Families() {
  KinematicBicycleParams car;
  car.v_min = 2.0;
  car.v_max = 8.0;
  car.accel_max = 1.5;
  car.steer_max = 0.5;
  DoubleIntegratorParams point;
  point.v_max = 5.0;
  point.accel_max = 1.0;
  FixedWingParams plane;
  plane.v_min = 20.0;
  plane.v_max = 25.0;
  plane.accel_max = 1.0;
  plane.climb_rate_max = 2.0;
  const auto drone = std::make_shared<const UnicycleModel>();
  return {
      {"drone_euler_grid", drone, Integrator::kEuler, SeparationKind::kGrid, 23.0, 150.0, 0.2},
      {"drone_euler_continuous", drone, Integrator::kEuler, SeparationKind::kContinuous, 25.0,
       150.0, 0.2},
      {"drone_rk4_continuous", drone, Integrator::kRk4, SeparationKind::kContinuous, 26.0, 150.0,
       0.2},
      {"car_euler_continuous", std::make_shared<const KinematicBicycleModel>(car),
       Integrator::kEuler, SeparationKind::kContinuous, 10.0, 60.0, 0.2},
      {"point_rk4_grid", std::make_shared<const DoubleIntegrator2dModel>(point), Integrator::kRk4,
       SeparationKind::kGrid, 6.0, 40.0, 0.2},
      {"plane_euler_grid", std::make_shared<const FixedWingModel>(plane), Integrator::kEuler,
       SeparationKind::kGrid, 40.0, 300.0, 0.2},
  };
}

class Phi3BoundFamilyTest : public ::testing::TestWithParam<Family> {};

// Pairs placed r to 1.1 r apart, closing: the relaxation's bound is above its objective at
// every sampled manoeuvre (random inputs, every vehicle's corners held constant, and the
// multi-start's solution with noise), and above the multi-start's phi3.
TEST_P(Phi3BoundFamilyTest, NoFeasibleManoeuvreExceedsTheBound) {
  const Family& f = GetParam();
  const Fleet fleet({f.model, f.model, f.model});
  TimeGrid grid(f.step * 30, 30, f.step * 30);
  grid.set_integrator(f.integrator);
  ProblemSpec spec;
  spec.safety.rho_min = f.r / 6.0;
  spec.safety.r = f.r;
  spec.safety.separation = f.kind;
  spec.safety.terminal_set.center = Eigen::VectorXd::Zero(fleet.position_dim());
  spec.safety.terminal_set.radius = f.radius;
  Phi3Options options;
  options.local_solves = 8;
  Phi3Solver phi3(fleet, grid, spec, options);
  Phi3BoundOptions bound_options;
  bound_options.max_nodes = 400;
  Phi3BoundSolver bound(fleet, grid, spec, bound_options);
  std::mt19937 rng(17);
  const int N = grid.steps();
  int checked = 0;
  for (int trial = 0; trial < 6; ++trial) {
    InitialStateSampler sampler(fleet, spec, f.r, 40 + trial);
    Eigen::VectorXd zeta;
    ASSERT_TRUE(sampler.Sample(0, &zeta));
    // Vehicle 1 put r to 1.1 r from vehicle 0 and turned toward it.
    const Eigen::VectorXd p0 = fleet.PositionOf(zeta, 0);
    Eigen::VectorXd dir = fleet.PositionOf(zeta, 1) - p0;
    dir.normalize();
    fleet.SetPositionOf(1, p0 + dir * f.r * test::Uniform(1.0, 1.1, &rng), &zeta);
    bool inside = (fleet.PositionOf(zeta, 1)).norm() <= f.radius;
    for (int j = 2; j < fleet.size(); ++j) {
      inside = inside && (fleet.PositionOf(zeta, j) - fleet.PositionOf(zeta, 1)).norm() >= f.r;
    }
    if (!inside) continue;
    const Phi3Result r = phi3.Solve(zeta);
    if (r.controls.size() == 0) continue;
    const int K = 8;
    const Phi3Bound b = bound.PairRelaxation(zeta, 0, 1, K, r.phi3);
    ASSERT_TRUE(std::isfinite(b.upper_bound)) << f.name;
    // The multi-start's solution is feasible for the relaxation.
    const double at_solution =
        RelaxationValue(fleet, grid, f.kind, zeta, r.controls, 0, 1, K);
    if (!std::isnan(at_solution)) {
      EXPECT_LE(at_solution, b.upper_bound) << f.name;
    }
    const Eigen::VectorXd& lower = fleet.model(0).InputLower();
    const Eigen::VectorXd& upper = fleet.model(0).InputUpper();
    const int m = fleet.input_dim(0);
    for (int sample = 0; sample < 600; ++sample) {
      Eigen::VectorXd u = r.controls;
      for (int v : {0, 1}) {
        const int corner = sample % 9;
        for (int k = 0; k < N; ++k) {
          for (int c = 0; c < m; ++c) {
            double x;
            if (sample < 200) {
              x = test::Uniform(lower(c), upper(c), &rng);
            } else if (sample < 300) {
              const int level = (c == 0 ? corner % 3 : corner / 3) + v;
              x = level % 3 == 0 ? lower(c) : (level % 3 == 1 ? 0.0 : upper(c));
            } else {
              const double noise = 0.1 * (upper(c) - lower(c));
              x = std::clamp(r.controls(fleet.control_offset(v, N) + k * m + c) +
                                 test::Uniform(-noise, noise, &rng),
                             lower(c), upper(c));
            }
            u(fleet.control_offset(v, N) + k * m + c) = x;
          }
        }
      }
      const double value = RelaxationValue(fleet, grid, f.kind, zeta, u, 0, 1, K);
      if (std::isnan(value)) continue;
      ++checked;
      ASSERT_LE(value, b.upper_bound) << f.name << " trial " << trial << " sample " << sample;
    }
  }
  EXPECT_GT(checked, 500) << f.name;
}

INSTANTIATE_TEST_SUITE_P(Models, Phi3BoundFamilyTest, ::testing::ValuesIn(Families()),
                         [](const ::testing::TestParamInfo<Family>& param_info) {
                           return param_info.param.name;
                         });

TEST(Phi3BoundTest, MeetsTheMultiStartOnHeadOnEncounters) {
  // Early encounters decide psi, and there the pair's relaxation is tight: within 1e-3 of the
  // multi-start's phi3 for exact head-on pairs at the speed bounds, r to r + 6.4 m apart.
  for (double r : {23.0, 25.0, 27.0}) {
    DroneProblem s(4, 35, r);
    Phi3Options options;
    options.local_solves = 16;
    Phi3Solver phi3(s.fleet, s.grid, s.spec, options);
    Phi3BoundSolver bound(s.fleet, s.grid, s.spec);
    for (double extra : {0.0, 1.7, 4.1}) {
      for (const auto& v : {std::array<double, 2>{16.0, 16.0}, std::array<double, 2>{13.0, 16.0}}) {
        const Eigen::VectorXd zeta = HeadOn(r + extra, v[0], v[1]);
        const Phi3Result res = phi3.Solve(zeta);
        ASSERT_FALSE(res.controls.size() == 0);
        const Phi3Bound b = bound.Prove(zeta, res.controls, res.phi3 * (1.0 + 1e-3));
        EXPECT_GE(b.upper_bound, res.phi3) << r << " " << extra;
        EXPECT_LE(b.upper_bound, res.phi3 * (1.0 + 1e-3))
            << "r " << r << " +" << extra << " v " << v[0] << "/" << v[1] << ": phi3 "
            << res.phi3 << " bound " << b.upper_bound;
      }
    }
  }
}

TEST(Phi3BoundTest, SegmentsKeepTheirTrueMinimumAcrossBoxes) {
  // Found in development: with the separation between samples, the surrogate of a segment
  // (its squared distance at the box centre's closest parameter) changes from box to box, and
  // a monotonicity test on the surrogate's gradient had discarded the part of the box holding
  // the maximum: the "bound" came out 0.0009 m^2 below the multi-start's phi3 here.
  DroneProblem s(4, 35, 25.636428938909784, SeparationKind::kContinuous);
  const Eigen::VectorXd zeta =
      States({{-82.598865655452173, 87.892426933865892, 15.887558458409668, 3.9429964718420147},
              {-105.40433002272829, 65.534355064026656, 13.494693226764172, 7.0485310132642747},
              {101.77748356661822, -15.292737735998418, 15.679530234486101, -2.4229423228359286},
              {29.770611996687279, 35.766897095475272, 13.046974548135456, 1.5783945186483572}});
  // The best of two independent multi-starts (structured and random starts, all run).
  double best = 0.0;
  for (Phi3Starts starts : {Phi3Starts::kStructured, Phi3Starts::kRandom}) {
    Phi3Options options;
    options.starts = starts;
    options.local_solves = 16;
    options.adaptive = false;
    options.prove = false;
    const Phi3Result r = Phi3Solver(s.fleet, s.grid, s.spec, options).Solve(zeta);
    ASSERT_FALSE(r.controls.size() == 0);
    best = std::max(best, r.phi3);
  }
  EXPECT_GT(best, 53.74);
  Phi3BoundSolver bound(s.fleet, s.grid, s.spec);
  for (int K : {6, 8}) {
    EXPECT_GE(bound.PairRelaxation(zeta, 0, 1, K, best * (1.0 + 1e-3)).upper_bound, best)
        << "K = " << K;
  }
}

TEST(Phi3BoundTest, AModelWithoutEnclosuresProvesNothing) {
  // A model that does not enclose its dynamics: no bound is claimed.
  class Opaque : public UnicycleModel {
   public:
    bool EncloseDynamics(const Interval*, const Interval*, Interval*, Interval*,
                         Interval*) const override {
      return false;
    }
  };
  const Fleet fleet({std::make_shared<const Opaque>(), std::make_shared<const Opaque>()});
  const TimeGrid grid(7.0, 35, 7.0);
  const ProblemSpec spec = test::PaperSafetySpec(23.0, SeparationKind::kGrid);
  Phi3BoundSolver bound(fleet, grid, spec);
  const Eigen::VectorXd zeta = HeadOn(23.0, 16.0, 16.0, 2);
  EXPECT_FALSE(std::isfinite(bound.Apriori(zeta).upper_bound));
  const Phi3Bound b = bound.PairRelaxation(zeta, 0, 1, 6, 10.0);
  EXPECT_FALSE(std::isfinite(b.upper_bound));
}

TEST(Phi3BoundTest, OptionsAreValidated) {
  Phi3BoundOptions o;
  std::string error;
  EXPECT_TRUE(o.Validate(&error));
  o.max_nodes = 0;
  EXPECT_FALSE(o.Validate(&error));
  EXPECT_NE(error.find("max_nodes"), std::string::npos);
  o = {};
  o.rounds = 0;
  EXPECT_FALSE(o.Validate(&error));
  EXPECT_NE(error.find("rounds"), std::string::npos);
}

}  // namespace
}  // namespace fleetrhc
