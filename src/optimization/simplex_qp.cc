#include "fleetrhc/optimization/simplex_qp.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace fleetrhc {

double QpColumns::Dot(int t, const double* y) const {
  const double* g = Column(t);
  double sum = 0.0;
  if (range_begin == nullptr) {
    for (int r = 0; r < rows; ++r) sum += g[r] * y[r];
    return sum;
  }
  const int s = index[t];
  for (int q = range_begin[s]; q < range_begin[s + 1]; ++q) {
    for (int r = ranges[q].first; r < ranges[q].second; ++r) sum += g[r] * y[r];
  }
  return sum;
}

void QpColumns::Axpy(int t, double w, double* out) const {
  const double* g = Column(t);
  if (range_begin == nullptr) {
    for (int r = 0; r < rows; ++r) out[r] += w * g[r];
    return;
  }
  const int s = index[t];
  for (int q = range_begin[s]; q < range_begin[s + 1]; ++q) {
    for (int r = ranges[q].first; r < ranges[q].second; ++r) out[r] += w * g[r];
  }
}

double QpColumns::MaskedDot(int a, int b, const char* mask) const {
  const double* ga = Column(a);
  const double* gb = Column(b);
  double sum = 0.0;
  if (range_begin == nullptr) {
    for (int r = 0; r < rows; ++r) {
      if (mask[r]) sum += ga[r] * gb[r];
    }
    return sum;
  }
  const int s = index[a];  // b is zero outside its ranges, so a's ranges suffice
  for (int q = range_begin[s]; q < range_begin[s + 1]; ++q) {
    for (int r = ranges[q].first; r < ranges[q].second; ++r) {
      if (mask[r]) sum += ga[r] * gb[r];
    }
  }
  return sum;
}

SimplexQp::SimplexQp(int max_variables, int max_pieces, const SimplexQpOptions& options)
    : options_(options), max_pieces_(max_pieces) {
  mu_.setZero(max_pieces);
  mu_hat_.setZero(max_pieces);
  mu_old_.setZero(max_pieces);
  d_.setZero(max_pieces);
  grad_.setZero(max_pieces);
  pieces_value_.setZero(max_pieces);
  v_.setZero(max_variables);
  dv_.setZero(max_variables);
  hv_.setZero(max_variables);
  bound_value_.setZero(max_variables);
  free_.assign(max_variables, 1);
  in_support_.assign(max_pieces, 0);
  support_.reserve(max_pieces);
  identity_.resize(max_pieces);
  std::iota(identity_.begin(), identity_.end(), 0);
  // Sized for the supports that occur: at a vertex at most n + 1 pieces carry weight (n free
  // variables). A degenerate active-set path through a larger support grows the buffer
  // once (SolveOnSupport). Sizing for all J + K pieces instead cost 240 MB of zeroing per
  // solve for 16 drones (K ~ 5500), a quarter of the run time.
  const int capacity = std::min(max_pieces, max_variables + 1) + 1;
  kkt_.setZero(capacity, capacity);
  rhs_.setZero(capacity);
}

void SimplexQp::Combine(const Columns& G, const Eigen::VectorXd& w, Eigen::VectorXd* out) {
  out->head(G.rows).setZero();
  for (int i = 0; i < G.count; ++i) {
    if (w(i) != 0.0) G.Axpy(i, w(i), out->data());
  }
}

void SimplexQp::Transpose(const Columns& G, const double* y, Eigen::VectorXd* out) {
  for (int i = 0; i < G.count; ++i) (*out)(i) = G.Dot(i, y);
}

double SimplexQp::Primal(const Columns& G, const Eigen::Ref<const Eigen::VectorXd>& c,
                         double delta, const Eigen::Ref<const Eigen::VectorXd>& h) {
  double max_piece = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < G.count; ++i) max_piece = std::max(max_piece, c(i) + G.Dot(i, h.data()));
  return max_piece + 0.5 * delta * h.squaredNorm();
}

bool SimplexQp::SolveOnSupport(const Columns& G, double delta) {
  const int s = static_cast<int>(support_.size());
  // KKT system of min (1/2) mu^T H mu - d^T mu s.t. 1^T mu = 1 on the support:
  //   [H  -1] [mu    ]   [d]
  //   [1^T 0] [lambda] = [1],   H = (1/delta) G_FS^T G_FS + reg I.
  // H alone is singular whenever the support has more than n_F pieces (a vertex of the
  // min-max has up to n + 1), but the bordered matrix is not; the tiny ridge only matters
  // for duplicated pieces. Solved by Gaussian elimination with partial pivoting.
  const int m = s + 1;
  if (kkt_.rows() < m) {
    const int grown = std::min(max_pieces_ + 1, std::max(m, 2 * static_cast<int>(kkt_.rows())));
    kkt_.setZero(grown, grown);
    rhs_.setZero(grown);
  }
  double max_diag = 0.0;
  for (int a = 0; a < s; ++a) {
    for (int b = 0; b <= a; ++b) {
      kkt_(a, b) = kkt_(b, a) = G.MaskedDot(support_[a], support_[b], free_.data()) / delta;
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

int SimplexQp::SolveSimplexQuadratic(const Columns& G, double delta) {
  const int n = G.rows;
  const int pieces = G.count;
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
    for (int i : support_) G.Axpy(i, mu_(i), hv_.data());
    for (int r = 0; r < n; ++r) {
      if (!free_[r]) hv_(r) = 0.0;
    }
    Transpose(G, hv_.data(), &grad_);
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

void SimplexQp::LineSearchDual(const Columns& G, const Eigen::Ref<const Eigen::VectorXd>& c,
                               double delta, const Eigen::Ref<const Eigen::VectorXd>& lower,
                               const Eigen::Ref<const Eigen::VectorXd>& upper) {
  const int n = G.rows;
  const int pieces = G.count;
  // phi(t) = q(mu_old + t dmu); phi'(t) = <c, dmu> + <h(t), G dmu>, decreasing in t.
  mu_hat_.head(pieces) = mu_.head(pieces) - mu_old_.head(pieces);  // dmu
  Combine(G, mu_hat_, &dv_);
  Combine(G, mu_old_, &v_);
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
  QpColumns columns;
  columns.data = G.data();
  columns.rows = static_cast<int>(G.rows());
  columns.stride = static_cast<int>(G.outerStride());
  columns.index = identity_.data();
  columns.count = pieces;
  return Solve(columns, c, delta, lower, upper, warm_start, h, mu);
}

SimplexQpResult SimplexQp::Solve(const QpColumns& G, const Eigen::Ref<const Eigen::VectorXd>& c,
                                 double delta, const Eigen::Ref<const Eigen::VectorXd>& lower,
                                 const Eigen::Ref<const Eigen::VectorXd>& upper, bool warm_start,
                                 Eigen::Ref<Eigen::VectorXd> h, Eigen::Ref<Eigen::VectorXd> mu) {
  const int n = G.rows;
  const int pieces = G.count;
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
      const double value = c(i) - G.Dot(i, G.Column(i)) / (2.0 * delta);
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
    Combine(G, mu_, &v_);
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
    Transpose(G, bound_value_.data(), &d_);
    d_.head(pieces) += c.head(pieces);
    mu_old_.head(pieces) = mu_.head(pieces);
    result.inner_iterations += SolveSimplexQuadratic(G, delta);
    // Globalisation: the piece's maximiser is an ascent direction of the true dual q (both
    // are tangent at mu_old); take the exact maximiser of the concave q on the segment.
    LineSearchDual(G, c, delta, lower, upper);

    Combine(G, mu_, &v_);
    hv_.head(n) = (-v_.head(n) / delta).cwiseMax(lower).cwiseMin(upper);
    const double dual = c.head(pieces).dot(mu_.head(pieces)) + v_.head(n).dot(hv_.head(n)) +
                        0.5 * delta * hv_.head(n).squaredNorm();
    const double primal = Primal(G, c, delta, hv_.head(n));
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
