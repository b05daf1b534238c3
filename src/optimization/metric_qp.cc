#include "fleetrhc/optimization/metric_qp.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace fleetrhc {

namespace {
constexpr int kPdasRounds = 12;    // primal-dual active-set rounds before the safe method
constexpr int kMaxRounds = 2000;   // rounds of the primal feasible method
constexpr int kContinuationChanges = 64;  // the LU's changes of the support after it
constexpr int kIncrementalPieces = 48;  // pieces from which the simplex dual's support is
                                        // first found with an updated Cholesky factor
}  // namespace

MetricQp::MetricQp(int max_variables, int max_pieces)
    : transformed_(max_variables, std::max(1, max_pieces)),
      h_full_(max_variables),
      h_cur_(max_variables),
      y_(max_variables),
      c_tilde_(std::max(1, max_pieces)),
      shift_(max_variables),
      newly_fixed_(max_variables, 0) {}

void MetricQp::BuildSegments(const std::vector<MinimaxProblem::MetricBlock>& blocks, int n) {
  segments_.clear();
  int next = 0;
  for (const auto& b : blocks) {
    if (b.begin > next) segments_.push_back({next, b.begin - next, nullptr});
    segments_.push_back({b.begin, static_cast<int>(b.matrix.rows()), &b.matrix});
    next = b.begin + static_cast<int>(b.matrix.rows());
  }
  if (next < n) segments_.push_back({next, n - next, nullptr});
}

double MetricQp::HessianRow(const Segment& s, int a, double delta,
                            const Eigen::VectorXd& h) const {
  double value = delta * h(a);
  if (s.matrix != nullptr) value += s.matrix->row(a - s.begin).dot(h.segment(s.begin, s.size));
  return value;
}

void MetricQp::StartFactor(double kappa, double ridge) {
  std::vector<int> support;
  support.swap(support_);
  for (int t : support) {
    if (!AppendToFactor(t, kappa, ridge)) break;  // keep the independent prefix
  }
}

bool MetricQp::AppendToFactor(int piece, double kappa, double ridge) {
  const int s = static_cast<int>(support_.size());
  if (chol_.rows() < s + 1) chol_.conservativeResize(2 * (s + 1), 2 * (s + 1));
  chol_row_.resize(s);
  for (int a = 0; a < s; ++a) chol_row_(a) = gram_(support_[a], piece) + kappa;
  const double diagonal = gram_(piece, piece) + kappa + ridge;
  if (s > 0) {
    chol_.topLeftCorner(s, s).triangularView<Eigen::Lower>().solveInPlace(chol_row_);
  }
  const double pivot2 = diagonal - chol_row_.squaredNorm();
  if (!(pivot2 > 1e-11 * diagonal)) return false;
  chol_.row(s).head(s) = chol_row_.transpose();
  chol_(s, s) = std::sqrt(pivot2);
  support_.push_back(piece);
  return true;
}

void MetricQp::RemoveFromFactor(int position) {
  // Dropping row and column `position` of M: the rows below it keep their first `position`
  // entries, and their trailing block L22 takes the removed column v as a rank-one update,
  // L22' L22'^T = L22 L22^T + v v^T (by rotations, O(s^2)).
  const int s = static_cast<int>(support_.size()), m = s - position - 1;
  chol_row_ = chol_.col(position).segment(position + 1, m);
  for (int k = 0; k < m; ++k) {
    const int kk = position + 1 + k;
    const double lkk = chol_(kk, kk), r = std::hypot(lkk, chol_row_(k));
    const double cosine = r / lkk, sine = chol_row_(k) / lkk;
    chol_(kk, kk) = r;
    for (int i = k + 1; i < m; ++i) {
      const int ii = position + 1 + i;
      chol_(ii, kk) = (chol_(ii, kk) + sine * chol_row_(i)) / cosine;
      chol_row_(i) = cosine * chol_row_(i) - sine * chol_(ii, kk);
    }
  }
  // Shift the rows below up by one and the columns right of `position` left by one.
  for (int i = position; i < s - 1; ++i) {
    for (int j = 0; j < position; ++j) chol_(i, j) = chol_(i + 1, j);
    for (int j = position; j <= i; ++j) chol_(i, j) = chol_(i + 1, j + 1);
  }
  support_.erase(support_.begin() + position);
}

bool MetricQp::SolveSimplexDual(const Eigen::Ref<const Eigen::MatrixXd>& Gt,
                                const Eigen::Ref<const Eigen::VectorXd>& c, bool warm,
                                Eigen::Ref<Eigen::VectorXd> mu, bool incremental,
                                int max_iterations) {
  // max_{mu on the simplex} c^T mu - (1/2) mu^T Q mu, Q = Gt^T Gt, by a primal active set on
  // the support S of mu: on S the KKT system [Q_SS 1; 1^T 0] [mu_S; nu] = [c_S; 1]; a negative
  // entry is stepped back to 0 and leaves S; at a point with mu_S >= 0 the piece with the
  // largest c_i - (Q mu)_i above nu enters. Q is formed once (p is small).
  //
  // Incrementally: with 1^T mu_S = 1 the system is M mu_S = c_S + (kappa - nu) 1 for
  // M = Q_SS + kappa 1 1^T, so mu_S = x + (kappa - nu) w with M x = c_S, M w = 1 and nu from
  // 1^T mu_S = 1; M's Cholesky factor is updated as pieces enter and leave.
  const int p = static_cast<int>(c.size());
  gram_.noalias() = Gt.transpose() * Gt;
  const double ridge = 1e-13 * (1.0 + gram_.diagonal().maxCoeff());
  const double kappa = 1.0 + gram_.diagonal().maxCoeff();
  support_.clear();
  if (warm && mu.size() == p && mu.minCoeff() >= 0.0 && std::abs(mu.sum() - 1.0) < 1e-9) {
    for (int t = 0; t < p; ++t) {
      if (mu(t) > 0.0) support_.push_back(t);
    }
  }
  if (incremental && !support_.empty()) {
    StartFactor(kappa, ridge);
    // A support cut short by a dependent column: mu restarted on the kept prefix.
    double kept = 0.0;
    for (int t : support_) kept += mu(t);
    if (support_.size() < static_cast<size_t>((mu.array() > 0.0).count())) {
      if (!(kept > 0.0)) support_.clear();
      Eigen::VectorXd restart = Eigen::VectorXd::Zero(p);
      for (int t : support_) restart(t) = mu(t) / kept;
      mu = restart;
    }
  }
  if (support_.empty()) {
    int best = 0;
    for (int t = 1; t < p; ++t) {
      if (c(t) - 0.5 * gram_(t, t) > c(best) - 0.5 * gram_(best, best)) best = t;
    }
    mu.setZero();
    mu(best) = 1.0;
    support_.push_back(best);
    if (incremental) {
      support_.clear();
      if (!AppendToFactor(best, kappa, ridge)) return false;
    }
  }
  Eigen::VectorXd solution;
  // Anti-cycling: a piece that leaves at a step of length 0 (its weight on the support came
  // out negative at once: a near-dependent support, where the factor's answer is inexact)
  // may not enter again until mu moves. With fewer pieces than kIncrementalPieces none is
  // blocked: that path stays as it was (it has not been seen to cycle).
  blocked_.assign(p, 0);
  const int iterations = max_iterations > 0 ? max_iterations : 10 * p + 50;
  for (int iteration = 0; iteration < iterations; ++iteration) {
    // A support of a few hundred pieces can take seconds of changes: the deadline holds here.
    if (has_deadline_ && iteration % 16 == 15 && std::chrono::steady_clock::now() > deadline_) {
      return false;
    }
    const int s = static_cast<int>(support_.size());
    solution.resize(s + 1);
    if (incremental) {
      const auto L = chol_.topLeftCorner(s, s).triangularView<Eigen::Lower>();
      chol_x_.resize(s);
      chol_w_.setOnes(s);
      for (int a = 0; a < s; ++a) chol_x_(a) = c(support_[a]);
      L.solveInPlace(chol_x_);
      L.transpose().solveInPlace(chol_x_);
      L.solveInPlace(chol_w_);
      L.transpose().solveInPlace(chol_w_);
      // One step of iterative refinement of each against M itself (O(s^2)): the factor,
      // updated through many changes, is accurate to far fewer digits than M.
      for (Eigen::VectorXd* v : {&chol_x_, &chol_w_}) {
        chol_row_.resize(s);
        const double sum = v->sum();
        for (int a = 0; a < s; ++a) {
          double mv = kappa * sum + ridge * (*v)(a);
          for (int b = 0; b < s; ++b) mv += gram_(support_[a], support_[b]) * (*v)(b);
          chol_row_(a) = (v == &chol_x_ ? c(support_[a]) : 1.0) - mv;
        }
        L.solveInPlace(chol_row_);
        L.transpose().solveInPlace(chol_row_);
        *v += chol_row_;
      }
      const double shift = (1.0 - chol_x_.sum()) / chol_w_.sum();  // kappa - nu
      solution.head(s) = chol_x_ + shift * chol_w_;
      solution(s) = kappa - shift;
    } else {
      kkt_.setZero(s + 1, s + 1);
      rhs_.resize(s + 1);
      for (int a = 0; a < s; ++a) {
        for (int b = 0; b < s; ++b) kkt_(a, b) = gram_(support_[a], support_[b]);
        kkt_(a, a) += ridge;
        kkt_(a, s) = kkt_(s, a) = 1.0;
        rhs_(a) = c(support_[a]);
      }
      rhs_(s) = 1.0;
      solution = kkt_.fullPivLu().solve(rhs_);
    }
    if (!solution.allFinite()) return false;
    // Step from mu toward the support's optimum, stopping where an entry would turn negative.
    double step = 1.0;
    int leaving = -1;
    for (int a = 0; a < s; ++a) {
      const double target = solution(a), current = mu(support_[a]);
      if (target < 0.0 && current - target > 0.0 && current / (current - target) < step) {
        step = current / (current - target);
        leaving = a;
      }
    }
    double moved = 0.0;
    for (int a = 0; a < s; ++a) {
      moved = std::max(moved, std::abs(step * (solution(a) - mu(support_[a]))));
      mu(support_[a]) += step * (solution(a) - mu(support_[a]));
    }
    if (moved > 1e-14) std::fill(blocked_.begin(), blocked_.end(), 0);
    if (leaving >= 0) {
      if (step == 0.0 && p >= kIncrementalPieces) blocked_[support_[leaving]] = 1;
      mu(support_[leaving]) = 0.0;
      if (support_.size() == 1) return false;
      if (incremental) {
        RemoveFromFactor(leaving);
      } else {
        support_.erase(support_.begin() + leaving);
      }
      continue;
    }
    // Optimal on S; the multiplier of sum mu = 1 is nu = c_S - Q_S mu.
    const double nu = solution(s);
    grad_ = c;
    for (int t : support_) grad_.noalias() -= mu(t) * gram_.col(t);
    int entering = -1;
    double most = 1e-12 * (1.0 + std::abs(nu));
    for (int t = 0; t < p; ++t) {
      if (mu(t) > 0.0 || blocked_[t]) continue;
      if (grad_(t) - nu > most) {
        most = grad_(t) - nu;
        entering = t;
      }
    }
    if (entering < 0) {
      const double total = mu.sum();
      if (!(total > 0.0)) return false;
      mu /= total;
      return true;
    }
    if (incremental) {
      if (!AppendToFactor(entering, kappa, ridge)) return false;
    } else {
      support_.push_back(entering);
    }
  }
  return false;
}

bool MetricQp::SolveReduced(const Eigen::MatrixXd& G, const std::vector<int>& columns,
                            const Eigen::Ref<const Eigen::VectorXd>& c,
                            const Eigen::Ref<const Eigen::VectorXd>& weights, double delta,
                            const Eigen::Ref<const Eigen::VectorXd>& lower,
                            const Eigen::Ref<const Eigen::VectorXd>& upper, bool warm,
                            Eigen::Ref<Eigen::VectorXd> mu, bool* tight) {
  const int n = static_cast<int>(G.rows());
  const int p = static_cast<int>(columns.size());
  // h_A at its bounds; F the rest.
  h_full_.head(n).setZero();
  free_.clear();
  free_begin_.assign(segments_.size() + 1, 0);
  for (size_t s = 0; s < segments_.size(); ++s) {
    free_begin_[s] = static_cast<int>(free_.size());
    const Segment& seg = segments_[s];
    for (int a = seg.begin; a < seg.begin + seg.size; ++a) {
      if (lower(a) >= upper(a)) state_[a] = -1;  // a fixed variable stays fixed
      if (state_[a] < 0) {
        h_full_(a) = lower(a);
      } else if (state_[a] > 0) {
        h_full_(a) = upper(a);
      } else {
        free_.push_back(a);
      }
    }
  }
  free_begin_.back() = static_cast<int>(free_.size());
  const int nf = static_cast<int>(free_.size());

  // Per segment: H_FF = L L^T and the shift H_FA h_A.
  for (size_t s = 0; s < segments_.size(); ++s) {
    const Segment& seg = segments_[s];
    const int begin = free_begin_[s], size = free_begin_[s + 1] - begin;
    if (seg.matrix == nullptr || size == 0) {
      shift_.segment(begin, size).setZero();
      continue;
    }
    const Eigen::MatrixXd& M = *seg.matrix;
    sub_.resize(size, size);
    for (int q = 0; q < size; ++q) {
      for (int r = 0; r < size; ++r) {
        sub_(r, q) = M(free_[begin + r] - seg.begin, free_[begin + q] - seg.begin);
      }
      sub_(q, q) += delta;
    }
    factors_[s].compute(sub_);
    if (factors_[s].info() != Eigen::Success) return false;  // not positive definite
    for (int r = 0; r < size; ++r) {
      double t = 0.0;
      for (int a = seg.begin; a < seg.begin + seg.size; ++a) {
        if (state_[a] != 0) t += M(free_[begin + r] - seg.begin, a - seg.begin) * h_full_(a);
      }
      shift_(begin + r) = t;
    }
  }
  // The pieces in y = L^T h_F: columns L^{-1} (w G_F + shift), offsets w (c + G_A^T h_A).
  for (int t = 0; t < p; ++t) {
    const auto col = G.col(columns[t]);
    const double weight = weights(t);
    double offset = c(t);
    for (int a = 0; a < n; ++a) {
      if (state_[a] != 0) offset += col(a) * h_full_(a);
    }
    c_tilde_(t) = weight * offset;
    for (size_t s = 0; s < segments_.size(); ++s) {
      const int begin = free_begin_[s], size = free_begin_[s + 1] - begin;
      if (size == 0) continue;
      auto v = transformed_.block(begin, t, size, 1);
      bool zero = true;
      for (int r = 0; r < size; ++r) {
        v(r, 0) = weight * col(free_[begin + r]) + shift_(begin + r);
        zero = zero && v(r, 0) == 0.0;
      }
      if (zero) continue;
      if (segments_[s].matrix == nullptr) {
        v /= std::sqrt(delta);
      } else {
        factors_[s].matrixL().solveInPlace(v);
      }
    }
  }
  if (nf == 0) {
    int best = 0;
    for (int t = 1; t < p; ++t) {
      if (c_tilde_(t) > c_tilde_(best)) best = t;
    }
    mu.head(p).setZero();
    mu(best) = 1.0;
    return true;
  }
  const auto Gt = transformed_.topLeftCorner(nf, p);
  // The certificate: P(y) >= theta >= q(mu), y = -Gt mu.
  double primal = 0.0, gap = 0.0;
  auto certify = [&] {
    y_.head(nf).noalias() = -(Gt * mu.head(p));
    double max_piece = -std::numeric_limits<double>::infinity();
    for (int t = 0; t < p; ++t) {
      max_piece = std::max(max_piece, c_tilde_(t) + Gt.col(t).dot(y_.head(nf)));
    }
    const double half = 0.5 * y_.head(nf).squaredNorm();
    primal = max_piece + half;
    gap = primal - (c_tilde_.head(p).dot(mu.head(p)) - half);
  };
  // With many pieces the updated factor finds the support and the LU then solves on it (one
  // factorisation when the support is right, else it goes on from there): the factor is
  // O(s^2) per change of the support against the LU's O(s^3), which dominated long horizons
  // (s ~ 170 supports, 700 changes a step). It is a few digits less accurate, and where the
  // dual is not unique the two can end at different multipliers, which the box's active set
  // reads: with few pieces (the LU is cheap there) the LU alone keeps its path.
  // A run that misses the gap (the factor has drifted through its updates) or stops at its
  // iteration cap is run once more from where it stopped, with the factor rebuilt.
  const Eigen::VectorXd start = mu.head(p);
  auto tight_gap = [&] { return gap <= 1e-9 * (1.0 + std::abs(primal)); };
  auto on_simplex = [&] {
    return mu.head(p).allFinite() && mu.head(p).minCoeff() >= 0.0 &&
           std::abs(mu.head(p).sum() - 1.0) < 1e-9;
  };
  bool fast = false;
  for (int run = 0; run < 2 && p >= kIncrementalPieces; ++run) {
    if (run == 1 && !on_simplex()) break;
    fast = SolveSimplexDual(Gt, c_tilde_.head(p), warm || run == 1, mu.head(p), true);
    if (fast) certify();
    if (fast && tight_gap()) break;
  }
  if (!fast || !tight_gap()) {
    // From a factor's answer that only missed the gap the LU gets a few dozen changes of the
    // support: at a degenerate, near-stationary subproblem it was seen to take 1100 (6 s)
    // where the caller's identity step costs milliseconds. After a factor run that failed
    // (a dependent column, its cap) the LU gets its full count, from where that run stopped.
    const bool from_fast = p >= kIncrementalPieces && on_simplex();
    if (!from_fast) mu.head(p) = start;
    if (!SolveSimplexDual(Gt, c_tilde_.head(p), warm || from_fast, mu.head(p), false,
                          fast ? kContinuationChanges : 0)) {
      return false;
    }
    certify();
  }
  if (!(gap <= 1e-3 * std::abs(primal) + 1e-12)) return false;
  *tight = *tight && gap <= 1e-9 * (1.0 + std::abs(primal));
  for (size_t s = 0; s < segments_.size(); ++s) {
    const int begin = free_begin_[s], size = free_begin_[s + 1] - begin;
    if (size == 0) continue;
    auto y = y_.segment(begin, size);
    if (segments_[s].matrix == nullptr) {
      y /= std::sqrt(delta);
    } else {
      factors_[s].matrixU().solveInPlace(y);
    }
    for (int q = 0; q < size; ++q) h_full_(free_[begin + q]) = y(q);
  }
  return true;
}

double MetricQp::FixedDerivative(const Eigen::MatrixXd& G, const std::vector<int>& columns,
                                 const Eigen::Ref<const Eigen::VectorXd>& weights, double delta,
                                 const Eigen::Ref<const Eigen::VectorXd>& mu, const Segment& seg,
                                 int a, const Eigen::VectorXd& h) const {
  double w = HessianRow(seg, a, delta, h);
  for (size_t t = 0; t < columns.size(); ++t) w += mu(t) * weights(t) * G(a, columns[t]);
  return w;
}

MetricQpResult MetricQp::Solve(const Eigen::MatrixXd& G, const std::vector<int>& columns,
                               const Eigen::Ref<const Eigen::VectorXd>& c,
                               const Eigen::Ref<const Eigen::VectorXd>& weights,
                               const std::vector<MinimaxProblem::MetricBlock>& blocks,
                               double delta, const Eigen::Ref<const Eigen::VectorXd>& lower,
                               const Eigen::Ref<const Eigen::VectorXd>& upper, bool warm_start,
                               Eigen::Ref<Eigen::VectorXd> h, Eigen::Ref<Eigen::VectorXd> mu) {
  const int n = static_cast<int>(G.rows());
  const int p = static_cast<int>(columns.size());
  MetricQpResult result;
  BuildSegments(blocks, n);
  if (static_cast<int>(state_.size()) != n) {
    state_.assign(n, 0);
    for (int a = 0; a < n; ++a) {
      if (lower(a) >= 0.0) {
        state_[a] = -1;
      } else if (upper(a) <= 0.0) {
        state_[a] = 1;
      }
    }
  }
  factors_.resize(segments_.size());
  bool warm = warm_start, tight = true, kkt = false;
  // The derivative of the Lagrangian in a fixed variable holds it at its bound when it points
  // out of the box.
  auto wrong_sign = [&](const Segment& seg, int a, const Eigen::VectorXd& at) {
    const double w = FixedDerivative(G, columns, weights, delta, mu, seg, a, at);
    const double tol = 1e-12 * (1.0 + std::abs(w));
    return (state_[a] < 0 && w < -tol) || (state_[a] > 0 && w > tol) ? std::abs(w) : 0.0;
  };

  // 1. Primal-dual active set: every violation fixed and every wrong sign freed at once.
  //    Usually optimal in a few rounds, but it can cycle.
  auto out_of_time = [&] {
    return has_deadline_ && std::chrono::steady_clock::now() > deadline_;
  };
  for (int round = 0; round < kPdasRounds; ++round) {
    if (out_of_time()) return result;
    tight = true;
    if (!SolveReduced(G, columns, c, weights, delta, lower, upper, warm, mu, &tight)) {
      return result;
    }
    warm = true;
    bool changed = false;
    std::fill(newly_fixed_.begin(), newly_fixed_.begin() + n, 0);
    for (int a : free_) {
      const double tol = 1e-12 * (1.0 + std::abs(h_full_(a)));
      if (h_full_(a) < lower(a) - tol || h_full_(a) > upper(a) + tol) {
        state_[a] = h_full_(a) < lower(a) ? -1 : 1;
        newly_fixed_[a] = 1;
        changed = true;
      }
    }
    for (const Segment& seg : segments_) {
      for (int a = seg.begin; a < seg.begin + seg.size; ++a) {
        if (state_[a] == 0 || newly_fixed_[a] || lower(a) >= upper(a)) continue;
        if (wrong_sign(seg, a, h_full_) > 0.0) {
          state_[a] = 0;
          changed = true;
        }
      }
    }
    ++result.rounds;
    if (!changed) {
      kkt = true;
      break;
    }
  }

  // 2. Otherwise a primal feasible active set from inside the box: move toward the reduced
  //    minimiser until a bound blocks (fix it), or reach it and free the worst wrong sign.
  //    The model decreases every round (it is convex along each segment), so it cannot cycle.
  if (!kkt) {
    h_cur_ = h_full_.head(n).cwiseMax(lower).cwiseMin(upper);
    for (int a = 0; a < n; ++a) {  // the set of the clipped point
      if (state_[a] == 0 && h_cur_(a) <= lower(a)) state_[a] = -1;
      if (state_[a] == 0 && h_cur_(a) >= upper(a)) state_[a] = 1;
      if (state_[a] != 0) h_cur_(a) = state_[a] < 0 ? lower(a) : upper(a);
    }
    for (int round = 0; round < kMaxRounds && !kkt; ++round, ++result.rounds) {
      if (out_of_time()) return result;
      tight = true;
      if (!SolveReduced(G, columns, c, weights, delta, lower, upper, true, mu, &tight)) {
        return result;
      }
      double step = 1.0;
      int blocking = -1;
      for (int a : free_) {
        const double d = h_full_(a) - h_cur_(a);
        if (h_full_(a) < lower(a) && d < 0.0 && (lower(a) - h_cur_(a)) / d < step) {
          step = std::max(0.0, (lower(a) - h_cur_(a)) / d);
          blocking = a;
        } else if (h_full_(a) > upper(a) && d > 0.0 && (upper(a) - h_cur_(a)) / d < step) {
          step = std::max(0.0, (upper(a) - h_cur_(a)) / d);
          blocking = a;
        }
      }
      for (int a : free_) h_cur_(a) += step * (h_full_(a) - h_cur_(a));
      if (blocking >= 0) {
        state_[blocking] = h_full_(blocking) < lower(blocking) ? -1 : 1;
        h_cur_(blocking) = state_[blocking] < 0 ? lower(blocking) : upper(blocking);
        continue;
      }
      double worst = 0.0;
      int release = -1;
      for (const Segment& seg : segments_) {
        for (int a = seg.begin; a < seg.begin + seg.size; ++a) {
          if (state_[a] == 0 || lower(a) >= upper(a)) continue;
          const double v = wrong_sign(seg, a, h_cur_);
          if (v > worst) {
            worst = v;
            release = a;
          }
        }
      }
      if (release < 0) {
        kkt = true;
      } else {
        state_[release] = 0;
      }
    }
    h_full_.head(n) = h_cur_;
  }

  // The direction inside the box and its model value.
  h = h_full_.head(n).cwiseMax(lower).cwiseMin(upper);
  double max_piece = -std::numeric_limits<double>::infinity();
  for (int t = 0; t < p; ++t) {
    max_piece = std::max(max_piece, weights(t) * (c(t) + G.col(columns[t]).dot(h)));
  }
  double quadratic = delta * h.squaredNorm();
  for (const Segment& seg : segments_) {
    if (seg.matrix == nullptr) continue;
    const auto hs = h.segment(seg.begin, seg.size);
    quadratic += hs.dot(*seg.matrix * hs);
  }
  result.primal = max_piece + 0.5 * quadratic;
  result.solved = std::isfinite(result.primal);
  result.exact = result.solved && kkt && tight;
  return result;
}

}  // namespace fleetrhc
