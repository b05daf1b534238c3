// The plant: the vehicles' continuous dynamics (1) integrated accurately (classic RK4 at a
// step well below sigma), not the controller's forward-Euler model (37), so the model
// mismatch shows; plus seeded disturbances (a constant wind and gusts, both added to the
// velocity of the position, and measurement noise). And the safety monitor, which measures
// the true separation of the plant's trajectory, between samples too.
#ifndef FLEETRHC_RHC_PLANT_H_
#define FLEETRHC_RHC_PLANT_H_

#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "fleetrhc/discretization/fleet.h"

namespace fleetrhc {

struct Disturbances {
  Eigen::VectorXd wind;          // m/s, size d; empty or zero: none
  double gust_std = 0.0;         // m/s per axis, of a gust redrawn every gust_period
  double gust_period = 2.0;      // s
  double position_noise_std = 0.0;  // m per axis, on every measured position
  // Per state entry, on the other measured entries (size n of each model; empty: none).
  Eigen::VectorXd state_noise_std;
  // Bounded disturbances (the robust certificate's model, DisturbanceBound): each vehicle's
  // own gust, uniform in the disk (ball) of radius gust_max and redrawn every gust_period,
  // and each measured position's error, uniform in the disk of radius position_noise_max.
  double gust_max = 0.0;            // m/s
  double position_noise_max = 0.0;  // m
  uint64_t seed = 1;
  bool Validate(int position_dim, std::string* error) const;
};

class Plant {
 public:
  // `fleet` must outlive the plant. `substeps` RK4 steps per control interval sigma.
  Plant(const Fleet& fleet, const Eigen::VectorXd& initial_state, double sigma, int substeps,
        const Disturbances& disturbances);

  // Integrates over one control interval [t, t + sigma) with the stacked inputs `inputs`
  // (u_1, ..., u_Nv, held constant), calling observe(time, state) after every substep.
  void Advance(const Eigen::VectorXd& inputs,
               const std::function<void(double, const Eigen::VectorXd&)>& observe);
  // The measured states: the true states plus the seeded noise of this sampling time.
  Eigen::VectorXd Measure() const;

  const Eigen::VectorXd& state() const { return state_; }
  double time() const { return time_; }
  // The disturbance velocity added to every position at time t (wind + gust).
  Eigen::VectorXd WindAt(double t) const;
  // Vehicle i's own bounded gust at time t (size d; zero without gust_max).
  Eigen::VectorXd GustAt(double t, int i) const;

 private:
  // `winds`: the disturbance velocity of each vehicle (column i).
  void Derivative(const Eigen::VectorXd& x, const Eigen::VectorXd& u, const Eigen::MatrixXd& winds,
                  Eigen::VectorXd* xdot) const;

  const Fleet* fleet_;
  Eigen::VectorXd state_;
  double sigma_;
  int substeps_;
  Disturbances disturbances_;
  double time_ = 0.0;
  int64_t intervals_ = 0;  // control intervals so far (time_ = intervals_ * sigma, exactly)
};

// The minimum pairwise distance of the plant's trajectory, over the straight segments
// between consecutive observations (RK4 substeps: the chord error is ~v h^2 / 8R, below a
// millimetre for the paper's drones), and the violations of rho_min.
class SafetyMonitor {
 public:
  SafetyMonitor(const Fleet& fleet, double rho_min);
  // Observes every vehicle's position at time t; `members[i]` tells whether vehicle i is
  // under the controller at this time (the members-only minimum is tracked too).
  void Observe(double t, const Eigen::VectorXd& state, const std::vector<bool>& members);

  struct Violation {
    int vehicle_i = -1, vehicle_j = -1;
    double start = 0.0, end = 0.0;  // s: entering and leaving the rho_min disc
    double min_distance = 0.0;      // m
  };
  double min_distance() const { return min_distance_; }  // m, all pairs
  double min_distance_members() const { return min_distance_members_; }
  int min_pair_i() const { return min_i_; }
  int min_pair_j() const { return min_j_; }
  double min_time() const { return min_time_; }
  const std::vector<Violation>& violations() const { return violations_; }

 private:
  const Fleet* fleet_;
  double rho_min_;
  bool first_ = true;
  double last_time_ = 0.0;
  std::vector<Eigen::VectorXd> last_positions_;
  std::vector<bool> last_members_;
  std::vector<int> open_violation_;  // per pair: index into violations_, or -1
  double min_distance_ = std::numeric_limits<double>::infinity();
  double min_distance_members_ = std::numeric_limits<double>::infinity();
  int min_i_ = -1, min_j_ = -1;
  double min_time_ = 0.0;
  std::vector<Violation> violations_;
};

}  // namespace fleetrhc

#endif  // FLEETRHC_RHC_PLANT_H_
