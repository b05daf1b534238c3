#include "fleetrhc/problem/constraints.h"

#include <cmath>
#include <stdexcept>

#include "fleetrhc/problem/separation.h"

namespace fleetrhc {

double TerminalSeparationConstraint::Evaluate(const FleetTrajectory& t,
                                              Partials* partials) const {
  if (partials == nullptr) return r_ * r_ - PairDistanceSquared(i_, j_, k_).Evaluate(t, nullptr);
  const Partials::Mark mark = partials->GetMark();
  const double d2 = PairDistanceSquared(i_, j_, k_).Evaluate(t, partials);
  partials->ScaleSince(mark, -1.0);
  return r_ * r_ - d2;
}

double RegionConstraint::Evaluate(const FleetTrajectory& t, Partials* partials) const {
  const int d = t.fleet().position_dim();
  double value = 0.0;
  for (int a = 0; a < d; ++a) {
    const double diff = t.Position(i_, k_, a) - center_(a);
    value += diff * diff;
    if (partials != nullptr) {
      partials->AddState(i_, k_, t.fleet().position_indices(i_)[a], 2.0 * diff);
    }
  }
  return value - radius_ * radius_;
}

double StateBoundConstraint::Evaluate(const FleetTrajectory& t, Partials* partials) const {
  const VehicleModel& model = t.fleet().model(i_);
  const int n = model.StateDim();
  double grad[16];  // models have at most 16 states here; checked below
  if (n > 16) throw std::logic_error("StateBoundConstraint: state dimension above 16");
  const double s = model.EvaluateStateBound(bound_, t.State(i_, k_), partials ? grad : nullptr);
  const double sign = side_ == Side::kUpper ? 1.0 : -1.0;
  if (partials != nullptr) {
    for (int r = 0; r < n; ++r) {
      if (grad[r] != 0.0) partials->AddState(i_, k_, r, sign * grad[r]);
    }
  }
  return side_ == Side::kUpper ? s - limit_ : limit_ - s;
}

FunctionList MakeTerminalSeparationConstraints(int num_vehicles, int k, double r) {
  FunctionList out;
  for (int i = 0; i < num_vehicles; ++i) {
    for (int j = i + 1; j < num_vehicles; ++j) {
      out.push_back(std::make_unique<TerminalSeparationConstraint>(i, j, k, r));
    }
  }
  return out;
}

namespace {
void AppendStateBounds(const Fleet& fleet, int first, int last, const std::string& prefix,
                       FunctionList* out) {
  for (int i = 0; i < fleet.size(); ++i) {
    const std::vector<StateBound> bounds = fleet.model(i).StateBounds();
    for (size_t b = 0; b < bounds.size(); ++b) {
      for (int k = first; k <= last; ++k) {
        using Side = StateBoundConstraint::Side;
        if (std::isfinite(bounds[b].upper)) {
          out->push_back(std::make_unique<StateBoundConstraint>(
              prefix + bounds[b].name + "_max", i, static_cast<int>(b), k, Side::kUpper,
              bounds[b].upper));
        }
        if (std::isfinite(bounds[b].lower)) {
          out->push_back(std::make_unique<StateBoundConstraint>(
              prefix + bounds[b].name + "_min", i, static_cast<int>(b), k, Side::kLower,
              bounds[b].lower));
        }
      }
    }
  }
}
}  // namespace

FunctionList MakeTerminalRegionConstraints(const Fleet& fleet, int k,
                                           const Eigen::VectorXd& center, double radius) {
  FunctionList out;
  for (int i = 0; i < fleet.size(); ++i) {
    out.push_back(std::make_unique<RegionConstraint>("terminal_region", i, k, center, radius));
  }
  return out;
}

FunctionList MakeTerminalSetConstraints(const Fleet& fleet, int k, const Eigen::VectorXd& center,
                                        double radius) {
  FunctionList out = MakeTerminalRegionConstraints(fleet, k, center, radius);
  AppendStateBounds(fleet, k, k, "terminal_", &out);
  return out;
}

FunctionList MakeStateBoundConstraints(const Fleet& fleet, int first, int last) {
  FunctionList out;
  AppendStateBounds(fleet, first, last, "", &out);
  return out;
}

FunctionList MakeHoldingPatternConstraints(const Fleet& fleet, int first, int last,
                                           const Eigen::VectorXd& center, double radius) {
  FunctionList out;
  for (int i = 0; i < fleet.size(); ++i) {
    for (int k = first; k <= last; ++k) {
      out.push_back(std::make_unique<RegionConstraint>("holding_pattern", i, k, center, radius));
    }
  }
  return out;
}

}  // namespace fleetrhc
