#include "fleetrhc/optimization/simplex_qp.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace fleetrhc {

namespace {
// out = G(:, 0..pieces-1) w, skipping the zero weights: the multipliers are supported on a
// few pieces (at most n + 1 at a vertex), so this is |support| n work instead of p n.
void CombineColumns(const Eigen::Ref<const Eigen::MatrixXd>& G,
                    const Eigen::Ref<const Eigen::VectorXd>& w, int pieces,
                    Eigen::Ref<Eigen::VectorXd> out) {
  out.setZero();
  for (int i = 0; i < pieces; ++i) {
    if (w(i) != 0.0) out += w(i) * G.col(i);
  }
}
}  // namespace

SimplexQp::SimplexQp(int max_variables, int max_pieces, const SimplexQpOptions& options)
    : options_(options), max_variables_(max_variables), max_pieces_(max_pieces) {
  mu_.setZero(max_pieces);
  mu_hat_.setZero(max_pieces);
  mu_old_.setZero(max_pieces);
  dv_.setZero(max_variables);
  d_.setZero(max_pieces);
  grad_.setZero(max_pieces);
  pieces_value_.setZero(max_pieces);
  v_.setZero(max_variables);
  hv_.setZero(max_variables);
  bound_value_.setZero(max_variables);
  free_.assign(max_variables, 1);
  in_support_.assign(max_pieces, 0);
  support_.reserve(max_pieces);
  kkt_.setZero(max_pieces + 1, max_pieces + 1);
  rhs_.setZero(max_pieces + 1);
}

double SimplexQp::Primal(const Eigen::Ref<const Eigen::MatrixXd>& G,
                         const Eigen::Ref<const Eigen::VectorXd>& c, int pieces, double delta,
                         const Eigen::Ref<const Eigen::VectorXd>& h) {
  pieces_value_.head(pieces).noalias() = G.leftCols(pieces).transpose() * h;
  pieces_value_.head(pieces) += c.head(pieces);
  return pieces_value_.head(pieces).maxCoeff() + 0.5 * delta * h.squaredNorm();
}

bool SimplexQp::SolveOnSupport(const Eigen::Ref<const Eigen::MatrixXd>& G, double delta) {
  const int s = static_cast<int>(support_.size());
  const int n = static_cast<int>(G.rows());
  // KKT system of min (1/2) mu^T H mu - d^T mu s.t. 1^T mu = 1 on the support:
  //   [H  -1] [mu    ]   [d]
  //   [1^T 0] [lambda] = [1],   H = (1/delta) G_FS^T G_FS + reg I.
  // H alone is singular whenever the support has more than n_F pieces (a vertex of the
  // min-max has up to n + 1), but the bordered matrix is not; the tiny ridge only matters
  // for duplicated pieces. Solved by Gaussian elimination with partial pivoting.
  const int m = s + 1;
  double max_diag = 0.0;
  for (int a = 0; a < s; ++a) {
    const double* ga = G.col(support_[a]).data();
    for (int b = 0; b <= a; ++b) {
      const double* gb = G.col(support_[b]).data();
      double sum = 0.0;
      for (int r = 0; r < n; ++r) {
        if (free_[r]) sum += ga[r] * gb[r];
      }
      kkt_(a, b) = kkt_(b, a) = sum / delta;
    }
    max_diag = std::max(max_diag, kkt_(a, a));
    kkt_(a, s) = -1.0;
    kkt_(s, a) = 1.0;
    rhs_(a) = d_(support_[a]);
  }
  kkt_(s, s) = 0.0;
  rhs_(s) = 1.0;
  const double reg = 1e-13 * std::max(1.0, max_diag);
  for (int a = 0; a < s; ++a) kkt_(a, a) += reg;
  for (int col = 0; col < m; ++col) {
    int pivot = col;
    for (int r = col + 1; r < m; ++r) {
      if (std::abs(kkt_(r, col)) > std::abs(kkt_(pivot, col))) pivot = r;
    }
    if (!(std::abs(kkt_(pivot, col)) > 0.0)) return false;
    if (pivot != col) {
      for (int c2 = col; c2 < m; ++c2) std::swap(kkt_(col, c2), kkt_(pivot, c2));
      std::swap(rhs_(col), rhs_(pivot));
    }
    for (int r = col + 1; r < m; ++r) {
      const double factor = kkt_(r, col) / kkt_(col, col);
      if (factor == 0.0) continue;
      for (int c2 = col; c2 < m; ++c2) kkt_(r, c2) -= factor * kkt_(col, c2);
      rhs_(r) -= factor * rhs_(col);
    }
  }
  for (int r = m - 1; r >= 0; --r) {
    double sum = rhs_(r);
    for (int c2 = r + 1; c2 < m; ++c2) sum -= kkt_(r, c2) * rhs_(c2);
    rhs_(r) = sum / kkt_(r, r);
  }
  for (int a = 0; a < s; ++a) {
    if (!std::isfinite(rhs_(a))) return false;
    mu_hat_(support_[a]) = rhs_(a);
  }
  return true;
}

int SimplexQp::SolveSimplexQuadratic(const Eigen::Ref<const Eigen::MatrixXd>& G, int pieces,
                                     double delta) {
  const int n = static_cast<int>(G.rows());
  const int max_inner =
      options_.max_inner_iterations > 0 ? options_.max_inner_iterations : 5 * pieces + 50;
  support_.clear();
  std::fill(in_support_.begin(), in_support_.begin() + pieces, 0);
  for (int i = 0; i < pieces; ++i) {
    if (mu_(i) > 0.0) {
      support_.push_back(i);
      in_support_[i] = 1;
    }
  }
  if (support_.empty()) {
    int best = 0;
    for (int i = 1; i < pieces; ++i) {
      if (d_(i) > d_(best)) best = i;
    }
    support_.push_back(best);
    in_support_[best] = 1;
    mu_.head(pieces).setZero();
    mu_(best) = 1.0;
  }
  int iterations = 0;
  for (; iterations < max_inner; ++iterations) {
    if (!SolveOnSupport(G, delta)) break;
    // Ratio test: move from mu toward mu_hat until a support entry reaches zero.
    double step = 1.0;
    int blocking = -1;
    for (size_t a = 0; a < support_.size(); ++a) {
      const int i = support_[a];
      if (mu_hat_(i) < 0.0) {
        const double t = mu_(i) / (mu_(i) - mu_hat_(i));
        if (t < step) {
          step = t;
          blocking = static_cast<int>(a);
        }
      }
    }
    for (int i : support_) mu_(i) += step * (mu_hat_(i) - mu_(i));
    if (blocking >= 0) {
      const int i = support_[blocking];
      mu_(i) = 0.0;
      in_support_[i] = 0;
      support_.erase(support_.begin() + blocking);  // no allocation: erase shifts in place
      continue;
    }
    // Optimal on the support; price the others: grad_i = (1/delta) <G_F,i, G_F mu> - d_i.
    hv_.head(n).setZero();
    for (int i : support_) hv_.head(n) += mu_(i) * G.col(i);
    for (int r = 0; r < n; ++r) {
      if (!free_[r]) hv_(r) = 0.0;
    }
    grad_.head(pieces).noalias() = G.leftCols(pieces).transpose() * hv_.head(n);
    grad_.head(pieces) = grad_.head(pieces) / delta - d_.head(pieces);
    double lambda = 0.0, scale = 1.0;
    for (int i : support_) lambda += mu_(i) * grad_(i);
    for (int i = 0; i < pieces; ++i) scale = std::max(scale, std::abs(grad_(i)));
    int entering = -1;
    double most_negative = -1e-12 * scale;
    for (int i = 0; i < pieces; ++i) {
      if (in_support_[i]) continue;
      const double reduced = grad_(i) - lambda;
      if (reduced < most_negative) {
        most_negative = reduced;
        entering = i;
      }
    }
    if (entering < 0) break;
    support_.push_back(entering);
    in_support_[entering] = 1;
  }
  return iterations;
}

void SimplexQp::LineSearchDual(const Eigen::Ref<const Eigen::MatrixXd>& G,
                               const Eigen::Ref<const Eigen::VectorXd>& c, int pieces,
                               double delta, const Eigen::Ref<const Eigen::VectorXd>& lower,
                               const Eigen::Ref<const Eigen::VectorXd>& upper) {
  const int n = static_cast<int>(G.rows());
  // phi(t) = q(mu_old + t dmu); phi'(t) = <c, dmu> + <h(t), G dmu>, decreasing in t.
  mu_hat_.head(pieces) = mu_.head(pieces) - mu_old_.head(pieces);  // dmu
  CombineColumns(G, mu_hat_.head(pieces), pieces, dv_.head(n));
  CombineColumns(G, mu_old_.head(pieces), pieces, v_.head(n));
  const double c_dmu = c.head(pieces).dot(mu_hat_.head(pieces));
  auto slope = [&](double t) {
    double sum = c_dmu;
    for (int r = 0; r < n; ++r) {
      const double h = std::clamp(-(v_(r) + t * dv_(r)) / delta, lower(r), upper(r));
      sum += h * dv_(r);
    }
    return sum;
  };
  double t = 1.0;
  if (slope(1.0) < 0.0) {
    double lo = 0.0, hi = 1.0;
    if (slope(0.0) <= 0.0) {
      hi = 0.0;
    } else {
      for (int it = 0; it < 60; ++it) {
        const double mid = 0.5 * (lo + hi);
        (slope(mid) > 0.0 ? lo : hi) = mid;
      }
    }
    t = 0.5 * (lo + hi);
  }
  mu_.head(pieces) = mu_old_.head(pieces) + t * mu_hat_.head(pieces);
  for (int i = 0; i < pieces; ++i) {
    if (mu_(i) < 1e-300) mu_(i) = 0.0;  // keep the support exact for the warm start
  }
}

SimplexQpResult SimplexQp::Solve(const Eigen::Ref<const Eigen::MatrixXd>& G,
                                 const Eigen::Ref<const Eigen::VectorXd>& c, int pieces,
                                 double delta, const Eigen::Ref<const Eigen::VectorXd>& lower,
                                 const Eigen::Ref<const Eigen::VectorXd>& upper, bool warm_start,
                                 Eigen::Ref<Eigen::VectorXd> h, Eigen::Ref<Eigen::VectorXd> mu) {
  const int n = static_cast<int>(G.rows());
  SimplexQpResult result;
  mu_.head(pieces).setZero();
  if (warm_start) {
    for (int i = 0; i < pieces; ++i) mu_(i) = std::max(0.0, mu(i));
    const double total = mu_.head(pieces).sum();
    if (total > 0.0) {
      mu_.head(pieces) /= total;
    } else {
      mu_.head(pieces).setZero();
    }
  }
  if (mu_.head(pieces).sum() == 0.0) {
    // Start at the best single piece, ignoring the box: c_i - |G_i|^2 / (2 delta).
    int best = 0;
    double best_value = -std::numeric_limits<double>::infinity();
    for (int i = 0; i < pieces; ++i) {
      const double value = c(i) - G.col(i).squaredNorm() / (2.0 * delta);
      if (value > best_value) {
        best_value = value;
        best = i;
      }
    }
    mu_(best) = 1.0;
  }
  double best_primal = std::numeric_limits<double>::infinity();
  double last_dual = -std::numeric_limits<double>::infinity();
  for (int outer = 0; outer < options_.max_outer_iterations; ++outer) {
    result.outer_iterations = outer + 1;
    // Clipped set of h(mu) = clip(-G mu / delta).
    CombineColumns(G, mu_.head(pieces), pieces, v_.head(n));
    for (int r = 0; r < n; ++r) {
      const double unclipped = -v_(r) / delta;
      char is_free = 1;
      double bound = 0.0;
      if (unclipped < lower(r)) {
        is_free = 0;
        bound = lower(r);
      } else if (unclipped > upper(r)) {
        is_free = 0;
        bound = upper(r);
      }
      free_[r] = is_free;
      bound_value_(r) = bound;
    }
    // d = c + G_B^T b (the clipped components' contribution is linear in mu).
    d_.head(pieces).noalias() = G.leftCols(pieces).transpose() * bound_value_.head(n);
    d_.head(pieces) += c.head(pieces);
    mu_old_.head(pieces) = mu_.head(pieces);
    result.inner_iterations += SolveSimplexQuadratic(G, pieces, delta);
    // Globalisation: the piece's maximiser is an ascent direction of the true dual q (both
    // are tangent at mu_old); take the exact maximiser of the concave q on the segment.
    LineSearchDual(G, c, pieces, delta, lower, upper);

    CombineColumns(G, mu_.head(pieces), pieces, v_.head(n));
    hv_.head(n) = (-v_.head(n) / delta).cwiseMax(lower).cwiseMin(upper);
    const double dual = c.head(pieces).dot(mu_.head(pieces)) + v_.head(n).dot(hv_.head(n)) +
                        0.5 * delta * hv_.head(n).squaredNorm();
    const double primal = Primal(G, c, pieces, delta, hv_.head(n));
    if (primal < best_primal) {
      best_primal = primal;
      result.primal = primal;
      result.dual = dual;
      h = hv_.head(n);
      mu.head(pieces) = mu_.head(pieces);
    }
    if (primal - dual <= options_.gap_tolerance * (1.0 + std::abs(primal))) {
      result.converged = true;
      break;
    }
    // The dual increases monotonically; stop when it no longer moves (numerical limit).
    if (outer > 0 && dual <= last_dual + 1e-15 * (1.0 + std::abs(dual))) break;
    last_dual = dual;
  }
  if (!result.converged) {
    result.converged =
        result.primal - result.dual <= options_.gap_tolerance * (1.0 + std::abs(result.primal));
  }
  return result;
}

}  // namespace fleetrhc
