#include "fleetrhc/safety/phi3_problem.h"

#include <stdexcept>

namespace fleetrhc {

std::shared_ptr<const FleetMinimax> Phi3Problem::Describe(const Fleet& fleet,
                                                          const TimeGrid& grid,
                                                          const ProblemSpec& spec) {
  return FleetMinimax::Create(fleet, grid, spec, FleetMinimax::EveryVehicle(fleet),
                              OcpObjective::kMaxSeparation);
}

Phi3Problem::Phi3Problem(const Fleet& fleet, const TimeGrid& grid, const ProblemSpec& spec)
    : Phi3Problem(Describe(fleet, grid, spec)) {}

Phi3Problem::Phi3Problem(std::shared_ptr<const FleetMinimax> problem)
    : FleetMinimaxWorkspace(std::move(problem), /*pair_filter=*/false) {
  if (objective() != OcpObjective::kMaxSeparation ||
      commanded().size() != static_cast<size_t>(fleet().size())) {
    throw std::invalid_argument(
        "Phi3Problem: the problem must be kMaxSeparation with every vehicle commanded");
  }
}

Phi3Descriptions::Phi3Descriptions(const Fleet& fleet, const TimeGrid& grid,
                                   const ProblemSpec& spec)
    : fleet_(&fleet), grid_(grid), spec_(spec) {}

std::shared_ptr<const FleetMinimax> Phi3Descriptions::At(double r) {
  const std::lock_guard<std::mutex> lock(mutex_);
  std::shared_ptr<const FleetMinimax>& problem = at_r_[r];
  if (problem == nullptr) {
    ProblemSpec at_r = spec_;
    at_r.safety.r = r;
    problem = Phi3Problem::Describe(*fleet_, grid_, at_r);
  }
  return problem;
}

}  // namespace fleetrhc
