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
      sensitivities_(fleet, grid) {
  for (const auto& f : functions_.separations) {
    objective_support_.push_back(SupportOf(*f, fleet, grid.steps()));
  }
  for (const auto& g : functions_.constraints) {
    constraint_support_.push_back(SupportOf(*g, fleet, grid.steps()));
  }
}

void Phi3Problem::SetInitialState(const Eigen::VectorXd& zeta) {
  if (zeta.size() != fleet_->total_state_dim()) {
    throw std::invalid_argument("Phi3Problem: initial state has " + std::to_string(zeta.size()) +
                                " entries, expected " +
                                std::to_string(fleet_->total_state_dim()));
  }
  zeta_ = zeta;
}

void Phi3Problem::SetControlBox(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper) {
  if (lower.size() != num_variables_ || upper.size() != num_variables_) {
    throw std::invalid_argument("Phi3Problem: control box of " + std::to_string(lower.size()) +
                                " entries, expected " + std::to_string(num_variables_));
  }
  box_lower_ = lower;
  box_upper_ = upper;
}

void Phi3Problem::Bounds(Eigen::VectorXd* lower, Eigen::VectorXd* upper) const {
  if (box_lower_.size() == num_variables_) {
    *lower = box_lower_;
    *upper = box_upper_;
    return;
  }
  fleet_->ControlBounds(grid_.steps(), lower, upper);
}

bool Phi3Problem::Evaluate(const Eigen::VectorXd& x, bool with_gradients, Eigen::VectorXd* f,
                           Eigen::VectorXd* g) {
  FleetTrajectory& t = with_gradients ? sensitivities_ : values_;
  t.Compute(zeta_, x);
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

void Phi3Problem::ObjectiveGradientOnSupport(int j, double* values) {
  partials_.Clear();
  functions_.separations[j]->Evaluate(sensitivities_, &partials_);
  const GradientSupport& support = objective_support_[j];
  ChainRuleOnSupport(sensitivities_, partials_, support, values);
  for (int t = 0; t < support.size; ++t) values[t] = -values[t];
}

void Phi3Problem::ConstraintGradientOnSupport(int k, double* values) {
  partials_.Clear();
  functions_.constraints[k]->Evaluate(sensitivities_, &partials_);
  ChainRuleOnSupport(sensitivities_, partials_, constraint_support_[k], values);
}

Eigen::VectorXd Phi3Problem::InitialStateGradient(const Eigen::VectorXd& x,
                                                  const Eigen::VectorXd& objective_multipliers,
                                                  const Eigen::VectorXd& constraint_multipliers) {
  if (zeta_sensitivities_ == nullptr) {
    RolloutOptions options;
    options.control_sensitivities = false;
    options.initial_state_sensitivities = true;
    zeta_sensitivities_ = std::make_unique<FleetTrajectory>(*fleet_, grid_, options);
  }
  // Without weight on the objective the multipliers do not describe phi3's sensitivity.
  if (!(objective_multipliers.sum() > 0.0)) return Eigen::VectorXd();
  FleetTrajectory& t = *zeta_sensitivities_;
  t.Compute(zeta_, x);
  Eigen::VectorXd gradient = Eigen::VectorXd::Zero(fleet_->total_state_dim());
  Eigen::VectorXd piece(fleet_->total_state_dim());
  auto add = [&](const FleetFunction& function, double weight) {
    if (weight == 0.0) return;
    partials_.Clear();
    function.Evaluate(t, &partials_);
    ChainRuleInitialState(t, partials_, piece);
    gradient += weight * piece;
  };
  for (int j = 0; j < objective_multipliers.size() && j < NumObjectives(); ++j) {
    add(*functions_.separations[j], objective_multipliers(j));
  }
  for (int k = 0; k < constraint_multipliers.size() && k < NumConstraints(); ++k) {
    add(*functions_.constraints[k], -constraint_multipliers(k));
  }
  return gradient;
}

void Phi3Problem::ObjectiveSupport(int j, std::vector<int>* indices) const {
  *indices = SupportIndices(objective_support_[j], *fleet_, grid_.steps());
}

void Phi3Problem::ConstraintSupport(int k, std::vector<int>* indices) const {
  *indices = SupportIndices(constraint_support_[k], *fleet_, grid_.steps());
}

}  // namespace fleetrhc
