#include "fleetrhc/safety/phi3_bound.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <queue>
#include <string>
#include <utility>

#include "fleetrhc/discretization/rollout.h"
#include "fleetrhc/problem/separation.h"

namespace fleetrhc {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Upward rounding margin for sums of many terms: the bound stays a bound despite rounding.
double RoundUp(double value, double magnitude) {
  return value + 1e-13 * magnitude + 1e-300;
}

// The segment parameter used by a box: s* of the closest approach at the box's centre,
// rounded to a multiple of 1/1024 so that 1 - s and s are exact (the piece is then exactly a
// point of the segment, whose squared distance bounds the segment's minimum from above).
double DyadicParameter(const double* q0, const double* q1, int d) {
  double dot = 0.0, len2 = 0.0;
  for (int c = 0; c < d; ++c) {
    const double e = q1[c] - q0[c];
    dot += q0[c] * e;
    len2 += e * e;
  }
  const double s = len2 > 0.0 ? std::clamp(-dot / len2, 0.0, 1.0) : 0.0;
  return std::round(s * 1024.0) / 1024.0;
}

}  // namespace

bool Phi3BoundOptions::Validate(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error != nullptr) *error = m;
    return false;
  };
  if (max_nodes < 1) return fail("max_nodes = " + std::to_string(max_nodes) + ": expected >= 1");
  if (max_variables < 1) {
    return fail("max_variables = " + std::to_string(max_variables) + ": expected >= 1");
  }
  if (extra_steps < 0) {
    return fail("extra_steps = " + std::to_string(extra_steps) + ": expected >= 0");
  }
  if (rounds < 1) return fail("rounds = " + std::to_string(rounds) + ": expected >= 1");
  if (max_pairs < 0) return fail("max_pairs = " + std::to_string(max_pairs) + ": expected >= 0");
  if (max_triples < 0) {
    return fail("max_triples = " + std::to_string(max_triples) + ": expected >= 0");
  }
  return true;
}

// The relaxation of a few vehicles (a pair, a triple) over steps 0..K: branch and bound over
// boxes of their controls. Its pieces are every pair's separation pieces, pair-major.
class Phi3BoundSolver::Relaxation {
 public:
  Relaxation(const Fleet& fleet, const TimeGrid& grid, SeparationKind kind,
             const std::vector<int>& vehicles, int K, SimplexQp* lp)
      : kind_(kind), K_(K), d_(fleet.position_dim()), lp_(lp) {
    const int count = static_cast<int>(vehicles.size());
    side_.resize(count);
    zeta_.assign(count, nullptr);
    for (int a = 0; a < count; ++a) {
      for (int b = a + 1; b < count; ++b) pairs_.push_back({a, b});
    }
    int offset = 0;
    for (int v = 0; v < count; ++v) {
      Side& s = side_[v];
      s.model = &fleet.model(vehicles[v]);
      s.n = s.model->StateDim();
      s.m = s.model->InputDim();
      s.position = fleet.position_indices(vehicles[v]);
      s.offset = offset;
      offset += K * s.m;
      s.box = std::make_unique<IntervalRollout>(*s.model, grid, K);
      s.centre = std::make_unique<IntervalRollout>(*s.model, grid, K);
      s.bounds = s.model->StateBounds();
      s.grad.resize(s.n);
    }
    P_ = offset;
    per_pair_ = kind == SeparationKind::kGrid ? K + 1 : K;
    pieces_ = per_pair_ * static_cast<int>(pairs_.size());
    piece_value_.resize(pieces_);
    piece_centre_.resize(pieces_);
    piece_grad_.assign(static_cast<size_t>(pieces_) * P_, Interval(0.0));
    piece_low_.resize(pieces_);
    if (kind == SeparationKind::kContinuous) {
      piece_slope_.assign(static_cast<size_t>(pieces_) * P_, Interval(0.0));
    }
    radius_.resize(P_);
    centre_.resize(P_);
  }

  int variables() const { return P_; }

  // Branch and bound from the whole input box, with zetas[v] the initial state of vehicle v.
  Phi3Bound Solve(const std::vector<const double*>& zetas, double target, int max_nodes) {
    zeta_ = zetas;
    Phi3Bound out;
    std::vector<double> lo(P_), hi(P_);
    for (size_t v = 0; v < side_.size(); ++v) {
      const Side& s = side_[v];
      for (int k = 0; k < K_; ++k) {
        for (int c = 0; c < s.m; ++c) {
          lo[s.offset + k * s.m + c] = s.model->InputLower()(c);
          hi[s.offset + k * s.m + c] = s.model->InputUpper()(c);
        }
      }
    }
    struct Node {
      double ub;
      int branch;
      size_t slot;
    };
    auto by_bound = [](const Node& a, const Node& b) { return a.ub < b.ub; };
    std::priority_queue<Node, std::vector<Node>, decltype(by_bound)> queue(by_bound);
    std::vector<double> pool;  // node boxes: lo then hi, 2 P doubles per slot
    std::vector<size_t> free_slots;
    double settled = 0.0;  // least upper bound over the boxes no longer in the queue
    double best = -kInf;   // the relaxation's best feasible value (its lower bound)
    auto store = [&](const std::vector<double>& l, const std::vector<double>& h) {
      size_t slot;
      if (!free_slots.empty()) {
        slot = free_slots.back();
        free_slots.pop_back();
      } else {
        slot = pool.size() / (2 * P_);
        pool.resize(pool.size() + 2 * P_);
      }
      std::copy(l.begin(), l.end(), pool.begin() + static_cast<long>(slot * 2 * P_));
      std::copy(h.begin(), h.end(), pool.begin() + static_cast<long>(slot * 2 * P_ + P_));
      return slot;
    };
    // Bounds a box and files it: dropped (infeasible), settled (<= target or unsplittable),
    // or queued. False when an enclosure failed: nothing can be proven.
    auto file = [&](std::vector<double>& l, std::vector<double>& h) {
      ++out.nodes;
      const BoxBound b = Bound(l, h, target);
      if (!b.ok) return false;
      if (b.value > best) best = b.value;
      if (!b.feasible) return true;
      if (b.ub <= target || b.branch < 0) {
        settled = std::max(settled, b.ub);
        return true;
      }
      queue.push({b.ub, b.branch, store(l, h)});
      return true;
    };
    bool ok = file(lo, hi);
    while (ok && !queue.empty()) {
      const Node top = queue.top();
      if (top.ub <= target || best > target || out.nodes >= max_nodes) break;
      queue.pop();
      const size_t base = top.slot * 2 * P_;
      std::copy(pool.begin() + static_cast<long>(base),
                pool.begin() + static_cast<long>(base + P_), lo.begin());
      std::copy(pool.begin() + static_cast<long>(base + P_),
                pool.begin() + static_cast<long>(base + 2 * P_), hi.begin());
      free_slots.push_back(top.slot);
      const int l = top.branch;
      const double middle = 0.5 * (lo[l] + hi[l]);
      std::vector<double> lo2 = lo, hi2 = hi;
      hi[l] = middle;
      lo2[l] = middle;
      ok = file(lo, hi) && file(lo2, hi2);
    }
    out.relaxation_value = best;
    if (!ok) return out;  // upper_bound stays infinite
    out.upper_bound = std::max(settled, queue.empty() ? 0.0 : queue.top().ub);
    out.method = side_.size() == 2 ? "pair relaxation" : "triple relaxation";
    out.steps = K_;
    return out;
  }

 private:
  struct Side {
    const VehicleModel* model = nullptr;
    int n = 0, m = 0, offset = 0;
    std::vector<int> position;
    std::unique_ptr<IntervalRollout> box, centre;
    std::vector<StateBound> bounds;
    std::vector<Interval> grad;
  };
  // A state-bound constraint g <= 0 not surely satisfied on the box.
  struct Constraint {
    Interval value, centre;
    std::vector<Interval> grad;  // P
  };
  struct BoxBound {
    bool ok = true;        // enclosures finite
    bool feasible = true;  // false: some state bound fails on the whole box
    double ub = kInf;
    double value = -kInf;  // the exact relaxation value at the centre, if feasible there
    int branch = -1;       // the variable to split, -1: nothing left to split
  };

  // (d/du) of position coordinate c of side v at step k, for variable l of that side.
  void AddPositionGradient(int v, int k, int axis, const Interval& weight, Interval* grad) const {
    const Side& s = side_[v];
    const int row = s.position[axis];
    for (int t = 0; t < k; ++t) {
      for (int e = 0; e < s.m; ++e) {
        grad[s.offset + t * s.m + e] += weight * s.box->Sensitivity(k, row, t, e);
      }
    }
  }

  // The pair's separation pieces over the box. Grid pieces are d^2(k) itself. A segment's
  // minimum over s is bounded above by a surrogate, the squared distance at the fixed s of
  // the box's centre (piece_value_, piece_centre_, piece_grad_: what the upper bounds use),
  // while its true lower bound and the envelope gradient (grad_s phi at s*(u), for the
  // monotonicity test) come from the enclosure S of s* over the box (piece_low_,
  // piece_slope_): the surrogate changes from box to box, the true piece does not.
  void Pieces() {
    for (size_t pair = 0; pair < pairs_.size(); ++pair) PairPieces(static_cast<int>(pair));
  }

  void PairPieces(int pair) {
    const int va = pairs_[pair].first, vb = pairs_[pair].second;
    const IntervalRollout& ai = *side_[va].box;
    const IntervalRollout& aj = *side_[vb].box;
    const IntervalRollout& ci = *side_[va].centre;
    const IntervalRollout& cj = *side_[vb].centre;
    auto q = [&](const IntervalRollout& a, const IntervalRollout& b, int k, int axis) {
      return a.State(k, side_[va].position[axis]) - b.State(k, side_[vb].position[axis]);
    };
    for (int k = 0; k < per_pair_; ++k) {
      const int p = pair * per_pair_ + k;
      Interval* grad = &piece_grad_[static_cast<size_t>(p) * P_];
      std::fill(grad, grad + P_, Interval(0.0));
      Interval value(0.0), centre(0.0);
      if (kind_ == SeparationKind::kGrid) {
        for (int axis = 0; axis < d_; ++axis) {
          const Interval qa = q(ai, aj, k, axis);
          value += Square(qa);
          centre += Square(q(ci, cj, k, axis));
          const Interval w = Interval(2.0) * qa;
          AddPositionGradient(va, k, axis, w, grad);
          AddPositionGradient(vb, k, axis, -w, grad);
        }
        piece_value_[p] = value;
        piece_low_[p] = value.lo();
        piece_centre_[p] = centre;
        continue;
      }
      double q0[3], q1[3];
      for (int axis = 0; axis < d_; ++axis) {
        q0[axis] = q(ci, cj, k, axis).mid();
        q1[axis] = q(ci, cj, k + 1, axis).mid();
      }
      const double s = DyadicParameter(q0, q1, d_);
      const Interval a(1.0 - s), b(s);
      // S: s* = -(q0 . e) / |e|^2 clamped to [0, 1], e = q1 - q0, over the box.
      Interval dot(0.0), len2(0.0);
      for (int axis = 0; axis < d_; ++axis) {
        const Interval e = q(ai, aj, k + 1, axis) - q(ai, aj, k, axis);
        dot += q(ai, aj, k, axis) * e;
        len2 += Square(e);
      }
      const Interval ratio = -dot / len2;
      const Interval S(std::clamp(ratio.IsFinite() ? ratio.lo() : 0.0, 0.0, 1.0),
                       std::clamp(ratio.IsFinite() ? ratio.hi() : 1.0, 0.0, 1.0));
      const Interval one_minus_S = Interval(1.0) - S;
      Interval low(0.0);
      Interval* slope = &piece_slope_[static_cast<size_t>(p) * P_];
      std::fill(slope, slope + P_, Interval(0.0));
      for (int axis = 0; axis < d_; ++axis) {
        const Interval q_lo = q(ai, aj, k, axis), q_hi = q(ai, aj, k + 1, axis);
        const Interval qs = a * q_lo + b * q_hi;
        value += Square(qs);
        centre += Square(a * q(ci, cj, k, axis) + b * q(ci, cj, k + 1, axis));
        const Interval w = Interval(2.0) * qs;
        if (s < 1.0) {
          AddPositionGradient(va, k, axis, w * a, grad);
          AddPositionGradient(vb, k, axis, -(w * a), grad);
        }
        if (s > 0.0) {
          AddPositionGradient(va, k + 1, axis, w * b, grad);
          AddPositionGradient(vb, k + 1, axis, -(w * b), grad);
        }
        // The point of the segment where the minimum is, for some s in S.
        const Interval q_star = q_lo + S * (q_hi - q_lo);
        low += Square(q_star);
        const Interval w_star = Interval(2.0) * q_star;
        AddPositionGradient(va, k, axis, w_star * one_minus_S, slope);
        AddPositionGradient(vb, k, axis, -(w_star * one_minus_S), slope);
        AddPositionGradient(va, k + 1, axis, w_star * S, slope);
        AddPositionGradient(vb, k + 1, axis, -(w_star * S), slope);
      }
      piece_value_[p] = value;
      piece_low_[p] = low.lo();
      piece_centre_[p] = centre;
    }
  }

  // The gradient the monotonicity test uses: d^2(k)'s own, or a segment minimum's envelope.
  const Interval& MonotoneSlope(int p, int l) const {
    const size_t at = static_cast<size_t>(p) * P_ + l;
    return kind_ == SeparationKind::kGrid ? piece_grad_[at] : piece_slope_[at];
  }

  // The exact relaxation value at the centre (the segment's own minimum, not the piece's).
  double CentreValue() const {
    double best = kInf;
    for (const auto& pair : pairs_) {
      const Side& si = side_[pair.first];  // named, not bound: lambdas capture them (clang 14)
      const Side& sj = side_[pair.second];
      const IntervalRollout& ci = *si.centre;
      const IntervalRollout& cj = *sj.centre;
      auto q = [&](int k, double* out) {
        for (int a = 0; a < d_; ++a) {
          out[a] = ci.State(k, si.position[a]).mid() - cj.State(k, sj.position[a]).mid();
        }
      };
      double q0[3], q1[3];
      q(0, q0);
      if (kind_ == SeparationKind::kGrid) {
        for (int k = 0; k <= K_; ++k) {
          q(k, q0);
          double d2 = 0.0;
          for (int a = 0; a < d_; ++a) d2 += q0[a] * q0[a];
          best = std::min(best, d2);
        }
        continue;
      }
      for (int k = 0; k < K_; ++k) {
        q(k, q0);
        q(k + 1, q1);
        double dot = 0.0, len2 = 0.0;
        for (int a = 0; a < d_; ++a) {
          dot += q0[a] * (q1[a] - q0[a]);
          len2 += (q1[a] - q0[a]) * (q1[a] - q0[a]);
        }
        const double s = len2 > 0.0 ? std::clamp(-dot / len2, 0.0, 1.0) : 0.0;
        double d2 = 0.0;
        for (int a = 0; a < d_; ++a) {
          const double x = q0[a] + s * (q1[a] - q0[a]);
          d2 += x * x;
        }
        best = std::min(best, d2);
      }
    }
    return best;
  }

  // The state bounds of both vehicles at steps 1..K over the box. False when one fails on
  // the whole box; `centre_feasible` says whether the centre keeps them all.
  bool Constraints(bool* centre_feasible) {
    constraints_.clear();
    *centre_feasible = true;
    for (size_t v = 0; v < side_.size(); ++v) {
      Side& s = side_[v];
      for (int b = 0; b < static_cast<int>(s.bounds.size()); ++b) {
        for (int k = 1; k <= K_; ++k) {
          Interval value, centre;
          if (!s.model->EncloseStateBound(b, &s.box->State(k, 0), &value, s.grad.data())) break;
          s.model->EncloseStateBound(b, &s.centre->State(k, 0), &centre, nullptr);
          for (int sign : {1, -1}) {
            const double limit = sign > 0 ? s.bounds[b].upper : s.bounds[b].lower;
            if (!std::isfinite(limit)) continue;
            // g = value - upper <= 0, or lower - value <= 0.
            const Interval g = sign > 0 ? value - Interval(limit) : Interval(limit) - value;
            const Interval gc = sign > 0 ? centre - Interval(limit) : Interval(limit) - centre;
            if (gc.hi() > 0.0) *centre_feasible = false;
            if (g.lo() > 0.0) return false;
            if (g.hi() <= 0.0) continue;  // holds on the whole box
            Constraint c;
            c.value = g;
            c.centre = gc;
            c.grad.assign(P_, Interval(0.0));
            for (int t = 0; t < k; ++t) {
              for (int e = 0; e < s.m; ++e) {
                Interval acc(0.0);
                for (int r = 0; r < s.n; ++r) {
                  if (s.grad[r].lo() == 0.0 && s.grad[r].hi() == 0.0) continue;
                  acc += s.grad[r] * s.box->Sensitivity(k, r, t, e);
                }
                c.grad[s.offset + t * s.m + e] = sign > 0 ? acc : -acc;
              }
            }
            constraints_.push_back(std::move(c));
          }
        }
      }
    }
    return true;
  }

  // Rolls both sides out over the box and at its centre.
  bool Enclose(const std::vector<double>& lo, const std::vector<double>& hi) {
    for (int l = 0; l < P_; ++l) {
      centre_[l] = 0.5 * (lo[l] + hi[l]);
      radius_[l] = std::max(hi[l] - centre_[l], centre_[l] - lo[l]);
    }
    for (size_t v = 0; v < side_.size(); ++v) {
      Side& s = side_[v];
      if (!s.box->Compute(zeta_[v], lo.data() + s.offset, hi.data() + s.offset, true)) return false;
      if (!s.centre->Compute(zeta_[v], centre_.data() + s.offset, centre_.data() + s.offset,
                             false)) {
        return false;
      }
    }
    return true;
  }

  BoxBound Bound(std::vector<double>& lo, std::vector<double>& hi, double target) {
    BoxBound out;
    for (int pass = 0; pass < 4; ++pass) {
      if (!Enclose(lo, hi)) {
        out.ok = false;
        return out;
      }
      bool centre_feasible = true;
      if (!Constraints(&centre_feasible)) {
        out.feasible = false;
        return out;
      }
      Pieces();
      // Natural and first-order (centred) bounds per piece.
      double ub0 = kInf;
      piece_ub_.resize(pieces_);
      for (int p = 0; p < pieces_; ++p) {
        const Interval* g = &piece_grad_[static_cast<size_t>(p) * P_];
        double spread = 0.0;
        for (int l = 0; l < P_; ++l) spread += g[l].mag() * radius_[l];
        const double centred = RoundUp(piece_centre_[p].hi() + spread,
                                       std::abs(piece_centre_[p].hi()) + spread);
        piece_ub_[p] = std::min(piece_value_[p].hi(), centred);
        ub0 = std::min(ub0, piece_ub_[p]);
      }
      if (centre_feasible) out.value = std::max(out.value, CentreValue());
      // Pieces that can be the minimum somewhere in the box.
      relevant_.clear();
      for (int p = 0; p < pieces_; ++p) {
        if (piece_low_[p] <= ub0) relevant_.push_back(p);
      }
      // Monotonicity: a control along which every relevant piece grows and no open state
      // bound tightens has the box's max on that face (and the reverse).
      bool collapsed = false;
      for (int l = 0; l < P_; ++l) {
        if (!(hi[l] > lo[l])) continue;
        bool up = true, down = true;
        for (int p : relevant_) {
          const Interval& g = MonotoneSlope(p, l);
          up = up && g.lo() >= 0.0;
          down = down && g.hi() <= 0.0;
        }
        for (const Constraint& c : constraints_) {
          up = up && c.grad[l].hi() <= 0.0;
          down = down && c.grad[l].lo() >= 0.0;
        }
        if (up) {
          lo[l] = hi[l];
          collapsed = true;
        } else if (down) {
          hi[l] = lo[l];
          collapsed = true;
        }
      }
      if (collapsed && pass < 3) continue;  // bound the face instead
      out.ub = ub0;
      if (ub0 > target) out.ub = std::min(ub0, AffineBound(ub0));
      // Split the control with the largest effect on the relevant pieces.
      double best_score = 0.0;
      for (int l = 0; l < P_; ++l) {
        if (!(hi[l] > lo[l])) continue;
        double score = 0.0;
        for (int p : relevant_) {
          score = std::max(score, piece_grad_[static_cast<size_t>(p) * P_ + l].mag());
        }
        for (const Constraint& c : constraints_) score = std::max(score, 1e-3 * c.grad[l].mag());
        score *= hi[l] - lo[l];
        if (score > best_score) {
          best_score = score;
          out.branch = l;
        }
      }
      return out;
    }
    return out;
  }

  // The LP bound: max over the box of the minimum of the pieces' affine upper forms and of
  // the state bounds' penalty pieces U - M (affine lower form of g), which are >= U wherever
  // g <= 0. Any multipliers mu on the simplex give the valid bound
  //   sum_t mu_t a_t + sum_l r_l |sum_t mu_t g_tl|;
  // SimplexQp's (a QP with a small proximal term) are near the LP's optimal ones.
  double AffineBound(double U) {
    const int objective = static_cast<int>(relevant_.size());
    const int total = objective + static_cast<int>(constraints_.size());
    if (total < 2 || P_ == 0) return kInf;
    offsets_.resize(total);
    slopes_.resize(P_, total);
    double scale = 0.0, r2 = 0.0;
    for (int l = 0; l < P_; ++l) r2 += radius_[l] * radius_[l];
    if (!(r2 > 0.0)) return kInf;
    for (int t = 0; t < objective; ++t) {
      const int p = relevant_[t];
      const Interval* g = &piece_grad_[static_cast<size_t>(p) * P_];
      double remainder = 0.0, variation = 0.0;
      for (int l = 0; l < P_; ++l) {
        remainder += g[l].rad() * radius_[l];
        slopes_(l, t) = g[l].mid();
        variation += std::abs(g[l].mid()) * radius_[l];
      }
      offsets_(t) = RoundUp(piece_centre_[p].hi() + remainder,
                            std::abs(piece_centre_[p].hi()) + remainder);
      scale = std::max(scale, variation);
    }
    for (size_t m = 0; m < constraints_.size(); ++m) {
      const Constraint& c = constraints_[m];
      const int t = objective + static_cast<int>(m);
      double remainder = 0.0, variation = 0.0;
      for (int l = 0; l < P_; ++l) {
        remainder += c.grad[l].rad() * radius_[l];
        variation += std::abs(c.grad[l].mid()) * radius_[l];
      }
      // g >= b + h.d on the box: b = g(centre) - remainder (rounded down).
      const double b = c.centre.lo() - remainder - 1e-13 * (std::abs(c.centre.lo()) + remainder);
      const double weight = variation > 0.0 ? 1e3 * std::max(scale, 1e-12) / variation : 0.0;
      if (weight == 0.0) {
        if (b > 0.0) return -kInf;  // g > 0 on the whole box: infeasible
        offsets_(t) = kInf;          // never binding
      } else {
        offsets_(t) = U - weight * b;
      }
      for (int l = 0; l < P_; ++l) slopes_(l, t) = -weight * c.grad[l].mid();
    }
    // Drop pieces that cannot bind.
    int kept = 0;
    for (int t = 0; t < total; ++t) {
      if (!std::isfinite(offsets_(t))) continue;
      if (kept != t) {
        offsets_(kept) = offsets_(t);
        slopes_.col(kept) = slopes_.col(t);
      }
      ++kept;
    }
    if (kept < 2) return kInf;
    // SimplexQp minimises max_t (c_t + G_t.h) + delta/2 |h|^2: c = -a, G = -g.
    qp_c_ = -offsets_.head(kept);
    qp_g_ = -slopes_.leftCols(kept);
    qp_lower_ = -Eigen::Map<const Eigen::VectorXd>(radius_.data(), P_);
    qp_upper_ = Eigen::Map<const Eigen::VectorXd>(radius_.data(), P_);
    qp_h_.resize(P_);
    qp_mu_.resize(kept);
    // The proximal weight: small against the LP's variation over the box.
    const double delta = 1e-3 * std::max(scale, 1e-12) / r2;
    lp_->Solve(qp_g_, qp_c_, kept, delta, qp_lower_, qp_upper_, false, qp_h_, qp_mu_);
    // The valid bound at these multipliers (clipped onto the simplex).
    double total_weight = 0.0;
    for (int t = 0; t < kept; ++t) total_weight += std::max(0.0, qp_mu_(t));
    if (!(total_weight > 0.0)) return kInf;
    double bound = 0.0, magnitude = 0.0;
    for (int t = 0; t < kept; ++t) {
      const double mu = std::max(0.0, qp_mu_(t)) / total_weight;
      bound += mu * offsets_(t);
      magnitude += mu * std::abs(offsets_(t));
    }
    for (int l = 0; l < P_; ++l) {
      double slope = 0.0, slope_mag = 0.0;
      for (int t = 0; t < kept; ++t) {
        const double mu = std::max(0.0, qp_mu_(t)) / total_weight;
        slope += mu * slopes_(l, t);
        slope_mag += mu * std::abs(slopes_(l, t));
      }
      bound += radius_[l] * std::abs(slope);
      magnitude += radius_[l] * slope_mag;
    }
    // Rounding of the multipliers' normalisation and of the sums.
    return RoundUp(bound, magnitude * 1e3);
  }

  SeparationKind kind_;
  int K_, d_, P_ = 0, pieces_ = 0, per_pair_ = 0;
  SimplexQp* lp_;
  std::vector<Side> side_;
  std::vector<std::pair<int, int>> pairs_;  // (a, b) indices into side_, a < b
  std::vector<const double*> zeta_;
  std::vector<Interval> piece_value_, piece_centre_, piece_grad_, piece_slope_;
  std::vector<double> piece_low_;
  std::vector<double> piece_ub_, radius_, centre_;
  std::vector<int> relevant_;
  std::vector<Constraint> constraints_;
  Eigen::VectorXd offsets_, qp_c_, qp_lower_, qp_upper_, qp_h_, qp_mu_;
  Eigen::MatrixXd slopes_, qp_g_;
};

Phi3BoundSolver::Phi3BoundSolver(const Fleet& fleet, const TimeGrid& grid,
                                 const ProblemSpec& spec, const Phi3BoundOptions& options)
    : fleet_(&fleet), grid_(grid), spec_(spec), options_(options) {
  std::string error;
  if (!options_.Validate(&error)) throw std::invalid_argument("phi3 bound options: " + error);
  for (int i = 0; i < fleet.size(); ++i) {
    apriori_.push_back(std::make_unique<IntervalRollout>(fleet.model(i), grid, 1));
  }
  // Pieces: K + 1 separations and up to 2 bounds x K steps x 2 vehicles per state bound.
  lp_ = std::make_unique<SimplexQp>(options_.max_variables, 64 + 8 * options_.max_variables);
}

Phi3BoundSolver::~Phi3BoundSolver() = default;

Phi3Bound Phi3BoundSolver::Apriori(const Eigen::VectorXd& zeta) {
  const auto start = std::chrono::steady_clock::now();
  Phi3Bound out;
  const int nv = fleet_->size(), d = fleet_->position_dim();
  std::vector<double> lo, hi;
  for (int i = 0; i < nv; ++i) {
    const int m = fleet_->input_dim(i);
    lo.assign(fleet_->model(i).InputLower().data(), fleet_->model(i).InputLower().data() + m);
    hi.assign(fleet_->model(i).InputUpper().data(), fleet_->model(i).InputUpper().data() + m);
    if (!apriori_[i]->Compute(zeta.data() + fleet_->state_offset(i), lo.data(), hi.data(),
                              false)) {
      return out;
    }
  }
  double best = kInf;
  for (int i = 0; i < nv; ++i) {
    for (int j = i + 1; j < nv; ++j) {
      const IntervalRollout& a = *apriori_[i];
      const IntervalRollout& b = *apriori_[j];
      auto q = [&](int k, int axis) {
        return a.State(k, fleet_->position_indices(i)[axis]) -
               b.State(k, fleet_->position_indices(j)[axis]);
      };
      double pair = kInf;
      if (spec_.safety.separation == SeparationKind::kGrid) {
        for (int k = 0; k <= 1; ++k) {
          Interval d2(0.0);
          for (int axis = 0; axis < d; ++axis) d2 += Square(q(k, axis));
          pair = std::min(pair, d2.hi());
        }
      } else {
        // The first segment at its closest point for the box's midpoint positions (any
        // point of the segment bounds the segment's minimum).
        double q0[3], q1[3];
        for (int axis = 0; axis < d; ++axis) {
          q0[axis] = q(0, axis).mid();
          q1[axis] = q(1, axis).mid();
        }
        const double s = DyadicParameter(q0, q1, d);
        Interval d2(0.0);
        for (int axis = 0; axis < d; ++axis) {
          d2 += Square(Interval(1.0 - s) * q(0, axis) + Interval(s) * q(1, axis));
        }
        pair = d2.hi();
      }
      if (pair < best) {
        best = pair;
        out.vehicle_i = i;
        out.vehicle_j = j;
        out.vehicles = {i, j};
      }
    }
  }
  out.upper_bound = best;
  out.method = "a-priori";
  out.steps = 1;
  out.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

Phi3Bound Phi3BoundSolver::PairRelaxation(const Eigen::VectorXd& zeta, int i, int j, int K,
                                          double target) {
  const auto start = std::chrono::steady_clock::now();
  Phi3Bound out = SubsetRelaxation(zeta, {i, j}, K, target);
  out.vehicle_i = i;
  out.vehicle_j = j;
  out.steps = K;
  out.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

Phi3Bound Phi3BoundSolver::SubsetRelaxation(const Eigen::VectorXd& zeta,
                                            const std::vector<int>& vehicles, int K,
                                            double target) {
  const auto start = std::chrono::steady_clock::now();
  Relaxation relaxation(*fleet_, grid_, spec_.safety.separation, vehicles, K, lp_.get());
  Phi3Bound out;
  if (relaxation.variables() <= options_.max_variables) {
    std::vector<const double*> zetas;
    for (int v : vehicles) zetas.push_back(zeta.data() + fleet_->state_offset(v));
    out = relaxation.Solve(zetas, target, budget_ > 0 ? budget_ : options_.max_nodes);
  }
  out.vehicles = vehicles;
  out.vehicle_i = vehicles.empty() ? -1 : vehicles[0];
  out.vehicle_j = vehicles.size() < 2 ? -1 : vehicles[1];
  out.steps = K;
  out.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

Phi3Bound Phi3BoundSolver::Prove(const Eigen::VectorXd& zeta, const Eigen::VectorXd& controls,
                                 double target, int max_nodes) {
  const auto start = std::chrono::steady_clock::now();
  const int per_relaxation = max_nodes > 0 ? max_nodes : options_.max_nodes;
  budget_ = per_relaxation;
  Phi3Bound best = Apriori(zeta);
  auto finish = [&](Phi3Bound b) {
    b.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    budget_ = 0;
    return b;
  };
  if (best.upper_bound <= target || options_.max_pairs == 0) return finish(best);
  // The pairs closest at the solution, with the step where each binds.
  FleetTrajectory t(*fleet_, grid_, RolloutOptions{false, false, -1});
  t.Compute(zeta, controls);
  const int nd = grid_.sample_steps();
  const SeparationKind kind = spec_.safety.separation;
  struct Pair {
    double value;
    int i, j, step;
  };
  std::vector<Pair> pairs;
  const FunctionList pieces = MakeSeparationPieces(fleet_->size(), nd, kind);
  for (const auto& piece : pieces) {
    const double v = piece->Evaluate(t, nullptr);
    const std::vector<int> ij = piece->Vehicles();
    auto it = std::find_if(pairs.begin(), pairs.end(),
                           [&](const Pair& p) { return p.i == ij[0] && p.j == ij[1]; });
    if (it == pairs.end()) {
      pairs.push_back({v, ij[0], ij[1], piece->Step()});
    } else if (v < it->value) {
      it->value = v;
      it->step = piece->Step();
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) { return a.value < b.value; });
  int nodes = best.nodes;
  // All relaxations together bound at most twice one's boxes (a bound that cannot be proven
  // costs a bounded multiple of one that can).
  const long total = 2L * per_relaxation;
  auto left = [&] {
    budget_ = static_cast<int>(std::min<long>(per_relaxation, total - nodes));
    return budget_ > 0;
  };
  for (int p = 0; p < static_cast<int>(pairs.size()) && p < options_.max_pairs; ++p) {
    // A relaxation's max is at least the pair's value at the solution (which is feasible for
    // it): pairs farther apart than the target cannot prove it.
    if (pairs[p].value > target || !left()) break;
    const int need = pairs[p].step + (kind == SeparationKind::kContinuous ? 1 : 0);
    int K = std::min(nd, std::max(1, need + options_.extra_steps));
    for (int round = 0; round < options_.rounds && left(); ++round) {
      Phi3Bound b = PairRelaxation(zeta, pairs[p].i, pairs[p].j, K, target);
      nodes += b.nodes;
      if (b.upper_bound < best.upper_bound) best = b;
      if (best.upper_bound <= target || K >= nd) break;
      // Only a longer relaxation can be tighter; grow K while the variables allow.
      const int next = std::min(nd, K + std::max(1, options_.extra_steps));
      const int per_step = fleet_->input_dim(pairs[p].i) + fleet_->input_dim(pairs[p].j);
      if (next * per_step > options_.max_variables) break;
      K = next;
    }
    if (best.upper_bound <= target) break;
  }
  // Converging triples: the closest pair and the vehicle closest to either of it.
  if (best.upper_bound > target && options_.max_triples > 0 && fleet_->size() >= 3 &&
      !pairs.empty() && pairs[0].value <= target && left()) {
    const int i = pairs[0].i, j = pairs[0].j;
    int third = -1, step = pairs[0].step;
    double closest = kInf;
    for (const Pair& q : pairs) {
      const bool touches = (q.i == i || q.j == i || q.i == j || q.j == j) &&
                           !(q.i == i && q.j == j);
      if (!touches || !(q.value < closest)) continue;
      closest = q.value;
      third = q.i == i || q.i == j ? q.j : q.i;
      step = std::max(step, q.step);
    }
    if (third >= 0 && closest <= 4.0 * target) {
      // Shorter relaxations are tighter here (fewer free controls) as long as they hold the
      // encounter: K from one step past it.
      const int need = std::max(pairs[0].step, step) + (kind == SeparationKind::kContinuous ? 1 : 0);
      for (int extra = 1; extra <= std::max(1, options_.extra_steps) && left(); ++extra) {
        const int K = std::min(nd, std::max(1, need + extra));
        Phi3Bound b = SubsetRelaxation(zeta, {i, j, third}, K, target);
        nodes += b.nodes;
        if (b.upper_bound < best.upper_bound) best = b;
        if (best.upper_bound <= target || K >= nd) break;
      }
    }
  }
  best.nodes = nodes;
  return finish(best);
}

}  // namespace fleetrhc
