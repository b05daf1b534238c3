#include <cmath>

#include "fleetrhc/models/builtin_models.h"
#include "models/model_util.h"
#include "models/param_checks.h"

namespace fleetrhc {

bool FixedWingParams::Validate(std::string* error) const {
  using namespace internal;
  if (v_min < 0.0) return Fail(error, "v_min = " + Num(v_min) + ": expected a speed >= 0");
  if (!CheckOrdered("v_min", v_min, "v_max", v_max, error) ||
      !CheckPositive("accel_max", accel_max, error) ||
      !CheckPositive("yaw_rate_max", yaw_rate_max, error) ||
      !CheckPositive("climb_rate_max", climb_rate_max, error)) {
    return false;
  }
  if (std::isnan(altitude_min) || std::isnan(altitude_max) || altitude_min == INFINITY ||
      altitude_max == -INFINITY || altitude_min > altitude_max) {
    return Fail(error, "altitude_min = " + Num(altitude_min) + ", altitude_max = " +
                           Num(altitude_max) + ": expected altitude_min <= altitude_max");
  }
  if (!ambient.allFinite() || ambient.norm() > 100.0) {
    return internal::Fail(error, "ambient: expected a finite velocity of at most 100 m/s");
  }
  return true;
}

FixedWingModel::FixedWingModel(const FixedWingParams& params) : params_(params) {
  internal::RequireValid("fixed_wing", params_);
  upper_ = internal::SymmetricBox(
      {params_.accel_max, params_.yaw_rate_max, params_.climb_rate_max}, 1.0);
  lower_ = -upper_;
}

std::vector<StateBound> FixedWingModel::StateBounds() const {
  std::vector<StateBound> bounds = {{"speed", params_.v_min, params_.v_max}};
  if (std::isfinite(params_.altitude_min) || std::isfinite(params_.altitude_max)) {
    bounds.push_back({"altitude", params_.altitude_min, params_.altitude_max});
  }
  return bounds;
}

double FixedWingModel::EvaluateStateBound(int index, const ConstVectorRef& x,
                                          double* grad) const {
  if (index == 0) return internal::StateEntryBound(x, 3, grad);
  if (index == 1 && (std::isfinite(params_.altitude_min) || std::isfinite(params_.altitude_max))) return internal::StateEntryBound(x, 2, grad);
  return VehicleModel::EvaluateStateBound(index, x, grad);
}

bool FixedWingModel::EncloseStateBound(int index, const Interval* x, Interval* value,
                                       Interval* grad) const {
  if (index == 0) return internal::EncloseStateEntry(x, 5, 3, value, grad);
  const bool altitude = std::isfinite(params_.altitude_min) || std::isfinite(params_.altitude_max);
  return index == 1 && altitude && internal::EncloseStateEntry(x, 5, 2, value, grad);
}

std::vector<std::pair<int, int>> FixedWingModel::StateJacobianPattern() const {
  return {{0, 3}, {0, 4}, {1, 3}, {1, 4}};
}

void FixedWingModel::SampleState(const Eigen::VectorXd& position,
                                 const std::function<double()>& uniform, VectorRef x) const {
  x.head<3>() = position.head<3>();
  x(3) = params_.v_min + (params_.v_max - params_.v_min) * uniform();
  x(4) = M_PI * (2.0 * uniform() - 1.0);
}

bool FixedWingModel::SpeedRange(double* lower, double* upper) const {
  *lower = params_.v_min;
  *upper = params_.v_max;
  return true;
}

bool FixedWingModel::StateWithVelocity(const Eigen::VectorXd& position,
                                       const Eigen::VectorXd& velocity, VectorRef x) const {
  // The horizontal speed and heading; a vertical velocity is an input (the climb rate).
  x.head<3>() = position.head<3>();
  x(3) = velocity.head<2>().norm();
  x(4) = std::atan2(velocity(1), velocity(0));
  return true;
}

}  // namespace fleetrhc
