// The time grid of Sect. 4: horizon T split into N steps of sigma = T / N (31)-(32), and the
// sampling time Delta = N_Delta * sigma.
#ifndef FLEETRHC_DISCRETIZATION_TIME_GRID_H_
#define FLEETRHC_DISCRETIZATION_TIME_GRID_H_

#include <string>

namespace fleetrhc {

// How a step z(k) -> z(k+1) of the rollout integrates the dynamics over sigma:
//   kEuler: z + sigma h(z, u), the paper's (37);
//   kRk4:   the classic 4-stage Runge-Kutta step, which matches the continuous plant to
//           O(sigma^5) per step, so a controller's predictions (and a separation certified
//           on them) hold for the vehicle itself rather than for its Euler model.
enum class Integrator { kEuler, kRk4 };
std::string ToString(Integrator integrator);                     // "euler" | "rk4"
bool FromString(const std::string& name, Integrator* integrator);

class TimeGrid {
 public:
  // Validates and builds the grid; on failure returns false and sets *error to a message
  // naming the quantity (horizon, steps, sample_time) and what was expected.
  static bool Create(double horizon, int steps, double sample_time, TimeGrid* grid,
                     std::string* error);
  // Throws std::invalid_argument with the Create() message on failure.
  TimeGrid(double horizon, int steps, double sample_time);

  double horizon() const { return horizon_; }          // T, s
  int steps() const { return steps_; }                 // N
  double step() const { return step_; }                // sigma = T / N, s
  double sample_time() const { return sample_time_; }  // Delta, s
  int sample_steps() const { return sample_steps_; }   // N_Delta = Delta / sigma
  Integrator integrator() const { return integrator_; }
  void set_integrator(Integrator integrator) { integrator_ = integrator; }

 private:
  TimeGrid() = default;
  double horizon_ = 0.0;
  int steps_ = 0;
  double step_ = 0.0;
  double sample_time_ = 0.0;
  int sample_steps_ = 0;
  Integrator integrator_ = Integrator::kEuler;
};

}  // namespace fleetrhc

#endif  // FLEETRHC_DISCRETIZATION_TIME_GRID_H_
