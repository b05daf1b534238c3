#include "fleetrhc/safety/phi3_problem.h"

#include <algorithm>
#include <numeric>

namespace fleetrhc {

namespace {
RolloutOptions ValuesOnly() {
  RolloutOptions o;
  o.control_sensitivities = false;
  return o;
}
}  // namespace

Phi3Problem::Phi3Problem(const Fleet& fleet, const TimeGrid& grid, const ProblemSpec& spec)
    : fleet_(&fleet),
      grid_(grid),
      spec_(spec),
      functions_(BuildProblemFunctions(fleet, grid, spec, 1)),
      num_variables_(fleet.total_control_dim(grid.steps())),
      zeta_(Eigen::VectorXd::Zero(fleet.total_state_dim())),
      values_(fleet, grid, ValuesOnly()),
      sensitivities_(fleet, grid),
      last_(&values_) {}

void Phi3Problem::SetInitialState(const Eigen::VectorXd& zeta) {
  if (zeta.size() != fleet_->total_state_dim()) {
    throw std::invalid_argument("Phi3Problem: initial state has " + std::to_string(zeta.size()) +
                                " entries, expected " +
                                std::to_string(fleet_->total_state_dim()));
  }
  zeta_ = zeta;
}

void Phi3Problem::Bounds(Eigen::VectorXd* lower, Eigen::VectorXd* upper) const {
  fleet_->ControlBounds(grid_.steps(), lower, upper);
}

bool Phi3Problem::Evaluate(const Eigen::VectorXd& x, bool with_gradients, Eigen::VectorXd* f,
                           Eigen::VectorXd* g) {
  FleetTrajectory& t = with_gradients ? sensitivities_ : values_;
  t.Compute(zeta_, x);
  last_ = &t;
  for (int j = 0; j < NumObjectives(); ++j) {
    (*f)(j) = -functions_.separations[j]->Evaluate(t, nullptr);  // (45): max of -d^2
  }
  for (int k = 0; k < NumConstraints(); ++k) {
    (*g)(k) = functions_.constraints[k]->Evaluate(t, nullptr);
  }
  return f->allFinite() && g->allFinite();
}

void Phi3Problem::ObjectiveGradient(int j, Eigen::Ref<Eigen::VectorXd> grad) {
  EvaluateWithGradient(*functions_.separations[j], sensitivities_, &partials_, grad);
  grad = -grad;
}

void Phi3Problem::ConstraintGradient(int k, Eigen::Ref<Eigen::VectorXd> grad) {
  EvaluateWithGradient(*functions_.constraints[k], sensitivities_, &partials_, grad);
}

void Phi3Problem::Support(const FleetFunction& f, std::vector<int>* indices) const {
  indices->clear();
  const int N = grid_.steps();
  std::vector<int> vehicles = f.Vehicles();
  if (vehicles.empty()) {
    vehicles.resize(fleet_->size());
    std::iota(vehicles.begin(), vehicles.end(), 0);
  }
  std::sort(vehicles.begin(), vehicles.end());
  // z_i(k) depends on u_i(0..k-1) only.
  const int steps = std::min(N, f.LastStateStep());
  for (int i : vehicles) {
    const int begin = fleet_->control_offset(i, N);
    for (int c = 0; c < steps * fleet_->input_dim(i); ++c) indices->push_back(begin + c);
  }
}

void Phi3Problem::ObjectiveSupport(int j, std::vector<int>* indices) const {
  Support(*functions_.separations[j], indices);
}

void Phi3Problem::ConstraintSupport(int k, std::vector<int>* indices) const {
  Support(*functions_.constraints[k], indices);
}

}  // namespace fleetrhc
