#include <cmath>

#include "fleetrhc/models/builtin_models.h"
#include "models/model_util.h"
#include "models/param_checks.h"

namespace fleetrhc {

bool UnicycleParams::Validate(std::string* error) const {
  using namespace internal;
  if (v_min < 0.0) return Fail(error, "v_min = " + Num(v_min) + ": expected a speed >= 0");
  if (!ambient.allFinite() || ambient.norm() > 100.0) {
    return internal::Fail(error, "ambient: expected a finite velocity of at most 100 m/s");
  }
  return CheckOrdered("v_min", v_min, "v_max", v_max, error) &&
         CheckPositive("accel_max", accel_max, error) &&
         CheckPositive("yaw_rate_max", yaw_rate_max, error);
}

UnicycleModel::UnicycleModel(const UnicycleParams& params) : params_(params) {
  internal::RequireValid("unicycle", params_);
  upper_ = internal::SymmetricBox({params_.accel_max, params_.yaw_rate_max}, 1.0);
  lower_ = -upper_;
}

std::vector<StateBound> UnicycleModel::StateBounds() const {
  return {{"speed", params_.v_min, params_.v_max}};
}

double UnicycleModel::EvaluateStateBound(int index, const ConstVectorRef& x,
                                         double* grad) const {
  if (index != 0) return VehicleModel::EvaluateStateBound(index, x, grad);
  return internal::StateEntryBound(x, 2, grad);
}

bool UnicycleModel::EncloseStateBound(int index, const Interval* x, Interval* value,
                                      Interval* grad) const {
  return index == 0 && internal::EncloseStateEntry(x, 4, 2, value, grad);
}

std::vector<std::pair<int, int>> UnicycleModel::StateJacobianPattern() const {
  return {{0, 2}, {0, 3}, {1, 2}, {1, 3}};
}

void UnicycleModel::Jacobians(const ConstVectorRef& x, const ConstVectorRef& /*u*/,
                              MatrixRef dfdx, MatrixRef dfdu) const {
  const double c = std::cos(x(3));
  const double s = std::sin(x(3));
  dfdx.setZero();
  dfdx(0, 2) = c;
  dfdx(0, 3) = -x(2) * s;
  dfdx(1, 2) = s;
  dfdx(1, 3) = x(2) * c;
  dfdu.setZero();
  dfdu(2, 0) = 1.0;
  dfdu(3, 1) = 1.0;
}

std::vector<std::string> BuiltinModelNames() {
  return {"unicycle", "double_integrator_2d", "double_integrator_3d", "kinematic_bicycle",
          "fixed_wing"};
}

void UnicycleModel::SampleState(const Eigen::VectorXd& position,
                                const std::function<double()>& uniform, VectorRef x) const {
  x(0) = position(0);
  x(1) = position(1);
  x(2) = params_.v_min + (params_.v_max - params_.v_min) * uniform();
  x(3) = M_PI * (2.0 * uniform() - 1.0);
}

bool UnicycleModel::SpeedRange(double* lower, double* upper) const {
  *lower = params_.v_min;
  *upper = params_.v_max;
  return true;
}

bool UnicycleModel::StateWithVelocity(const Eigen::VectorXd& position,
                                      const Eigen::VectorXd& velocity, VectorRef x) const {
  x(0) = position(0);
  x(1) = position(1);
  x(2) = velocity.head<2>().norm();
  x(3) = std::atan2(velocity(1), velocity(0));
  return true;
}

}  // namespace fleetrhc
