// Enclosures of one vehicle's rollout over a box of controls: for every control sequence with
// u(j) in [lower_j, upper_j], j = 0..K-1, the states z(k) of (37) (or the grid's RK4 step) lie
// in the interval vectors State(k), and their sensitivities dz(k)/du(j) in Sensitivity(k, j),
// k = 0..K. Built on the model's EncloseDynamics (interval.h), so every enclosure holds despite
// rounding. The relaxation bounds on phi3 (safety/phi3_bound.h) branch on such boxes.
//
// Sensitivities propagate like the point rollout's (rollout.h), with interval Jacobians over
// the state and input boxes: S(k+1) = A_k S(k), dz(k+1)/du(k) = B_k, where A_k and B_k enclose
// dF/dz and dF/du of the step F over the boxes.
#ifndef FLEETRHC_DISCRETIZATION_INTERVAL_ROLLOUT_H_
#define FLEETRHC_DISCRETIZATION_INTERVAL_ROLLOUT_H_

#include <vector>

#include "fleetrhc/discretization/time_grid.h"
#include "fleetrhc/models/interval.h"
#include "fleetrhc/models/vehicle_model.h"

namespace fleetrhc {

class IntervalRollout {
 public:
  // `model` must outlive the rollout; `steps` = K, the last step enclosed (1 <= K <= N).
  IntervalRollout(const VehicleModel& model, const TimeGrid& grid, int steps);

  // Encloses the rollout from the point initial state zeta (n entries) over the box
  // lower <= u <= upper (K m entries, time-major: u(j)_c at j m + c). With `sensitivities`
  // false only the states are enclosed (cheaper). False when the model cannot enclose its
  // dynamics or an enclosure stops being finite.
  bool Compute(const double* zeta, const double* lower, const double* upper, bool sensitivities);

  int steps() const { return steps_; }
  int state_dim() const { return n_; }
  int input_dim() const { return m_; }
  // z(k)_c, k = 0..K.
  const Interval& State(int k, int c) const { return states_[k * n_ + c]; }
  // dz(k)_c / du(j)_e for j < k (zero for j >= k, not stored).
  const Interval& Sensitivity(int k, int c, int j, int e) const {
    return sensitivity_[Offset(k) + c * (k * m_) + j * m_ + e];
  }

 private:
  size_t Offset(int k) const { return block_offset_[k]; }
  // One step from z(k) over the input box u: writes z(k+1) and, when `jacobians`, A (n x n)
  // and B (n x m), row-major.
  bool Step(const Interval* z, const Interval* u, Interval* next, bool jacobians);

  const VehicleModel* model_;
  double sigma_;
  Integrator integrator_;
  int steps_, n_, m_;
  std::vector<Interval> states_;        // (K + 1) x n
  std::vector<Interval> sensitivity_;   // per k: n x (k m), row-major
  std::vector<size_t> block_offset_;
  std::vector<Interval> inputs_;        // the box of u(k) being stepped
  // Step scratch: the stage points and slopes, their Jacobians and their derivatives.
  std::vector<Interval> a_, b_, xdot_, jx_, ju_, stage_x_, dk_dz_, dk_du_, sum_dz_, sum_du_,
      din_dz_, din_du_, slope_sum_, previous_slope_;
};

}  // namespace fleetrhc

#endif  // FLEETRHC_DISCRETIZATION_INTERVAL_ROLLOUT_H_
