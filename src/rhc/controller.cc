#include "fleetrhc/rhc/controller.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

namespace fleetrhc {

namespace {
using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

std::string Num(double v) {
  std::ostringstream out;
  out.precision(4);
  out << v;
  return out.str();
}

constexpr std::pair<PlanSource, const char*> kSourceNames[] = {
    {PlanSource::kSolve, "solve"},
    {PlanSource::kPhi3, "phi3"},
    {PlanSource::kPreviousPlan, "previous_plan"},
    {PlanSource::kEmergency, "emergency"},
};
constexpr std::pair<InjectedFault, const char*> kFaultNames[] = {
    {InjectedFault::kNone, "none"},
    {InjectedFault::kFail, "fail"},
    {InjectedFault::kTimeout, "timeout"},
};

// In the leverage-scaled variables the scaled cost's curvature is ~10 times the paper's
// delta = 1: the first trial step then mostly passes the Armijo test (docs/results.md).
constexpr double kScaledDeltaFactor = 10.0;

// A stopped solve whose iterate is feasible is a usable plan: feasibility, not optimality,
// is what keeps the fleet safe. A time-out is not (the budget is the contract).
bool UsableStatus(SolverStatus s) {
  return s == SolverStatus::kConverged || s == SolverStatus::kIterationLimit ||
         s == SolverStatus::kEvaluationLimit || s == SolverStatus::kStepFailure;
}

std::string Describe(const std::vector<Violation>& violations) {
  std::string out;
  for (size_t i = 0; i < violations.size() && i < 3; ++i) {
    out += (i ? ", " : "") + violations[i].constraint + " = " + Num(violations[i].value);
  }
  if (violations.size() > 3) out += " and " + std::to_string(violations.size() - 3) + " more";
  return out;
}
}  // namespace

std::string ToString(PlanSource source) {
  for (const auto& [s, name] : kSourceNames) {
    if (s == source) return name;
  }
  return "unknown";
}

std::string ToString(InjectedFault fault) {
  for (const auto& [f, name] : kFaultNames) {
    if (f == fault) return name;
  }
  return "unknown";
}

bool FromString(const std::string& name, InjectedFault* fault) {
  for (const auto& [f, n] : kFaultNames) {
    if (name == n) {
      *fault = f;
      return true;
    }
  }
  return false;
}

PolakHeOptions ControllerOptions::DefaultSolverOptions() {
  PolakHeOptions o;
  // The scaled cost starts at 1 at the warm start, which with T = Delta is the previous
  // plan's extension and can cost 1e8 times the optimum: a stationarity of 1e-6 would stop
  // the Gauss-Newton iterations 30 times above IPOPT's cost. They reach 1e-12 in a few more
  // steps; the iteration cap bounds the step's time deterministically (the first-order
  // method, "polak_he", stops at that cap: its landed tolerance was 1e-6).
  o.optimality_tolerance = 1e-9;
  o.max_iterations = 200;
  o.max_evaluations = 8000;
  // A violation of 1e-9 (m^2, m/s) is far below the plan check's tolerance: without it the
  // line search treats a point 1e-12 outside as infeasible and can stop there "infeasible".
  o.feasibility_tolerance = 1e-9;
  return o;
}

bool ControllerOptions::Validate(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error != nullptr) *error = m;
    return false;
  };
  if (!solver.Validate(error)) return false;
  std::string unknown;
  if (MakeSolver(solver_name, &unknown) == nullptr) return fail("solver: " + unknown);
  if (!reference_solver.empty() && MakeSolver(reference_solver, &unknown) == nullptr) {
    return fail("reference_solver: " + unknown);
  }
  if (!phi3.Validate(error)) return false;
  if (!(time_budget_s >= 1e-3 && time_budget_s <= 3600.0)) {
    return fail("time_budget_s = " + Num(time_budget_s) + ": expected 0.001 to 3600 s");
  }
  if (!(fallback_budget_s >= 1e-3 && fallback_budget_s <= 3600.0)) {
    return fail("fallback_budget_s = " + Num(fallback_budget_s) + ": expected 0.001 to 3600 s");
  }
  if (!(separation_margin >= 0.0 && separation_margin <= 100.0)) {
    return fail("separation_margin = " + Num(separation_margin) + ": expected 0 to 100 m");
  }
  // One tolerance for m^2, m/s and input units: it must stay far below all of them.
  if (!(feasibility_tolerance >= 0.0 && feasibility_tolerance <= 1e-3)) {
    return fail("feasibility_tolerance = " + Num(feasibility_tolerance) + ": expected 0 to 1e-3");
  }
  return true;
}

RhcController::RhcController(const Fleet& fleet, const TimeGrid& grid, const ProblemSpec& spec,
                             const ControllerOptions& options)
    : fleet_(&fleet),
      grid_(grid),
      planning_(spec, grid.sample_time()),
      options_(options) {
  std::string error;
  if (!options_.Validate(&error)) throw std::invalid_argument("controller: " + error);
}

PolakHeOptions RhcController::PolakHeFor(const std::string& name) const {
  PolakHeOptions o = options_.solver;
  if (options_.scale_variables) o.delta *= kScaledDeltaFactor;
  // polak_he_gn's model, also for the polish after an IPOPT primary solve.
  o.metric = name == "polak_he" ? PolakHeMetric::kIdentity : PolakHeMetric::kProblem;
  return o;
}

std::unique_ptr<MinimaxSolver> RhcController::PrimarySolver(double budget_s) const {
  if (options_.solver_name == "ipopt") {
    IpoptOptions o;
    o.max_iterations = options_.solver.max_iterations;
    o.max_cpu_time_s = budget_s;
    o.constraint_tolerance = std::max(options_.feasibility_tolerance, 1e-9);
    return std::make_unique<IpoptSolver>(o);
  }
  PolakHeOptions o = PolakHeFor(options_.solver_name);
  o.max_time_s = budget_s;
  return std::make_unique<PolakHeSolver>(o, options_.solver_name);
}

RhcController::Problems& RhcController::ProblemsFor(const std::vector<int>& commanded) {
  // The caches hold the few commanded sets in use (each join or departure makes a new one);
  // the least recently used beyond kCachedSets are dropped, so memory stays flat over a day.
  constexpr size_t kCachedSets = 4;
  last_used_[commanded] = ++use_clock_;
  while (last_used_.size() > kCachedSets) {
    auto oldest = std::min_element(last_used_.begin(), last_used_.end(),
                                   [](const auto& a, const auto& b) { return a.second < b.second; });
    problems_.erase(oldest->first);
    phi3_.erase(oldest->first);
    last_used_.erase(oldest);
  }
  auto it = problems_.find(commanded);
  if (it != problems_.end()) return it->second;
  Problems p;
  p.cost = std::make_unique<OcpProblem>(*fleet_, grid_, spec(), commanded, OcpObjective::kCost,
                                        options_.separation_margin);
  p.max_separation = std::make_unique<OcpProblem>(*fleet_, grid_, spec(), commanded,
                                                  OcpObjective::kMaxSeparation);
  return problems_.emplace(commanded, std::move(p)).first->second;
}

Eigen::VectorXd RhcController::WarmStart(const std::vector<int>& commanded,
                                         const Eigen::VectorXd& obstacle_controls) const {
  Eigen::VectorXd warm = obstacle_controls;
  if (previous_plan_.size() != warm.size()) return warm;
  const int N = grid_.steps(), shift = grid_.sample_steps();
  for (int i : commanded) {
    if (!std::binary_search(previous_commanded_.begin(), previous_commanded_.end(), i)) continue;
    const int m = fleet_->input_dim(i), offset = fleet_->control_offset(i, N);
    for (int k = 0; k < N; ++k) {
      // (19) shifted by Delta; beyond the old horizon, hold its last input.
      const int from = std::min(k + shift, N - 1);
      warm.segment(offset + k * m, m) = previous_plan_.segment(offset + from * m, m);
    }
  }
  return warm;
}

bool RhcController::Usable(OcpProblem& problem, const Eigen::VectorXd& controls,
                           std::vector<Violation>* violations) {
  *violations = problem.Check(controls, options_.feasibility_tolerance);
  return violations->empty();
}

Eigen::VectorXd RhcController::SafestPlan(Problems& problems, const Eigen::VectorXd& zeta,
                                          const std::vector<int>& commanded,
                                          const Eigen::VectorXd& warm, std::string* note) {
  OcpProblem& check = *problems.cost;
  std::vector<Violation> violations;
  std::vector<Eigen::VectorXd> starts;
  // The certified maximiser: phi3 of the commanded vehicles alone (the problem psi was
  // computed for), which is feasible for the whole problem unless an obstacle is in the way.
  if (commanded.size() >= 2) {
    auto it = phi3_.find(commanded);
    if (it == phi3_.end()) {
      std::vector<std::shared_ptr<const VehicleModel>> models;
      for (int i : commanded) models.push_back(fleet_->model_ptr(i));
      auto sub = std::make_unique<Fleet>(std::move(models));
      // Its local solves (the warm start's and local_solves more) share the fallback budget.
      // A plan, not a proof: no relaxation bound, and the whole multi-start in the budget.
      Phi3Options phi3 = options_.phi3;
      phi3.prove = false;
      phi3.random_starts = 0;
      phi3.max_time_s = options_.fallback_budget_s;
      phi3.polak_he.max_time_s = options_.fallback_budget_s / 4.0;
      auto solver = std::make_unique<Phi3Solver>(*sub, grid_, planning_, phi3);
      it = phi3_.emplace(commanded, std::make_pair(std::move(sub), std::move(solver))).first;
    }
    const Fleet& sub = *it->second.first;
    Eigen::VectorXd sub_zeta(sub.total_state_dim());
    Eigen::VectorXd sub_warm(sub.total_control_dim(grid_.steps()));
    const int N = grid_.steps();
    for (size_t s = 0; s < commanded.size(); ++s) {
      const int i = commanded[s];
      sub_zeta.segment(sub.state_offset(s), sub.state_dim(s)) =
          zeta.segment(fleet_->state_offset(i), fleet_->state_dim(i));
      sub_warm.segment(sub.control_offset(s, N), sub.input_dim(s) * N) =
          warm.segment(fleet_->control_offset(i, N), fleet_->input_dim(i) * N);
    }
    const Phi3Result phi3 = it->second.second->Solve(sub_zeta, 0.0, &sub_warm);
    if (phi3.controls.size() == sub_warm.size()) {
      Eigen::VectorXd full = warm;
      for (size_t s = 0; s < commanded.size(); ++s) {
        const int i = commanded[s];
        full.segment(fleet_->control_offset(i, N), fleet_->input_dim(i) * N) =
            phi3.controls.segment(sub.control_offset(s, N), sub.input_dim(s) * N);
      }
      *note = "phi3 = " + Num(phi3.phi3) + " m^2 (" + ToString(phi3.status) + ")";
      if (Usable(check, full, &violations)) return full;
      starts.push_back(full);
    } else {
      *note = "phi3 " + ToString(phi3.status) + ": " + phi3.message;
    }
  }
  // Obstacles in the way, or a single vehicle: the max-separation problem with them.
  starts.push_back(warm);
  OcpProblem& problem = *problems.max_separation;
  PolakHeOptions solver = options_.phi3.polak_he;
  solver.max_time_s = options_.fallback_budget_s / 4.0;
  Eigen::VectorXd best;
  double best_separation = -std::numeric_limits<double>::infinity();
  for (const Eigen::VectorXd& start : starts) {
    const MinimaxResult r = SolvePolakHe(problem, problem.Restrict(start), solver);
    const Eigen::VectorXd full = problem.Expand(r.x);
    if (!Usable(check, full, &violations)) continue;
    const double separation = check.SeparationsOf(full).min_distance;
    if (separation > best_separation) {
      best_separation = separation;
      best = full;
    }
  }
  if (best.size() > 0) *note += (note->empty() ? "" : "; ") + std::string("with obstacles");
  return best;
}

double RhcController::BoundExcess(OcpProblem& problem, const Eigen::VectorXd& plan) {
  double excess = 0.0;
  for (const Violation& v : problem.Check(plan, options_.feasibility_tolerance)) {
    if (v.kind != "min_separation" && v.kind != "terminal_separation") {
      excess += v.value;
    }
  }
  return excess;
}

Eigen::VectorXd RhcController::EmergencyPlan(OcpProblem& problem,
                                             const std::vector<int>& commanded,
                                             const Eigen::VectorXd& warm) {
  const int N = grid_.steps();
  const double rho_min = spec().safety.rho_min;
  // Safety first (rho_min over [0, Delta]); among safe plans the one nearest the model's
  // state bounds, so that a vehicle pushed outside them (a speed below v_min) is steered
  // back rather than held there; among unsafe ones the largest separation.
  struct Score {
    double separation, excess;
    bool BetterThan(const Score& o, double rho) const {
      const bool safe = separation >= rho, other_safe = o.separation >= rho;
      if (safe != other_safe) return safe;
      if (safe && excess != o.excess) return excess < o.excess;
      return separation > o.separation;
    }
  };
  auto score = [&](const Eigen::VectorXd& p) {
    return Score{problem.SeparationsOf(p).min_distance, BoundExcess(problem, p)};
  };
  Eigen::VectorXd plan = warm;
  Score best = score(plan);
  // Greedy coordinate ascent over each vehicle's inputs: its last input held, or each input
  // at its lower bound, neutral (zero, clamped into the bounds) or upper bound, held for the
  // whole horizon or for its first 1/8, 1/4 or 1/2 and neutral after. The shorter pulses
  // matter: a speed just outside its bounds needs less than a whole horizon of full
  // acceleration, which would overshoot the other bound (a soak flew 12.7 <-> 16.2 m/s for
  // an hour, between v_min = 13 and v_max = 16).
  std::vector<int> lengths = {N};
  for (int divisor : {8, 4, 2}) {
    const int k = std::max(1, N / divisor);
    if (std::find(lengths.begin(), lengths.end(), k) == lengths.end()) lengths.push_back(k);
  }
  for (int sweep = 0; sweep < 2; ++sweep) {
    for (int i : commanded) {
      const VehicleModel& model = fleet_->model(i);
      const int m = model.InputDim(), offset = fleet_->control_offset(i, N);
      const Eigen::VectorXd neutral =
          Eigen::VectorXd::Zero(m).cwiseMax(model.InputLower()).cwiseMin(model.InputUpper());
      std::vector<std::pair<Eigen::VectorXd, int>> candidates = {{warm.segment(offset, m), N}};
      int combos = 1;
      for (int c = 0; c < m; ++c) combos *= 3;
      for (int code = 0; code < combos; ++code) {
        Eigen::VectorXd u(m);
        for (int c = 0, rest = code; c < m; ++c, rest /= 3) {
          const int level = rest % 3;
          u(c) = level == 0 ? model.InputLower()(c)
                            : level == 1 ? neutral(c) : model.InputUpper()(c);
        }
        for (int length : lengths) {
          if (length == N || u != neutral) candidates.emplace_back(u, length);
        }
      }
      for (const auto& [u, length] : candidates) {
        Eigen::VectorXd trial = plan;
        for (int k = 0; k < N; ++k) trial.segment(offset + k * m, m) = k < length ? u : neutral;
        const Score trial_score = score(trial);
        if (trial_score.BetterThan(best, rho_min)) {
          best = trial_score;
          plan = trial;
        }
      }
    }
  }
  return plan;
}

StepReport RhcController::Step(const Eigen::VectorXd& zeta, const std::vector<int>& commanded,
                               const Eigen::VectorXd& obstacle_controls,
                               const StepRequest& request, Eigen::VectorXd* plan) {
  const auto start = Clock::now();
  Problems& problems = ProblemsFor(commanded);
  for (OcpProblem* p : {problems.cost.get(), problems.max_separation.get()}) {
    if (p->pair_filter() != options_.pair_filter) p->SetPairFilter(options_.pair_filter);
    p->SetInitialState(zeta);
    p->SetObstacleControls(obstacle_controls);
  }
  OcpProblem& ocp = *problems.cost;
  const Eigen::VectorXd warm = WarmStart(commanded, obstacle_controls);
  StepReport report;
  report.separation_pieces = ocp.filter_stats().separation_total;
  report.separation_pieces_kept = ocp.filter_stats().separation_kept;
  report.terminal_pairs = ocp.filter_stats().terminal_total;
  report.terminal_pairs_kept = ocp.filter_stats().terminal_kept;
  std::vector<Violation> violations;
  bool have_plan = false;

  if (request.hold) {
    report.source = PlanSource::kPhi3;
    std::string note;
    *plan = SafestPlan(problems, zeta, commanded, warm, &note);
    have_plan = plan->size() > 0;
    report.cause = "operator hold: safest plan" + (note.empty() ? "" : " (" + note + ")");
    if (!have_plan) {
      report.fallback = true;
      report.cause = "operator hold: no feasible safe plan (" + note + ")";
    }
  } else {
    ocp.SetCostScale(1.0 / std::max(ocp.Cost(warm), 1.0));
    ocp.SetVariableScaling(options_.scale_variables ? ocp.LeverageScaling(warm)
                                                    : Eigen::VectorXd::Ones(ocp.NumVariables()));
    const double budget =
        request.fault == InjectedFault::kTimeout ? 1e-9 : options_.time_budget_s;
    const std::unique_ptr<MinimaxSolver> solver = PrimarySolver(budget);
    MinimaxResult result;
    const auto solve_start = Clock::now();
    if (request.fault == InjectedFault::kFail) {
      result.status = SolverStatus::kNumericalFailure;
      result.message = "injected failure";
    } else {
      result = solver->Solve(ocp, ocp.Restrict(warm));
    }
    report.solve_time_s = Seconds(solve_start);
    report.solver_status = result.status;
    report.iterations = result.iterations;
    report.solve_cost = std::numeric_limits<double>::quiet_NaN();
    if (result.x.size() == ocp.NumVariables()) report.solve_cost = ocp.Cost(ocp.Expand(result.x));
    if (!options_.reference_solver.empty()) {
      std::unique_ptr<MinimaxSolver> reference = MakeSolver(options_.reference_solver);
      reference->SetLimits({options_.solver.max_iterations * 20, 0.0});
      // A reference must pass the same plan check: IPOPT's own 1e-6 default would sit on it.
      if (auto* ipopt = dynamic_cast<IpoptSolver*>(reference.get())) {
        ipopt->options().constraint_tolerance =
            0.1 * std::max(options_.feasibility_tolerance, 1e-9);
      }
      const auto reference_start = Clock::now();
      const MinimaxResult r = reference->Solve(ocp, ocp.Restrict(warm));
      report.reference_time_s = Seconds(reference_start);
      report.reference_status = r.status;
      std::vector<Violation> reference_violations;
      report.reference_cost =
          r.x.size() == ocp.NumVariables() && Usable(ocp, ocp.Expand(r.x), &reference_violations)
              ? ocp.Cost(ocp.Expand(r.x))
              : std::numeric_limits<double>::quiet_NaN();
    }
    if (UsableStatus(result.status) && result.x.size() == ocp.NumVariables() &&
        Usable(ocp, ocp.Expand(result.x), &violations)) {
      *plan = ocp.Expand(result.x);
      have_plan = true;
      report.source = PlanSource::kSolve;
    } else {
      report.solver_failed = true;
      report.fallback = true;
      if (request.fault != InjectedFault::kNone) {
        report.cause = "injected " + ToString(request.fault);
      } else if (!UsableStatus(result.status)) {
        report.cause = "solver " + ToString(result.status) +
                       (result.message.empty() ? "" : ": " + result.message);
      } else {
        report.cause = "solver " + ToString(result.status) + " at an infeasible point: " +
                       Describe(violations);
      }
      std::string note;
      *plan = SafestPlan(problems, zeta, commanded, warm, &note);
      have_plan = plan->size() > 0;
      report.source = PlanSource::kPhi3;
      if (have_plan && options_.polish_fallback) {
        PolakHeOptions polish = PolakHeFor(options_.solver_name);
        polish.max_time_s = options_.fallback_budget_s / 4.0;
        const MinimaxResult r = SolvePolakHe(ocp, ocp.Restrict(*plan), polish);
        if (r.x.size() == ocp.NumVariables() && Usable(ocp, ocp.Expand(r.x), &violations)) {
          *plan = ocp.Expand(r.x);
          note += "; polished on the cost";
        }
      }
      report.cause += "; fallback (a): " + (have_plan ? note : "failed (" + note + ")");
    }
  }
  if (!have_plan) {
    // (b) the previous plan's tail, unless (c) finds constant inputs that are safer, or as
    // safe and nearer the state bounds and S (a tail that leaves S is never kept when a
    // turn keeps the fleet in it: a fleet outside S has no certificate to come back to).
    const OcpProblem::Separations tail = ocp.SeparationsOf(warm);
    const double tail_excess = BoundExcess(ocp, warm);
    Eigen::VectorXd emergency = EmergencyPlan(ocp, commanded, warm);
    if (emergency == warm) {
      *plan = warm;
      report.source = PlanSource::kPreviousPlan;
      report.cause += "; fallback (b): previous plan keeps " + Num(tail.min_distance) + " m";
    } else {
      *plan = std::move(emergency);
      report.source = PlanSource::kEmergency;
      report.cause += "; fallback (c): previous plan keeps " +
                      std::string(tail.min_distance >= spec().safety.rho_min ? "" : "only ") +
                      Num(tail.min_distance) + " m" +
                      (tail_excess > 0.0 ? " outside the state bounds or S (excess " +
                                               Num(tail_excess) + ")"
                                         : "") +
                      ", emergency manoeuvre keeps " +
                      Num(ocp.SeparationsOf(*plan).min_distance) + " m";
    }
  }
  report.feasible = Usable(ocp, *plan, &violations);
  for (size_t v = 0; v < violations.size() && v < 5; ++v) {
    report.violations.push_back(violations[v].constraint);
  }
  report.cost = ocp.Cost(*plan);
  const OcpProblem::Separations s = ocp.SeparationsOf(*plan);
  report.predicted_min_distance = s.min_distance;
  report.predicted_terminal_distance = s.terminal_distance;
  previous_plan_ = *plan;
  previous_commanded_ = commanded;
  report.total_time_s = Seconds(start);
  return report;
}

}  // namespace fleetrhc
