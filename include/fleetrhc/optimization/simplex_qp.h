// The direction-finding subproblem of the Polak-He method:
//
//   theta = min_h  max_i (c_i + <G_i, h>) + (delta / 2) |h|^2   subject to  lower <= h <= upper,
//
// with pieces i = 0..p-1 (columns G_i of G). Its dual is a concave maximisation over the
// unit simplex of multipliers mu,
//
//   q(mu) = min_{lower <= h <= upper} <c, mu> + <G mu, h> + (delta / 2) |h|^2,
//
// whose inner minimiser is h(mu) = clip(-G mu / delta, lower, upper). We maximise q by a
// semismooth-Newton iteration on the set of clipped components: for a fixed clipped set q is
// a concave quadratic on the simplex, solved exactly by a primal active-set method on the
// simplex support (warm-started). Every answer carries a certificate: the primal value
// P(h) at h = h(mu) and the dual value q(mu) bracket theta, q <= theta <= P.
//
// All buffers are sized at construction (max_variables, max_pieces); Solve() allocates
// nothing. One object per thread.
#ifndef FLEETRHC_OPTIMIZATION_SIMPLEX_QP_H_
#define FLEETRHC_OPTIMIZATION_SIMPLEX_QP_H_

#include <utility>
#include <vector>

#include <Eigen/Core>

namespace fleetrhc {

// The columns G_i of the subproblem, as a view on column-major storage: column t is storage
// column index[t]. When `range_begin` is set, storage column s is zero outside its row ranges
// ranges[range_begin[s]] .. ranges[range_begin[s + 1] - 1] (half-open [first, second)), and
// every operation skips the zeros: the separation pieces of a fleet touch two vehicles and the
// steps before theirs only.
struct QpColumns {
  const double* data = nullptr;
  int rows = 0;
  int stride = 0;  // distance between storage columns
  const int* index = nullptr;
  int count = 0;
  const int* range_begin = nullptr;  // null: dense columns
  const std::pair<int, int>* ranges = nullptr;

  const double* Column(int t) const { return data + static_cast<size_t>(index[t]) * stride; }
  // <G_t, y>.
  double Dot(int t, const double* y) const;
  // out += w G_t.
  void Axpy(int t, double w, double* out) const;
  // sum over rows r with mask[r] of G_a[r] G_b[r].
  double MaskedDot(int a, int b, const char* mask) const;
};

struct SimplexQpOptions {
  // Stop when P(h) - q(mu) <= gap_tolerance * (1 + |P(h)|).
  double gap_tolerance = 1e-10;
  int max_outer_iterations = 100;  // changes of the clipped set
  int max_inner_iterations = 0;    // active-set changes per outer iteration; 0: 5 p + 50
};

struct SimplexQpResult {
  bool converged = false;  // gap within tolerance
  double primal = 0.0;     // P(h) >= theta
  double dual = 0.0;       // q(mu) <= theta
  int outer_iterations = 0;
  int inner_iterations = 0;
};

class SimplexQp {
 public:
  SimplexQp(int max_variables, int max_pieces, const SimplexQpOptions& options = {});

  // Solves the subproblem for the columns G (n = G.rows, p = G.count) and offsets c (size p).
  // Writes h (size n) and mu (size p, on the simplex). When warm_start is true, mu on entry is
  // used as the starting multiplier (it must be on the simplex).
  SimplexQpResult Solve(const QpColumns& G, const Eigen::Ref<const Eigen::VectorXd>& c,
                        double delta, const Eigen::Ref<const Eigen::VectorXd>& lower,
                        const Eigen::Ref<const Eigen::VectorXd>& upper, bool warm_start,
                        Eigen::Ref<Eigen::VectorXd> h, Eigen::Ref<Eigen::VectorXd> mu);
  // The same for the first `pieces` columns of a dense matrix.
  SimplexQpResult Solve(const Eigen::Ref<const Eigen::MatrixXd>& G,
                        const Eigen::Ref<const Eigen::VectorXd>& c, int pieces, double delta,
                        const Eigen::Ref<const Eigen::VectorXd>& lower,
                        const Eigen::Ref<const Eigen::VectorXd>& upper, bool warm_start,
                        Eigen::Ref<Eigen::VectorXd> h, Eigen::Ref<Eigen::VectorXd> mu);

 private:
  using Columns = QpColumns;
  // Maximises <d, mu> - (1 / (2 delta)) |G_F mu|^2 over the simplex, G_F the rows of G not
  // clipped (free_[r]); warm-started from mu_ / support_.
  int SolveSimplexQuadratic(const Columns& G, double delta);
  // The equality-constrained step on the support (writes mu_hat_).
  bool SolveOnSupport(const Columns& G, double delta);
  // Moves mu_ from mu_old_ toward the piece maximiser in mu_ to the maximiser of q on the
  // segment.
  void LineSearchDual(const Columns& G, const Eigen::Ref<const Eigen::VectorXd>& c,
                      double delta, const Eigen::Ref<const Eigen::VectorXd>& lower,
                      const Eigen::Ref<const Eigen::VectorXd>& upper);
  double Primal(const Columns& G, const Eigen::Ref<const Eigen::VectorXd>& c, double delta,
                const Eigen::Ref<const Eigen::VectorXd>& h);
  // out = sum_i w_i G_i over the nonzero w_i.
  void Combine(const Columns& G, const Eigen::VectorXd& w, Eigen::VectorXd* out);
  // out_i = <G_i, y> for every column.
  void Transpose(const Columns& G, const double* y, Eigen::VectorXd* out);

  SimplexQpOptions options_;
  int max_pieces_;  // the variables' buffers are sized once, in the constructor
  // Workspaces.
  Eigen::VectorXd mu_, mu_hat_, mu_old_, dv_, d_, grad_, v_, hv_, bound_value_, pieces_value_;
  std::vector<char> free_, in_support_;
  std::vector<int> support_;
  std::vector<int> identity_;  // 0..max_pieces-1, the index of a dense view
  Eigen::MatrixXd kkt_;  // (|S| + 1)^2 KKT matrix, leading block used
  Eigen::VectorXd rhs_;
};

}  // namespace fleetrhc

#endif  // FLEETRHC_OPTIMIZATION_SIMPLEX_QP_H_
