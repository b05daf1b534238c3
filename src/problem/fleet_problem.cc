#include "fleetrhc/problem/fleet_problem.h"

#include <cmath>
#include <sstream>

#include "fleetrhc/problem/constraints.h"
#include "fleetrhc/problem/costs.h"

namespace fleetrhc {

namespace {
constexpr std::pair<CostType, const char*> kCostNames[] = {
    {CostType::kNone, "none"},
    {CostType::kFuel, "fuel"},
    {CostType::kArrival, "arrival"},
    {CostType::kJoinHolding, "join_holding"},
    {CostType::kFormation, "formation"},
};

std::string Num(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

void Append(FunctionList* to, FunctionList from) {
  for (auto& f : from) to->push_back(std::move(f));
}
}  // namespace

std::string ToString(CostType type) {
  for (const auto& [t, name] : kCostNames) {
    if (t == type) return name;
  }
  return "unknown";
}

bool FromString(const std::string& name, CostType* type) {
  for (const auto& [t, n] : kCostNames) {
    if (name == n) {
      *type = t;
      return true;
    }
  }
  return false;
}

PlanningSpec::PlanningSpec(const ProblemSpec& spec, double delta) : problem_(spec) {
  const DisturbanceBound& b = spec.safety.disturbance;
  if (!b.active()) return;
  const double e = b.Deviation(delta);
  robust_ = true;
  slack_ = e + b.position_error;
  problem_.safety.rho_min += 2.0 * e;
  problem_.safety.r += 2.0 * e;
  problem_.safety.terminal_set.radius -= e;
  if (problem_.holding_pattern) problem_.holding_pattern->radius -= e;  // (38) holds for the truth too
  problem_.safety.disturbance = DisturbanceBound{};  // the planning problem is a nominal one
}

InitialRegion PlanningSpec::InitialRegionFor(double planned_r) const {
  // r + 2e - 2(e + eta) = r - 2 eta; (R - e) + (e + eta) = R + eta.
  InitialRegion out{planned_r - 2.0 * slack_, problem_.safety.terminal_set, robust_};
  out.region.radius += slack_;
  return out;
}

InitialRegion InitialRegionOf(const ProblemSpec& spec, double r) {
  const DisturbanceBound& b = spec.safety.disturbance;
  InitialRegion out{r - 2.0 * b.position_error, spec.safety.terminal_set, b.active()};
  out.region.radius += b.position_error;
  return out;
}

std::optional<SpecViolation> CheckProblemSpec(const ProblemSpec& spec, int position_dim) {
  using V = std::optional<SpecViolation>;
  const SafetySpec& s = spec.safety;
  if (!std::isfinite(s.rho_min) || s.rho_min <= 0.0) {
    return V({"safety.rho_min", "found " + Num(s.rho_min) + ": expected a finite distance > 0 m"});
  }
  if (!std::isfinite(s.r) || s.r < s.rho_min) {
    return V({"safety.r", "found " + Num(s.r) + " m: expected r >= rho_min = " + Num(s.rho_min) +
                              " m (Proposition 3.2 certifies only r >= rho_min)"});
  }
  if (!std::isfinite(s.terminal_set.radius) || s.terminal_set.radius <= 0.0) {
    return V({"safety.terminal_set.radius",
              "found " + Num(s.terminal_set.radius) + ": expected a finite distance > 0 m"});
  }
  if (s.terminal_set.center.size() != position_dim || !s.terminal_set.center.allFinite()) {
    return V({"safety.terminal_set.center", "expected " + std::to_string(position_dim) +
                                                " finite coordinates (the fleet's position "
                                                "dimension)"});
  }
  const DisturbanceBound& b = s.disturbance;
  // Two measured positions may be 2 eta closer than the true ones, which are >= rho_min apart.
  if (!(b.position_error >= 0.0 && b.position_error < 0.5 * s.rho_min)) {
    return V({"safety.disturbance.position_error",
              "found " + Num(b.position_error) + ": expected 0 to below rho_min / 2 = " +
                  Num(0.5 * s.rho_min) + " m (two measured positions may be 2 eta too close)"});
  }
  if (!(b.gust >= 0.0 && b.gust <= 100.0)) {
    return V({"safety.disturbance.gust", "found " + Num(b.gust) + ": expected 0 to 100 m/s"});
  }
  if (!(b.model_error >= 0.0 && b.model_error <= 1000.0)) {
    return V({"safety.disturbance.model_error",
              "found " + Num(b.model_error) + ": expected 0 to 1000 m"});
  }
  if (spec.holding_pattern) {
    const HoldingPattern& h = *spec.holding_pattern;
    if (!std::isfinite(h.radius) || h.radius <= 0.0) {
      return V({"holding_pattern.radius", "found " + Num(h.radius) + ": expected a distance > 0 m"});
    }
    if (h.center.size() != position_dim || !h.center.allFinite()) {
      return V({"holding_pattern.center",
                "expected " + std::to_string(position_dim) + " finite coordinates"});
    }
  }
  const CostSpec& c = spec.cost;
  if (!std::isfinite(c.weight) || c.weight < 0.0) {
    return V({"cost.weight", "found " + Num(c.weight) + ": expected a finite weight >= 0"});
  }
  if (!std::isfinite(c.target_time)) {
    return V({"cost.target_time", "found " + Num(c.target_time) + ": expected a finite time"});
  }
  if ((c.type == CostType::kJoinHolding || c.type == CostType::kFormation) &&
      (!std::isfinite(c.radius) || c.radius <= 0.0)) {
    return V({"cost.radius", "found " + Num(c.radius) + ": expected a distance > 0 m"});
  }
  if (c.type == CostType::kJoinHolding &&
      (c.center.size() != position_dim || !c.center.allFinite())) {
    return V({"cost.center", "expected " + std::to_string(position_dim) + " finite coordinates"});
  }
  return std::nullopt;
}

std::optional<SpecViolation> CheckProblemSpec(const ProblemSpec& spec, const TimeGrid& grid,
                                              int position_dim) {
  using V = std::optional<SpecViolation>;
  if (V v = CheckProblemSpec(spec, position_dim)) return v;
  const DisturbanceBound& b = spec.safety.disturbance;
  if (!b.active()) return std::nullopt;
  // The bound covers the path the model predicts only where that prediction is close to the
  // flown one: RK4 (Euler (37) is metres off over a turn), with the separation measured
  // between samples too (model_error then covers the arcs against the chords).
  if (grid.integrator() != Integrator::kRk4) {
    return V({"grid.integrator", "found euler with a disturbance bound: expected rk4 (the bound "
                                 "needs predictions close to the flown paths)"});
  }
  if (spec.safety.separation != SeparationKind::kContinuous) {
    return V({"safety.separation", "found '" + ToString(spec.safety.separation) +
                                       "' with a disturbance bound: expected continuous (the "
                                       "robust certificate bounds the approach between "
                                       "samples)"});
  }
  const double e = b.Deviation(grid.sample_time());
  if (!(e < spec.safety.terminal_set.radius)) {
    return V({"safety.disturbance", "the deviation bound e = position_error + gust * Delta + "
                                    "model_error = " + Num(e) +
                                        " m: expected below the terminal set's radius " +
                                        Num(spec.safety.terminal_set.radius) +
                                        " m (S shrinks by e)"});
  }
  if (spec.holding_pattern && !(e < spec.holding_pattern->radius)) {
    return V({"holding_pattern.radius", "found " + Num(spec.holding_pattern->radius) +
                                            " m: expected more than the disturbance bound's e = " +
                                            Num(e) + " m (the pattern shrinks by e)"});
  }
  return std::nullopt;
}

bool ValidateProblemSpec(const ProblemSpec& spec, int position_dim, std::string* error) {
  const std::optional<SpecViolation> v = CheckProblemSpec(spec, position_dim);
  if (v && error != nullptr) *error = v->ToString();
  return !v;
}

std::unique_ptr<FleetFunction> MakeCost(const CostSpec& c, int position_dim,
                                        const std::vector<int>& vehicles) {
  switch (c.type) {
    case CostType::kNone: return nullptr;
    case CostType::kFuel: return MakeFuelCost(vehicles);
    case CostType::kArrival: return MakeArrivalCost(c.weight, c.target_time, vehicles);
    case CostType::kJoinHolding: return MakeJoinHoldingCost(c.weight, c.center, c.radius, vehicles);
    case CostType::kFormation: return MakeFormationCost(position_dim, c.radius, vehicles);
  }
  return nullptr;
}

ProblemFunctions BuildProblemFunctions(const Fleet& fleet, const TimeGrid& grid,
                                       const ProblemSpec& spec, int first_state_step) {
  std::string error;
  if (!ValidateProblemSpec(spec, fleet.position_dim(), &error)) {
    throw std::invalid_argument(error);
  }
  const int nd = grid.sample_steps();
  const int N = grid.steps();
  const int nv = fleet.size();
  ProblemFunctions out;
  out.separations = MakeSeparationPieces(nv, nd, spec.safety.separation);
  Append(&out.constraints, MakeTerminalSeparationConstraints(nv, nd, spec.safety.r));
  // S at N_Delta: the region here; its state bounds are those of (53)-(54) at k = N_Delta,
  // already in the list below (repeating them would duplicate constraints).
  Append(&out.constraints,
         MakeTerminalRegionConstraints(fleet, nd, spec.safety.terminal_set.center,
                                       spec.safety.terminal_set.radius));
  Append(&out.constraints, MakeStateBoundConstraints(fleet, first_state_step, N));
  if (spec.holding_pattern) {
    Append(&out.constraints,
           MakeHoldingPatternConstraints(fleet, first_state_step, N,
                                         spec.holding_pattern->center,
                                         spec.holding_pattern->radius));
  }
  out.cost = MakeCost(spec.cost, fleet.position_dim());
  return out;
}

std::vector<Violation> CheckTrajectory(const FleetTrajectory& t, const ProblemSpec& spec,
                                       double tolerance) {
  const Fleet& fleet = t.fleet();
  std::vector<Violation> violations;
  // Input box, every step.
  for (int i = 0; i < fleet.size(); ++i) {
    const VehicleModel& model = fleet.model(i);
    const std::vector<std::string> names = model.InputNames();
    for (int k = 0; k < t.steps(); ++k) {
      const auto u = t.Control(i, k);
      for (int c = 0; c < u.size(); ++c) {
        const double excess = std::max(u(c) - model.InputUpper()(c), model.InputLower()(c) - u(c));
        if (!(excess <= tolerance)) {  // also catches NaN
          violations.push_back({"input_bound[" + std::to_string(i) + "]@" + std::to_string(k) +
                                    ":" + names[c],
                                "input_bound", {i}, k, excess});
        }
      }
    }
  }
  // (16): rho_min over [0, Delta].
  const double rho2 = spec.safety.rho_min * spec.safety.rho_min;
  for (const auto& piece : MakeSeparationPieces(fleet.size(), t.grid().sample_steps(),
                                                spec.safety.separation)) {
    const double g = rho2 - piece->Evaluate(t, nullptr);
    if (!(g <= tolerance)) {
      std::string name = piece->Name();
      name.replace(0, piece->Kind().size(), "min_separation");
      violations.push_back({name, "min_separation", piece->Vehicles(), piece->Step(), g});
    }
  }
  // (17), (18), (53)-(54), (38).
  const ProblemFunctions functions = BuildProblemFunctions(fleet, t.grid(), spec, 0);
  for (const auto& g : functions.constraints) {
    const double value = g->Evaluate(t, nullptr);
    if (!(value <= tolerance)) {
      violations.push_back({g->Name(), g->Kind(), g->Vehicles(), g->Step(), value});
    }
  }
  return violations;
}

}  // namespace fleetrhc
