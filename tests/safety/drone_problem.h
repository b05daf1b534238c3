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
#include "test_util.h"

namespace fleetrhc {

// The paper's drones on a grid of `steps` steps of 0.2 s (Delta = T).
struct DroneProblem {
  explicit DroneProblem(int vehicles, int steps = 35, double r = 23.0,
                 SeparationKind kind = SeparationKind::kGrid)
      : fleet(std::vector<std::shared_ptr<const VehicleModel>>(
            vehicles, std::make_shared<UnicycleModel>())),
        grid(0.2 * steps, steps, 0.2 * steps),
        spec(test::PaperSafetySpec(r, kind)) {}
  Fleet fleet;
  TimeGrid grid;
  ProblemSpec spec;
};

// `vehicles` of the paper's drones in a uniform wind (ambient velocity, m/s).
inline Fleet WindyDrones(int vehicles, const Eigen::Vector2d& wind) {
  UnicycleParams windy;
  windy.ambient = wind;
  return Fleet(std::vector<std::shared_ptr<const VehicleModel>>(
      vehicles, std::make_shared<UnicycleModel>(windy)));
}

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
