#include "fleetrhc/rhc/plant.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "safety/split_mix.h"

namespace fleetrhc {

namespace {
// A standard normal variate that is a pure function of (seed, stream, index, axis), so the
// disturbances do not depend on how often or in which order they are queried.
double Gaussian(uint64_t seed, uint64_t stream, uint64_t index, uint64_t axis) {
  using internal::SplitMix64;
  const uint64_t h = SplitMix64(SplitMix64(SplitMix64(seed ^ (stream << 56)) ^ index) ^ axis);
  const double u1 = (static_cast<double>(h >> 11) + 0.5) * 0x1.0p-53;
  const double u2 = static_cast<double>(SplitMix64(h) >> 11) * 0x1.0p-53;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);  // Box-Muller
}
constexpr uint64_t kGustStream = 1, kNoiseStream = 2, kBoundedGustStream = 3,
                   kBoundedNoiseStream = 4;

// A point uniform in the d-ball of `radius`, a pure function of (seed, stream, index, key):
// a Gaussian direction, and radius u^(1/d).
Eigen::VectorXd UniformInBall(uint64_t seed, uint64_t stream, uint64_t index, uint64_t key,
                              int d, double radius) {
  Eigen::VectorXd v(d);
  for (int a = 0; a < d; ++a) v(a) = Gaussian(seed, stream, index, key * 8 + static_cast<uint64_t>(a));
  const uint64_t h = internal::SplitMix64(internal::SplitMix64(seed ^ (stream << 56) ^ index) ^
                                          (key * 8 + 7));
  const double u = static_cast<double>(h >> 11) * 0x1.0p-53;
  const double norm = v.norm();
  if (!(norm > 0.0)) return Eigen::VectorXd::Zero(d);
  return v * (radius * std::pow(u, 1.0 / d) / norm);
}

std::string Num(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

// Squared distance of the closest approach of two points moving in straight lines from
// (a0, b0) to (a1, b1) over the same interval.
double SegmentMinSquared(const Eigen::VectorXd& a0, const Eigen::VectorXd& a1,
                         const Eigen::VectorXd& b0, const Eigen::VectorXd& b1, double* s_out) {
  const Eigen::VectorXd q0 = a0 - b0, dq = (a1 - b1) - q0;
  const double dd = dq.squaredNorm();
  double s = dd > 0.0 ? std::clamp(-q0.dot(dq) / dd, 0.0, 1.0) : 0.0;
  *s_out = s;
  return (q0 + s * dq).squaredNorm();
}
}  // namespace

bool Disturbances::Validate(int position_dim, std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error != nullptr) *error = m;
    return false;
  };
  if (wind.size() != 0 && (wind.size() != position_dim || !wind.allFinite() ||
                           wind.norm() > 100.0)) {
    return fail("wind: expected " + std::to_string(position_dim) +
                " finite components, at most 100 m/s in all");
  }
  if (!(gust_std >= 0.0 && gust_std <= 100.0)) {
    return fail("gust_std = " + Num(gust_std) + ": expected 0 to 100 m/s");
  }
  if (!std::isfinite(gust_period) || gust_period <= 0.0) {
    return fail("gust_period = " + Num(gust_period) + ": expected > 0 s");
  }
  if (!(gust_max >= 0.0 && gust_max <= 100.0)) {
    return fail("gust_max = " + Num(gust_max) + ": expected 0 to 100 m/s");
  }
  if (!(position_noise_max >= 0.0 && position_noise_max <= 1000.0)) {
    return fail("position_noise_max = " + Num(position_noise_max) + ": expected 0 to 1000 m");
  }
  if (!(position_noise_std >= 0.0 && position_noise_std <= 1000.0)) {
    return fail("position_noise_std = " + Num(position_noise_std) + ": expected 0 to 1000 m");
  }
  if (state_noise_std.size() != 0 &&
      (!state_noise_std.allFinite() || state_noise_std.minCoeff() < 0.0 ||
       state_noise_std.maxCoeff() > 1000.0)) {
    return fail("state_noise_std: expected standard deviations from 0 to 1000");
  }
  return true;
}

Plant::Plant(const Fleet& fleet, const Eigen::VectorXd& initial_state, double sigma,
             int substeps, const Disturbances& disturbances)
    : fleet_(&fleet),
      state_(initial_state),
      sigma_(sigma),
      substeps_(substeps),
      disturbances_(disturbances) {
  if (initial_state.size() != fleet.total_state_dim()) {
    throw std::invalid_argument("Plant: initial state has " + std::to_string(initial_state.size()) +
                                " entries, expected " + std::to_string(fleet.total_state_dim()));
  }
  if (!(sigma > 0.0) || substeps < 1) {
    throw std::invalid_argument("Plant: expected sigma > 0 and at least one substep");
  }
  std::string error;
  if (!disturbances.Validate(fleet.position_dim(), &error)) {
    throw std::invalid_argument("Plant: " + error);
  }
  if (disturbances_.wind.size() == 0) {
    disturbances_.wind = Eigen::VectorXd::Zero(fleet.position_dim());
  }
}

Eigen::VectorXd Plant::WindAt(double t) const {
  Eigen::VectorXd w = disturbances_.wind;
  if (disturbances_.gust_std > 0.0) {
    const auto period = static_cast<uint64_t>(std::floor(t / disturbances_.gust_period));
    for (int a = 0; a < w.size(); ++a) {
      w(a) += disturbances_.gust_std * Gaussian(disturbances_.seed, kGustStream, period, a);
    }
  }
  return w;
}

Eigen::VectorXd Plant::GustAt(double t, int i) const {
  const int d = fleet_->position_dim();
  if (!(disturbances_.gust_max > 0.0)) return Eigen::VectorXd::Zero(d);
  const auto period = static_cast<uint64_t>(std::floor(t / disturbances_.gust_period));
  return UniformInBall(disturbances_.seed, kBoundedGustStream, period, static_cast<uint64_t>(i), d,
                       disturbances_.gust_max);
}

void Plant::Derivative(const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                       const Eigen::MatrixXd& winds, Eigen::VectorXd* xdot) const {
  const int N = 1;
  for (int i = 0; i < fleet_->size(); ++i) {
    const int n = fleet_->state_dim(i), so = fleet_->state_offset(i);
    const int m = fleet_->input_dim(i), uo = fleet_->control_offset(i, N);
    auto out = xdot->segment(so, n);
    fleet_->model(i).Dynamics(x.segment(so, n), u.segment(uo, m), out);
    const std::vector<int>& p = fleet_->position_indices(i);
    for (size_t a = 0; a < p.size(); ++a) (*xdot)(so + p[a]) += winds(static_cast<int>(a), i);
  }
}

void Plant::Advance(const Eigen::VectorXd& inputs,
                    const std::function<void(double, const Eigen::VectorXd&)>& observe) {
  if (inputs.size() != fleet_->total_control_dim(1)) {
    throw std::invalid_argument("Plant::Advance: inputs have " + std::to_string(inputs.size()) +
                                " entries, expected " + std::to_string(fleet_->total_control_dim(1)));
  }
  const double h = sigma_ / substeps_;
  const double t0 = static_cast<double>(intervals_) * sigma_;
  // Gusts are held over a control interval (they change every gust_period >= sigma in
  // practice), so the RK4 stages see a smooth right-hand side.
  Eigen::MatrixXd wind(fleet_->position_dim(), fleet_->size());  // per vehicle
  const Eigen::VectorXd common = WindAt(t0);
  for (int i = 0; i < fleet_->size(); ++i) wind.col(i) = common + GustAt(t0, i);
  Eigen::VectorXd k1(state_.size()), k2(state_.size()), k3(state_.size()), k4(state_.size());
  for (int s = 0; s < substeps_; ++s) {
    Derivative(state_, inputs, wind, &k1);
    Derivative(state_ + 0.5 * h * k1, inputs, wind, &k2);
    Derivative(state_ + 0.5 * h * k2, inputs, wind, &k3);
    Derivative(state_ + h * k3, inputs, wind, &k4);
    state_ += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    if (observe) observe(t0 + (s + 1) * h, state_);
  }
  ++intervals_;
  time_ = static_cast<double>(intervals_) * sigma_;
}

Eigen::VectorXd Plant::Measure() const {
  Eigen::VectorXd z = state_;
  const uint64_t when = static_cast<uint64_t>(intervals_);
  for (int i = 0; i < fleet_->size(); ++i) {
    const int so = fleet_->state_offset(i), n = fleet_->state_dim(i);
    const std::vector<int>& p = fleet_->position_indices(i);
    for (int e = 0; e < n; ++e) {
      const bool position = std::find(p.begin(), p.end(), e) != p.end();
      const double std_dev =
          position ? disturbances_.position_noise_std
                   : (disturbances_.state_noise_std.size() > e ? disturbances_.state_noise_std(e)
                                                               : 0.0);
      if (std_dev > 0.0) {
        z(so + e) += std_dev * Gaussian(disturbances_.seed, kNoiseStream, when,
                                        static_cast<uint64_t>(so + e));
      }
    }
    if (disturbances_.position_noise_max > 0.0) {
      const Eigen::VectorXd error =
          UniformInBall(disturbances_.seed, kBoundedNoiseStream, when, static_cast<uint64_t>(i),
                        static_cast<int>(p.size()), disturbances_.position_noise_max);
      for (size_t a = 0; a < p.size(); ++a) z(so + p[a]) += error(static_cast<int>(a));
    }
  }
  return z;
}

SafetyMonitor::SafetyMonitor(const Fleet& fleet, double rho_min)
    : fleet_(&fleet),
      rho_min_(rho_min),
      last_positions_(fleet.size()),
      last_members_(fleet.size(), false),
      open_violation_(fleet.size() * fleet.size(), -1) {}

void SafetyMonitor::Observe(double t, const Eigen::VectorXd& state,
                            const std::vector<bool>& members) {
  const int nv = fleet_->size();
  std::vector<Eigen::VectorXd> positions(nv);
  for (int i = 0; i < nv; ++i) positions[i] = fleet_->PositionOf(state, i);
  for (int i = 0; i < nv; ++i) {
    for (int j = i + 1; j < nv; ++j) {
      double s = 0.0, d2;
      if (first_) {
        d2 = (positions[i] - positions[j]).squaredNorm();
      } else {
        d2 = SegmentMinSquared(last_positions_[i], positions[i], last_positions_[j],
                               positions[j], &s);
      }
      const double d = std::sqrt(d2);
      const double when = first_ ? t : last_time_ + s * (t - last_time_);
      if (d < min_distance_) {
        min_distance_ = d;
        min_i_ = i;
        min_j_ = j;
        min_time_ = when;
      }
      // Members-only: both members over the whole interval (joins happen at samples).
      if (members[i] && members[j] && (first_ || (last_members_[i] && last_members_[j]))) {
        min_distance_members_ = std::min(min_distance_members_, d);
      }
      // Violation episodes: the times the pair enters and leaves the rho_min disc, from the
      // roots of |q0 + s dq|^2 = rho_min^2 on this segment.
      int& open = open_violation_[i * nv + j];
      if (d < rho_min_) {
        double enter = 0.0, leave = 1.0;
        if (!first_) {
          const Eigen::VectorXd q0 = last_positions_[i] - last_positions_[j];
          const Eigen::VectorXd dq = (positions[i] - positions[j]) - q0;
          const double a = dq.squaredNorm(), b = q0.dot(dq);
          const double c = q0.squaredNorm() - rho_min_ * rho_min_;
          const double disc = b * b - a * c;
          if (a > 0.0 && disc >= 0.0) {
            enter = std::clamp((-b - std::sqrt(disc)) / a, 0.0, 1.0);
            leave = std::clamp((-b + std::sqrt(disc)) / a, 0.0, 1.0);
          }
        }
        const double dt = first_ ? 0.0 : t - last_time_;
        const double t0 = first_ ? t : last_time_;
        if (open < 0) {
          open = static_cast<int>(violations_.size());
          violations_.push_back({i, j, t0 + enter * dt, t0 + leave * dt, d});
        }
        Violation& v = violations_[open];
        v.end = t0 + leave * dt;
        v.min_distance = std::min(v.min_distance, d);
        if (leave < 1.0) open = -1;  // left the disc within this segment
      } else {
        open = -1;
      }
    }
  }
  last_positions_ = std::move(positions);
  last_members_ = members;
  last_time_ = t;
  first_ = false;
}

}  // namespace fleetrhc
