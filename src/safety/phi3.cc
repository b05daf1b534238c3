#include "fleetrhc/safety/phi3.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>
#include <sstream>

namespace fleetrhc {

std::string ToString(Phi3Backend backend) {
  return backend == Phi3Backend::kPolakHe ? "polak-he" : "ipopt";
}

bool FromString(const std::string& name, Phi3Backend* backend) {
  if (name == "polak-he") {
    *backend = Phi3Backend::kPolakHe;
  } else if (name == "ipopt") {
    *backend = Phi3Backend::kIpopt;
  } else {
    return false;
  }
  return true;
}

std::string ToString(Phi3Status status) {
  switch (status) {
    case Phi3Status::kOptimal: return "optimal";
    case Phi3Status::kInfeasible: return "infeasible";
    case Phi3Status::kFailed: return "failed";
  }
  return "failed";
}

bool Phi3Options::Validate(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error != nullptr) *error = m;
    return false;
  };
  if (max_candidates < 1) {
    return fail("max_candidates = " + std::to_string(max_candidates) + ": expected >= 1");
  }
  if (local_solves < 1) {
    return fail("local_solves = " + std::to_string(local_solves) + ": expected >= 1");
  }
  if (!(accept_optimality >= 0.0) || !std::isfinite(accept_optimality)) {
    return fail("accept_optimality: expected a finite number >= 0");
  }
  if (!(feasibility_tolerance >= 0.0) || !std::isfinite(feasibility_tolerance)) {
    return fail("feasibility_tolerance: expected a finite number >= 0");
  }
  std::string sub;
  if (!polak_he.Validate(&sub)) return fail("polak_he." + sub);
  if (!ipopt.Validate(&sub)) return fail("ipopt." + sub);
  return true;
}

bool CheckInitialState(const Fleet& fleet, const ProblemSpec& spec, const Eigen::VectorXd& zeta,
                       double r, std::string* error, std::string* note) {
  auto fail = [&](const std::string& m) {
    if (error != nullptr) *error = m;
    return false;
  };
  if (zeta.size() != fleet.total_state_dim()) {
    return fail("expected " + std::to_string(fleet.total_state_dim()) + " state entries, found " +
                std::to_string(zeta.size()));
  }
  if (!zeta.allFinite()) return fail("expected finite states");
  const TerminalSet& set = spec.safety.terminal_set;
  auto position = [&](int i) { return fleet.PositionOf(zeta, i); };
  for (int i = 0; i < fleet.size(); ++i) {
    const double distance = (position(i) - set.center).norm();
    const double allowed = set.radius + spec.safety.initial_region_slack;
    // Relative slack for rounding: S grown by eta is R + eta here, (R - e) + (e + eta) in the
    // planning spec.
    if (distance > allowed * (1.0 + 1e-12)) {
      std::ostringstream out;
      out << "vehicle " << i << " is " << distance << " m from the centre of S: expected <= "
          << allowed << " m (zeta must lie in S"
          << (spec.safety.initial_region_slack > 0.0 ? " grown by the measurement error)" : ")");
      return fail(out.str());
    }
    const VehicleModel& model = fleet.model(i);
    const std::vector<StateBound> bounds = model.StateBounds();
    const Eigen::VectorXd x = zeta.segment(fleet.state_offset(i), fleet.state_dim(i));
    for (size_t b = 0; b < bounds.size(); ++b) {
      const double value = model.EvaluateStateBound(static_cast<int>(b), x, nullptr);
      if (value < bounds[b].lower || value > bounds[b].upper) {
        std::ostringstream out;
        out << "vehicle " << i << " " << bounds[b].name << " = " << value << ": expected ["
            << bounds[b].lower << ", " << bounds[b].upper << "] (zeta must lie in S)";
        return fail(out.str());
      }
    }
  }
  if (note != nullptr) note->clear();
  for (int i = 0; i < fleet.size() && note != nullptr; ++i) {
    for (int j = i + 1; j < fleet.size(); ++j) {
      const double d = (position(i) - position(j)).norm();
      if (d < r) {
        std::ostringstream out;
        out << "zeta is not in I(r): vehicles " << i << " and " << j << " are " << d
            << " m apart, less than r = " << r << " m";
        *note = out.str();
        break;
      }
    }
    if (!note->empty()) break;
  }
  return true;
}

Phi3Solver::Phi3Solver(const Fleet& fleet, const TimeGrid& grid, const ProblemSpec& spec,
                       const Phi3Options& options)
    : fleet_(&fleet), grid_(grid), spec_(spec), options_(options) {
  std::string error;
  if (!options_.Validate(&error)) throw std::invalid_argument("phi3 options: " + error);
  if (fleet.size() < 2) {
    throw std::invalid_argument("phi3: the fleet has " + std::to_string(fleet.size()) +
                                " vehicle: expected at least 2");
  }
}

Phi3Problem& Phi3Solver::ProblemFor(double r) {
  auto it = problems_.find(r);
  if (it == problems_.end()) {
    ProblemSpec spec = spec_;
    spec.safety.r = r;
    it = problems_.emplace(r, std::make_unique<Phi3Problem>(*fleet_, grid_, spec)).first;
  }
  return *it->second;
}

MinimaxResult Phi3Solver::SolveLocal(const Eigen::VectorXd& zeta, const Eigen::VectorXd& u0,
                                     double r) {
  Phi3Problem& problem = ProblemFor(r > 0.0 ? r : spec_.safety.r);
  problem.SetInitialState(zeta);
  if (options_.backend == Phi3Backend::kIpopt) return SolveWithIpopt(problem, u0, options_.ipopt);
  return SolvePolakHe(problem, u0, options_.polak_he);
}

namespace {

// Constant input levels per vehicle: each input at its lower bound, 0 (clamped into the box)
// or its upper bound; duplicates removed.
std::vector<std::vector<Eigen::VectorXd>> InputLevels(const Fleet& fleet) {
  std::vector<std::vector<Eigen::VectorXd>> levels(fleet.size());
  for (int i = 0; i < fleet.size(); ++i) {
    const Eigen::VectorXd& lo = fleet.model(i).InputLower();
    const Eigen::VectorXd& hi = fleet.model(i).InputUpper();
    const int m = fleet.input_dim(i);
    int combos = 1;
    for (int c = 0; c < m; ++c) combos *= 3;
    for (int code = 0; code < combos; ++code) {
      Eigen::VectorXd u(m);
      int rest = code;
      for (int c = 0; c < m; ++c) {
        const int level = rest % 3;
        rest /= 3;
        u(c) = level == 0 ? std::clamp(0.0, lo(c), hi(c)) : (level == 1 ? lo(c) : hi(c));
      }
      bool duplicate = false;
      for (const auto& existing : levels[i]) duplicate = duplicate || existing == u;
      if (!duplicate) levels[i].push_back(u);
    }
  }
  return levels;
}

}  // namespace

Phi3Result Phi3Solver::Solve(const Eigen::VectorXd& zeta, double r_override,
                             const Eigen::VectorXd* warm_start) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  Phi3Result result;
  result.r = r_override > 0.0 ? r_override : spec_.safety.r;
  std::string error, note;
  if (!CheckInitialState(*fleet_, spec_, zeta, result.r, &error, &note)) {
    result.status = Phi3Status::kFailed;
    result.message = "invalid initial state: " + error;
    return result;
  }
  Phi3Problem& problem = ProblemFor(result.r);
  problem.SetInitialState(zeta);
  const int N = grid_.steps();
  const int nv = fleet_->size();
  const int J = problem.NumObjectives(), K = problem.NumConstraints();
  Eigen::VectorXd f(J), g(K), lower, upper;
  problem.Bounds(&lower, &upper);

  // 1. Rank candidate manoeuvres by one rollout each: every vehicle holds an input level
  // either for the whole horizon or for its first quarter (an evasive manoeuvre, then straight
  // on: full-horizon turns often leave S or end too close).
  const auto levels = InputLevels(*fleet_);
  const int short_hold = std::max(1, N / 4);
  const std::array<int, 2> holds = {N, short_hold};
  double total = 2.0;
  for (const auto& l : levels) total *= static_cast<double>(l.size());
  const bool enumerate = total <= options_.max_candidates;
  const int count = enumerate ? static_cast<int>(total) : options_.max_candidates;
  std::mt19937_64 rng(options_.seed);
  std::vector<int> choice(nv, 0);
  struct Candidate {
    std::vector<int> choice;
    int hold;
    double separation, violation;
  };
  std::vector<Candidate> candidates;
  candidates.reserve(count);
  Eigen::VectorXd u(problem.NumVariables());
  auto fill = [&](const Candidate& candidate) {
    for (int i = 0; i < nv; ++i) {
      const int m = fleet_->input_dim(i);
      const Eigen::VectorXd& level = levels[i][candidate.choice[i]];
      const Eigen::VectorXd& rest = levels[i][0];  // zero, clamped into the box
      for (int k = 0; k < N; ++k) {
        u.segment(fleet_->control_offset(i, N) + k * m, m) = k < candidate.hold ? level : rest;
      }
    }
  };
  for (int c = 0; c < count; ++c) {
    if (enumerate) {
      int rest = c / 2;
      for (int i = 0; i < nv; ++i) {
        choice[i] = rest % static_cast<int>(levels[i].size());
        rest /= static_cast<int>(levels[i].size());
      }
    } else {
      for (int i = 0; i < nv; ++i) {
        choice[i] = static_cast<int>(rng() % levels[i].size());
      }
    }
    Candidate candidate{choice, holds[c % 2], 0.0, 0.0};
    fill(candidate);
    if (!problem.Evaluate(u, false, &f, &g)) continue;
    candidate.separation = -f.maxCoeff();
    candidate.violation = K > 0 ? g.maxCoeff() : -INFINITY;
    candidates.push_back(std::move(candidate));
  }
  result.candidates_ranked = static_cast<int>(candidates.size());
  const double tol = options_.feasibility_tolerance;
  // Two orders, interleaved: feasible candidates first (largest separation first, then the
  // least infeasible), and by separation alone. The second matters where the best manoeuvre
  // held constant would leave S or end too close: the local solve repairs that late in the
  // horizon, while the separation, won early, stays.
  std::vector<int> feasible_first(candidates.size()), by_separation(candidates.size());
  std::iota(feasible_first.begin(), feasible_first.end(), 0);
  std::iota(by_separation.begin(), by_separation.end(), 0);
  std::stable_sort(feasible_first.begin(), feasible_first.end(), [&](int ia, int ib) {
    const Candidate& a = candidates[ia];
    const Candidate& b = candidates[ib];
    const bool fa = a.violation <= tol, fb = b.violation <= tol;
    if (fa != fb) return fa;
    if (fa) return a.separation > b.separation;
    return a.violation < b.violation;
  });
  std::stable_sort(by_separation.begin(), by_separation.end(), [&](int ia, int ib) {
    return candidates[ia].separation > candidates[ib].separation;
  });

  // 2. Local solves: the warm start first, then from the best few candidates. Distinct starts
  // only: candidates that differ just in vehicles far from the binding pair rank with the
  // same separation and would all lead to the same local solution.
  std::vector<int> chosen;
  size_t next_a = 0, next_b = 0;
  auto distinct = [&](int c) {
    for (int k : chosen) {
      if (k == c) return false;
      if (std::abs(candidates[k].separation - candidates[c].separation) <=
              1e-9 * (1.0 + std::abs(candidates[c].separation)) &&
          std::abs(candidates[k].violation - candidates[c].violation) <=
              1e-9 * (1.0 + std::abs(candidates[c].violation))) {
        return false;
      }
    }
    return true;
  };
  for (int turn = 0; static_cast<int>(chosen.size()) < options_.local_solves &&
                     (next_a < candidates.size() || next_b < candidates.size());
       ++turn) {
    std::vector<int>& order = turn % 2 == 0 ? feasible_first : by_separation;
    size_t& next = turn % 2 == 0 ? next_a : next_b;
    while (next < order.size() && !distinct(order[next])) ++next;
    if (next < order.size()) chosen.push_back(order[next++]);
  }
  const bool warm = warm_start != nullptr && warm_start->size() == u.size();
  const int solves = static_cast<int>(chosen.size()) + (warm ? 1 : 0);
  double best = -INFINITY, worst = INFINITY;
  int best_start = -1;
  MinimaxResult best_local;
  for (int s = 0; s < solves; ++s) {
    Phi3Start entry;
    if (warm && s == 0) {
      u = warm_start->cwiseMax(lower).cwiseMin(upper);
      if (problem.Evaluate(u, false, &f, &g)) {
        entry.candidate_separation = -f.maxCoeff();
        entry.candidate_violation = K > 0 ? g.maxCoeff() : -INFINITY;
      }
    } else {
      const Candidate& candidate = candidates[chosen[s - (warm ? 1 : 0)]];
      fill(candidate);
      entry.candidate_separation = candidate.separation;
      entry.candidate_violation = candidate.violation;
    }
    const auto local_start = Clock::now();
    MinimaxResult local = SolveLocal(zeta, u, result.r);
    entry.solver_status = local.status;
    entry.optimality = local.optimality;
    entry.iterations = local.iterations;
    entry.time_s = std::chrono::duration<double>(Clock::now() - local_start).count();
    result.iterations += local.iterations;
    result.evaluations += local.evaluations;
    entry.feasible = local.x.size() == u.size() && std::isfinite(local.objective) &&
                     local.max_violation <= tol;
    if (entry.feasible) {
      entry.value = -local.objective;
      worst = std::min(worst, entry.value);
      if (entry.value > best) {
        best = entry.value;
        best_start = s;
        result.controls = local.x;
        best_local = std::move(local);
      }
    }
    result.starts.push_back(entry);
  }
  if (best_start >= 0) result.spread = best - worst;

  // 3. Verify independently and report. Infeasible only on evidence: every local solve ran
  // to a stationary point of the constraint violation.
  bool all_infeasible = solves > 0;
  for (const Phi3Start& local : result.starts) {
    all_infeasible = all_infeasible && local.solver_status == SolverStatus::kInfeasible;
  }
  if (best_start < 0 && all_infeasible) {
    result.status = Phi3Status::kInfeasible;
    result.phi3 = 0.0;  // convention (42)
    result.message = "no feasible control: all " + std::to_string(solves) +
                     " local solves converged to a minimum of the constraint violation";
  } else if (best_start < 0) {
    result.status = Phi3Status::kFailed;
    result.phi3 = 0.0;
    result.message = "no feasible control found, but not every local solve proved "
                     "infeasibility (limits or failures); phi3 is unknown";
  } else {
    FleetTrajectory t(*fleet_, grid_, RolloutOptions{false, false, -1});
    t.Compute(zeta, result.controls);
    ProblemSpec spec = problem.spec();
    bool feasible = true;
    for (const Violation& v : CheckTrajectory(t, spec, tol)) {
      if (v.kind != "min_separation") feasible = false;  // rho_min is not a constraint of (42)
    }
    const int nd = grid_.sample_steps();
    const SeparationSummary grid_sep = SummarizeSeparation(t, nd, SeparationKind::kGrid);
    const SeparationSummary cont_sep =
        nd >= 1 ? SummarizeSeparation(t, nd, SeparationKind::kContinuous) : grid_sep;
    const double in_force = spec.safety.separation == SeparationKind::kGrid
                                ? grid_sep.distance_squared
                                : cont_sep.distance_squared;
    result.phi3 = best;
    result.min_distance = std::sqrt(in_force);
    result.min_distance_grid = std::sqrt(grid_sep.distance_squared);
    result.min_distance_continuous = std::sqrt(cont_sep.distance_squared);
    result.verified = feasible && std::abs(in_force - best) <= 1e-9 * (1.0 + std::abs(best));
    const Phi3Start& best_entry = result.starts[best_start];
    const SolverStatus best_status = best_entry.solver_status;
    const bool stalled_near_stationary =
        (best_status == SolverStatus::kStepFailure ||
         best_status == SolverStatus::kIterationLimit) &&
        best_entry.optimality <= options_.accept_optimality * (1.0 + std::abs(best));
    if (!result.verified) {
      result.status = Phi3Status::kFailed;
      result.message = "the checker disagrees with the solver's solution";
    } else if (best_status == SolverStatus::kConverged || stalled_near_stationary) {
      result.status = Phi3Status::kOptimal;
      std::ostringstream m;
      m << "best of " << solves << " local solves, ";
      if (best_status == SolverStatus::kConverged) {
        m << "converged";
      } else {
        m << "stopped by " << ToString(best_status) << " at stationarity " << best_entry.optimality
          << " (accepted: <= " << options_.accept_optimality << " (1 + |phi3|))";
      }
      result.message = m.str();
      result.zeta_gradient = problem.InitialStateGradient(
          result.controls, best_local.objective_multipliers, best_local.constraint_multipliers);
    } else {
      result.status = Phi3Status::kFailed;
      result.message = "best feasible value from a local solve that ended with " +
                       ToString(best_status) + " (a lower bound on phi3)";
    }
  }
  if (!note.empty()) result.message += "; note: " + note;
  result.time_s = std::chrono::duration<double>(Clock::now() - start).count();
  return result;
}

}  // namespace fleetrhc
