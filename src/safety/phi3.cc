#include "fleetrhc/safety/phi3.h"

#include "fleetrhc/problem/separation.h"
#include "safety/phi3_starts.h"
#include "safety/split_mix.h"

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

std::string ToString(Phi3Starts starts) {
  return starts == Phi3Starts::kRandom ? "random" : "structured";
}

std::string ToString(Phi3Status status) {
  switch (status) {
    case Phi3Status::kOptimal: return "optimal";
    case Phi3Status::kLocal: return "local";
    case Phi3Status::kInfeasible: return "infeasible";
    case Phi3Status::kFailed: return "failed";
  }
  return "failed";
}

bool FromString(const std::string& name, Phi3Status* status) {
  for (Phi3Status s : {Phi3Status::kOptimal, Phi3Status::kLocal, Phi3Status::kInfeasible,
                       Phi3Status::kFailed}) {
    if (name == ToString(s)) {
      *status = s;
      return true;
    }
  }
  return false;
}

bool Phi3Options::Validate(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error != nullptr) *error = m;
    return false;
  };
  if (local_solves < 1) {
    return fail("local_solves = " + std::to_string(local_solves) + ": expected >= 1");
  }
  if (random_starts < 0) {
    return fail("random_starts = " + std::to_string(random_starts) + ": expected >= 0");
  }
  if (min_local_solves < 1) {
    return fail("min_local_solves = " + std::to_string(min_local_solves) + ": expected >= 1");
  }
  if (max_combinations < 1) {
    return fail("max_combinations = " + std::to_string(max_combinations) + ": expected >= 1");
  }
  if (!(agreement >= 0.0) || !std::isfinite(agreement)) {
    return fail("agreement: expected a finite number >= 0");
  }
  if (!(feasibility_tolerance >= 0.0) || !std::isfinite(feasibility_tolerance)) {
    return fail("feasibility_tolerance: expected a finite number >= 0");
  }
  if (!(max_time_s >= 0.0) || !std::isfinite(max_time_s)) {
    return fail("max_time_s: expected a finite number >= 0 (0: no limit)");
  }
  if (!(refutation_threshold >= 0.0) || !std::isfinite(refutation_threshold)) {
    return fail("refutation_threshold: expected a finite number >= 0 (0: none)");
  }
  if (std::isnan(prove_below)) return fail("prove_below: expected a number (infinity: always)");
  if (first_bound_nodes < 0) {
    return fail("first_bound_nodes = " + std::to_string(first_bound_nodes) + ": expected >= 0");
  }
  if (refutation_nodes < 1) {
    return fail("refutation_nodes = " + std::to_string(refutation_nodes) + ": expected >= 1");
  }
  if (!(optimality_gap >= 0.0) || !std::isfinite(optimality_gap)) {
    return fail("optimality_gap: expected a finite number >= 0");
  }
  std::string sub;
  if (!polak_he.Validate(&sub)) return fail("polak_he." + sub);
  if (!ipopt.Validate(&sub)) return fail("ipopt." + sub);
  if (!bound.Validate(&sub)) return fail("bound." + sub);
  return true;
}

bool CheckInitialState(const Fleet& fleet, const InitialRegion& region, const Eigen::VectorXd& zeta,
                       std::string* error, std::string* note) {
  auto fail = [&](const std::string& m) {
    if (error != nullptr) *error = m;
    return false;
  };
  if (zeta.size() != fleet.total_state_dim()) {
    return fail("expected " + std::to_string(fleet.total_state_dim()) + " state entries, found " +
                std::to_string(zeta.size()));
  }
  if (!zeta.allFinite()) return fail("expected finite states");
  const TerminalSet& set = region.region;
  const double r = region.separation;
  auto position = [&](int i) { return fleet.PositionOf(zeta, i); };
  for (int i = 0; i < fleet.size(); ++i) {
    const double distance = (position(i) - set.center).norm();
    const double allowed = set.radius;
    // Relative slack for rounding: S grown by eta is R + eta, or (R - e) + (e + eta) from a
    // planning spec.
    if (distance > allowed * (1.0 + 1e-12)) {
      std::ostringstream out;
      out << "vehicle " << i << " is " << distance << " m from the centre of S: expected <= "
          << allowed << " m (zeta must lie in S"
          << (region.measured ? " grown by the measurement error)" : ")");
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
        const bool measured = region.measured;
        out << (measured ? "zeta is not a measured state of I(r): vehicles "
                         : "zeta is not in I(r): vehicles ")
            << i << " and " << j << " are " << d << " m apart, less than "
            << (measured ? "r - 2 eta = " : "r = ") << r << " m";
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
    : Phi3Solver(fleet, grid, PlanningSpec(spec, grid.sample_time()), options) {}

Phi3Solver::Phi3Solver(const Fleet& fleet, const TimeGrid& grid, const PlanningSpec& planning,
                       const Phi3Options& options, std::shared_ptr<Phi3Descriptions> shared)
    : fleet_(&fleet),
      grid_(grid),
      planning_(planning),
      options_(options),
      descriptions_(shared != nullptr
                        ? std::move(shared)
                        : std::make_shared<Phi3Descriptions>(fleet, grid, planning.problem())) {
  // The shared descriptions must be of this solver's problem (the terminal separation
  // aside, which each description sets).
  const TimeGrid& g = descriptions_->grid();
  const SafetySpec& a = descriptions_->spec().safety;
  const SafetySpec& b = planning.problem().safety;
  const bool same_grid = g.steps() == grid.steps() && g.horizon() == grid.horizon() &&
                         g.sample_time() == grid.sample_time() &&
                         g.integrator() == grid.integrator();
  const bool same_safety = a.rho_min == b.rho_min && a.separation == b.separation &&
                           a.terminal_set.radius == b.terminal_set.radius &&
                           a.terminal_set.center == b.terminal_set.center;
  if (&descriptions_->fleet() != &fleet || !same_grid || !same_safety) {
    throw std::invalid_argument(
        "phi3: the shared problem descriptions are of another fleet, grid or problem");
  }
  std::string error;
  if (!options_.Validate(&error)) throw std::invalid_argument("phi3 options: " + error);
  if (fleet.size() < 2) {
    throw std::invalid_argument("phi3: the fleet has " + std::to_string(fleet.size()) +
                                " vehicle: expected at least 2");
  }
  starts_ = std::make_unique<internal::StartLibrary>(fleet, grid);
}

Phi3Solver::~Phi3Solver() = default;

Phi3Problem& Phi3Solver::ProblemFor(double r) {
  auto it = problems_.find(r);
  if (it == problems_.end()) {
    it = problems_.emplace(r, std::make_unique<Phi3Problem>(descriptions_->At(r))).first;
  }
  return *it->second;
}

Phi3BoundSolver& Phi3Solver::BoundFor(double r) {
  auto it = bounds_.find(r);
  if (it == bounds_.end()) {
    ProblemSpec at_r = spec();
    at_r.safety.r = r;
    it = bounds_.emplace(r, std::make_unique<Phi3BoundSolver>(*fleet_, grid_, at_r,
                                                              options_.bound)).first;
  }
  return *it->second;
}

MinimaxResult Phi3Solver::SolveLocal(const Eigen::VectorXd& zeta, const Eigen::VectorXd& u0,
                                     double r) {
  Phi3Problem& problem = ProblemFor(r > 0.0 ? r : spec().safety.r);
  problem.SetInitialState(zeta);
  deadline_s_ = 0.0;  // neither the last Solve's budget nor its `enough`
  enough_ = INFINITY;
  return LocalSolve(problem, u0);
}

MinimaxResult Phi3Solver::LocalSolve(Phi3Problem& problem, const Eigen::VectorXd& u0) {
  if (options_.backend == Phi3Backend::kIpopt) return SolveWithIpopt(problem, u0, options_.ipopt);
  PolakHeOptions ph = options_.polak_he;
  if (std::isfinite(enough_)) ph.target = -enough_;  // (45) minimises -phi2
  if (deadline_s_ > 0.0) {
    const double left = std::max(1e-3, deadline_s_ - Seconds());
    ph.max_time_s = ph.max_time_s > 0.0 ? std::min(ph.max_time_s, left) : left;
  }
  return SolvePolakHe(problem, u0, ph);
}

double Phi3Solver::Seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - solve_start_).count();
}

Phi3Bound Phi3Solver::Bound(const Eigen::VectorXd& zeta, const Eigen::VectorXd& controls,
                            double r, double target) {
  return BoundFor(r > 0.0 ? r : spec().safety.r).Prove(zeta, controls, target);
}

void Phi3Solver::RandomControls(int index, Eigen::VectorXd* u) const {
  // Each vehicle: one to three segments, each a constant input level (every input at 0 or a
  // bound) or a uniform random input, from (seed, index) alone.
  std::mt19937_64 rng(internal::SplitMix64(options_.seed * 0x9e3779b97f4a7c15ULL +
                                           static_cast<uint64_t>(index)));
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const int N = grid_.steps();
  u->resize(fleet_->total_control_dim(N));
  for (int i = 0; i < fleet_->size(); ++i) {
    const Eigen::VectorXd& lo = fleet_->model(i).InputLower();
    const Eigen::VectorXd& hi = fleet_->model(i).InputUpper();
    const int m = fleet_->input_dim(i), offset = fleet_->control_offset(i, N);
    const int segments = 1 + static_cast<int>(unit(rng) * 3.0);
    int k = 0;
    for (int segment = 0; segment < segments; ++segment) {
      const int end = segment + 1 == segments ? N : k + static_cast<int>(unit(rng) * (N - k));
      Eigen::VectorXd level(m);
      const bool corner = unit(rng) < 0.7;
      for (int c = 0; c < m; ++c) {
        if (corner) {
          const int which = static_cast<int>(unit(rng) * 3.0);
          level(c) = which == 0 ? std::clamp(0.0, lo(c), hi(c)) : (which == 1 ? lo(c) : hi(c));
        } else {
          level(c) = lo(c) + unit(rng) * (hi(c) - lo(c));
        }
      }
      for (; k < end; ++k) u->segment(offset + k * m, m) = level;
    }
  }
}

bool Phi3Solver::Repair(Phi3Problem& problem, const std::vector<int>& pinned,
                        Eigen::VectorXd* u) {
  const int N = grid_.steps();
  Eigen::VectorXd lower, upper;
  fleet_->ControlBounds(N, &lower, &upper);
  bool any = false;
  // Pinned controls may move a quarter of their range: enough to repair (e.g. ease an
  // acceleration), not to switch the evasive side.
  for (int i = 0; i < fleet_->size(); ++i) {
    const int m = fleet_->input_dim(i), offset = fleet_->control_offset(i, N);
    const Eigen::VectorXd play =
        0.25 * (fleet_->model(i).InputUpper() - fleet_->model(i).InputLower());
    for (int k = 0; k < std::min(pinned[i], N); ++k) {
      const auto x = u->segment(offset + k * m, m);
      lower.segment(offset + k * m, m) = (x - play).cwiseMax(lower.segment(offset + k * m, m));
      upper.segment(offset + k * m, m) = (x + play).cwiseMin(upper.segment(offset + k * m, m));
      any = true;
    }
  }
  if (!any) return false;
  problem.SetControlBox(lower, upper);
  const MinimaxResult local = LocalSolve(problem, *u);
  problem.ResetControlBox();
  if (local.x.size() != u->size() || !std::isfinite(local.max_violation)) return false;
  // Nearer to feasible is a better start for the full solve even when not there yet.
  Eigen::VectorXd f(problem.NumObjectives()), g(problem.NumConstraints());
  const double before =
      problem.Evaluate(*u, false, &f, &g) && g.size() > 0 ? g.maxCoeff() : INFINITY;
  if (local.max_violation < before) *u = local.x;
  return local.max_violation <= options_.feasibility_tolerance;
}

Phi3Result Phi3Solver::Solve(const Eigen::VectorXd& zeta, double r_override,
                             const Eigen::VectorXd* warm_start, double enough) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  solve_start_ = start;
  deadline_s_ = options_.max_time_s;
  enough_ = std::isnan(enough) ? INFINITY : enough;
  Phi3Result result;
  result.r = r_override > 0.0 ? r_override : spec().safety.r;
  std::string error, note;
  // Under a disturbance bound zeta is measured: its pairs may be 2 (e + eta) closer than the
  // planned r + 2e, i.e. r - 2 eta apart, as InitialRegionOf says.
  if (!CheckInitialState(*fleet_, planning_.InitialRegionFor(result.r), zeta, &error, &note)) {
    result.status = Phi3Status::kFailed;
    result.message = "invalid initial state: " + error;
    return result;
  }
  Phi3Problem& problem = ProblemFor(result.r);
  problem.SetInitialState(zeta);
  const int J = problem.NumObjectives(), K = problem.NumConstraints();
  const double tol = options_.feasibility_tolerance;
  Eigen::VectorXd f(J), g(K), lower, upper;
  problem.Bounds(&lower, &upper);

  // 1. The a-priori bound, then the starts: the best distinct combinations of evasive
  // manoeuvres (phi3_starts.h).
  Phi3BoundSolver& bounds = BoundFor(result.r);
  const Phi3Bound apriori = bounds.Apriori(zeta);
  result.upper_bound = apriori.upper_bound;
  result.bound = apriori;
  std::vector<internal::Combination> combinations;
  if (options_.starts == Phi3Starts::kStructured) {
    starts_->Build(zeta, problem.spec(), apriori.upper_bound, tol);
    combinations =
        starts_->Best(options_.local_solves, options_.max_combinations, &result.combinations);
    // The roundabouts right after the best combination, so that the adaptive stop (after
    // min_local_solves) never skips them.
    std::vector<internal::Combination> rotations = starts_->Rotations(combinations);
    combinations.insert(combinations.begin() + std::min<size_t>(1, combinations.size()),
                        rotations.begin(), rotations.end());
  }

  // 2. Local solves: the warm start first, then the combinations in order, each repaired with
  // its evasive part pinned when it violates a constraint later in the horizon.
  const bool warm = warm_start != nullptr && warm_start->size() == lower.size();
  double best = -INFINITY, worst = INFINITY;
  int best_start = -1;
  MinimaxResult best_local;
  std::vector<double> maxima;  // distinct local maxima (values)
  int agreeing = 0;            // starts that reached the best value
  bool proven = false, tried_bound = false, tried_first = false;
  auto same_value = [&](double a, double b) {
    return std::abs(a - b) <= options_.agreement * (1.0 + std::abs(b));
  };
  // The relaxation is wanted while it could prove something worth its cost.
  auto proving = [&] { return options_.prove && best < options_.prove_below; };
  auto try_bound = [&](int nodes) {
    tried_bound = nodes == 0;  // a full attempt (a first, smaller one may be repeated)
    const Phi3Bound b =
        bounds.Prove(zeta, result.controls, best * (1.0 + options_.optimality_gap), nodes);
    if (b.upper_bound < result.upper_bound) {
      result.upper_bound = b.upper_bound;
      result.bound = b;
    }
    proven = result.upper_bound <= best * (1.0 + options_.optimality_gap);
  };
  Eigen::VectorXd u;
  std::vector<int> pinned;
  int total = 0;  // local solves run
  // One local solve from u (repaired first, pinned, when it violates a constraint); true when
  // the multi-start should stop (the a-priori bound met, or the time budget spent).
  auto run = [&](const std::string& origin, bool repair) {
    Phi3Start entry;
    entry.origin = origin;
    ++total;
    if (problem.Evaluate(u, false, &f, &g)) {
      entry.candidate_separation = -f.maxCoeff();
      entry.candidate_violation = K > 0 ? g.maxCoeff() : -INFINITY;
    }
    const auto local_start = Clock::now();
    if (repair && entry.candidate_violation > tol) entry.repaired = Repair(problem, pinned, &u);
    MinimaxResult local = LocalSolve(problem, u);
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
      if (std::none_of(maxima.begin(), maxima.end(),
                       [&](double v) { return same_value(v, entry.value); })) {
        maxima.push_back(entry.value);
      }
      if (best_start < 0 || (entry.value > best && !same_value(entry.value, best))) {
        agreeing = 1;
      } else if (same_value(entry.value, best)) {
        ++agreeing;
      }
      if (entry.value > best) {
        best = entry.value;
        best_start = total - 1;
        result.controls = local.x;
        best_local = std::move(local);
        tried_bound = false;
      }
    }
    result.starts.push_back(entry);
    if (deadline_s_ > 0.0 && Seconds() >= deadline_s_) return true;  // the budget is spent
    if (best_start >= 0 && best >= enough_) return true;  // all the caller needs to know
    if (best_start >= 0 && best >= apriori.upper_bound * (1.0 - 1e-12)) {
      proven = true;  // the a-priori bound is met
      return true;
    }
    return false;
  };
  bool stop = false;
  if (warm) {
    u = warm_start->cwiseMax(lower).cwiseMin(upper);
    stop = run("warm start", false);
  }
  if (options_.starts == Phi3Starts::kRandom) {
    for (int s = 0; s < options_.local_solves && !stop; ++s) {
      RandomControls(s, &u);
      stop = run("random " + std::to_string(s), false);
    }
  } else {
    // The combinations in order; adaptive: after min_local_solves, two distinct starts that
    // agree on the best value end it (when `prove`, only once the relaxation proves it).
    for (size_t c = 0; c < combinations.size() && !stop; ++c) {
      starts_->Controls(combinations[c], &u, &pinned);
      stop = run(starts_->Describe(combinations[c]), true);
      if (stop || best_start < 0) continue;
      if (options_.adaptive && proving() && options_.first_bound_nodes > 0 && !tried_first) {
        tried_first = true;
        try_bound(options_.first_bound_nodes);
        if (proven) break;
      }
      if (options_.adaptive && static_cast<int>(c) + 1 >= options_.min_local_solves &&
          agreeing >= 2) {
        if (!proving()) break;
        if (!tried_bound) try_bound(0);
        if (proven) break;
      }
    }
    // Random starts, a family independent of the structured one, unless a bound already
    // proved the value (they catch the multi-body encounters the combinations miss).
    if (!stop && !proven && options_.random_starts > 0) {
      if (proving() && best_start >= 0 && !tried_bound) try_bound(0);
      for (int s = 0; s < options_.random_starts && !stop && !proven; ++s) {
        RandomControls(s, &u);
        stop = run("random " + std::to_string(s), false);
      }
    }
  }
  result.distinct_maxima = static_cast<int>(maxima.size());
  if (best_start >= 0) result.spread = best - worst;

  // 4. Verify independently and report what is known.
  int at_minimum = 0;  // local solves that ended at a minimum of the violation
  for (const Phi3Start& local : result.starts) {
    at_minimum += local.solver_status == SolverStatus::kInfeasible ? 1 : 0;
  }
  std::ostringstream m;
  if (best_start < 0 && at_minimum > 0) {
    result.status = Phi3Status::kInfeasible;
    result.phi3 = 0.0;  // convention (42)
    m << "no feasible control found: " << at_minimum << " of " << total
      << " local solves converged to a minimum of the constraint violation (evidence, not a "
         "proof)";
  } else if (best_start < 0) {
    result.status = Phi3Status::kFailed;
    result.phi3 = 0.0;
    m << "no feasible control found, but not every local solve proved infeasibility (limits "
         "or failures); phi3 is unknown";
  } else {
    FleetTrajectory t(*fleet_, grid_, RolloutOptions{false, false, -1});
    t.Compute(zeta, result.controls);
    bool feasible = true;
    for (const Violation& v : CheckTrajectory(t, problem.spec(), tol)) {
      if (v.kind != "min_separation") feasible = false;  // rho_min is not a constraint of (42)
    }
    const int nd = grid_.sample_steps();
    const SeparationSummary grid_sep = SummarizeSeparation(t, nd, SeparationKind::kGrid);
    const SeparationSummary cont_sep =
        nd >= 1 ? SummarizeSeparation(t, nd, SeparationKind::kContinuous) : grid_sep;
    const double in_force = problem.spec().safety.separation == SeparationKind::kGrid
                                ? grid_sep.distance_squared
                                : cont_sep.distance_squared;
    result.phi3 = best;
    result.min_distance = std::sqrt(in_force);
    result.min_distance_grid = std::sqrt(grid_sep.distance_squared);
    result.min_distance_continuous = std::sqrt(cont_sep.distance_squared);
    result.verified = feasible && std::abs(in_force - best) <= 1e-9 * (1.0 + std::abs(best));
    const bool enough_known = best >= enough_;
    if (!proven && proving() && !tried_bound && !enough_known) try_bound(0);
    proven = result.upper_bound <= best * (1.0 + options_.optimality_gap);
    // Below the refutation threshold and not proven: is phi3 < threshold provable?
    const double threshold = options_.refutation_threshold;
    if (options_.prove && !proven && best < threshold && result.upper_bound >= threshold) {
      const Phi3Bound b = bounds.Prove(zeta, result.controls, threshold * (1.0 - 1e-9),
                                       options_.refutation_nodes);
      if (b.upper_bound < result.upper_bound) {
        result.upper_bound = b.upper_bound;
        result.bound = b;
      }
      proven = result.upper_bound <= best * (1.0 + options_.optimality_gap);
    }
    if (!result.verified) {
      result.status = Phi3Status::kFailed;
      m << "the checker disagrees with the solver's solution";
    } else {
      result.status = proven ? Phi3Status::kOptimal : Phi3Status::kLocal;
      m << "best of " << result.starts.size() << " local solves (" << result.distinct_maxima
        << " distinct local maxima)";
      if (enough_known && !proven) {
        m << ", stopped at phi3 >= " << enough_ << " m^2 as asked (a lower bound)";
      }
      if (proven) {
        m << ", proven within " << (result.upper_bound / best - 1.0) << " by the "
          << result.bound.method << " bound";
      } else if (std::isfinite(result.upper_bound)) {
        m << "; the best upper bound proven (" << result.bound.method << ") is "
          << result.upper_bound << " m^2";
      }
    }
    result.gap = std::isfinite(result.upper_bound) && best > 0.0
                     ? std::max(0.0, result.upper_bound / best - 1.0)
                     : (result.upper_bound <= 0.0 ? 0.0 : INFINITY);
    // d phi3 / d zeta from the multipliers where the best solve ended stationary.
    const SolverStatus st = best_local.status;
    const bool stationary = st == SolverStatus::kConverged ||
                            ((st == SolverStatus::kStepFailure ||
                              st == SolverStatus::kIterationLimit) &&
                             best_local.optimality <= 1e-4 * (1.0 + std::abs(best)));
    if (result.verified && stationary) {
      result.zeta_gradient = problem.InitialStateGradient(
          result.controls, best_local.objective_multipliers, best_local.constraint_multipliers);
    }
  }
  result.message = m.str();
  if (!note.empty()) result.message += "; note: " + note;
  result.time_s = std::chrono::duration<double>(Clock::now() - start).count();
  return result;
}

}  // namespace fleetrhc
