// The paper's drone fleet (Sect. 5) as a phi3/psi problem, for the safety-layer tests.
#ifndef FLEETRHC_TESTS_SAFETY_DRONE_PROBLEM_H_
#define FLEETRHC_TESTS_SAFETY_DRONE_PROBLEM_H_

#include <array>
#include <initializer_list>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "fleetrhc/discretization/fleet.h"
#include "fleetrhc/discretization/time_grid.h"
#include "fleetrhc/models/builtin_models.h"
#include "fleetrhc/problem/fleet_problem.h"

namespace fleetrhc {

// The paper's drones on a grid of `steps` steps of 0.2 s (Delta = T).
struct DroneProblem {
  explicit DroneProblem(int vehicles, int steps = 35, double r = 23.0,
                 SeparationKind kind = SeparationKind::kGrid)
      : fleet(std::vector<std::shared_ptr<const VehicleModel>>(
            vehicles, std::make_shared<UnicycleModel>())),
        grid(0.2 * steps, steps, 0.2 * steps) {
    spec.safety.rho_min = 4.0;
    spec.safety.r = r;
    spec.safety.separation = kind;
    spec.safety.terminal_set.center = Eigen::Vector2d::Zero();
    spec.safety.terminal_set.radius = 150.0;
  }
  Fleet fleet;
  TimeGrid grid;
  ProblemSpec spec;
};

inline Eigen::VectorXd States(std::initializer_list<std::array<double, 4>> rows) {
  Eigen::VectorXd z(4 * rows.size());
  int i = 0;
  for (const auto& r : rows) {
    for (int c = 0; c < 4; ++c) z(4 * i + c) = r[c];
    ++i;
  }
  return z;
}

}  // namespace fleetrhc

#endif  // FLEETRHC_TESTS_SAFETY_DRONE_PROBLEM_H_
