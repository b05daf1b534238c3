#include "fleetrhc/optimization/simplex_qp.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace fleetrhc {
namespace {

double Primal(const Eigen::MatrixXd& G, const Eigen::VectorXd& c, double delta,
              const Eigen::VectorXd& h) {
  return (c + G.transpose() * h).maxCoeff() + 0.5 * delta * h.squaredNorm();
}

TEST(SimplexQpTest, SinglePieceIsSeparableClosedForm) {
  // theta = c + sum_r min_{l <= h <= u} g_r h + h^2 / 2 (delta = 1): h_r = clip(-g_r).
  Eigen::MatrixXd G(3, 1);
  G << -10, 0.5, 3;
  Eigen::VectorXd c(1), lower(3), upper(3), h(3), mu(1);
  c << 2.0;
  lower << -1, -1, -1;
  upper << 1, 1, 1;
  SimplexQp qp(3, 1);
  const SimplexQpResult r = qp.Solve(G, c, 1, 1.0, lower, upper, false, h, mu);
  EXPECT_TRUE(r.converged);
  EXPECT_NEAR(h(0), 1.0, 1e-14);   // clipped at the upper bound
  EXPECT_NEAR(h(1), -0.5, 1e-14);  // free
  EXPECT_NEAR(h(2), -1.0, 1e-14);  // clipped at the lower bound
  const double expected = 2.0 + (-10 + 0.5) + (-0.25 + 0.125) + (-3 + 0.5);
  EXPECT_NEAR(r.primal, expected, 1e-12);
  EXPECT_NEAR(r.dual, expected, 1e-12);
  EXPECT_DOUBLE_EQ(mu(0), 1.0);
}

TEST(SimplexQpTest, OpposedPiecesBalance) {
  // max(h, -h) + h^2/2 is minimised at h = 0 with mu = (1/2, 1/2).
  Eigen::MatrixXd G(1, 2);
  G << 1, -1;
  Eigen::VectorXd c = Eigen::VectorXd::Zero(2), h(1), mu(2);
  const Eigen::VectorXd lower = Eigen::VectorXd::Constant(1, -INFINITY);
  const Eigen::VectorXd upper = Eigen::VectorXd::Constant(1, INFINITY);
  SimplexQp qp(1, 2);
  const SimplexQpResult r = qp.Solve(G, c, 2, 1.0, lower, upper, false, h, mu);
  EXPECT_TRUE(r.converged);
  EXPECT_NEAR(h(0), 0.0, 1e-12);
  EXPECT_NEAR(mu(0), 0.5, 1e-12);
  EXPECT_NEAR(r.primal, 0.0, 1e-12);
}

// Random problems: the certificate (gap) must be closed, and no point of a fine grid (2-D)
// or of random feasible perturbations may beat the returned primal value.
TEST(SimplexQpTest, RandomProblemsAreSolvedToACertifiedOptimum) {
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  int converged = 0, total = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 1 + trial % 8;
    const int p = 1 + (trial * 7) % 25;
    const double delta = 0.1 + 3.0 * uniform(rng);
    Eigen::MatrixXd G(n, p);
    for (int i = 0; i < G.size(); ++i) G.data()[i] = 5.0 * normal(rng);
    if (trial % 5 == 0 && p > 2) G.col(1) = G.col(0);  // duplicated pieces (degenerate)
    Eigen::VectorXd c(p), lower(n), upper(n), h(n), mu(p);
    for (int i = 0; i < p; ++i) c(i) = -std::abs(normal(rng));
    for (int r = 0; r < n; ++r) {
      lower(r) = trial % 3 == 0 ? -INFINITY : -uniform(rng) * 2.0;
      upper(r) = trial % 3 == 0 ? INFINITY : uniform(rng) * 2.0;
    }
    SimplexQp qp(n, p);
    const SimplexQpResult r = qp.Solve(G, c, p, delta, lower, upper, false, h, mu);
    ++total;
    converged += r.converged;
    EXPECT_TRUE(r.converged) << "trial " << trial << " gap " << r.primal - r.dual;
    EXPECT_LE(r.dual, r.primal + 1e-9);
    EXPECT_NEAR(Primal(G, c, delta, h), r.primal, 1e-9 * (1 + std::abs(r.primal)));
    EXPECT_NEAR(mu.sum(), 1.0, 1e-12);
    EXPECT_GE(mu.minCoeff(), 0.0);
    for (int r2 = 0; r2 < n; ++r2) {
      EXPECT_GE(h(r2), lower(r2));
      EXPECT_LE(h(r2), upper(r2));
    }
    for (int probe = 0; probe < 200; ++probe) {
      Eigen::VectorXd hp = h;
      for (int r2 = 0; r2 < n; ++r2) {
        hp(r2) = std::clamp(h(r2) + 0.05 * normal(rng), lower(r2), upper(r2));
      }
      EXPECT_GE(Primal(G, c, delta, hp), r.primal - 1e-9 * (1 + std::abs(r.primal)))
          << "trial " << trial;
    }
  }
  EXPECT_EQ(converged, total);
}

TEST(SimplexQpTest, WarmStartReachesTheSameOptimum) {
  std::mt19937 rng(3);
  std::normal_distribution<double> normal;
  const int n = 12, p = 30;
  Eigen::MatrixXd G(n, p);
  for (int i = 0; i < G.size(); ++i) G.data()[i] = normal(rng);
  Eigen::VectorXd c = -Eigen::VectorXd::Random(p).cwiseAbs();
  const Eigen::VectorXd lower = Eigen::VectorXd::Constant(n, -0.3);
  const Eigen::VectorXd upper = Eigen::VectorXd::Constant(n, 0.4);
  Eigen::VectorXd h1(n), mu1(p), h2(n), mu2(p);
  SimplexQp qp(n, p);
  const SimplexQpResult cold = qp.Solve(G, c, p, 1.0, lower, upper, false, h1, mu1);
  c += 1e-3 * Eigen::VectorXd::Random(p);
  mu2 = mu1;
  const SimplexQpResult warm = qp.Solve(G, c, p, 1.0, lower, upper, true, h2, mu2);
  SimplexQp fresh(n, p);
  Eigen::VectorXd h3(n), mu3(p);
  const SimplexQpResult reference = fresh.Solve(G, c, p, 1.0, lower, upper, false, h3, mu3);
  EXPECT_TRUE(cold.converged);
  EXPECT_TRUE(warm.converged);
  EXPECT_NEAR(warm.primal, reference.primal, 1e-9);
  EXPECT_LT((h2 - h3).norm(), 1e-6);  // strictly convex in h: a unique minimiser
}

}  // namespace
}  // namespace fleetrhc
