#include "fleetrhc/discretization/fleet.h"

#include <stdexcept>
#include <string>

namespace fleetrhc {

Fleet::Fleet(std::vector<std::shared_ptr<const VehicleModel>> models)
    : models_(std::move(models)) {
  if (models_.empty()) throw std::invalid_argument("fleet: expected at least one vehicle");
  state_offset_.push_back(0);
  control_offset_per_step_.push_back(0);
  for (size_t i = 0; i < models_.size(); ++i) {
    if (models_[i] == nullptr) {
      throw std::invalid_argument("fleet: vehicle " + std::to_string(i) + " has no model");
    }
    const VehicleModel& m = *models_[i];
    state_dim_.push_back(m.StateDim());
    input_dim_.push_back(m.InputDim());
    position_indices_.push_back(m.PositionIndices());
    const int d = static_cast<int>(position_indices_.back().size());
    if (d != 2 && d != 3) {
      throw std::invalid_argument("fleet: vehicle " + std::to_string(i) + " (" + m.Name() +
                                  ") has position dimension " + std::to_string(d) +
                                  ": expected 2 or 3");
    }
    if (i == 0) position_dim_ = d;
    if (d != position_dim_) {
      throw std::invalid_argument("fleet: vehicle " + std::to_string(i) + " (" + m.Name() +
                                  ") is " + std::to_string(d) + "-D but vehicle 0 is " +
                                  std::to_string(position_dim_) +
                                  "-D: expected one position dimension for the whole fleet");
    }
    state_offset_.push_back(state_offset_.back() + state_dim_.back());
    control_offset_per_step_.push_back(control_offset_per_step_.back() + input_dim_.back());
  }
}

void Fleet::ControlBounds(int steps, Eigen::VectorXd* lower, Eigen::VectorXd* upper) const {
  lower->resize(total_control_dim(steps));
  upper->resize(total_control_dim(steps));
  for (int i = 0; i < size(); ++i) {
    const int m = input_dim_[i];
    for (int k = 0; k < steps; ++k) {
      lower->segment(control_offset(i, steps) + k * m, m) = models_[i]->InputLower();
      upper->segment(control_offset(i, steps) + k * m, m) = models_[i]->InputUpper();
    }
  }
}

Eigen::VectorXd Fleet::PositionOf(const Eigen::VectorXd& stacked, int i) const {
  Eigen::VectorXd p(position_dim_);
  for (int a = 0; a < position_dim_; ++a) p(a) = stacked(state_offset_[i] + position_indices_[i][a]);
  return p;
}

void Fleet::SetPositionOf(int i, const Eigen::VectorXd& position, Eigen::VectorXd* stacked) const {
  for (int a = 0; a < position_dim_; ++a) {
    (*stacked)(state_offset_[i] + position_indices_[i][a]) = position(a);
  }
}

}  // namespace fleetrhc
