// A fleet: one (possibly different) vehicle model per vehicle, and the layout of the stacked
// decision vector. The stacked controls are vehicle-major, then time-major:
//   u = (u_1(0), ..., u_1(N-1), u_2(0), ..., u_Nv(N-1)),  u_i(k) in R^{m_i}  (33)-(36),
// and the stacked initial state is zeta = (zeta_1, ..., zeta_Nv) (10).
#ifndef FLEETRHC_DISCRETIZATION_FLEET_H_
#define FLEETRHC_DISCRETIZATION_FLEET_H_

#include <memory>
#include <vector>

#include <Eigen/Core>

#include "fleetrhc/models/vehicle_model.h"

namespace fleetrhc {

class Fleet {
 public:
  explicit Fleet(std::vector<std::shared_ptr<const VehicleModel>> models);

  int size() const { return static_cast<int>(models_.size()); }  // N_v
  const VehicleModel& model(int i) const { return *models_[i]; }
  const std::shared_ptr<const VehicleModel>& model_ptr(int i) const { return models_[i]; }
  int state_dim(int i) const { return state_dim_[i]; }
  int input_dim(int i) const { return input_dim_[i]; }
  // Position dimension d, common to the fleet (mixing 2-D and 3-D models is rejected).
  int position_dim() const { return position_dim_; }
  const std::vector<int>& position_indices(int i) const { return position_indices_[i]; }

  // Offset of zeta_i in the stacked initial state, and its total size.
  int state_offset(int i) const { return state_offset_[i]; }
  int total_state_dim() const { return state_offset_.back(); }
  // Vehicle i's position (d entries) within a stacked state, read and written.
  Eigen::VectorXd PositionOf(const Eigen::VectorXd& stacked, int i) const;
  void SetPositionOf(int i, const Eigen::VectorXd& position, Eigen::VectorXd* stacked) const;
  // Offset of u_i(k) in the stacked controls for a grid of `steps` steps, and the total size.
  int control_offset(int i, int steps) const { return control_offset_per_step_[i] * steps; }
  int total_control_dim(int steps) const { return control_offset_per_step_.back() * steps; }

  // The box on the stacked controls (each u_i(k) in [InputLower, InputUpper]).
  void ControlBounds(int steps, Eigen::VectorXd* lower, Eigen::VectorXd* upper) const;

 private:
  std::vector<std::shared_ptr<const VehicleModel>> models_;
  std::vector<int> state_dim_, input_dim_;
  std::vector<std::vector<int>> position_indices_;
  std::vector<int> state_offset_;             // size N_v + 1
  std::vector<int> control_offset_per_step_;  // size N_v + 1, prefix sums of m_i
  int position_dim_ = 0;
};

}  // namespace fleetrhc

#endif  // FLEETRHC_DISCRETIZATION_FLEET_H_
