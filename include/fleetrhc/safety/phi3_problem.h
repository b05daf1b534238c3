// phi3(r, zeta) (42) as the constrained min-max problem (45):
//
//   phi3 = - min_u max_{i<j, k} -d^2_ij(k)   s.t.  (17), (18)/(50), (53)-(54), [(38)],  u in U,
//
// with the separation pieces of the config (grid points (39) or the continuous segments):
// the fleet's min-max problem (fleet_minimax.h) with every vehicle commanded, the same
// problem OCP 2.1's max-separation objective solves for a subset. Values come from one
// rollout per point; gradients from the rollout's sensitivities, only for the pieces the
// solver asks for. The solver's variables are the stacked controls themselves.
#ifndef FLEETRHC_SAFETY_PHI3_PROBLEM_H_
#define FLEETRHC_SAFETY_PHI3_PROBLEM_H_

#include <map>
#include <memory>
#include <mutex>

#include "fleetrhc/safety/fleet_minimax.h"

namespace fleetrhc {

class Phi3Problem : public FleetMinimaxWorkspace {
 public:
  // `fleet` must outlive the problem. spec.safety.r is the terminal separation in force.
  // Every piece is kept (the reachability filter is off; SetPairFilter turns it on).
  Phi3Problem(const Fleet& fleet, const TimeGrid& grid, const ProblemSpec& spec);
  // A workspace of `problem`, shared with other threads' Phi3Problems: kMaxSeparation with
  // every vehicle commanded (std::invalid_argument otherwise).
  explicit Phi3Problem(std::shared_ptr<const FleetMinimax> problem);

  // The description of (45) for `spec`, to share between threads.
  static std::shared_ptr<const FleetMinimax> Describe(const Fleet& fleet, const TimeGrid& grid,
                                                      const ProblemSpec& spec);
};

// The descriptions of (45) for one fleet and grid at each terminal separation r, each built
// once and shared by the phi3 solvers of every thread (each solve keeps its own workspace, a
// Phi3Problem). Thread-safe. `fleet` must outlive it.
class Phi3Descriptions {
 public:
  Phi3Descriptions(const Fleet& fleet, const TimeGrid& grid, const ProblemSpec& spec);
  // (45) with spec.safety.r = r.
  std::shared_ptr<const FleetMinimax> At(double r);
  const Fleet& fleet() const { return *fleet_; }
  const TimeGrid& grid() const { return grid_; }
  const ProblemSpec& spec() const { return spec_; }

 private:
  const Fleet* fleet_;
  TimeGrid grid_;
  ProblemSpec spec_;
  std::mutex mutex_;
  std::map<double, std::shared_ptr<const FleetMinimax>> at_r_;
};

}  // namespace fleetrhc

#endif  // FLEETRHC_SAFETY_PHI3_PROBLEM_H_
