#include <algorithm>
#include <set>
#include <stdexcept>

#include "fleetrhc/problem/fleet_function.h"

namespace fleetrhc {

std::string FleetFunction::Name() const {
  std::string name = Kind();
  const std::vector<int> vehicles = Vehicles();
  if (!vehicles.empty()) {
    name += "[";
    for (size_t i = 0; i < vehicles.size(); ++i) {
      if (i > 0) name += ",";
      name += std::to_string(vehicles[i]);
    }
    name += "]";
  }
  if (Step() >= 0) name += "@" + std::to_string(Step());
  return name;
}

void ChainRule(const FleetTrajectory& trajectory, const Partials& partials,
               Eigen::Ref<Eigen::VectorXd> grad) {
  const Fleet& fleet = trajectory.fleet();
  const int N = trajectory.steps();
  grad.setZero();
  for (const Partials::Entry& e : partials.state()) {
    if (e.step == 0) continue;  // z(0) = zeta does not depend on the controls
    if (!trajectory.options().control_sensitivities) {
      throw std::logic_error("ChainRule: the rollout has no control sensitivities "
                             "(RolloutOptions.control_sensitivities = false)");
    }
    if (e.step > trajectory.sensitivity_steps()) {
      throw std::logic_error("ChainRule: a partial at step " + std::to_string(e.step) +
                             " needs sensitivities beyond step " +
                             std::to_string(trajectory.sensitivity_steps()));
    }
    const int n = fleet.state_dim(e.vehicle);
    const int columns = e.step * fleet.input_dim(e.vehicle);
    const double* s = trajectory.ControlSensitivityData(e.vehicle, e.step) + e.index;
    double* g = grad.data() + fleet.control_offset(e.vehicle, N);
    for (int c = 0; c < columns; ++c) g[c] += e.value * s[c * n];  // row `index` of dz/du
  }
  for (const Partials::Entry& e : partials.control()) {
    grad(fleet.control_offset(e.vehicle, N) + e.step * fleet.input_dim(e.vehicle) + e.index) +=
        e.value;
  }
}

void ChainRuleInitialState(const FleetTrajectory& trajectory, const Partials& partials,
                           Eigen::Ref<Eigen::VectorXd> grad) {
  const Fleet& fleet = trajectory.fleet();
  grad.setZero();
  for (const Partials::Entry& e : partials.state()) {
    const auto phi = trajectory.InitialStateSensitivity(e.vehicle, e.step);
    grad.segment(fleet.state_offset(e.vehicle), fleet.state_dim(e.vehicle)) +=
        e.value * phi.row(e.index).transpose();
  }
}

double EvaluateWithGradient(const FleetFunction& f, const FleetTrajectory& trajectory,
                            Partials* scratch, Eigen::Ref<Eigen::VectorXd> grad) {
  scratch->Clear();
  const double value = f.Evaluate(trajectory, scratch);
  ChainRule(trajectory, *scratch, grad);
  return value;
}

ExtremumFunction::ExtremumFunction(Type type, std::string kind, FunctionList pieces)
    : type_(type), kind_(std::move(kind)), pieces_(std::move(pieces)) {
  if (pieces_.empty()) throw std::invalid_argument(kind_ + ": expected at least one piece");
}

std::vector<int> ExtremumFunction::Vehicles() const {
  std::set<int> all;
  for (const auto& p : pieces_) {
    for (int v : p->Vehicles()) all.insert(v);
  }
  return {all.begin(), all.end()};
}

int ExtremumFunction::LastStateStep() const {
  int last = 0;
  for (const auto& p : pieces_) last = std::max(last, p->LastStateStep());
  return last;
}

int ExtremumFunction::ArgExtremum(const FleetTrajectory& trajectory) const {
  int best = 0;
  double best_value = pieces_[0]->Evaluate(trajectory, nullptr);
  for (size_t i = 1; i < pieces_.size(); ++i) {
    const double v = pieces_[i]->Evaluate(trajectory, nullptr);
    if (type_ == Type::kMax ? v > best_value : v < best_value) {
      best = static_cast<int>(i);
      best_value = v;
    }
  }
  return best;
}

double ExtremumFunction::Evaluate(const FleetTrajectory& trajectory, Partials* partials) const {
  return pieces_[ArgExtremum(trajectory)]->Evaluate(trajectory, partials);
}

}  // namespace fleetrhc
