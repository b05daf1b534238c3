#include <cmath>
#include <limits>

#include "fleetrhc/models/builtin_models.h"
#include "models/model_util.h"
#include "models/param_checks.h"

namespace fleetrhc {

bool DoubleIntegratorParams::Validate(std::string* error) const {
  using namespace internal;
  if (!CheckFinite("v_min", v_min, error)) return false;
  if (v_min < 0.0) return Fail(error, "v_min = " + Num(v_min) + ": expected a speed >= 0");
  return CheckOrdered("v_min", v_min, "v_max", v_max, error) &&
         CheckPositive("v_max", v_max, error) && CheckPositive("accel_max", accel_max, error);
}

template <int D>
DoubleIntegratorModel<D>::DoubleIntegratorModel(const DoubleIntegratorParams& params)
    : params_(params) {
  internal::RequireValid(D == 2 ? "double_integrator_2d" : "double_integrator_3d", params_);
  upper_ = Eigen::VectorXd::Constant(D, params_.accel_max);
  lower_ = -upper_;
}

template <int D>
std::vector<std::string> DoubleIntegratorModel<D>::StateNames() const {
  if (D == 2) return {"px", "py", "vx", "vy"};
  return {"px", "py", "pz", "vx", "vy", "vz"};
}

template <int D>
std::vector<std::string> DoubleIntegratorModel<D>::InputNames() const {
  if (D == 2) return {"ax", "ay"};
  return {"ax", "ay", "az"};
}

template <int D>
std::vector<int> DoubleIntegratorModel<D>::PositionIndices() const {
  if (D == 2) return {0, 1};
  return {0, 1, 2};
}

template <int D>
std::vector<StateBound> DoubleIntegratorModel<D>::StateBounds() const {
  // v_min = 0 is no lower bound (|v|^2 >= 0 always holds and has a zero gradient at rest).
  const double lower = params_.v_min > 0.0 ? params_.v_min * params_.v_min
                                           : -std::numeric_limits<double>::infinity();
  return {{"speed_squared", lower, params_.v_max * params_.v_max}};
}

template <int D>
double DoubleIntegratorModel<D>::EvaluateStateBound(int index, const ConstVectorRef& x,
                                                    double* grad) const {
  if (index != 0) return VehicleModel::EvaluateStateBound(index, x, grad);
  double s = 0.0;
  for (int i = 0; i < D; ++i) s += x(D + i) * x(D + i);
  if (grad != nullptr) {
    for (int i = 0; i < D; ++i) {
      grad[i] = 0.0;
      grad[D + i] = 2.0 * x(D + i);
    }
  }
  return s;
}

template <int D>
bool DoubleIntegratorModel<D>::EncloseStateBound(int index, const Interval* x, Interval* value,
                                                 Interval* grad) const {
  if (index != 0) return false;
  Interval s(0.0);
  for (int i = 0; i < D; ++i) s += Square(x[D + i]);
  *value = s;
  if (grad != nullptr) {
    for (int i = 0; i < D; ++i) {
      grad[i] = Interval(0.0);
      grad[D + i] = Interval(2.0) * x[D + i];
    }
  }
  return true;
}

template <int D>
std::vector<std::pair<int, int>> DoubleIntegratorModel<D>::StateJacobianPattern() const {
  std::vector<std::pair<int, int>> pattern;
  for (int i = 0; i < D; ++i) pattern.emplace_back(i, D + i);
  return pattern;
}

template <int D>
bool DoubleIntegratorModel<D>::SpeedRange(double* lower, double* upper) const {
  *lower = params_.v_min;
  *upper = params_.v_max;
  return true;
}

template <int D>
bool DoubleIntegratorModel<D>::StateWithVelocity(const Eigen::VectorXd& position,
                                                 const Eigen::VectorXd& velocity,
                                                 VectorRef x) const {
  x.template head<D>() = position.template head<D>();
  x.template tail<D>() = velocity.template head<D>();
  return true;
}

template <int D>
void DoubleIntegratorModel<D>::SampleState(const Eigen::VectorXd& position,
                                           const std::function<double()>& uniform,
                                           VectorRef x) const {
  // Speed uniform in [v_min, v_max], direction uniform on the circle / sphere.
  const double speed = params_.v_min + (params_.v_max - params_.v_min) * uniform();
  Eigen::Matrix<double, D, 1> direction;
  const double phi = 2.0 * M_PI * uniform();
  if (D == 2) {
    direction(0) = std::cos(phi);
    direction(1) = std::sin(phi);
  } else {
    const double z = 2.0 * uniform() - 1.0, ring = std::sqrt(1.0 - z * z);
    direction(0) = ring * std::cos(phi);
    direction(1) = ring * std::sin(phi);
    direction(D - 1) = z;
  }
  x.template head<D>() = position.template head<D>();
  x.template tail<D>() = speed * direction;
}

template class DoubleIntegratorModel<2>;
template class DoubleIntegratorModel<3>;

}  // namespace fleetrhc
