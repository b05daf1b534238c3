#include <algorithm>
#include <cmath>

#include "fleetrhc/models/builtin_models.h"
#include "models/model_util.h"
#include "models/param_checks.h"

namespace fleetrhc {

bool KinematicBicycleParams::Validate(std::string* error) const {
  using namespace internal;
  if (!CheckPositive("wheelbase", wheelbase, error) ||
      !CheckOrdered("v_min", v_min, "v_max", v_max, error) ||
      !CheckPositive("accel_max", accel_max, error) ||
      !CheckPositive("steer_max", steer_max, error)) {
    return false;
  }
  if (steer_max >= M_PI / 2) {
    return Fail(error, "steer_max = " + Num(steer_max) + ": expected an angle < pi/2 rad");
  }
  if (!ambient.allFinite() || ambient.norm() > 100.0) {
    return internal::Fail(error, "ambient: expected a finite velocity of at most 100 m/s");
  }
  return true;
}

KinematicBicycleModel::KinematicBicycleModel(const KinematicBicycleParams& params)
    : params_(params) {
  internal::RequireValid("kinematic_bicycle", params_);
  upper_ = internal::SymmetricBox({params_.accel_max, params_.steer_max}, 1.0);
  lower_ = -upper_;
}

std::vector<StateBound> KinematicBicycleModel::StateBounds() const {
  return {{"speed", params_.v_min, params_.v_max}};
}

double KinematicBicycleModel::EvaluateStateBound(int index, const ConstVectorRef& x,
                                                 double* grad) const {
  if (index != 0) return VehicleModel::EvaluateStateBound(index, x, grad);
  return internal::StateEntryBound(x, 3, grad);
}

bool KinematicBicycleModel::EncloseStateBound(int index, const Interval* x, Interval* value,
                                              Interval* grad) const {
  return index == 0 && internal::EncloseStateEntry(x, 4, 3, value, grad);
}

std::vector<std::pair<int, int>> KinematicBicycleModel::StateJacobianPattern() const {
  return {{0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
}

void KinematicBicycleModel::SampleState(const Eigen::VectorXd& position,
                                        const std::function<double()>& uniform,
                                        VectorRef x) const {
  x(0) = position(0);
  x(1) = position(1);
  x(2) = M_PI * (2.0 * uniform() - 1.0);
  x(3) = params_.v_min + (params_.v_max - params_.v_min) * uniform();
}

bool KinematicBicycleModel::SpeedRange(double* lower, double* upper) const {
  *lower = std::max(0.0, params_.v_min);  // forward motion; reversing is left to the search
  *upper = params_.v_max;
  return true;
}

bool KinematicBicycleModel::StateWithVelocity(const Eigen::VectorXd& position,
                                              const Eigen::VectorXd& velocity,
                                              VectorRef x) const {
  x(0) = position(0);
  x(1) = position(1);
  x(2) = std::atan2(velocity(1), velocity(0));
  x(3) = velocity.head<2>().norm();
  return true;
}

}  // namespace fleetrhc
