// The joining scenario's problem (Sect. 5 with cost (55)) shared by the rhc tests: three
// drones on the 100 m circle and a fourth at `joiner_x` on the x axis, flying east.
#ifndef FLEETRHC_TESTS_RHC_FORMATION_H_
#define FLEETRHC_TESTS_RHC_FORMATION_H_

#include "fleetrhc/problem/fleet_problem.h"
#include "test_util.h"

namespace fleetrhc::test {

inline ProblemSpec FormationSpec() {
  ProblemSpec spec = PaperSafetySpec(26.0, SeparationKind::kContinuous);
  spec.cost.type = CostType::kFormation;
  spec.cost.radius = 100.0;
  return spec;
}

// -190 m: outside S (an obstacle until it joins); -120 m: inside S.
inline Eigen::VectorXd FourDrones(double joiner_x) {
  Eigen::VectorXd zeta(16);
  zeta << UnicycleState(0.0, 100.0, 14.0, 3.14), UnicycleState(-86.6, -50.0, 14.0, -1.05),
      UnicycleState(86.6, -50.0, 14.0, 1.05), UnicycleState(joiner_x, 10.0, 15.0, 0.0);
  return zeta;
}

}  // namespace fleetrhc::test

#endif  // FLEETRHC_TESTS_RHC_FORMATION_H_
