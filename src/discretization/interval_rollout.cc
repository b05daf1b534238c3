#include "fleetrhc/discretization/interval_rollout.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace fleetrhc {

IntervalRollout::IntervalRollout(const VehicleModel& model, const TimeGrid& grid, int steps)
    : model_(&model),
      sigma_(grid.step()),
      integrator_(grid.integrator()),
      steps_(steps),
      n_(model.StateDim()),
      m_(model.InputDim()) {
  if (steps < 1 || steps > grid.steps()) {
    throw std::invalid_argument("interval rollout: steps = " + std::to_string(steps) +
                                ": expected 1 to N = " + std::to_string(grid.steps()));
  }
  states_.resize(static_cast<size_t>(steps + 1) * n_);
  size_t offset = 0;
  for (int k = 0; k <= steps; ++k) {
    block_offset_.push_back(offset);
    offset += static_cast<size_t>(n_) * k * m_;
  }
  sensitivity_.resize(offset);
  const size_t nn = static_cast<size_t>(n_) * n_, nm = static_cast<size_t>(n_) * m_;
  a_.resize(nn);
  b_.resize(nm);
  xdot_.resize(n_);
  jx_.resize(nn);
  ju_.resize(nm);
  stage_x_.resize(n_);
  dk_dz_.resize(nn);
  dk_du_.resize(nm);
  sum_dz_.resize(nn);
  sum_du_.resize(nm);
  din_dz_.resize(nn);
  din_du_.resize(nm);
  inputs_.resize(m_);
  slope_sum_.resize(n_);
  previous_slope_.resize(n_);
}

bool IntervalRollout::Step(const Interval* z, const Interval* u, Interval* next, bool jacobians) {
  const int n = n_, m = m_;
  Interval* jx = jacobians ? jx_.data() : nullptr;
  Interval* ju = jacobians ? ju_.data() : nullptr;
  if (integrator_ == Integrator::kEuler) {
    // z + sigma h(z, u); A = I + sigma dh/dz, B = sigma dh/du.
    if (!model_->EncloseDynamics(z, u, xdot_.data(), jx, ju)) return false;
    const Interval sigma(sigma_);
    for (int r = 0; r < n; ++r) next[r] = z[r] + sigma * xdot_[r];
    if (jacobians) {
      for (int r = 0; r < n; ++r) {
        for (int c = 0; c < n; ++c) {
          a_[r * n + c] = sigma * jx_[r * n + c] + Interval(r == c ? 1.0 : 0.0);
        }
        for (int c = 0; c < m; ++c) b_[r * m + c] = sigma * ju_[r * m + c];
      }
    }
    return true;
  }
  // RK4: x_s = z + c_s sigma k_{s-1}, k_s = h(x_s, u), F = z + sigma/6 (k1 + 2 k2 + 2 k3 + k4).
  // dk_s/dz = Jx(x_s) (I + c_s sigma dk_{s-1}/dz), dk_s/du = Jx(x_s) c_s sigma dk_{s-1}/du + Ju(x_s).
  constexpr double kShift[4] = {0.0, 0.5, 0.5, 1.0};
  constexpr double kWeight[4] = {1.0, 2.0, 2.0, 1.0};
  std::vector<Interval>& slope_sum = slope_sum_;
  std::vector<Interval>& previous_slope = previous_slope_;
  std::fill(slope_sum.begin(), slope_sum.end(), Interval(0.0));
  if (jacobians) {
    std::fill(sum_dz_.begin(), sum_dz_.end(), Interval(0.0));
    std::fill(sum_du_.begin(), sum_du_.end(), Interval(0.0));
  }
  for (int s = 0; s < 4; ++s) {
    const Interval shift(kShift[s] * sigma_);
    for (int r = 0; r < n; ++r) stage_x_[r] = s == 0 ? z[r] : z[r] + shift * previous_slope[r];
    if (!model_->EncloseDynamics(stage_x_.data(), u, xdot_.data(), jx, ju)) return false;
    if (jacobians) {
      // d x_s / dz = I + c_s sigma dk_{s-1}/dz, d x_s / du = c_s sigma dk_{s-1}/du.
      for (int r = 0; r < n; ++r) {
        for (int c = 0; c < n; ++c) {
          din_dz_[r * n + c] = s == 0 ? Interval(r == c ? 1.0 : 0.0)
                                      : Interval(r == c ? 1.0 : 0.0) + shift * dk_dz_[r * n + c];
        }
        for (int c = 0; c < m; ++c) {
          din_du_[r * m + c] = s == 0 ? Interval(0.0) : shift * dk_du_[r * m + c];
        }
      }
      for (int r = 0; r < n; ++r) {
        for (int c = 0; c < n; ++c) {
          Interval acc(0.0);
          for (int t = 0; t < n; ++t) acc += jx_[r * n + t] * din_dz_[t * n + c];
          dk_dz_[r * n + c] = acc;
        }
        for (int c = 0; c < m; ++c) {
          Interval acc = ju_[r * m + c];
          for (int t = 0; t < n; ++t) acc += jx_[r * n + t] * din_du_[t * m + c];
          dk_du_[r * m + c] = acc;
        }
      }
      const Interval w(kWeight[s]);
      for (size_t e = 0; e < sum_dz_.size(); ++e) sum_dz_[e] += w * dk_dz_[e];
      for (size_t e = 0; e < sum_du_.size(); ++e) sum_du_[e] += w * dk_du_[e];
    }
    for (int r = 0; r < n; ++r) {
      previous_slope[r] = xdot_[r];
      slope_sum[r] += Interval(kWeight[s]) * xdot_[r];
    }
  }
  const Interval sixth_enclosure = Interval::Around(sigma_ / 6.0, sigma_ / 6.0);
  for (int r = 0; r < n; ++r) next[r] = z[r] + sixth_enclosure * slope_sum[r];
  if (jacobians) {
    for (int r = 0; r < n; ++r) {
      for (int c = 0; c < n; ++c) {
        a_[r * n + c] = Interval(r == c ? 1.0 : 0.0) + sixth_enclosure * sum_dz_[r * n + c];
      }
      for (int c = 0; c < m; ++c) b_[r * m + c] = sixth_enclosure * sum_du_[r * m + c];
    }
  }
  return true;
}

bool IntervalRollout::Compute(const double* zeta, const double* lower, const double* upper,
                              bool sensitivities) {
  const int n = n_, m = m_;
  for (int c = 0; c < n; ++c) states_[c] = Interval(zeta[c]);
  for (int k = 0; k < steps_; ++k) {
    for (int c = 0; c < m; ++c) inputs_[c] = Interval(lower[k * m + c], upper[k * m + c]);
    Interval* next = &states_[(k + 1) * n];
    if (!Step(&states_[k * n], inputs_.data(), next, sensitivities)) return false;
    for (int c = 0; c < n; ++c) {
      if (!next[c].IsFinite()) return false;
    }
    if (!sensitivities) continue;
    // S(k+1) = A_k S(k) on the columns j < k, and B_k on column block k.
    const int old_cols = k * m, cols = (k + 1) * m;
    const size_t from = Offset(k), to = Offset(k + 1);
    for (int r = 0; r < n; ++r) {
      for (int col = 0; col < old_cols; ++col) {
        Interval acc(0.0);
        for (int t = 0; t < n; ++t) {
          const Interval& a = a_[r * n + t];
          if (a.lo() == 0.0 && a.hi() == 0.0) continue;
          acc += a * sensitivity_[from + t * old_cols + col];
        }
        sensitivity_[to + r * cols + col] = acc;
      }
      for (int e = 0; e < m; ++e) sensitivity_[to + r * cols + old_cols + e] = b_[r * m + e];
    }
  }
  return true;
}

}  // namespace fleetrhc
