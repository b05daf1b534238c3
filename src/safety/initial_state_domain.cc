#include "fleetrhc/safety/initial_state_domain.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "fleetrhc/safety/initial_state_sampler.h"
#include "fleetrhc/safety/phi3.h"

namespace fleetrhc {

namespace {
constexpr int kScaleSamples = 64;
constexpr uint64_t kScaleSeed = 0x5ca1e5ULL;
}  // namespace

InitialStateDomain::InitialStateDomain(const Fleet& fleet, const ProblemSpec& spec, double r)
    : fleet_(&fleet), region_(InitialRegionOf(spec, r)) {
  const int n = fleet.total_state_dim();
  std::vector<bool> is_position(n, false);
  for (int i = 0; i < fleet.size(); ++i) {
    for (int index : fleet.position_indices(i)) is_position[fleet.state_offset(i) + index] = true;
  }
  // Spread of each coordinate over I(r); a sampler that fails (I(r) empty) leaves unit scales
  // for the non-position coordinates: the search reports the empty domain before stepping.
  InitialStateSampler sampler(fleet, spec, r, kScaleSeed, 2000);
  Eigen::VectorXd low = Eigen::VectorXd::Constant(n, INFINITY);
  Eigen::VectorXd high = Eigen::VectorXd::Constant(n, -INFINITY);
  Eigen::VectorXd zeta;
  for (int s = 0; s < kScaleSamples; ++s) {
    if (!sampler.Sample(static_cast<uint64_t>(s), &zeta)) break;
    low = low.cwiseMin(zeta);
    high = high.cwiseMax(zeta);
  }
  scales_.resize(n);
  for (int c = 0; c < n; ++c) {
    const double spread = high(c) - low(c);
    scales_(c) = is_position[c] ? r / 4.0
                                 : (std::isfinite(spread) && spread > 0.0 ? spread / 4.0 : 1.0);
  }
}

bool InitialStateDomain::Contains(const Eigen::VectorXd& zeta) const {
  std::string error, note;
  return CheckInitialState(*fleet_, region_, zeta, &error, &note) && note.empty();
}

bool InitialStateDomain::Repair(Eigen::VectorXd* zeta) const {
  if (zeta->size() != fleet_->total_state_dim() || !zeta->allFinite()) return false;
  const int nv = fleet_->size(), d = fleet_->position_dim();
  const TerminalSet& set = region_.region;
  // Aim a hair inside every bound so that rounding cannot leave the point just outside.
  const double margin = 1e-9 * (1.0 + region_.separation);
  auto position = [&](int i) { return fleet_->PositionOf(*zeta, i); };
  auto set_position = [&](int i, const Eigen::VectorXd& p) { fleet_->SetPositionOf(i, p, zeta); };
  for (int i = 0; i < nv; ++i) {
    const VehicleModel& model = fleet_->model(i);
    const std::vector<StateBound> bounds = model.StateBounds();
    auto x = zeta->segment(fleet_->state_offset(i), fleet_->state_dim(i));
    Eigen::VectorXd gradient(fleet_->state_dim(i));
    for (int b = 0; b < static_cast<int>(bounds.size()); ++b) {
      for (int newton = 0; newton < 20; ++newton) {
        const Eigen::VectorXd xi = x;
        const double value = model.EvaluateStateBound(b, xi, gradient.data());
        const double width = bounds[b].upper - bounds[b].lower;
        const double inset = std::isfinite(width) ? std::min(margin, 0.25 * width) : margin;
        double target = value;
        if (value < bounds[b].lower) target = bounds[b].lower + inset;
        if (value > bounds[b].upper) target = bounds[b].upper - inset;
        if (target == value) break;
        const double norm2 = gradient.squaredNorm();
        if (!(norm2 > 0.0)) return false;
        x += (target - value) / norm2 * gradient;
      }
    }
  }
  for (int sweep = 0; sweep < 100; ++sweep) {
    bool moved = false;
    for (int i = 0; i < nv; ++i) {
      Eigen::VectorXd offset = position(i) - set.center;
      const double distance = offset.norm();
      if (distance > set.radius) {
        set_position(i, set.center + offset * ((set.radius - margin) / distance));
        moved = true;
      }
    }
    for (int i = 0; i < nv; ++i) {
      for (int j = i + 1; j < nv; ++j) {
        const Eigen::VectorXd pi = position(i), pj = position(j);
        Eigen::VectorXd axis = pj - pi;
        const double distance = axis.norm();
        if (distance >= region_.separation) continue;
        if (distance > 0.0) {
          axis /= distance;
        } else {
          axis = Eigen::VectorXd::Unit(d, 0);
        }
        const double push = 0.5 * (region_.separation - distance) + margin;
        set_position(i, pi - push * axis);
        set_position(j, pj + push * axis);
        moved = true;
      }
    }
    if (!moved) break;
  }
  return Contains(*zeta);
}

}  // namespace fleetrhc
