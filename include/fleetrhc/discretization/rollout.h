// Rollouts of a fleet on the grid and their exact first derivatives: forward Euler (37)
//
//   z_i(k+1) = z_i(k) + sigma h_i(z_i(k), u_i(k)),  z_i(0) = zeta_i,
//
// or, when the grid says so, a classic RK4 step z_i(k+1) = F(z_i(k), u_i(k)) with
// A_k = dF/dz and B_k = dF/du by the chain rule through the four stages.
//
// Vehicle i's trajectory depends only on zeta_i and u_i, and z_i(k) only on u_i(j) for j < k,
// so the sensitivity is block lower-triangular in time. With A_k = I + sigma dh/dx and
// B_k = sigma dh/du at (z_i(k), u_i(k)):
//   dz(k+1)/du(j) = A_k dz(k)/du(j) (j < k),  dz(k+1)/du(k) = B_k,
//   dz(k+1)/dzeta = A_k dz(k)/dzeta,          dz(0)/dzeta = I.
// A FleetTrajectory is a workspace: it owns every buffer, is built once per (fleet, grid)
// and then Compute() allocates nothing. One per thread.
#ifndef FLEETRHC_DISCRETIZATION_ROLLOUT_H_
#define FLEETRHC_DISCRETIZATION_ROLLOUT_H_

#include <utility>
#include <vector>

#include <Eigen/Core>

#include "fleetrhc/discretization/fleet.h"
#include "fleetrhc/discretization/time_grid.h"

namespace fleetrhc {

struct RolloutOptions {
  bool control_sensitivities = true;         // dz_i(k)/du_i(j)
  bool initial_state_sensitivities = false;  // dz_i(k)/dzeta_i
  // Sensitivities are computed for k = 0..sensitivity_steps; -1 means the whole grid (N).
  // The separation functions need only k <= N_Delta.
  int sensitivity_steps = -1;
};

class FleetTrajectory {
 public:
  // `fleet` must outlive this object.
  FleetTrajectory(const Fleet& fleet, const TimeGrid& grid, const RolloutOptions& options = {});

  // Rolls out (37) from the stacked initial state `zeta` with the stacked controls (layout in
  // fleet.h). Sizes must match the fleet and grid (checked; throws std::invalid_argument).
  void Compute(const ConstVectorRef& zeta, const ConstVectorRef& controls);

  const Fleet& fleet() const { return *fleet_; }
  const TimeGrid& grid() const { return grid_; }
  const RolloutOptions& options() const { return options_; }
  int steps() const { return grid_.steps(); }
  // Last step k for which sensitivities are available.
  int sensitivity_steps() const { return sensitivity_steps_; }

  // z_i(k), k = 0..N.
  Eigen::Map<const Eigen::VectorXd> State(int vehicle, int k) const {
    const Vehicle& v = vehicles_[vehicle];
    return Eigen::Map<const Eigen::VectorXd>(v.states.data() + k * v.n, v.n);
  }
  // Position coordinate `axis` (0..d-1) of vehicle i at step k.
  double Position(int vehicle, int k, int axis) const {
    const Vehicle& v = vehicles_[vehicle];
    return v.states[k * v.n + v.position[axis]];
  }
  // u_i(k), k = 0..N-1 (a copy of the controls of the last Compute()).
  Eigen::Map<const Eigen::VectorXd> Control(int vehicle, int k) const {
    const Vehicle& v = vehicles_[vehicle];
    return Eigen::Map<const Eigen::VectorXd>(v.controls.data() + k * v.m, v.m);
  }
  // dz_i(k)/du_i(0..k-1) as an n_i x (k m_i) column-major matrix: column j*m_i + c is
  // dz_i(k)/du_i(j)_c. (Columns for j >= k would be zero and are not stored.)
  Eigen::Map<const Eigen::MatrixXd> ControlSensitivity(int vehicle, int k) const;
  // dz_i(k)/dzeta_i, n_i x n_i. Requires options.initial_state_sensitivities.
  Eigen::Map<const Eigen::MatrixXd> InitialStateSensitivity(int vehicle, int k) const;

  // Raw access for hot loops: pointer to the column-major block of dz_i(k)/du_i, leading
  // dimension n_i, k*m_i columns.
  const double* ControlSensitivityData(int vehicle, int k) const {
    const Vehicle& v = vehicles_[vehicle];
    return v.sensitivity.data() + v.block_offset[k] + v.zeta_columns * v.n;
  }

 private:
  struct Vehicle {
    int n = 0, m = 0;
    std::vector<int> position;
    std::vector<std::pair<int, int>> pattern;  // nonzeros of dh/dx
    std::vector<double> states;                // (N+1) x n
    std::vector<double> controls;              // N x m
    int zeta_columns = 0;                      // n if initial-state sensitivities, else 0
    std::vector<size_t> block_offset;          // start of step k's block in `sensitivity`
    std::vector<double> sensitivity;           // blocks n x (zeta_columns + k m), k = 0..K
    Eigen::MatrixXd dfdx, dfdu;                // Jacobian scratch (A_k, B_k for RK4)
    Eigen::VectorXd xdot;                      // dynamics scratch
    // RK4 scratch: stages, their points, and their derivatives.
    Eigen::MatrixXd stage_k, stage_x;          // n x 4
    Eigen::MatrixXd jx, ju, dkdx, dkdu, sum_x, sum_u, a_in;
  };
  void ComputeVehicle(int i, const double* zeta, const double* controls);
  // One RK4 step of vehicle i from z with u: writes z(k+1) to next and, when `jacobians`,
  // A_k to v.dfdx and B_k to v.dfdu.
  void Rk4Step(Vehicle& v, const VehicleModel& model, const double* z, const double* u,
               double* next, bool jacobians);

  const Fleet* fleet_;
  TimeGrid grid_;
  RolloutOptions options_;
  int sensitivity_steps_ = 0;
  std::vector<Vehicle> vehicles_;
};

}  // namespace fleetrhc

#endif  // FLEETRHC_DISCRETIZATION_ROLLOUT_H_
