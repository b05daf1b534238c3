// The Polak-He direction subproblem with a metric: for a block-diagonal H = B + delta I
// (B from MinimaxProblem::ObjectiveMetric, positive semidefinite),
//
//   theta_H = min_h  max_i (c_i + <G_i, h>) + (1/2) h^T H h   subject to  lower <= h <= upper.
//
// The box is handled by an active set on the variables: with the variables of A fixed at a
// bound, the rest F solve the problem without a box, which the change of variables
// y = L^T h_F (H_FF = L L^T, block by block) turns into min_y max_t (c~_t + <G~_t, y>) +
// |y|^2 / 2, whose dual over the simplex (p pieces, a dense p x p Gram matrix) is solved by an
// active set on the multipliers' support. First a primal-dual active set on the box (every
// free variable that leaves it is fixed, every fixed one whose Lagrangian derivative
// (G mu + H h)_a points into it is freed); if that has not settled in a few rounds (it can
// cycle), a primal feasible active set, one change per round, finishes. The set is
// warm-started from the previous call (the iterates' bound pattern changes little).
//
// With B = 0 this is SimplexQp's subproblem; with the Gauss-Newton B of a least-squares cost
// the step is a Gauss-Newton step on the cost within the linearised constraints, so the
// Polak-He iteration converges in a few steps where the identity metric crawls.
#ifndef FLEETRHC_OPTIMIZATION_METRIC_QP_H_
#define FLEETRHC_OPTIMIZATION_METRIC_QP_H_

#include <chrono>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <Eigen/Core>

#include "fleetrhc/optimization/minimax_problem.h"

namespace fleetrhc {

struct MetricQpResult {
  // A direction was computed: every block factorised and each reduced problem solved to a
  // gap within 1e-3 of its value (the weighted pieces can make the dual stiff).
  bool solved = false;
  // And the active set is optimal (KKT of the box) with gaps within 1e-9: primal ~ theta_H.
  bool exact = false;
  double primal = 0.0;     // P(h) at the h written (inside the box), >= theta_H
  int rounds = 0;          // active-set changes
};

class MetricQp {
 public:
  MetricQp(int max_variables, int max_pieces);

  // Columns: storage column `columns[t]` of G (n rows) is piece t, t = 0..p-1, multiplied by
  // weights[t] > 0 together with its offset c(t) (c and weights have p entries).
  // `blocks` as MinimaxProblem::ObjectiveMetric (variables outside them get H = delta).
  // Writes h (n) and mu (p, on the simplex; used as the warm start when warm_start).
  MetricQpResult Solve(const Eigen::MatrixXd& G, const std::vector<int>& columns,
                       const Eigen::Ref<const Eigen::VectorXd>& c,
                       const Eigen::Ref<const Eigen::VectorXd>& weights,
                       const std::vector<MinimaxProblem::MetricBlock>& blocks, double delta,
                       const Eigen::Ref<const Eigen::VectorXd>& lower,
                       const Eigen::Ref<const Eigen::VectorXd>& upper, bool warm_start,
                       Eigen::Ref<Eigen::VectorXd> h, Eigen::Ref<Eigen::VectorXd> mu);

  // Forgets the active set (the next Solve starts from the variables at a bound).
  void Reset() { state_.clear(); }

  // A Solve still running at `deadline` stops at its next round, not solved: the caller's
  // wall-clock budget holds however many rounds the active set would take (up to 2000).
  void SetDeadline(std::chrono::steady_clock::time_point deadline) {
    deadline_ = deadline;
    has_deadline_ = true;
  }

 private:
  // A run of variables with one matrix: a metric block, or a gap with H = delta I.
  struct Segment {
    int begin = 0, size = 0;
    const Eigen::MatrixXd* matrix = nullptr;  // null: a gap
  };
  void BuildSegments(const std::vector<MinimaxProblem::MetricBlock>& blocks, int n);
  // With the variables of state_ != 0 at their bounds: the reduced problem's minimiser in
  // h_full_ and its multipliers in mu. False when a block is not positive definite or the
  // simplex QP did not get within 1e-3 of its value; *tight &= its gap is within 1e-9.
  bool SolveReduced(const Eigen::MatrixXd& G, const std::vector<int>& columns,
                    const Eigen::Ref<const Eigen::VectorXd>& c,
                    const Eigen::Ref<const Eigen::VectorXd>& weights, double delta,
                    const Eigen::Ref<const Eigen::VectorXd>& lower,
                    const Eigen::Ref<const Eigen::VectorXd>& upper, bool warm,
                    Eigen::Ref<Eigen::VectorXd> mu, bool* tight);
  // The reduced problem's dual over the simplex for the columns Gt (no box): mu. False if it
  // did not converge.
  // `incremental`: the support's system kept as an updated Cholesky factor (O(s^2) per
  // change of the support); otherwise a full-pivoting LU of the bordered KKT system per
  // change (O(s^3), the more robust: used when the factor loses a pivot or its answer does
  // not meet the duality-gap certificate).
  bool SolveSimplexDual(const Eigen::Ref<const Eigen::MatrixXd>& Gt,
                        const Eigen::Ref<const Eigen::VectorXd>& c, bool warm,
                        Eigen::Ref<Eigen::VectorXd> mu, bool incremental,
                        int max_iterations = 0);  // 0: 10 p + 50
  // The support's system for the incremental method: M = Q_SS + kappa 1 1^T + ridge I, the
  // Gram matrix of the columns with an entry sqrt(kappa) appended (positive definite when
  // the support's columns are affinely independent), as M = L L^T. Append is false when the
  // new column is (numerically) affinely dependent on the support.
  void StartFactor(double kappa, double ridge);
  bool AppendToFactor(int piece, double kappa, double ridge);
  void RemoveFromFactor(int position);
  // (G mu + H h)_a: the Lagrangian's derivative in variable a of segment seg.
  double FixedDerivative(const Eigen::MatrixXd& G, const std::vector<int>& columns,
                         const Eigen::Ref<const Eigen::VectorXd>& weights, double delta,
                         const Eigen::Ref<const Eigen::VectorXd>& mu, const Segment& seg,
                         int a, const Eigen::VectorXd& h) const;
  // (H h)_a for a in segment s, from h.
  double HessianRow(const Segment& s, int a, double delta, const Eigen::VectorXd& h) const;

  std::vector<Segment> segments_;
  std::vector<signed char> state_;  // per variable: -1 fixed at lower, +1 at upper, 0 free
  std::vector<int> free_;           // free variables, ascending
  std::vector<int> free_begin_;     // per segment, its first entry in free_
  std::vector<Eigen::LLT<Eigen::MatrixXd>> factors_;  // of H_FF per segment
  Eigen::MatrixXd transformed_;  // L^{-1} (G_F + H_FA h_A), |F| x p
  Eigen::MatrixXd sub_, gram_, kkt_, chol_;
  Eigen::VectorXd chol_x_, chol_w_, chol_row_;
  Eigen::VectorXd rhs_, grad_;
  std::vector<int> support_;
  std::vector<char> blocked_;  // per piece: left the support at a degenerate step
  Eigen::VectorXd h_full_, h_cur_, y_, c_tilde_, shift_;
  std::vector<char> newly_fixed_;  // per variable: fixed in this primal-dual round
  std::chrono::steady_clock::time_point deadline_;
  bool has_deadline_ = false;
};

}  // namespace fleetrhc

#endif  // FLEETRHC_OPTIMIZATION_METRIC_QP_H_
