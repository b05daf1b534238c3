// Pairwise separations d^2_ij(k) (39), the continuous segment closest approach, phi2 (41) as a
// minimum of pieces, and the chain rule through the rollout.
#include "fleetrhc/problem/separation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <ostream>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "fleetrhc/problem/fleet_function.h"
#include "test_util.h"

namespace fleetrhc {
namespace {

using test::UnicycleState;

constexpr double kPi = std::numbers::pi;

// Two paper drones at 16 m/s flying head-on along parallel lines `offset` m apart, starting
// 23 m apart along x (the worst case of Sect. 5 when offset = 0). The closing speed is 32 m/s,
// 6.4 m per step of sigma = 0.2 s, so q_x(k) = -23 + 6.4 k and the closest approach is at
// t = 23/32 s, inside step 3 at s* = (23/6.4 - 3) = 0.59375.
Eigen::VectorXd HeadOnZeta(double offset) {
  Eigen::VectorXd zeta(8);
  zeta << UnicycleState(-11.5, -offset / 2, 16.0, 0.0), UnicycleState(11.5, offset / 2, 16.0, kPi);
  return zeta;
}

class HeadOnTest : public ::testing::Test {
 protected:
  HeadOnTest() : fleet_(test::MakePaperFleet(2)), grid_(test::PaperGrid()), t_(fleet_, grid_) {}
  void Rollout(double offset) {
    t_.Compute(HeadOnZeta(offset), Eigen::VectorXd::Zero(fleet_.total_control_dim(35)));
  }
  Fleet fleet_;
  TimeGrid grid_;
  FleetTrajectory t_;
};

TEST_F(HeadOnTest, GridDistancesAreHandComputable) {
  Rollout(2.0);
  for (int k = 0; k <= 35; ++k) {
    const double qx = -23.0 + 6.4 * k;
    EXPECT_NEAR(PairDistanceSquared(0, 1, k).Evaluate(t_, nullptr), qx * qx + 4.0, 1e-9) << k;
    EXPECT_NEAR(PairDistanceSquared(1, 0, k).Evaluate(t_, nullptr), qx * qx + 4.0, 1e-9) << k;
  }
}

// With a 2 m offset the drones pass 2 m apart between grid points 3 and 4; the grid sees at
// best sqrt(2.6^2 + 2^2) = 3.28 m at k = 4, overstating the true closest approach by 1.28 m.
TEST_F(HeadOnTest, ContinuousMinimumIsTheAnalyticClosestApproach) {
  Rollout(2.0);
  const SeparationSummary grid = SummarizeSeparation(t_, 35, SeparationKind::kGrid);
  const SeparationSummary continuous = SummarizeSeparation(t_, 35, SeparationKind::kContinuous);
  EXPECT_NEAR(grid.distance_squared, 2.6 * 2.6 + 4.0, 1e-9);
  EXPECT_EQ(grid.step, 4);
  EXPECT_EQ(grid.vehicle_i, 0);
  EXPECT_EQ(grid.vehicle_j, 1);
  EXPECT_NEAR(continuous.distance_squared, 4.0, 1e-9);  // the offset, squared
  EXPECT_EQ(continuous.step, 3);
  EXPECT_NEAR(continuous.segment_parameter, 0.59375, 1e-12);
  EXPECT_EQ(continuous.vehicle_i, 0);
  EXPECT_EQ(continuous.vehicle_j, 1);
  EXPECT_LE(continuous.distance_squared, grid.distance_squared);
  EXPECT_GT(std::sqrt(grid.distance_squared) - std::sqrt(continuous.distance_squared), 1.0);

  // phi2 (41) and its continuous counterpart as single functions agree with the summaries.
  EXPECT_EQ(MakeMinSeparation(2, 35, SeparationKind::kGrid)->Evaluate(t_, nullptr),
            grid.distance_squared);
  EXPECT_EQ(MakeMinSeparation(2, 35, SeparationKind::kContinuous)->Evaluate(t_, nullptr),
            continuous.distance_squared);
}

// Exactly head-on (the paper's worst case): the Euler segments cross, so the continuous
// separation is 0 while the grid still reports 2.6 m.
TEST_F(HeadOnTest, ExactlyHeadOnSegmentsCollide) {
  Rollout(0.0);
  const SeparationSummary grid = SummarizeSeparation(t_, 35, SeparationKind::kGrid);
  const SeparationSummary continuous = SummarizeSeparation(t_, 35, SeparationKind::kContinuous);
  EXPECT_NEAR(std::sqrt(grid.distance_squared), 2.6, 1e-9);
  EXPECT_NEAR(continuous.distance_squared, 0.0, 1e-18);
  EXPECT_EQ(continuous.step, 3);
}

TEST_F(HeadOnTest, SegmentClosestParameterInteriorAndClamped) {
  Rollout(2.0);
  // Step 3 contains the closest approach.
  const SegmentDistanceSquared interior(0, 1, 3);
  EXPECT_NEAR(interior.ClosestParameter(t_), 0.59375, 1e-12);
  EXPECT_NEAR(interior.Evaluate(t_, nullptr), 4.0, 1e-9);
  // Approaching all along step 1: clamped at s = 1, the value is d^2(2).
  const SegmentDistanceSquared approaching(0, 1, 1);
  EXPECT_EQ(approaching.ClosestParameter(t_), 1.0);
  EXPECT_DOUBLE_EQ(approaching.Evaluate(t_, nullptr),
                   PairDistanceSquared(0, 1, 2).Evaluate(t_, nullptr));
  // Receding all along step 10: clamped at s = 0, the value is d^2(10).
  const SegmentDistanceSquared receding(0, 1, 10);
  EXPECT_EQ(receding.ClosestParameter(t_), 0.0);
  EXPECT_DOUBLE_EQ(receding.Evaluate(t_, nullptr),
                   PairDistanceSquared(0, 1, 10).Evaluate(t_, nullptr));
}

// Gradients of the head-on segments (closest point interior, clamped at 1, clamped at 0)
// at small random controls; the clamping regime is asserted first so each case is what it says.
TEST_F(HeadOnTest, SegmentGradientsMatchFiniteDifferences) {
  std::mt19937 rng(31);
  const Eigen::VectorXd zeta = HeadOnZeta(2.0);
  const Eigen::VectorXd u = test::RandomControls(fleet_, 35, &rng, 0.3);
  t_.Compute(zeta, u);
  struct Case {
    int step;
    double s_lo, s_hi;
  };
  for (const Case& c : {Case{3, 0.1, 0.9}, Case{1, 1.0, 1.0}, Case{10, 0.0, 0.0}}) {
    const SegmentDistanceSquared segment(0, 1, c.step);
    const double s = segment.ClosestParameter(t_);
    EXPECT_GE(s, c.s_lo) << c.step;
    EXPECT_LE(s, c.s_hi) << c.step;
    EXPECT_TRUE(test::ControlGradientMatches(segment, fleet_, grid_, zeta, u));
    EXPECT_TRUE(test::InitialStateGradientMatches(segment, fleet_, grid_, zeta, u));
    const SegmentDistanceSquared swapped(1, 0, c.step);
    EXPECT_DOUBLE_EQ(swapped.Evaluate(t_, nullptr), segment.Evaluate(t_, nullptr));
    EXPECT_TRUE(test::ControlGradientMatches(swapped, fleet_, grid_, zeta, u));
  }
}

// Random trajectories of three fleets: the paper fleet, every 2-D model, and one with
// positions at other state indices.
struct SeparationFleetCase {
  std::string name;
  Fleet (*make)();
  friend void PrintTo(const SeparationFleetCase& c, std::ostream* os) { *os << c.name; }
};

class SeparationGradientTest : public ::testing::TestWithParam<SeparationFleetCase> {
 protected:
  SeparationGradientTest() : fleet_(GetParam().make()), grid_(test::PaperGrid()), rng_(41) {
    zeta_ = test::RandomInitialState(fleet_, &rng_);
    u_ = test::RandomControls(fleet_, grid_.steps(), &rng_);
  }
  Fleet fleet_;
  TimeGrid grid_;
  std::mt19937 rng_;
  Eigen::VectorXd zeta_, u_;
};

TEST_P(SeparationGradientTest, PairDistanceSquaredAllPairs) {
  const int nv = fleet_.size();
  for (int i = 0; i < nv; ++i) {
    for (int j = i + 1; j < nv; ++j) {
      for (int k : {0, 1, 7, 20, 35}) {
        const PairDistanceSquared d2(i, j, k);
        EXPECT_TRUE(test::ControlGradientMatches(d2, fleet_, grid_, zeta_, u_));
        EXPECT_TRUE(test::InitialStateGradientMatches(d2, fleet_, grid_, zeta_, u_));
      }
    }
  }
}

TEST_P(SeparationGradientTest, SegmentDistanceSquaredAllPairs) {
  const int nv = fleet_.size();
  for (int i = 0; i < nv; ++i) {
    for (int j = i + 1; j < nv; ++j) {
      for (int k : {0, 6, 19, 34}) {
        const SegmentDistanceSquared seg(i, j, k);
        EXPECT_TRUE(test::ControlGradientMatches(seg, fleet_, grid_, zeta_, u_));
        EXPECT_TRUE(test::InitialStateGradientMatches(seg, fleet_, grid_, zeta_, u_));
      }
    }
  }
}

// The pair value equals |p_i - p_j|^2 read from the states through the position indices.
TEST_P(SeparationGradientTest, PairDistanceReadsPositionEntries) {
  FleetTrajectory t(fleet_, grid_);
  t.Compute(zeta_, u_);
  for (int i = 0; i < fleet_.size(); ++i) {
    for (int j = 0; j < fleet_.size(); ++j) {
      if (i == j) continue;
      const int k = 12;
      double expected = 0.0;
      for (int a = 0; a < fleet_.position_dim(); ++a) {
        const double diff = t.State(i, k)(fleet_.position_indices(i)[a]) -
                            t.State(j, k)(fleet_.position_indices(j)[a]);
        expected += diff * diff;
      }
      EXPECT_NEAR(PairDistanceSquared(i, j, k).Evaluate(t, nullptr), expected, 1e-12 * expected);
    }
  }
}

// Between grid points the straight segments can only come closer than their endpoints, and
// the continuous minimum never exceeds the grid minimum.
TEST_P(SeparationGradientTest, ContinuousNeverExceedsGrid) {
  FleetTrajectory t(fleet_, grid_);
  for (int trial = 0; trial < 5; ++trial) {
    t.Compute(test::RandomInitialState(fleet_, &rng_, 30.0),
              test::RandomControls(fleet_, grid_.steps(), &rng_));
    for (int i = 0; i < fleet_.size(); ++i) {
      for (int j = i + 1; j < fleet_.size(); ++j) {
        for (int k = 0; k < 35; ++k) {
          // A clamped end computes q0 + 1 (q1 - q0), which may differ from q1 by an ulp.
          const double seg = SegmentDistanceSquared(i, j, k).Evaluate(t, nullptr);
          const double rounding = 1.0 + 1e-12;
          EXPECT_LE(seg, rounding * PairDistanceSquared(i, j, k).Evaluate(t, nullptr));
          EXPECT_LE(seg, rounding * PairDistanceSquared(i, j, k + 1).Evaluate(t, nullptr));
          EXPECT_GE(seg, 0.0);
        }
      }
    }
    EXPECT_LE(SummarizeSeparation(t, 35, SeparationKind::kContinuous).distance_squared,
              SummarizeSeparation(t, 35, SeparationKind::kGrid).distance_squared);
  }
}

// phi2 (41) as an ExtremumFunction: its value is the smallest piece, its gradient that
// piece's. Checked where the minimum is unique by a margin (1 m^2, far more than a finite-
// difference step moves any piece), binds after k = 0 (so it depends on the controls) and, for
// segments, at an interior s* (at a clamped end two segments tie at their common grid point).
TEST_P(SeparationGradientTest, MinSeparationAtUniqueMinimum) {
  for (const SeparationKind kind : {SeparationKind::kGrid, SeparationKind::kContinuous}) {
    SCOPED_TRACE(ToString(kind));
    const auto phi2 = MakeMinSeparation(fleet_.size(), 35, kind);
    FleetTrajectory t(fleet_, grid_);
    bool found = false;
    Eigen::VectorXd zeta, u;
    std::vector<double> values;
    int arg = -1;
    for (int trial = 0; trial < 200 && !found; ++trial) {
      zeta = test::RandomInitialState(fleet_, &rng_, 40.0);
      u = test::RandomControls(fleet_, grid_.steps(), &rng_);
      t.Compute(zeta, u);
      values.clear();
      for (const auto& piece : phi2->pieces()) values.push_back(piece->Evaluate(t, nullptr));
      arg = phi2->ArgExtremum(t);
      std::vector<double> sorted = values;
      std::sort(sorted.begin(), sorted.end());
      const FleetFunction& binding = *phi2->pieces()[arg];
      bool interior = true;
      if (kind == SeparationKind::kContinuous) {
        const double s = static_cast<const SegmentDistanceSquared&>(binding).ClosestParameter(t);
        interior = s > 0.05 && s < 0.95;
      }
      found = binding.Step() > 0 && interior && sorted[1] - sorted[0] > 1.0;
    }
    ASSERT_TRUE(found) << "no trajectory with a unique, control-dependent minimum";
    const double smallest = *std::min_element(values.begin(), values.end());
    EXPECT_EQ(values[arg], smallest);
    EXPECT_EQ(phi2->Evaluate(t, nullptr), smallest);

    Partials partials;
    const int n = fleet_.total_control_dim(35);
    Eigen::VectorXd grad(n), piece_grad(n);
    EvaluateWithGradient(*phi2, t, &partials, grad);
    EvaluateWithGradient(*phi2->pieces()[arg], t, &partials, piece_grad);
    EXPECT_EQ(grad, piece_grad);
    EXPECT_GT(grad.norm(), 0.0);
    EXPECT_TRUE(test::ControlGradientMatches(*phi2, fleet_, grid_, zeta, u));
    EXPECT_TRUE(test::InitialStateGradientMatches(*phi2, fleet_, grid_, zeta, u));

    const SeparationSummary summary = SummarizeSeparation(t, 35, kind);
    EXPECT_EQ(summary.distance_squared, smallest);
    EXPECT_EQ(std::vector<int>({summary.vehicle_i, summary.vehicle_j}),
              phi2->pieces()[arg]->Vehicles());
    EXPECT_EQ(summary.step, phi2->pieces()[arg]->Step());
  }
}

INSTANTIATE_TEST_SUITE_P(
    Fleets, SeparationGradientTest,
    ::testing::Values(SeparationFleetCase{"PaperFleet", [] { return test::MakePaperFleet(); }},
                      SeparationFleetCase{"Mixed2d", test::MakeMixed2dFleet},
                      SeparationFleetCase{"Mixed3d", test::MakeMixed3dFleet},
                      SeparationFleetCase{"Reordered", test::MakeReorderedFleet}),
    [](const ::testing::TestParamInfo<SeparationFleetCase>& param_info) {
      return param_info.param.name;
    });

TEST(SeparationPiecesTest, CountsAndStableOrder) {
  const FunctionList grid = MakeSeparationPieces(4, 35, SeparationKind::kGrid);
  const FunctionList continuous = MakeSeparationPieces(4, 35, SeparationKind::kContinuous);
  ASSERT_EQ(grid.size(), 6u * 36u);
  ASSERT_EQ(continuous.size(), 6u * 35u);
  size_t g = 0, c = 0;
  for (int i = 0; i < 4; ++i) {
    for (int j = i + 1; j < 4; ++j) {
      for (int k = 0; k <= 35; ++k, ++g) {
        EXPECT_EQ(grid[g]->Kind(), "pair_distance_sq");
        EXPECT_EQ(grid[g]->Vehicles(), (std::vector<int>{i, j}));
        EXPECT_EQ(grid[g]->Step(), k);
        EXPECT_EQ(grid[g]->LastStateStep(), k);
      }
      for (int k = 0; k < 35; ++k, ++c) {
        EXPECT_EQ(continuous[c]->Kind(), "segment_distance_sq");
        EXPECT_EQ(continuous[c]->Vehicles(), (std::vector<int>{i, j}));
        EXPECT_EQ(continuous[c]->Step(), k);
        EXPECT_EQ(continuous[c]->LastStateStep(), k + 1);
      }
    }
  }
}

TEST(SeparationPiecesTest, NamesAndKinds) {
  EXPECT_EQ(PairDistanceSquared(0, 1, 5).Name(), "pair_distance_sq[0,1]@5");
  EXPECT_EQ(SegmentDistanceSquared(1, 3, 0).Name(), "segment_distance_sq[1,3]@0");
  const auto phi2 = MakeMinSeparation(4, 35, SeparationKind::kGrid);
  EXPECT_EQ(phi2->Kind(), "min_distance_sq");
  EXPECT_EQ(phi2->Name(), "min_distance_sq[0,1,2,3]");
  EXPECT_EQ(phi2->Vehicles(), (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(phi2->LastStateStep(), 35);
  const auto continuous = MakeMinSeparation(3, 35, SeparationKind::kContinuous);
  EXPECT_EQ(continuous->Kind(), "min_distance_sq_continuous");
  EXPECT_EQ(continuous->pieces().size(), 3u * 35u);
  EXPECT_EQ(continuous->LastStateStep(), 35);
}

TEST(SeparationKindTest, StringRoundTrip) {
  for (const SeparationKind kind : {SeparationKind::kGrid, SeparationKind::kContinuous}) {
    SeparationKind parsed =
        kind == SeparationKind::kGrid ? SeparationKind::kContinuous : SeparationKind::kGrid;
    ASSERT_TRUE(FromString(ToString(kind), &parsed));
    EXPECT_EQ(parsed, kind);
  }
  EXPECT_EQ(ToString(SeparationKind::kGrid), "grid");
  EXPECT_EQ(ToString(SeparationKind::kContinuous), "continuous");
  SeparationKind unchanged = SeparationKind::kContinuous;
  EXPECT_FALSE(FromString("Grid", &unchanged));
  EXPECT_FALSE(FromString("", &unchanged));
  EXPECT_EQ(unchanged, SeparationKind::kContinuous);
}

TEST(ExtremumFunctionTest, MaxOfPiecesAndBookkeeping) {
  const Fleet fleet = test::MakePaperFleet();
  const TimeGrid grid = test::PaperGrid();
  std::mt19937 rng(51);
  const Eigen::VectorXd zeta = test::RandomInitialState(fleet, &rng);
  const Eigen::VectorXd u = test::RandomControls(fleet, 35, &rng);
  FunctionList pieces;
  pieces.push_back(std::make_unique<PairDistanceSquared>(0, 1, 10));
  pieces.push_back(std::make_unique<PairDistanceSquared>(2, 3, 30));
  pieces.push_back(std::make_unique<SegmentDistanceSquared>(1, 3, 20));
  const ExtremumFunction max_f(ExtremumFunction::Type::kMax, "max_test", std::move(pieces));
  EXPECT_EQ(max_f.Kind(), "max_test");
  EXPECT_EQ(max_f.Vehicles(), (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(max_f.LastStateStep(), 30);
  FleetTrajectory t(fleet, grid);
  t.Compute(zeta, u);
  double largest = -1.0;
  for (const auto& p : max_f.pieces()) largest = std::max(largest, p->Evaluate(t, nullptr));
  EXPECT_EQ(max_f.Evaluate(t, nullptr), largest);
  EXPECT_EQ(max_f.pieces()[max_f.ArgExtremum(t)]->Evaluate(t, nullptr), largest);
  EXPECT_TRUE(test::ControlGradientMatches(max_f, fleet, grid, zeta, u));

  EXPECT_THROW(ExtremumFunction(ExtremumFunction::Type::kMin, "empty", FunctionList{}),
               std::invalid_argument);
}

TEST(ChainRuleTest, PartialsAccumulateAndStepZeroHasNoControlGradient) {
  const Fleet fleet = test::MakePaperFleet();
  const TimeGrid grid = test::PaperGrid();
  std::mt19937 rng(52);
  RolloutOptions options;
  options.initial_state_sensitivities = true;
  FleetTrajectory t(fleet, grid, options);
  t.Compute(test::RandomInitialState(fleet, &rng), test::RandomControls(fleet, 35, &rng));
  const int n = fleet.total_control_dim(35);
  Partials partials;
  Eigen::VectorXd grad = Eigen::VectorXd::Constant(n, 1.0);
  // d^2(0) depends on zeta only: zero control gradient (and grad is overwritten, not added to).
  EvaluateWithGradient(PairDistanceSquared(0, 1, 0), t, &partials, grad);
  EXPECT_EQ(grad, Eigen::VectorXd::Zero(n));
  Eigen::VectorXd zeta_grad(fleet.total_state_dim());
  ChainRuleInitialState(t, partials, zeta_grad);
  // dd^2/dp_0 = 2 (p_0 - p_1) and dd^2/dp_1 = -2 (p_0 - p_1) at k = 0.
  const Eigen::Vector2d q = t.State(0, 0).head<2>() - t.State(1, 0).head<2>();
  EXPECT_NEAR((zeta_grad.segment<2>(0) - 2.0 * q).norm(), 0.0, 1e-12);
  EXPECT_NEAR((zeta_grad.segment<2>(4) + 2.0 * q).norm(), 0.0, 1e-12);
  EXPECT_EQ(zeta_grad.segment<4>(8), Eigen::Vector4d::Zero());

  // Partials of two functions added into one object give the sum of the gradients.
  Eigen::VectorXd g1(n), g2(n), g12(n);
  EvaluateWithGradient(PairDistanceSquared(0, 1, 9), t, &partials, g1);
  EvaluateWithGradient(PairDistanceSquared(1, 2, 30), t, &partials, g2);
  partials.Clear();
  PairDistanceSquared(0, 1, 9).Evaluate(t, &partials);
  PairDistanceSquared(1, 2, 30).Evaluate(t, &partials);
  ChainRule(t, partials, g12);
  EXPECT_NEAR((g12 - g1 - g2).norm(), 0.0, 1e-12 * g12.norm());
}

TEST(ChainRuleTest, ThrowsBeyondSensitivitySteps) {
  const Fleet fleet = test::MakePaperFleet();
  const TimeGrid grid(14.0, 70, 7.0);
  std::mt19937 rng(53);
  RolloutOptions options;
  options.sensitivity_steps = 35;
  FleetTrajectory t(fleet, grid, options);
  t.Compute(test::RandomInitialState(fleet, &rng), test::RandomControls(fleet, 70, &rng));
  Partials partials;
  Eigen::VectorXd grad(fleet.total_control_dim(70));
  EXPECT_NO_THROW(EvaluateWithGradient(PairDistanceSquared(0, 1, 35), t, &partials, grad));
  EXPECT_THROW(EvaluateWithGradient(PairDistanceSquared(0, 1, 36), t, &partials, grad),
               std::logic_error);
  // The segment of step 35 reads z(36).
  EXPECT_THROW(EvaluateWithGradient(SegmentDistanceSquared(0, 1, 35), t, &partials, grad),
               std::logic_error);
}

// Gradients need the control sensitivities: without them ChainRule must refuse (it used to
// read past the sensitivity buffer: a crash with no sensitivities, a wrong gradient or a heap
// overflow with initial-state sensitivities only).
TEST(ChainRuleTest, ThrowsWithoutControlSensitivities) {
  const Fleet fleet = test::MakePaperFleet(2);
  const TimeGrid grid = test::PaperGrid();
  std::mt19937 rng(54);
  const Eigen::VectorXd zeta = test::RandomInitialState(fleet, &rng);
  const Eigen::VectorXd u = test::RandomControls(fleet, 35, &rng);
  for (const bool initial_state : {false, true}) {
    RolloutOptions options;
    options.control_sensitivities = false;
    options.initial_state_sensitivities = initial_state;
    FleetTrajectory t(fleet, grid, options);
    t.Compute(zeta, u);
    Partials partials;
    Eigen::VectorXd grad(u.size());
    for (int k : {1, 20, 35}) {
      EXPECT_THROW(EvaluateWithGradient(PairDistanceSquared(0, 1, k), t, &partials, grad),
                   std::logic_error)
          << "initial_state_sensitivities = " << initial_state << ", k = " << k;
    }
  }
}

// A NaN anywhere in the trajectory makes the minimum NaN: it is never skipped in favour of a
// finite piece (the checker would otherwise report a finite min distance for a broken run).
TEST(SeparationNanTest, NanPropagatesToTheMinimum) {
  const Fleet fleet = test::MakePaperFleet(3);
  std::mt19937 rng(4);
  Eigen::VectorXd zeta = test::RandomInitialState(fleet, &rng);
  Eigen::VectorXd u = test::RandomControls(fleet, 35, &rng);
  u(fleet.control_offset(2, 35) + 2 * 10) = std::numeric_limits<double>::quiet_NaN();
  FleetTrajectory t(fleet, TimeGrid(7.0, 35, 7.0));
  t.Compute(zeta, u);
  for (SeparationKind kind : {SeparationKind::kGrid, SeparationKind::kContinuous}) {
    EXPECT_TRUE(std::isnan(SummarizeSeparation(t, 35, kind).distance_squared));
    EXPECT_TRUE(std::isnan(MakeMinSeparation(3, 35, kind)->Evaluate(t, nullptr)));
  }
}

}  // namespace
}  // namespace fleetrhc
