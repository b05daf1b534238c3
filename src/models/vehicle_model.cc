#include "fleetrhc/models/vehicle_model.h"

#include <stdexcept>

namespace fleetrhc {

double VehicleModel::EvaluateStateBound(int index, const ConstVectorRef& /*x*/,
                                        double* /*grad*/) const {
  throw std::out_of_range(Name() + ": no state bound with index " + std::to_string(index));
}

void VehicleModel::SampleState(const Eigen::VectorXd& /*position*/,
                               const std::function<double()>& /*uniform*/, VectorRef /*x*/) const {
  throw std::logic_error(Name() + ": SampleState is not implemented for this model");
}

std::vector<std::pair<int, int>> VehicleModel::StateJacobianPattern() const {
  std::vector<std::pair<int, int>> pattern;
  const int n = StateDim();
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) pattern.emplace_back(r, c);
  }
  return pattern;
}

bool VehicleModel::SpeedRange(double* /*lower*/, double* /*upper*/) const { return false; }

bool VehicleModel::StateWithVelocity(const Eigen::VectorXd& /*position*/,
                                     const Eigen::VectorXd& /*velocity*/, VectorRef /*x*/) const {
  return false;
}

bool VehicleModel::EncloseDynamics(const Interval* /*x*/, const Interval* /*u*/,
                                   Interval* /*xdot*/, Interval* /*dfdx*/,
                                   Interval* /*dfdu*/) const {
  return false;
}

bool VehicleModel::EncloseStateBound(int /*index*/, const Interval* /*x*/, Interval* /*value*/,
                                     Interval* /*grad*/) const {
  return false;
}

}  // namespace fleetrhc
