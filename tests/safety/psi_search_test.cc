#include "fleetrhc/safety/psi_search.h"

#include "fleetrhc/safety/certification.h"
#include "fleetrhc/safety/psi_verification.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "fleetrhc/models/builtin_models.h"
#include "fleetrhc/safety/encounters.h"
#include "fleetrhc/safety/evaluation_store.h"
#include "fleetrhc/safety/initial_state_domain.h"
#include "fleetrhc/safety/initial_state_sampler.h"
#include "safety/drone_problem.h"

namespace fleetrhc {
namespace {

// Records every evaluation the search asks for (it still answers from memory).
class RecordingStore : public MemoryEvaluationStore {
 public:
  void Save(const std::string& key, const Phi3Record& record) override {
    MemoryEvaluationStore::Save(key, record);
    std::lock_guard<std::mutex> lock(mutex_);
    saved_.push_back(record);
    keys_.push_back(key);
  }
  std::vector<Phi3Record> saved_;
  std::vector<std::string> keys_;
  std::mutex mutex_;
};

double MinPairDistance(const Fleet& fleet, const Eigen::VectorXd& zeta) {
  double best = INFINITY;
  for (int i = 0; i < fleet.size(); ++i) {
    for (int j = i + 1; j < fleet.size(); ++j) {
      best = std::min(best, std::hypot(zeta(fleet.state_offset(i)) - zeta(fleet.state_offset(j)),
                                       zeta(fleet.state_offset(i) + 1) -
                                           zeta(fleet.state_offset(j) + 1)));
    }
  }
  return best;
}

TEST(InitialStateDomainTest, RepairBringsNearbyPointsIntoIrAndLeavesInnerPointsAlone) {
  DroneProblem p(4, 10);
  InitialStateDomain domain(p.fleet, p.spec, 23.0);
  InitialStateSampler sampler(p.fleet, p.spec, 23.0, 5);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (uint64_t s = 0; s < 50; ++s) {
    Eigen::VectorXd zeta;
    ASSERT_TRUE(sampler.Sample(s, &zeta));
    Eigen::VectorXd same = zeta;
    ASSERT_TRUE(domain.Repair(&same));
    EXPECT_EQ(same, zeta) << "a point of I(r) must not move";
    // Perturb hard: speeds out of [13, 16], positions out of the disk, pairs too close.
    Eigen::VectorXd bad = zeta;
    for (int c = 0; c < bad.size(); ++c) bad(c) += (c % 4 < 2 ? 60.0 : 3.0) * noise(rng);
    bad(4) = bad(0) + 1.0;  // vehicle 1 one metre from vehicle 0
    bad(5) = bad(1);
    ASSERT_TRUE(domain.Repair(&bad)) << "sample " << s;
    EXPECT_TRUE(domain.Contains(bad));
    EXPECT_GE(MinPairDistance(p.fleet, bad), 23.0);
    for (int i = 0; i < 4; ++i) {
      EXPECT_GE(bad(4 * i + 2), 13.0);
      EXPECT_LE(bad(4 * i + 2), 16.0);
      EXPECT_LE(std::hypot(bad(4 * i), bad(4 * i + 1)), 150.0);
    }
  }
  // Scales: r/4 along positions, a quarter of the sampled spread otherwise.
  EXPECT_DOUBLE_EQ(domain.scales()(0), 23.0 / 4.0);
  EXPECT_GT(domain.scales()(2), 0.5);  // speed spread ~ 3 m/s
  EXPECT_LE(domain.scales()(2), 0.75);
  EXPECT_GT(domain.scales()(3), 1.0);  // heading spread ~ 2 pi
}

// The cluster geometry: the closest two vehicles exactly `side` apart (a hair more) whatever
// the shape; the regular polygon without offsets; every vehicle aimed at the circle's centre
// turned by its twist, at its speed.
TEST(ClusterGeometryTest, ClosestPairIsTheSideForEveryShapeAndHeadingsAimAtTheCentre) {
  const Eigen::VectorXd centre = Eigen::Vector2d(3.0, -2.0);
  for (const std::vector<double>& offsets :
       {std::vector<double>{}, std::vector<double>{0.0, -0.19, 0.19},
        std::vector<double>{0.1, 0.3, -0.2}, std::vector<double>{0.0, 0.2, -0.1, 0.05}}) {
    const int k = offsets.size() == 4 ? 4 : 3;
    ClusterEncounter e;
    e.side = 27.5;
    e.offsets = offsets;
    for (int m = 0; m < k; ++m) {
      e.twists.push_back(0.05 * m);
      e.speeds.push_back(14.0 + m);
    }
    std::vector<Eigen::VectorXd> p, v;
    ClusterGeometry(e, centre, 0.7, &p, &v);
    ASSERT_EQ(static_cast<int>(p.size()), k);
    double closest = INFINITY, radius = (p[0] - centre).norm();
    for (int a = 0; a < k; ++a) {
      EXPECT_NEAR((p[a] - centre).norm(), radius, 1e-9) << "all on one circle";
      for (int b = a + 1; b < k; ++b) closest = std::min(closest, (p[a] - p[b]).norm());
      // The heading: the direction to the centre turned by the twist.
      const Eigen::VectorXd in = (centre - p[a]).normalized();
      const double turned = std::atan2(in(0) * v[a](1) - in(1) * v[a](0), in.dot(v[a]));
      EXPECT_NEAR(turned, e.twists[a], 1e-9);
      EXPECT_NEAR(v[a].norm(), e.speeds[a], 1e-9);
    }
    EXPECT_GE(closest, 27.5);
    EXPECT_NEAR(closest, 27.5, 1e-9);
    if (offsets.empty()) {
      EXPECT_NEAR(radius, 27.5 / std::sqrt(3.0), 1e-9) << "the regular triangle";
    }
  }
}

// A polygon given by its vertices (the attack's coordinates): each vertex at its distance and
// angle from vertex 0, the first side along the rotation, a hair beyond so that a side held
// at r stays r; the vertices' centroid at the centre; every vehicle aimed at the centroid
// turned by its twist.
TEST(ClusterGeometryTest, APolygonPutsEachVertexAtItsDistanceAndAngleFromTheFirst) {
  const Eigen::VectorXd centre = Eigen::Vector2d(3.0, -2.0);
  const double rotation = 0.7;
  for (const std::vector<double>& polygon :
       {std::vector<double>{27.5, 27.5, 1.17}, std::vector<double>{27.5, 47.0, 0.55, 27.5, 1.2}}) {
    const int k = static_cast<int>(polygon.size() + 3) / 2;
    ClusterEncounter e;
    e.polygon = polygon;
    for (int m = 0; m < k; ++m) {
      e.twists.push_back(0.05 * m - 0.04);
      e.speeds.push_back(13.0 + m);
    }
    std::vector<Eigen::VectorXd> p, v;
    ClusterGeometry(e, centre, rotation, &p, &v);
    ASSERT_EQ(static_cast<int>(p.size()), k);
    Eigen::VectorXd centroid = Eigen::Vector2d::Zero();
    for (const Eigen::VectorXd& q : p) centroid += q / k;
    EXPECT_NEAR((centroid - centre).norm(), 0.0, 1e-9);
    for (int m = 1; m < k; ++m) {
      const Eigen::VectorXd from = p[m] - p[0];
      const double distance = m == 1 ? polygon[0] : polygon[2 * m - 3];
      const double angle = m == 1 ? 0.0 : polygon[2 * m - 2];
      EXPECT_GE(from.norm(), distance);
      EXPECT_NEAR(from.norm(), distance, 1e-9);
      EXPECT_NEAR(std::remainder(std::atan2(from(1), from(0)) - rotation - angle, 2.0 * M_PI),
                  0.0, 1e-12);
    }
    for (int m = 0; m < k; ++m) {
      const Eigen::VectorXd in = (centre - p[m]).normalized();
      const double turned = std::atan2(in(0) * v[m](1) - in(1) * v[m](0), in.dot(v[m]));
      EXPECT_NEAR(turned, e.twists[m], 1e-9);
      EXPECT_NEAR(v[m].norm(), e.speeds[m], 1e-9);
    }
  }
}

// d phi3 / d zeta from the multipliers (the envelope theorem) against central differences of
// phi3 itself, each re-solved locally from the solution's controls.
TEST(Phi3ZetaGradientTest, MatchesFiniteDifferencesOfPhi3) {
  DroneProblem p(2, 20);
  Phi3Solver solver(p.fleet, p.grid, p.spec);
  // Head-on at 23 m with an offset: phi3 is set by one pair at one step, a smooth regime.
  const Eigen::VectorXd zeta = States({{0, 0, 14, 0.3}, {23, 2, 15, 3.0}});
  const Phi3Result at = solver.Solve(zeta);
  ASSERT_EQ(at.status, Phi3Status::kOptimal) << at.message;
  ASSERT_EQ(at.zeta_gradient.size(), zeta.size());
  const double h = 1e-4;
  for (int c = 0; c < zeta.size(); ++c) {
    Eigen::VectorXd plus = zeta, minus = zeta;
    plus(c) += h;
    minus(c) -= h;
    const MinimaxResult up = solver.SolveLocal(plus, at.controls);
    const MinimaxResult down = solver.SolveLocal(minus, at.controls);
    ASSERT_EQ(up.status, SolverStatus::kConverged);
    ASSERT_EQ(down.status, SolverStatus::kConverged);
    const double fd = (-up.objective - -down.objective) / (2.0 * h);
    EXPECT_NEAR(at.zeta_gradient(c), fd, 1e-3 * (1.0 + std::abs(fd))) << "coordinate " << c;
  }
  EXPECT_GT(at.zeta_gradient.norm(), 1.0) << "a vacuous gradient would pass trivially";
}

PsiOptions SmallSearch(PsiMethod method, int samples, int threads) {
  PsiOptions o;
  o.method = method;
  o.samples = samples;
  o.threads = threads;
  o.seed = 7;
  o.descents = 4;
  o.confirm_starts = 8;
  o.edge_starts = 0;
  o.pair_evaluations = 80;
  o.pair_cases = 2;
  o.cluster_evaluations = 60;
  o.cluster_cases = 1;
  return o;
}

class PsiSearchTest : public ::testing::TestWithParam<PsiMethod> {};

// Every value entering psi is a verified phi3 at a point of I(r), psi is the least of them,
// and the budget is spent exactly.
TEST_P(PsiSearchTest, PsiIsTheLeastConfirmedPhi3OverPointsOfIr) {
  DroneProblem p(3, 35);  // Delta = 7 s: every start can separate again by (17)
  const double r = 20.0;
  PsiSearch search(p.fleet, p.grid, p.spec, SmallSearch(GetParam(), 60, 2));
  RecordingStore store;
  const PsiResult result = search.Run(r, &store);
  ASSERT_EQ(result.status, PsiStatus::kOk) << result.message;
  EXPECT_EQ(result.evaluations, 60);
  EXPECT_EQ(result.optimal + result.local + result.infeasible + result.failed, 60);
  int staged = 0;
  for (const PsiStage& stage : result.stages) staged += stage.evaluations;
  EXPECT_EQ(staged, 60) << "every evaluation belongs to a stage";
  EXPECT_GE(result.restarts, 1);
  InitialStateDomain domain(p.fleet, p.spec, r);
  double least_confirmed = INFINITY;
  for (size_t q = 0; q < store.saved_.size(); ++q) {
    const Phi3Record& rec = store.saved_[q];
    EXPECT_TRUE(domain.Contains(rec.zeta)) << "evaluated a point outside I(r)";
    EXPECT_EQ(rec.r, r);
    if (store.keys_[q].rfind("confirm:", 0) == 0 && rec.status != Phi3Status::kFailed) {
      least_confirmed = std::min(least_confirmed, rec.value);
    }
  }
  EXPECT_LE(result.psi, least_confirmed);
  // psi is the least best-estimate over configurations, and every candidate is in I(r).
  double least_candidate = INFINITY;
  for (const Phi3Record& c : result.candidates) {
    EXPECT_TRUE(domain.Contains(c.zeta));
    if (c.status != Phi3Status::kFailed) least_candidate = std::min(least_candidate, c.value);
  }
  EXPECT_EQ(result.psi, least_candidate);
  EXPECT_DOUBLE_EQ(result.psi_distance, std::sqrt(result.psi));
  EXPECT_EQ(result.certified, result.psi >= 16.0);
  // The worst case re-solved from scratch by an independent solver with many starts.
  Phi3Options wide;
  wide.local_solves = 16;
  Phi3Solver check(p.fleet, p.grid, p.spec, wide);
  const Phi3Result again = check.Solve(result.worst.zeta, r);
  ASSERT_TRUE(again.status == Phi3Status::kOptimal || again.status == Phi3Status::kLocal)
      << again.message << "; psi " << result.psi << " " << ToString(result.worst.status);
  EXPECT_GT(result.psi, 0.0) << "a degenerate (infeasible) worst case would test little";
  EXPECT_LE(again.phi3, result.psi * (1.0 + 1e-3) + 1e-9);
  // History: decreasing, ending at psi.
  ASSERT_FALSE(result.history.empty());
  for (size_t h = 1; h < result.history.size(); ++h) {
    EXPECT_LT(result.history[h].second, result.history[h - 1].second);
    EXPECT_GT(result.history[h].first, result.history[h - 1].first);
  }
  EXPECT_EQ(result.history.back().second, result.psi);
}

// The same seed gives bit-identical results with 1 and 2 threads; a second run on the same
// store replays every evaluation and ends identically.
TEST_P(PsiSearchTest, DeterministicAcrossThreadCountsAndResumable) {
  DroneProblem p(3, 20);
  MemoryEvaluationStore store;
  PsiSearch one(p.fleet, p.grid, p.spec, SmallSearch(GetParam(), 40, 1));
  PsiSearch two(p.fleet, p.grid, p.spec, SmallSearch(GetParam(), 40, 2));
  const PsiResult a = one.Run(20.0, nullptr);
  const PsiResult b = two.Run(20.0, &store);
  const PsiResult c = two.Run(20.0, &store);
  for (const PsiResult* x : {&b, &c}) {
    EXPECT_EQ(x->psi, a.psi);
    EXPECT_EQ(x->worst.zeta, a.worst.zeta);
    EXPECT_EQ(x->worst.controls, a.worst.controls);
    EXPECT_EQ(x->history, a.history);
    EXPECT_EQ(x->optimal, a.optimal);
    EXPECT_EQ(x->restarts, a.restarts);
    EXPECT_EQ(x->subfleet_evaluations, a.subfleet_evaluations);
    ASSERT_EQ(x->stages.size(), a.stages.size());
    for (size_t s = 0; s < a.stages.size(); ++s) {
      EXPECT_EQ(x->stages[s].name, a.stages[s].name);
      EXPECT_EQ(x->stages[s].evaluations, a.stages[s].evaluations);
      EXPECT_EQ(x->stages[s].best, a.stages[s].best);
    }
  }
  EXPECT_LT(b.reused, b.evaluations);  // only repeats within the run itself
  EXPECT_EQ(c.reused, 40) << "the second run must not redo finished evaluations";
}

// Hooke-Jeeves with a larger budget never finds less: its first evaluations are the same
// (the descent's are not: its screening is a share of the budget).
TEST(PsiSearchTest, HookeJeevesWithMoreBudgetNeverFindsLess) {
  DroneProblem p(3, 20);
  PsiSearch small(p.fleet, p.grid, p.spec, SmallSearch(PsiMethod::kHookeJeeves, 20, 2));
  PsiSearch large(p.fleet, p.grid, p.spec, SmallSearch(PsiMethod::kHookeJeeves, 60, 2));
  const PsiResult a = small.Run(20.0, nullptr);
  const PsiResult b = large.Run(20.0, nullptr);
  ASSERT_EQ(a.status, PsiStatus::kOk);
  ASSERT_EQ(b.status, PsiStatus::kOk);
  EXPECT_LE(b.psi, a.psi);
}

INSTANTIATE_TEST_SUITE_P(Methods, PsiSearchTest,
                         ::testing::Values(PsiMethod::kCombined, PsiMethod::kDescent,
                                           PsiMethod::kHookeJeeves),
                         [](const auto& param_info) {
                           std::string name = ToString(param_info.param);
                           name.erase(std::remove(name.begin(), name.end(), '-'), name.end());
                           return name;
                         });

// Both searches beat plain random sampling on the same budget on the paper's fleet.
TEST(PsiSearchTest, SearchesImproveOnRandomSamplingOfTheSameBudget) {
  DroneProblem p(4, 35);
  const int budget = 120;
  PsiOptions screen_only = SmallSearch(PsiMethod::kDescent, budget, 2);
  screen_only.screen_fraction = 1.0;  // every evaluation a (seeded) random vector
  PsiSearch random(p.fleet, p.grid, p.spec, screen_only);
  PsiSearch descent(p.fleet, p.grid, p.spec, SmallSearch(PsiMethod::kDescent, budget, 2));
  const PsiResult base = random.Run(23.0, nullptr);
  const PsiResult best = descent.Run(23.0, nullptr);
  ASSERT_EQ(base.status, PsiStatus::kOk);
  ASSERT_EQ(best.status, PsiStatus::kOk);
  EXPECT_LT(best.psi, base.psi);
}

// Seeds are the first points evaluated, and a seed outside I(r) is refused.
// The pair stage's grid holds the speed bounds and the exact head-on alignment at D = r: on
// a budget of the grid alone it finds the worst pair of the paper's drones at r = 27 m, both
// at v_max (skip the bounds and it cannot), and the stage is reported.
TEST(PsiSearchTest, PairStageFindsTheHeadOnPairAtTheSpeedBounds) {
  DroneProblem p(2, 35, 27.0);
  PsiOptions o = SmallSearch(PsiMethod::kCombined, 3, 2);
  o.pair_evaluations = 135;  // 3 speed pairs x 5 angles x 9 phases: no refinement
  o.pair_cases = 1;
  o.cluster_evaluations = 0;
  PsiSearch search(p.fleet, p.grid, p.spec, o);
  const PsiResult result = search.Run(27.0, nullptr);
  ASSERT_EQ(result.status, PsiStatus::kOk) << result.message;
  EXPECT_EQ(result.subfleet_evaluations, 135);
  ASSERT_FALSE(result.stages.empty());
  EXPECT_EQ(result.stages[0].name, "pairs");
  EXPECT_GE(result.stages[0].evaluations, 1);
  // The exact head-on pair at v_max, 27 m apart, solved directly.
  const Eigen::VectorXd head_on = States({{-13.5, 0, 16, 0}, {13.5, 0, 16, M_PI}});
  Phi3Options wide;
  wide.local_solves = 16;
  const double reference = Phi3Solver(p.fleet, p.grid, p.spec, wide).Solve(head_on, 27.0).phi3;
  EXPECT_LE(result.psi, reference * (1.0 + 1e-6));
  EXPECT_EQ(result.stages[0].best, result.psi);
  EXPECT_EQ(result.worst.zeta(2), 16.0);
  EXPECT_EQ(result.worst.zeta(6), 16.0);
}

// The paper's drones at r = 25 m: three converging on a triangle of side r keep less than any
// pair can (the head-on pair's worst, 3.9223 m, is 15.3846 m^2): the cluster stage alone,
// without the pair stage or any random vector, must find a configuration below the pairs'.
TEST(PsiSearchTest, ClusterStageFindsTheConvergingTriangleBelowEveryPair) {
  DroneProblem p(3, 35, 25.0);
  PsiOptions o = SmallSearch(PsiMethod::kCombined, 4, 2);
  o.pair_evaluations = 0;
  o.cluster_evaluations = 120;
  o.cluster_cases = 1;
  PsiSearch search(p.fleet, p.grid, p.spec, o);
  const PsiResult result = search.Run(25.0, nullptr);
  ASSERT_EQ(result.status, PsiStatus::kOk) << result.message;
  ASSERT_FALSE(result.stages.empty());
  EXPECT_EQ(result.stages[0].name, "clusters");
  EXPECT_EQ(result.stages[0].subfleet_evaluations, 120);
  EXPECT_LT(result.stages[0].best, 15.0) << "the triangle keeps less than every pair (15.38)";
  // Not an under-solved hole: 32 more random starts at the worst configuration agree.
  Phi3Options wide;
  wide.local_solves = 16;
  wide.random_starts = 32;
  wide.adaptive = false;
  const Phi3Result check = Phi3Solver(p.fleet, p.grid, p.spec, wide).Solve(result.worst.zeta, 25.0);
  EXPECT_LT(check.phi3, 15.0);
  EXPECT_LE(result.psi, check.phi3 * (1.0 + 1e-6) + 1e-9);
}

// At r = 27 m the worst triangle has two drones turning away from each other and the third
// straight, twists about (-0.14, 0.14, 0): the sense opposite to the 25 m valley's. A grid of
// one sense only (the previous one) found 4.05 m there and certified 26.75 m; with both senses
// the cluster stage alone finds a triangle below rho_min = 4 m, confirmed by a wide
// multi-start.
TEST(PsiSearchTest, ClusterStageSearchesBothSensesOfTurnAndRefutes27m) {
  DroneProblem p(3, 35, 27.0);
  PsiOptions o = SmallSearch(PsiMethod::kCombined, 4, 2);
  o.pair_evaluations = 0;
  o.cluster_evaluations = 160;
  o.cluster_cases = 2;
  const PsiResult result = PsiSearch(p.fleet, p.grid, p.spec, o).Run(27.0, nullptr);
  ASSERT_EQ(result.status, PsiStatus::kOk) << result.message;
  ASSERT_FALSE(result.stages.empty());
  EXPECT_EQ(result.stages[0].name, "clusters");
  EXPECT_LT(result.stages[0].best, 16.0) << "a converging triangle below rho_min^2 at 27 m";
  Phi3Options wide;
  wide.local_solves = 32;
  wide.random_starts = 64;
  wide.adaptive = false;
  wide.prove = false;
  const Phi3Result check = Phi3Solver(p.fleet, p.grid, p.spec, wide).Solve(result.worst.zeta, 27.0);
  EXPECT_LT(check.phi3, 16.0);
  EXPECT_LE(result.psi, check.phi3 * (1.0 + 1e-6) + 1e-9);
}

// The attack alone (no pair or cluster stage): its random clusters are screened, the walk
// spends at most the rest of its budget, and the same seed gives the same attack whatever the
// thread count. (CertifyTest.TheAttackRefutes... shows it finding a refuting triangle.)
TEST(PsiSearchTest, AttackStageIsWithinItsBudgetAndDeterministicAcrossThreadCounts) {
  DroneProblem p(3, 35, 25.0);
  PsiOptions o = SmallSearch(PsiMethod::kCombined, 2, 2);
  o.pair_evaluations = 0;
  o.cluster_evaluations = 0;
  o.attack_samples = 24;
  o.attack_walks = 1;
  const PsiResult two = PsiSearch(p.fleet, p.grid, p.spec, o).Run(25.0, nullptr);
  ASSERT_EQ(two.status, PsiStatus::kOk) << two.message;
  ASSERT_FALSE(two.stages.empty());
  EXPECT_EQ(two.stages[0].name, "attack");
  EXPECT_GT(two.stages[0].subfleet_evaluations, 24) << "24 screened, then the walk";
  EXPECT_LE(two.stages[0].subfleet_evaluations, 72) << "the walk gets 48 more at most";
  EXPECT_TRUE(InitialStateDomain(p.fleet, p.spec, 25.0).Contains(two.worst.zeta))
      << "the embedded triangle is a configuration of I(r)";
  o.threads = 1;
  const PsiResult one = PsiSearch(p.fleet, p.grid, p.spec, o).Run(25.0, nullptr);
  EXPECT_EQ(one.psi, two.psi);
  EXPECT_EQ(one.worst.zeta, two.worst.zeta);
}

// Partial evaluations change no move: a probe stopped at the value it had to beat would not
// have beaten it evaluated to the end, and one that beats it is never stopped. So the paper's
// Hooke-Jeeves (from random vectors, every base evaluated in full) makes the same moves and
// finds the same worst case both ways; the partial run stops some probes early, the full run
// none.
TEST(PsiSearchTest, PartialEvaluationsMakeTheSameMoves) {
  DroneProblem p(3, 35, 25.0);
  PsiOptions o = SmallSearch(PsiMethod::kHookeJeeves, 40, 2);
  o.edge_starts = 0;
  const PsiResult partial = PsiSearch(p.fleet, p.grid, p.spec, o).Run(25.0, nullptr);
  o.partial_evaluations = false;
  const PsiResult full = PsiSearch(p.fleet, p.grid, p.spec, o).Run(25.0, nullptr);
  ASSERT_EQ(partial.status, PsiStatus::kOk) << partial.message;
  ASSERT_EQ(full.status, PsiStatus::kOk) << full.message;
  EXPECT_EQ(partial.psi, full.psi);
  EXPECT_EQ(partial.worst.zeta, full.worst.zeta);
  EXPECT_EQ(partial.history, full.history);
  EXPECT_EQ(partial.evaluations, full.evaluations);
  auto partials = [](const PsiResult& r) {
    return std::count_if(r.candidates.begin(), r.candidates.end(),
                         [](const Phi3Record& c) { return c.partial; });
  };
  EXPECT_GT(partials(partial), 0);
  EXPECT_EQ(partials(full), 0);
  EXPECT_FALSE(partial.worst.partial);
}

// A fleet of two kinds gets a cluster of every kind of triple, quadruple, ..., the fastest first:
// the three fast drones' triangle is searched even though vehicle 0 is slow.
TEST(PsiSearchTest, ClustersCoverEveryKindOfTripleFastestFirst) {
  UnicycleParams slow_params;
  slow_params.v_min = 6.0;
  slow_params.v_max = 8.0;
  auto slow = std::make_shared<UnicycleModel>(slow_params);
  auto fast = std::make_shared<UnicycleModel>();
  const Fleet mixed(std::vector<std::shared_ptr<const VehicleModel>>{slow, fast, fast, fast, slow});
  DroneProblem p(4);
  PsiSearch search(mixed, p.grid, p.spec, SmallSearch(PsiMethod::kCombined, 8, 1));
  const std::vector<std::vector<int>> expected = {
      {1, 2, 3}, {0, 1, 2}, {0, 1, 4},  // fff, sff, ssf
      {0, 1, 2, 3}, {0, 1, 2, 4},       // sfff, ssff
      {0, 1, 2, 3, 4}};                 // the whole fleet
  EXPECT_EQ(search.clusters(), expected);
  // A homogeneous fleet: the first three, four, ... six vehicles.
  PsiSearch same(p.fleet, p.grid, p.spec, SmallSearch(PsiMethod::kCombined, 8, 1));
  EXPECT_EQ(same.clusters(), (std::vector<std::vector<int>>{{0, 1, 2}, {0, 1, 2, 3}}));
  DroneProblem seven(7);
  PsiSearch large(seven.fleet, seven.grid, seven.spec, SmallSearch(PsiMethod::kCombined, 8, 1));
  EXPECT_EQ(large.clusters(), (std::vector<std::vector<int>>{
                                  {0, 1, 2}, {0, 1, 2, 3}, {0, 1, 2, 3, 4}, {0, 1, 2, 3, 4, 5}}));
  // Every cluster has its sub-fleet problem.
  for (const std::vector<int>& members : search.clusters()) {
    EXPECT_NO_THROW(search.SubfleetSolver(members, 0, false)) << members.size();
  }
}

// A cluster budget smaller than the stage's grid: the grid spends it, and the best grid
// points are still embedded into the fleet and evaluated there (they used to be erased by the
// confirmation that no longer fitted the budget).
TEST(PsiSearchTest, ClusterStageOfASmallBudgetStillEmbedsItsBestPoints) {
  DroneProblem p(3, 35, 25.0);
  PsiOptions o = SmallSearch(PsiMethod::kCombined, 4, 2);
  o.pair_evaluations = 0;
  o.cluster_evaluations = 30;  // fewer than the grid's points
  o.cluster_cases = 1;
  const PsiResult result = PsiSearch(p.fleet, p.grid, p.spec, o).Run(25.0, nullptr);
  ASSERT_EQ(result.status, PsiStatus::kOk) << result.message;
  ASSERT_FALSE(result.stages.empty());
  EXPECT_EQ(result.stages[0].name, "clusters");
  EXPECT_EQ(result.stages[0].subfleet_evaluations, 30);
  EXPECT_EQ(result.stages[0].evaluations, 1) << "the best grid point, embedded";
  EXPECT_TRUE(std::isfinite(result.stages[0].best));
}

// The robust certificate's pair stage: under a disturbance bound the worst head-on pair is
// the measured one, r - 2 eta apart, and at the r the previous search certified for the
// paper's drones (27.875 m, e = 1 m; examples/paper_drones_robust.yaml flies RK4 with the
// continuous separation, where the same pair keeps 5.91 m) it keeps less than
// rho_min + 2e = 6 m, with a proof.
TEST(PsiSearchTest, RobustPairStageRefutesWithThePairMeasuredTwoEtaCloser) {
  DroneProblem p(2, 35, 27.875);
  p.spec.safety.disturbance = DisturbanceBound{0.25, 0.1, 0.05};  // e = 1 m
  PsiOptions o = SmallSearch(PsiMethod::kCombined, 4, 2);
  o.pair_evaluations = 135;
  o.pair_cases = 1;
  o.stop_when_proven_refuted = true;
  PsiSearch search(p.fleet, p.grid, p.spec, o);
  const PsiResult result = search.Run(27.875, nullptr);
  ASSERT_EQ(result.status, PsiStatus::kOk) << result.message;
  EXPECT_TRUE(result.refuted) << result.message;
  EXPECT_FALSE(result.certified);
  EXPECT_LT(result.psi_upper_bound, 36.0);
  EXPECT_NEAR(MinPairDistance(p.fleet, result.worst.zeta), 27.875 - 2.0 * 0.25, 1e-6);
}

// certify's stop: once a confirmed value's upper bound is below rho_min^2 the verdict is final
// (refuted), and the rest of the budget is not spent.
TEST(PsiSearchTest, StopWhenProvenRefutedEndsAtTheFirstProof) {
  DroneProblem p(2, 35, 23.0);
  PsiOptions o = SmallSearch(PsiMethod::kCombined, 40, 2);
  const PsiResult full = PsiSearch(p.fleet, p.grid, p.spec, o).Run(23.0, nullptr);
  o.stop_when_proven_refuted = true;
  const PsiResult early = PsiSearch(p.fleet, p.grid, p.spec, o).Run(23.0, nullptr);
  ASSERT_EQ(full.status, PsiStatus::kOk) << full.message;
  ASSERT_EQ(early.status, PsiStatus::kOk) << early.message;
  // The pair stage's head-on pair (3.62 m at 23 m) refutes r with a proof, in both runs.
  EXPECT_TRUE(full.refuted);
  EXPECT_FALSE(full.refuted_early);
  EXPECT_EQ(full.evaluations, 40);
  EXPECT_TRUE(early.refuted);
  EXPECT_TRUE(early.refuted_early);
  EXPECT_FALSE(early.certified);
  EXPECT_LT(early.psi_upper_bound, 16.0);
  EXPECT_LT(early.evaluations, 40) << "the rest of the budget is not spent";
  EXPECT_NE(early.message.find("refutation was proven"), std::string::npos) << early.message;
}

TEST(PsiSearchTest, SeedsAreEvaluatedFirst) {
  DroneProblem p(3, 20);
  const double r = 20.0;
  // A head-on pair exactly r apart, the third vehicle far away.
  const Eigen::VectorXd seed = States({{0, 0, 15, 0}, {20, 0, 15, 3.14159}, {0, 100, 14, 1}});
  for (PsiMethod method : {PsiMethod::kCombined, PsiMethod::kDescent, PsiMethod::kHookeJeeves}) {
    PsiSearch search(p.fleet, p.grid, p.spec, SmallSearch(method, 12, 2));
    RecordingStore store;
    const PsiResult result = search.Run(r, &store, {}, {seed});
    ASSERT_EQ(result.status, PsiStatus::kOk) << result.message;
    // Among the first batch (threads save in the order they finish).
    bool evaluated = false;
    for (size_t q = 0; q < store.saved_.size() && q < 16; ++q) {
      evaluated = evaluated || store.saved_[q].zeta == seed;
    }
    EXPECT_TRUE(evaluated) << ToString(method);
    Phi3Solver solver(p.fleet, p.grid, p.spec);
    EXPECT_LE(result.psi, solver.Solve(seed, r).phi3 + 1e-9);
  }
  PsiSearch search(p.fleet, p.grid, p.spec, SmallSearch(PsiMethod::kDescent, 4, 1));
  const Eigen::VectorXd close = States({{0, 0, 15, 0}, {10, 0, 15, 3.14159}, {0, 100, 14, 1}});
  EXPECT_THROW(search.Run(r, nullptr, {}, {close}), std::invalid_argument);
}

TEST(PsiSearchTest, EmptyDomainIsReportedNotGuessed) {
  DroneProblem p(4, 10);
  PsiOptions o = SmallSearch(PsiMethod::kDescent, 10, 1);
  o.sampler_attempts = 200;
  PsiSearch search(p.fleet, p.grid, p.spec, o);
  const PsiResult result = search.Run(290.0, nullptr);  // 4 vehicles 290 m apart in a 150 m disk
  EXPECT_EQ(result.status, PsiStatus::kEmptyDomain);
  EXPECT_NE(result.message.find("I(r)"), std::string::npos) << result.message;
  EXPECT_THROW(search.Run(-1.0, nullptr), std::invalid_argument);
}

TEST(PsiSearchTest, InvalidOptionsAreRejectedNamingTheField) {
  DroneProblem p(2, 10);
  PsiOptions o;
  o.samples = 0;
  try {
    PsiSearch search(p.fleet, p.grid, p.spec, o);
    FAIL() << "expected invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("samples"), std::string::npos);
  }
}

TEST(EvaluationKeyTest, DependsOnEveryBitOfItsInputs) {
  Eigen::VectorXd zeta = Eigen::VectorXd::LinSpaced(8, 1.0, 8.0);
  Eigen::VectorXd warm = Eigen::VectorXd::Constant(4, 0.5);
  std::set<std::string> keys;
  keys.insert(EvaluationKey(23.0, zeta, nullptr));
  keys.insert(EvaluationKey(23.0, zeta, &warm));
  keys.insert(EvaluationKey(std::nextafter(23.0, 24.0), zeta, nullptr));
  Eigen::VectorXd z2 = zeta;
  z2(7) = std::nextafter(z2(7), 9.0);
  keys.insert(EvaluationKey(23.0, z2, nullptr));
  Eigen::VectorXd w2 = warm;
  w2(0) = -0.5;
  keys.insert(EvaluationKey(23.0, zeta, &w2));
  EXPECT_EQ(keys.size(), 5u);
  EXPECT_EQ(EvaluationKey(23.0, zeta, &warm), EvaluationKey(23.0, zeta, &warm));
  EXPECT_EQ(EvaluationKey(23.0, zeta, nullptr).size(), 32u);
}

// A candidate whose phi3 was underestimated is raised by the verifier, and the next lowest
// candidate is checked in its place; psi ends at the least verified value.
TEST(VerifyWorstCasesTest, RaisesUnderestimatesAndMovesOnToTheNextCandidate) {
  DroneProblem p(3, 35);
  const double r = 20.0;
  InitialStateSampler sampler(p.fleet, p.spec, r, 11);
  Phi3Solver solver(p.fleet, p.grid, p.spec);
  PsiResult result;
  result.status = PsiStatus::kOk;
  result.r = r;
  std::vector<double> truth;
  for (uint64_t s = 0; s < 3; ++s) {
    Phi3Record record;
    ASSERT_TRUE(sampler.Sample(s, &record.zeta));
    const Phi3Result phi3 = solver.Solve(record.zeta, r);
    ASSERT_TRUE(phi3.status == Phi3Status::kOptimal || phi3.status == Phi3Status::kLocal);
    record.r = r;
    record.status = phi3.status;
    record.value = phi3.phi3;
    record.controls = phi3.controls;
    truth.push_back(phi3.phi3);
    result.candidates.push_back(record);
  }
  // The lowest true value, reported at a tenth of itself; another at half of the least.
  const int least = static_cast<int>(std::min_element(truth.begin(), truth.end()) - truth.begin());
  const int other = (least + 1) % 3;
  result.candidates[least].value = 0.1 * truth[least];
  result.candidates[other].value = 0.5 * truth[least];
  result.worst = result.candidates[least];
  result.psi = result.worst.value;
  Phi3Options options;
  options.local_solves = 16;
  const std::vector<Phi3Verifier> verifier = {{"polak-he, 16 starts", options}};
  VerifyWorstCases(p.fleet, p.grid, p.spec, verifier, 8, 1e-3, &result);
  EXPECT_TRUE(result.verification.verified) << result.verification.message;
  EXPECT_EQ(result.verification.corrected, 2);
  // Both raised; the raised least is then the verifier's own value: no third solve.
  EXPECT_EQ(result.verification.checked, 2);
  EXPECT_NEAR(result.psi, truth[least], 1e-3 * truth[least]);
  EXPECT_EQ(result.worst.zeta, result.candidates.front().zeta);
  EXPECT_DOUBLE_EQ(result.psi_distance, std::sqrt(result.psi));
  // With a budget of one check it cannot vouch for the result.
  result.candidates[least].value = 0.1 * truth[least];
  result.candidates[other].value = 0.5 * truth[least];
  VerifyWorstCases(p.fleet, p.grid, p.spec, verifier, 1, 1e-3, &result);
  EXPECT_FALSE(result.verification.verified);
}

// A refutation already proven by an upper bound is not re-solved: the verifiers could only
// raise the least value, never above the proof. Without the proof the same candidates are
// re-solved, and the underestimate is raised.
TEST(VerifyWorstCasesTest, AProvenRefutationNeedsNoVerifier) {
  DroneProblem p(2, 35);
  p.spec.safety.rho_min = 5.0;
  const double r = 23.0;
  // The exact head-on pair at v_max, r apart: the pair relaxation proves phi3 < (4.5 m)^2.
  const Eigen::VectorXd zeta =
      States({{-0.5 * r, 0.0, 16.0, 0.0}, {0.5 * r, 0.0, 16.0, M_PI}});
  Phi3Solver solver(p.fleet, p.grid, p.spec);
  const Phi3Result phi3 = solver.Solve(zeta, r);
  ASSERT_EQ(phi3.status, Phi3Status::kOptimal);
  ASSERT_LT(phi3.upper_bound, 25.0);
  auto candidates = [&](bool proven) {
    PsiResult result;
    result.status = PsiStatus::kOk;
    result.r = r;
    Phi3Record record;
    record.zeta = zeta;
    record.r = r;
    record.status = Phi3Status::kLocal;
    record.value = 0.25 * phi3.phi3;  // an underestimate, below the proven one
    record.controls = phi3.controls;
    result.candidates.push_back(record);
    record.value = phi3.phi3;
    record.upper_bound = proven ? phi3.upper_bound : std::numeric_limits<double>::infinity();
    result.candidates.push_back(record);
    result.worst = result.candidates.front();
    result.psi = result.worst.value;
    return result;
  };
  const std::vector<Phi3Verifier> verifier = {{"polak-he", Phi3Options{}}};
  PsiResult proven = candidates(true);
  VerifyWorstCases(p.fleet, p.grid, p.spec, verifier, 8, 1e-3, &proven);
  EXPECT_FALSE(proven.verification.performed);
  EXPECT_EQ(proven.verification.checked, 0);
  EXPECT_TRUE(proven.refuted);
  EXPECT_FALSE(proven.certified);
  EXPECT_EQ(proven.psi_upper_bound, phi3.upper_bound);
  // The search's worst case and psi, as the search left them.
  EXPECT_EQ(proven.psi, 0.25 * phi3.phi3);
  EXPECT_EQ(proven.worst.value, 0.25 * phi3.phi3);
  EXPECT_EQ(proven.worst.controls, phi3.controls);
  EXPECT_TRUE(test::Contains(proven.verification.message, "not needed"));
  PsiResult unproven = candidates(false);
  VerifyWorstCases(p.fleet, p.grid, p.spec, verifier, 8, 1e-3, &unproven);
  EXPECT_TRUE(unproven.verification.performed);
  EXPECT_GE(unproven.verification.corrected, 1);
  EXPECT_NEAR(unproven.psi, phi3.phi3, 1e-3 * phi3.phi3);
  EXPECT_TRUE(unproven.refuted);  // the verifier's own bound proves it now
}

// Bisection: r* certified, the r below it not, within the resolution.
TEST(CertifyTest, BisectionBracketsTheSmallestCertifiedR) {
  DroneProblem p(2, 20);
  PsiSearch search(p.fleet, p.grid, p.spec, SmallSearch(PsiMethod::kDescent, 24, 2));
  MemoryEvaluationStore store;
  CertifyOptions options;
  options.r_min = 4.0;
  options.r_max = 40.0;
  options.resolution = 1.0;
  options.verify = false;
  const CertifyResult c = CertifySeparation(search, options, &store);
  ASSERT_TRUE(c.found) << c.message;
  EXPECT_TRUE(c.at_r_star.certified);
  EXPECT_GE(c.at_r_star.psi, 16.0);
  EXPECT_EQ(c.at_r_star.r, c.r_star);
  if (c.r_below > 0.0) {
    EXPECT_FALSE(c.below_r_star.certified);
    EXPECT_LE(c.r_star - c.r_below, 1.0);
    EXPECT_LT(c.r_below, c.r_star);
  }
  EXPECT_GE(c.evaluated.size(), 2u);
  for (const PsiResult& r : c.evaluated) {
    if (r.r >= c.r_star && r.status == PsiStatus::kOk && c.monotonicity_violations.empty()) {
      EXPECT_TRUE(r.certified) << r.r;
    }
  }
}

// Drones turning at most 5 deg/s cannot come back into S within Delta = 7 s from its edge,
// whatever r: certify says that r_max is not certified because its worst case has no
// feasible control, and does not claim that no smaller r is certified.
TEST(CertifyTest, AnRMaxWithoutAnyFeasibleControlSaysWhy) {
  UnicycleParams sluggish;
  sluggish.yaw_rate_max = 5.0 * M_PI / 180.0;
  const Fleet fleet(std::vector<std::shared_ptr<const VehicleModel>>(
      2, std::make_shared<UnicycleModel>(sluggish)));
  DroneProblem p(2, 35);
  PsiOptions o = SmallSearch(PsiMethod::kDescent, 12, 2);
  o.edge_starts = 4;
  o.stop_when_refuted = true;
  PsiSearch search(fleet, p.grid, p.spec, o);
  MemoryEvaluationStore store;
  CertifyOptions options;
  options.r_min = 4.0;
  options.r_max = 30.0;
  options.verify = false;
  options.attack_samples = 0;
  const CertifyResult c = CertifySeparation(search, options, &store);
  EXPECT_FALSE(c.found);
  ASSERT_EQ(c.evaluated.size(), 1u) << c.message;
  EXPECT_EQ(c.evaluated[0].worst.status, Phi3Status::kInfeasible);
  EXPECT_TRUE(test::Contains(c.message, "no feasible control")) << c.message;
  EXPECT_TRUE(test::Contains(c.message, "does not rule out a smaller r")) << c.message;
  EXPECT_FALSE(test::Contains(c.message, "no r <= r_max is certified")) << c.message;
}

// A search without structured stages certifies 25 m for three drones (its random vectors
// miss the converging triangle); the attack on that r* refutes it, and certify reports a
// larger r*, itself attacked, never the refuted one.
TEST(CertifyTest, TheAttackRefutesAWeakSearchsRStarAndTheBisectionGoesOnAbove) {
  DroneProblem p(3, 35);
  PsiOptions o = SmallSearch(PsiMethod::kDescent, 12, 2);
  o.stop_when_refuted = true;  // as the CLI's certify: the attack stops at its refutation
  PsiSearch search(p.fleet, p.grid, p.spec, o);
  CertifyOptions options;
  options.r_min = 25.0;
  options.r_max = 27.0;
  options.resolution = 2.0;
  options.verify = false;
  options.attack_samples = 0;
  const CertifyResult weak = CertifySeparation(search, options, nullptr);
  ASSERT_TRUE(weak.found) << weak.message;
  ASSERT_EQ(weak.r_star, 25.0) << "the search alone certifies r_min";
  EXPECT_TRUE(weak.attacks.empty());
  options.attack_samples = 200;
  options.attack_walks = 2;  // one walk ends in the valley of its best sample, not always this
  const CertifyResult c = CertifySeparation(search, options, nullptr);
  ASSERT_GE(c.attacks.size(), 2u) << "the first attack refutes 25 m";
  EXPECT_EQ(c.attacks[0].r, 25.0);
  EXPECT_FALSE(c.attacks[0].certified);
  EXPECT_LT(c.attacks[0].psi, 16.0);
  // Not an under-solved hole: a wide multi-start at the attack's worst case agrees.
  Phi3Options wide;
  wide.local_solves = 16;
  wide.random_starts = 32;
  wide.adaptive = false;
  wide.prove = false;
  const Phi3Result check =
      Phi3Solver(p.fleet, p.grid, p.spec, wide).Solve(c.attacks[0].worst.zeta, 25.0);
  EXPECT_LT(check.phi3, 16.0);
  for (const PsiResult& e : c.evaluated) {
    if (e.r == 25.0) {
      EXPECT_FALSE(e.certified) << "the refuted r is listed as not certified";
    }
  }
  if (c.found) {  // 27 m survived its attack
    EXPECT_EQ(c.r_star, 27.0);
    EXPECT_TRUE(c.at_r_star.certified);
    EXPECT_EQ(c.attacks.back().r, c.r_star);
    EXPECT_TRUE(c.attacks.back().certified) << "r* survived its attack";
    EXPECT_TRUE(std::any_of(c.at_r_star.stages.begin(), c.at_r_star.stages.end(),
                            [](const PsiStage& s) { return s.name == "attack"; }));
    EXPECT_EQ(c.r_below, 25.0);
    EXPECT_FALSE(c.below_r_star.certified);
  } else {  // the attack refuted 27 m too: nothing in range is reported
    EXPECT_NE(c.message.find("the attack refutes r = 27"), std::string::npos) << c.message;
    for (const PsiResult& a : c.attacks) EXPECT_FALSE(a.certified) << a.r;
  }
}

// A wind of 6 m/s pushes a drone at the downwind edge of S out of it: no control keeps
// (18) there, phi3 = 0 (42), and psi is not certified.
TEST(PsiSearchTest, WindThatPushesAVehicleOutOfSIsNotCertified) {
  const Fleet fleet = WindyDrones(3, Eigen::Vector2d(6.0, 0.0));
  const TimeGrid grid(7.0, 35, 7.0);
  PsiOptions options;
  options.samples = 3;
  options.threads = 1;
  PsiSearch search(fleet, grid, DroneProblem(3).spec, options);
  // drone 0 140 m east of the centre, flying east with the wind: out of S in 2 s.
  const Eigen::VectorXd edge = States({{140.0, 0.0, 16.0, 0.0}, {-80.0, -40.0, 14.0, 1.0},
                                       {-40.0, 60.0, 14.0, -1.0}});
  const PsiResult r = search.Run(23.0, nullptr, {}, {edge});
  EXPECT_GE(r.infeasible, 1);
  EXPECT_EQ(r.psi, 0.0);
  EXPECT_FALSE(r.certified) << r.message;
}

// An evaluation that ended without any feasible control (limits, not a proof) leaves phi3
// unknown there, possibly 0: the same search that certifies without it must not with it.
TEST(PsiSearchTest, UnknownPhi3WhereNoFeasibleControlWasFoundBlocksCertification) {
  DroneProblem p(3, 35, 27.0);
  PsiOptions options = SmallSearch(PsiMethod::kDescent, 3, 1);
  PsiSearch search(p.fleet, p.grid, p.spec, options);
  const Eigen::VectorXd seed = States({{0.0, 0.0, 14.0, 0.0}, {60.0, 0.0, 14.0, 2.0},
                                       {0.0, 70.0, 14.0, -2.0}});
  MemoryEvaluationStore clean;
  const PsiResult certified = search.Run(27.0, &clean, {}, {seed});
  ASSERT_TRUE(certified.certified) << certified.message;
  EXPECT_EQ(certified.unresolved, 0);
  MemoryEvaluationStore planted;
  Phi3Record failed;
  failed.r = 27.0;
  failed.zeta = seed;
  failed.status = Phi3Status::kFailed;  // no feasible control found, none proved absent
  planted.Save(EvaluationKey(27.0, seed, nullptr), failed);
  // Its confirmation (the wider multi-start) found nothing either.
  planted.Save("confirm:" + EvaluationKey(27.0, seed, nullptr), failed);
  const PsiResult blocked = search.Run(27.0, &planted, {}, {seed});
  EXPECT_EQ(blocked.unresolved, 1);
  EXPECT_FALSE(blocked.certified);
  EXPECT_NE(blocked.message.find("NOT certified"), std::string::npos) << blocked.message;
}

// Under a disturbance bound the search evaluates measured states (pairs r - 2 eta apart,
// positions in S grown by eta), solves phi3 with r + 2e at Delta, and certifies only
// psi >= (rho_min + 2e)^2 (docs/robust.md).
TEST(PsiSearchTest, RobustSearchCoversMeasuredStatesAndDemandsTheTightenedSeparation) {
  DroneProblem p(3, 35, 30.0);
  p.spec.safety.disturbance = DisturbanceBound{1.5, 0.1, 0.0};  // e = 2.2 m
  const double e = 2.2;
  PsiSearch search(p.fleet, p.grid, p.spec, SmallSearch(PsiMethod::kCombined, 24, 2));
  EXPECT_NEAR(search.planning().problem().safety.rho_min, 4.0 + 2.0 * e, 1e-12);
  EXPECT_NEAR(search.PlanningSeparation(30.0), 30.0 + 2.0 * e, 1e-12);
  RecordingStore store;
  const PsiResult r = search.Run(30.0, &store);
  ASSERT_EQ(r.status, PsiStatus::kOk) << r.message;
  double closest = INFINITY;
  for (const Phi3Record& record : store.saved_) {
    EXPECT_NEAR(record.r, 30.0 + 2.0 * e, 1e-12);
    const double d = MinPairDistance(p.fleet, record.zeta);
    EXPECT_GE(d, 30.0 - 2.0 * 1.5 - 1e-6);
    closest = std::min(closest, d);
    for (int i = 0; i < 3; ++i) {
      EXPECT_LE(std::hypot(record.zeta(4 * i), record.zeta(4 * i + 1)), 151.5 + 1e-9);
    }
  }
  EXPECT_LT(closest, 30.0 - 1.0) << "the measured region must really be larger than I(r)";
  // Below the tightened (rho_min + 2e)^2: not certified. (It once asserted psi >= 16 m^2 too,
  // a property of a search that missed the converging triangles of the turn's other sense.)
  EXPECT_LT(r.psi, std::pow(4.0 + 2.0 * e, 2));
  EXPECT_FALSE(r.certified) << r.psi;
}

// stop_when_refuted ends the search at its first confirmed value below rho_min^2: the answer
// (not certified) is the full search's, for a fraction of the budget.
TEST(PsiSearchTest, StopWhenRefutedEndsAtTheFirstValueBelowRhoMin) {
  const Fleet fleet = WindyDrones(3, Eigen::Vector2d(6.0, 0.0));
  const TimeGrid grid(7.0, 35, 7.0);
  PsiOptions options = SmallSearch(PsiMethod::kDescent, 20, 2);
  options.edge_starts = 8;  // the downwind edge is where the wind refutes r
  const PsiResult full = PsiSearch(fleet, grid, DroneProblem(3).spec, options).Run(23.0, nullptr);
  options.stop_when_refuted = true;
  const PsiResult early = PsiSearch(fleet, grid, DroneProblem(3).spec, options).Run(23.0, nullptr);
  EXPECT_FALSE(full.certified);
  EXPECT_FALSE(full.refuted_early);
  EXPECT_EQ(full.evaluations, 20);
  EXPECT_FALSE(early.certified);
  EXPECT_TRUE(early.refuted_early);
  // Refuted by a value below rho_min^2 or by an evaluation with no feasible control.
  EXPECT_TRUE(early.psi < 16.0 || early.unresolved > 0) << early.message;
  EXPECT_LE(early.evaluations, 8) << "the first batch, the edge starts, refutes r";
  EXPECT_NE(early.message.find("stopped at the first"), std::string::npos) << early.message;
  // A certified r is searched in full whatever the option.
  DroneProblem calm(3, 35, 27.0);
  const PsiResult fine = PsiSearch(calm.fleet, calm.grid, calm.spec, options).Run(27.0, nullptr);
  EXPECT_EQ(fine.evaluations, 20);
  EXPECT_FALSE(fine.refuted_early);
}

}  // namespace
}  // namespace fleetrhc
