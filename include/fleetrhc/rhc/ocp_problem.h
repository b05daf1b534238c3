// Optimal Control Problem 2.1 (14)-(18) for the vehicles the controller commands, as a
// constrained min-max problem for the solvers of `optimization`: the fleet's min-max problem
// (safety/fleet_minimax.h, which states both objectives) with the commanded vehicles'
// controls as variables and every other vehicle an obstacle on its predicted controls. The
// cost charges the commanded vehicles only, times the scale s (the controller sets s so that
// the solver starts near |f| = 1: (55) is ~1e8 m^4 per vehicle and second 100 m off the
// circle). The reachability filter is on by default.
#ifndef FLEETRHC_RHC_OCP_PROBLEM_H_
#define FLEETRHC_RHC_OCP_PROBLEM_H_

#include <vector>

#include "fleetrhc/safety/fleet_minimax.h"

namespace fleetrhc {

class OcpProblem : public FleetMinimaxWorkspace {
 public:
  // `fleet` must outlive the problem. `commanded`: fleet indices, ascending, at least one.
  // `margin` (m, >= 0) tightens (16) and (17) in the solver's constraints to rho_min + margin
  // and r + margin (Check() keeps the nominal values): room for what the model does not see.
  OcpProblem(const Fleet& fleet, const TimeGrid& grid, const ProblemSpec& spec,
             std::vector<int> commanded, OcpObjective objective, double margin = 0.0)
      : FleetMinimaxWorkspace(FleetMinimax::Create(fleet, grid, spec, std::move(commanded),
                                                   objective, margin),
                              /*pair_filter=*/true) {}
};

}  // namespace fleetrhc

#endif  // FLEETRHC_RHC_OCP_PROBLEM_H_
