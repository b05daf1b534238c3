#include "fleetrhc/safety/initial_state_sampler.h"

#include <cmath>
#include <limits>
#include <random>
#include <sstream>

#include "fleetrhc/safety/phi3.h"
#include "safety/split_mix.h"

namespace fleetrhc {

namespace {

using internal::SplitMix64;

// U[0, 1) from mt19937_64, whose output the C++ standard fixes: the same on every platform
// (unlike std::uniform_real_distribution).
class Uniform {
 public:
  explicit Uniform(uint64_t seed) : engine_(seed) {}
  double operator()() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }

 private:
  std::mt19937_64 engine_;
};

// One configuration drawn uniformly from S^Nv (positions by rejection from the cube).
void DrawConfiguration(const Fleet& fleet, const TerminalSet& set, Uniform& uniform,
                       Eigen::VectorXd* zeta) {
  const int d = fleet.position_dim();
  Eigen::VectorXd position(d);
  const std::function<double()> draw = [&uniform] { return uniform(); };
  for (int i = 0; i < fleet.size(); ++i) {
    do {
      for (int a = 0; a < d; ++a) position(a) = set.radius * (2.0 * uniform() - 1.0);
    } while (position.squaredNorm() > set.radius * set.radius);
    position += set.center;
    fleet.model(i).SampleState(position, draw,
                               zeta->segment(fleet.state_offset(i), fleet.state_dim(i)));
  }
}

}  // namespace

InitialStateSampler::InitialStateSampler(const Fleet& fleet, const ProblemSpec& spec, double r,
                                         uint64_t seed, int max_attempts)
    : fleet_(&fleet),
      region_(InitialRegionOf(spec, r)),
      seed_(seed),
      max_attempts_(max_attempts) {
  if (!(region_.separation > 0.0) || !std::isfinite(region_.separation)) {
    throw std::invalid_argument("InitialStateSampler: r = " + std::to_string(r) +
                                ": expected a finite distance > 2 position_error m");
  }
  if (max_attempts < 1) throw std::invalid_argument("InitialStateSampler: max_attempts < 1");
}

bool InitialStateSampler::Sample(uint64_t index, Eigen::VectorXd* zeta) const {
  zeta->resize(fleet_->total_state_dim());
  Uniform uniform(SplitMix64(SplitMix64(seed_) ^ index));
  std::string error, note;
  for (int attempt = 0; attempt < max_attempts_; ++attempt) {
    DrawConfiguration(*fleet_, region_.region, uniform, zeta);
    if (CheckInitialState(*fleet_, region_, *zeta, &error, &note) && note.empty()) return true;
  }
  return false;
}

bool InitialStateSampler::EdgeSample(uint64_t index, uint64_t count, Eigen::VectorXd* zeta) const {
  if (count == 0 || !Sample(SplitMix64(index ^ 0xed9e5ULL), zeta)) return false;
  const Fleet& fleet = *fleet_;
  const TerminalSet& set = region_.region;
  const int i = static_cast<int>(index % static_cast<uint64_t>(fleet.size()));
  const int d = fleet.position_dim();
  const double bearing = 2.0 * M_PI * static_cast<double>(index) / static_cast<double>(count);
  Eigen::VectorXd outward = Eigen::VectorXd::Zero(d);
  outward(0) = std::cos(bearing);
  if (d > 1) outward(1) = std::sin(bearing);
  const Eigen::VectorXd position = set.center + (set.radius * (1.0 - 1e-9)) * outward;
  // Of 32 states drawn at that point, the one moving out fastest with mid-range inputs.
  const VehicleModel& model = fleet.model(i);
  const Eigen::VectorXd mid = 0.5 * (model.InputLower() + model.InputUpper());
  Uniform uniform(SplitMix64(SplitMix64(seed_ ^ 0xed9eULL) ^ index));
  const std::function<double()> draw = [&uniform] { return uniform(); };
  Eigen::VectorXd x(model.StateDim()), xdot(model.StateDim()), best;
  double best_speed = -std::numeric_limits<double>::infinity();
  const std::vector<int> p = model.PositionIndices();
  for (int k = 0; k < 32; ++k) {
    model.SampleState(position, draw, x);
    model.Dynamics(x, mid, xdot);
    double speed = 0.0;
    for (int a = 0; a < d; ++a) speed += xdot(p[a]) * outward(a);
    if (k == 0 || speed > best_speed) {
      best_speed = speed;
      best = x;
    }
  }
  zeta->segment(fleet.state_offset(i), fleet.state_dim(i)) = best;
  return true;
}

double InitialStateSampler::EstimateAcceptance(int draws) const {
  Uniform uniform(SplitMix64(seed_ ^ 0x5ca1ab1eULL));
  Eigen::VectorXd zeta(fleet_->total_state_dim());
  std::string error, note;
  int accepted = 0;
  for (int k = 0; k < draws; ++k) {
    DrawConfiguration(*fleet_, region_.region, uniform, &zeta);
    accepted += CheckInitialState(*fleet_, region_, zeta, &error, &note) && note.empty();
  }
  return draws > 0 ? static_cast<double>(accepted) / draws : 0.0;
}

std::string InitialStateSampler::Diagnose() const {
  const int nv = fleet_->size();
  const int d = fleet_->position_dim();
  const double rho = region_.region.radius;
  const double r = region_.separation;
  std::ostringstream out;
  // Disjoint balls of radius r/2 centred in the ball of radius rho lie in the ball of radius
  // rho + r/2: a volume bound.
  if (nv * std::pow(r / 2.0, d) > std::pow(rho + r / 2.0, d)) {
    out << "I(r) is empty for r = " << r << " m: " << nv << " vehicles at least r apart do not "
        << "fit in the region of radius " << rho << " m (volume bound)";
    return out.str();
  }
  const double acceptance = EstimateAcceptance(20000);
  if (acceptance < 1e-4) {
    out << "I(r) is nearly empty for r = " << r << " m: " << acceptance
        << " of 20000 uniform configurations of S lie in it";
  }
  return out.str();
}

}  // namespace fleetrhc
