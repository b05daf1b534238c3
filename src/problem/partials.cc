#include <algorithm>
#include <cmath>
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

namespace {
// g[0 .. k m) += value * row `index` of dz_i(k)/du_i(0..k-1), for one state partial at step
// k >= 1: the chain rule through the rollout's sensitivities. `caller` names the function in
// the messages of the checks.
void AccumulateStatePartial(const FleetTrajectory& trajectory, const Partials::Entry& e,
                            const char* caller, double* g) {
  if (!trajectory.options().control_sensitivities) {
    throw std::logic_error(std::string(caller) + ": the rollout has no control sensitivities "
                           "(RolloutOptions.control_sensitivities = false)");
  }
  if (e.step > trajectory.sensitivity_steps()) {
    throw std::logic_error(std::string(caller) + ": a partial at step " +
                           std::to_string(e.step) + " needs sensitivities beyond step " +
                           std::to_string(trajectory.sensitivity_steps()));
  }
  const Fleet& fleet = trajectory.fleet();
  const int n = fleet.state_dim(e.vehicle);
  const int columns = e.step * fleet.input_dim(e.vehicle);
  const double* s = trajectory.ControlSensitivityData(e.vehicle, e.step) + e.index;
  for (int c = 0; c < columns; ++c) g[c] += e.value * s[c * n];
}
}  // namespace

void ChainRule(const FleetTrajectory& trajectory, const Partials& partials,
               Eigen::Ref<Eigen::VectorXd> grad) {
  const Fleet& fleet = trajectory.fleet();
  const int N = trajectory.steps();
  grad.setZero();
  for (const Partials::Entry& e : partials.state()) {
    if (e.step == 0) continue;  // z(0) = zeta does not depend on the controls
    AccumulateStatePartial(trajectory, e, "ChainRule",
                           grad.data() + fleet.control_offset(e.vehicle, N));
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

GradientSupport SupportOf(const FleetFunction& f, const Fleet& fleet, int steps) {
  std::vector<int> vehicles = f.Vehicles();
  if (vehicles.empty()) {
    for (int i = 0; i < fleet.size(); ++i) vehicles.push_back(i);
  }
  std::sort(vehicles.begin(), vehicles.end());
  // Costs may read controls directly at any step.
  const int last = f.Vehicles().empty() || f.ReadsControls() ? steps
                                                              : std::min(steps, f.LastStateStep());
  GradientSupport support;
  for (int v : vehicles) {
    support.blocks.emplace_back(v, last);
    support.size += last * fleet.input_dim(v);
  }
  return support;
}

std::vector<int> SupportIndices(const GradientSupport& support, const Fleet& fleet, int steps) {
  std::vector<int> indices;
  indices.reserve(support.size);
  for (const auto& [v, s] : support.blocks) {
    const int begin = fleet.control_offset(v, steps);
    for (int c = 0; c < s * fleet.input_dim(v); ++c) indices.push_back(begin + c);
  }
  return indices;
}

void ChainRuleOnSupport(const FleetTrajectory& trajectory, const Partials& partials,
                        const GradientSupport& support, double* values) {
  const Fleet& fleet = trajectory.fleet();
  std::fill(values, values + support.size, 0.0);
  auto block_offset = [&](int vehicle, int needed_steps) {
    int offset = 0;
    for (const auto& [v, s] : support.blocks) {
      if (v == vehicle) {
        if (needed_steps > s) break;
        return offset;
      }
      offset += s * fleet.input_dim(v);
    }
    throw std::logic_error("ChainRuleOnSupport: a partial of vehicle " + std::to_string(vehicle) +
                           " at step " + std::to_string(needed_steps) +
                           " lies outside the support");
  };
  for (const Partials::Entry& e : partials.state()) {
    if (e.step == 0) continue;
    AccumulateStatePartial(trajectory, e, "ChainRuleOnSupport",
                           values + block_offset(e.vehicle, e.step));
  }
  for (const Partials::Entry& e : partials.control()) {
    values[block_offset(e.vehicle, e.step + 1) + e.step * fleet.input_dim(e.vehicle) + e.index] +=
        e.value;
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
    if (std::isnan(best_value)) break;  // a NaN piece makes the extremum NaN
    if (std::isnan(v) || (type_ == Type::kMax ? v > best_value : v < best_value)) {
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
