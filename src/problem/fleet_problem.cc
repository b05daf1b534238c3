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

ProblemSpec PlanningSpec(const ProblemSpec& spec, double delta) {
  ProblemSpec out = spec;
  const DisturbanceBound& b = spec.safety.disturbance;
  if (!b.active()) return out;
  const double e = b.Deviation(delta);
  out.safety.rho_min += 2.0 * e;
  out.safety.r += 2.0 * e;
  out.safety.terminal_set.radius -= e;
  if (out.holding_pattern) out.holding_pattern->radius -= e;  // (38) holds for the truth too
  out.safety.initial_region_slack = spec.safety.initial_region_slack + e + b.position_error;
  out.safety.disturbance = DisturbanceBound{};  // the planning problem is a nominal one
  return out;
}

InitialRegion InitialRegionOf(const ProblemSpec& spec, double r) {
  const double eta = spec.safety.disturbance.position_error;
  InitialRegion out{r - 2.0 * eta, spec.safety.terminal_set};
  out.region.radius += eta + spec.safety.initial_region_slack;
  return out;
}

bool ValidateProblemSpec(const ProblemSpec& spec, int position_dim, std::string* error) {
  auto fail = [&](const std::string& m) {
    if (error != nullptr) *error = m;
    return false;
  };
  const SafetySpec& s = spec.safety;
  if (!std::isfinite(s.rho_min) || s.rho_min <= 0.0) {
    return fail("rho_min = " + Num(s.rho_min) + ": expected a finite distance > 0 m");
  }
  if (!std::isfinite(s.r) || s.r < s.rho_min) {
    return fail("r = " + Num(s.r) + ": expected a finite distance >= rho_min = " +
                Num(s.rho_min) + " m");
  }
  if (!std::isfinite(s.terminal_set.radius) || s.terminal_set.radius <= 0.0) {
    return fail("terminal_set.radius = " + Num(s.terminal_set.radius) +
                ": expected a finite distance > 0 m");
  }
  if (s.terminal_set.center.size() != position_dim || !s.terminal_set.center.allFinite()) {
    return fail("terminal_set.center: expected " + std::to_string(position_dim) +
                " finite coordinates (the fleet's position dimension)");
  }
  const DisturbanceBound& b = s.disturbance;
  // Two measured positions may be 2 eta closer than the true ones, which are >= rho_min apart.
  if (!(b.position_error >= 0.0 && b.position_error < 0.5 * s.rho_min)) {
    return fail("disturbance.position_error = " + Num(b.position_error) +
                ": expected an error from 0 to below rho_min / 2 = " + Num(0.5 * s.rho_min) +
                " m");
  }
  if (!(b.gust >= 0.0 && b.gust <= 100.0)) {
    return fail("disturbance.gust = " + Num(b.gust) + ": expected 0 to 100 m/s");
  }
  if (!(b.model_error >= 0.0 && b.model_error <= 1000.0)) {
    return fail("disturbance.model_error = " + Num(b.model_error) + ": expected 0 to 1000 m");
  }
  if (spec.holding_pattern) {
    const HoldingPattern& h = *spec.holding_pattern;
    if (!std::isfinite(h.radius) || h.radius <= 0.0) {
      return fail("holding_pattern.radius = " + Num(h.radius) + ": expected a distance > 0 m");
    }
    if (h.center.size() != position_dim || !h.center.allFinite()) {
      return fail("holding_pattern.center: expected " + std::to_string(position_dim) +
                  " finite coordinates");
    }
  }
  const CostSpec& c = spec.cost;
  if (!std::isfinite(c.weight) || c.weight < 0.0) {
    return fail("cost.weight = " + Num(c.weight) + ": expected a finite weight >= 0");
  }
  if (!std::isfinite(c.target_time)) {
    return fail("cost.target_time = " + Num(c.target_time) + ": expected a finite time");
  }
  if (c.type == CostType::kJoinHolding || c.type == CostType::kFormation) {
    if (!std::isfinite(c.radius) || c.radius <= 0.0) {
      return fail("cost.radius = " + Num(c.radius) + ": expected a distance > 0 m");
    }
  }
  if (c.type == CostType::kJoinHolding &&
      (c.center.size() != position_dim || !c.center.allFinite())) {
    return fail("cost.center: expected " + std::to_string(position_dim) + " finite coordinates");
  }
  return true;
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
