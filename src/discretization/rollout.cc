#include "fleetrhc/discretization/rollout.h"

#include <stdexcept>
#include <string>

namespace fleetrhc {

FleetTrajectory::FleetTrajectory(const Fleet& fleet, const TimeGrid& grid,
                                 const RolloutOptions& options)
    : fleet_(&fleet), grid_(grid), options_(options) {
  const int N = grid_.steps();
  sensitivity_steps_ = options_.sensitivity_steps < 0 ? N : options_.sensitivity_steps;
  if (sensitivity_steps_ > N) {
    throw std::invalid_argument("rollout: sensitivity_steps = " +
                                std::to_string(options_.sensitivity_steps) +
                                " exceeds the number of steps N = " + std::to_string(N));
  }
  const bool any_sensitivity =
      options_.control_sensitivities || options_.initial_state_sensitivities;
  vehicles_.resize(fleet.size());
  for (int i = 0; i < fleet.size(); ++i) {
    Vehicle& v = vehicles_[i];
    v.n = fleet.state_dim(i);
    v.m = fleet.input_dim(i);
    v.position = fleet.position_indices(i);
    v.pattern = fleet.model(i).StateJacobianPattern();
    v.states.assign(static_cast<size_t>(N + 1) * v.n, 0.0);
    v.controls.assign(static_cast<size_t>(N) * v.m, 0.0);
    v.zeta_columns = options_.initial_state_sensitivities ? v.n : 0;
    const int control_m = options_.control_sensitivities ? v.m : 0;
    size_t offset = 0;
    if (any_sensitivity) {
      for (int k = 0; k <= sensitivity_steps_; ++k) {
        v.block_offset.push_back(offset);
        offset += static_cast<size_t>(v.n) * (v.zeta_columns + k * control_m);
      }
    }
    v.sensitivity.assign(offset, 0.0);
    v.dfdx.setZero(v.n, v.n);
    v.dfdu.setZero(v.n, v.m);
    v.xdot.setZero(v.n);
    if (grid_.integrator() == Integrator::kRk4) {
      v.stage_k.setZero(v.n, 4);
      v.stage_x.setZero(v.n, 4);
      v.jx.setZero(v.n, v.n);
      v.ju.setZero(v.n, v.m);
      v.dkdx.setZero(v.n, v.n);
      v.dkdu.setZero(v.n, v.m);
      v.sum_x.setZero(v.n, v.n);
      v.sum_u.setZero(v.n, v.m);
      v.a_in.setZero(v.n, v.n);
      // A_k = dF/dz is dense in general.
      v.pattern.clear();
      for (int s = 0; s < v.n; ++s) {
        for (int r = 0; r < v.n; ++r) v.pattern.emplace_back(r, s);
      }
    }
  }
}

void FleetTrajectory::Rk4Step(Vehicle& v, const VehicleModel& model, const double* z,
                              const double* u_data, double* next, bool jacobians) {
  const int n = v.n;
  const double sigma = grid_.step();
  const Eigen::Map<const Eigen::VectorXd> x(z, n), u(u_data, v.m);
  constexpr double kStageShift[4] = {0.0, 0.5, 0.5, 1.0};
  constexpr double kWeight[4] = {1.0, 2.0, 2.0, 1.0};
  if (jacobians) {
    v.sum_x.setZero();
    v.sum_u.setZero();
  }
  for (int s = 0; s < 4; ++s) {
    // x_s = x + c_s sigma k_{s-1}; k_s = h(x_s, u).
    if (s == 0) {
      v.stage_x.col(0) = x;
    } else {
      v.stage_x.col(s) = x + kStageShift[s] * sigma * v.stage_k.col(s - 1);
    }
    model.Dynamics(v.stage_x.col(s), u, v.xdot);
    v.stage_k.col(s) = v.xdot;
    if (!jacobians) continue;
    model.Jacobians(v.stage_x.col(s), u, v.jx, v.ju);
    // dk_s/dx = J_x (I + c_s sigma dk_{s-1}/dx); dk_s/du = J_x c_s sigma dk_{s-1}/du + J_u.
    if (s == 0) {
      v.dkdx = v.jx;
      v.dkdu = v.ju;
    } else {
      const double c = kStageShift[s] * sigma;
      v.a_in = c * v.dkdx;
      v.a_in.diagonal().array() += 1.0;
      v.dkdx.noalias() = v.jx * v.a_in;
      v.ju.noalias() += c * (v.jx * v.dkdu);
      v.dkdu = v.ju;
    }
    v.sum_x += kWeight[s] * v.dkdx;
    v.sum_u += kWeight[s] * v.dkdu;
  }
  for (int r = 0; r < n; ++r) {
    next[r] = x(r) + sigma / 6.0 *
                         (v.stage_k(r, 0) + 2.0 * v.stage_k(r, 1) + 2.0 * v.stage_k(r, 2) +
                          v.stage_k(r, 3));
  }
  if (jacobians) {
    // A_k - I and B_k, stored where the Euler path keeps sigma dh/dx and sigma dh/du.
    v.dfdx = (sigma / 6.0) * v.sum_x;
    v.dfdu = (sigma / 6.0) * v.sum_u;
  }
}

void FleetTrajectory::Compute(const ConstVectorRef& zeta, const ConstVectorRef& controls) {
  const int N = grid_.steps();
  if (zeta.size() != fleet_->total_state_dim()) {
    throw std::invalid_argument("rollout: initial state has " + std::to_string(zeta.size()) +
                                " entries: expected " +
                                std::to_string(fleet_->total_state_dim()));
  }
  if (controls.size() != fleet_->total_control_dim(N)) {
    throw std::invalid_argument("rollout: controls have " + std::to_string(controls.size()) +
                                " entries: expected " +
                                std::to_string(fleet_->total_control_dim(N)));
  }
  for (int i = 0; i < fleet_->size(); ++i) {
    ComputeVehicle(i, zeta.data() + fleet_->state_offset(i),
                   controls.data() + fleet_->control_offset(i, N));
  }
}

void FleetTrajectory::ComputeVehicle(int i, const double* zeta, const double* controls) {
  Vehicle& v = vehicles_[i];
  const VehicleModel& model = fleet_->model(i);
  const int N = grid_.steps();
  const int n = v.n, m = v.m;
  const double sigma = grid_.step();
  const bool sensitivities = !v.block_offset.empty();
  const int control_m = options_.control_sensitivities ? m : 0;

  std::copy(zeta, zeta + n, v.states.begin());
  std::copy(controls, controls + static_cast<size_t>(N) * m, v.controls.begin());
  if (sensitivities && v.zeta_columns > 0) {
    double* block0 = v.sensitivity.data();  // dz(0)/dzeta = I
    for (int c = 0; c < n; ++c) {
      for (int r = 0; r < n; ++r) block0[c * n + r] = (r == c) ? 1.0 : 0.0;
    }
  }

  const bool rk4 = grid_.integrator() == Integrator::kRk4;
  // dfdx/dfdu hold dh/dx, dh/du (Euler: A_k = I + sigma dh/dx, B_k = sigma dh/du) or, for
  // RK4, A_k - I and B_k themselves; one propagation serves both.
  const double scale = rk4 ? 1.0 : sigma;
  for (int k = 0; k < N; ++k) {
    Eigen::Map<const Eigen::VectorXd> z(v.states.data() + k * n, n);
    Eigen::Map<const Eigen::VectorXd> u(v.controls.data() + k * m, m);
    double* next = v.states.data() + (k + 1) * n;
    const bool jacobians = sensitivities && k < sensitivity_steps_;
    if (rk4) {
      Rk4Step(v, model, z.data(), u.data(), next, jacobians);
    } else {
      model.Dynamics(z, u, v.xdot);
      for (int r = 0; r < n; ++r) next[r] = z(r) + sigma * v.xdot(r);  // (37)
    }

    if (!jacobians) continue;
    if (!rk4) model.Jacobians(z, u, v.dfdx, v.dfdu);
    const double* in = v.sensitivity.data() + v.block_offset[k];
    double* out = v.sensitivity.data() + v.block_offset[k + 1];
    const int columns = v.zeta_columns + k * control_m;
    // out = A_k in, with A_k = I + sigma dh/dx applied through its nonzeros only: copy the
    // block, then one strided pass over the columns per nonzero (r, s): row r += a row s.
    // (Measured: 2.5x fewer instructions than a column-by-column loop over the nonzeros.)
    std::copy(in, in + static_cast<size_t>(columns) * n, out);
    for (const auto& [r, s] : v.pattern) {
      const double a = scale * v.dfdx(r, s);
      if (a == 0.0) continue;
      double* out_r = out + r;
      const double* in_s = in + s;
      for (int c = 0; c < columns; ++c) out_r[c * n] += a * in_s[c * n];
    }
    // New columns dz(k+1)/du(k) = B_k.
    if (control_m > 0) {
      double* out_new = out + columns * n;
      for (int c = 0; c < m; ++c) {
        for (int r = 0; r < n; ++r) out_new[c * n + r] = scale * v.dfdu(r, c);
      }
    }
  }
}

Eigen::Map<const Eigen::MatrixXd> FleetTrajectory::ControlSensitivity(int vehicle, int k) const {
  const Vehicle& v = vehicles_[vehicle];
  if (!options_.control_sensitivities || k > sensitivity_steps_) {
    throw std::logic_error("rollout: control sensitivities at step " + std::to_string(k) +
                           " were not computed");
  }
  return Eigen::Map<const Eigen::MatrixXd>(ControlSensitivityData(vehicle, k), v.n, k * v.m);
}

Eigen::Map<const Eigen::MatrixXd> FleetTrajectory::InitialStateSensitivity(int vehicle,
                                                                           int k) const {
  const Vehicle& v = vehicles_[vehicle];
  if (v.zeta_columns == 0 || k > sensitivity_steps_) {
    throw std::logic_error("rollout: initial-state sensitivities at step " + std::to_string(k) +
                           " were not computed");
  }
  return Eigen::Map<const Eigen::MatrixXd>(v.sensitivity.data() + v.block_offset[k], v.n, v.n);
}

}  // namespace fleetrhc
