#include "fleetrhc/optimization/polak_he.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

namespace fleetrhc {

bool PolakHeOptions::Validate(std::string* error) const {
  auto fail = [&](const char* field, double value, const char* expected) {
    if (error != nullptr) {
      std::ostringstream out;
      out << field << " = " << value << ": expected " << expected;
      *error = out.str();
    }
    return false;
  };
  if (!(delta > 0.0) || !std::isfinite(delta)) return fail("delta", delta, "a finite number > 0");
  if (!(gamma >= 0.0) || !std::isfinite(gamma)) return fail("gamma", gamma, "a finite number >= 0");
  if (!(alpha > 0.0 && alpha < 1.0)) return fail("alpha", alpha, "a number in (0, 1)");
  if (!(beta > 0.0 && beta < 1.0)) return fail("beta", beta, "a number in (0, 1)");
  if (!(epsilon > 0.0)) return fail("epsilon", epsilon, "a number > 0 (may be +inf)");
  if (!(optimality_tolerance >= 0.0) || !std::isfinite(optimality_tolerance)) {
    return fail("optimality_tolerance", optimality_tolerance, "a finite number >= 0");
  }
  if (!(feasibility_tolerance >= 0.0) || !std::isfinite(feasibility_tolerance)) {
    return fail("feasibility_tolerance", feasibility_tolerance, "a finite number >= 0");
  }
  if (max_iterations < 1) return fail("max_iterations", max_iterations, "an integer >= 1");
  if (max_evaluations < 1) return fail("max_evaluations", max_evaluations, "an integer >= 1");
  if (max_step_reductions < 1) {
    return fail("max_step_reductions", max_step_reductions, "an integer >= 1");
  }
  if (!(max_time_s >= 0.0)) return fail("max_time_s", max_time_s, "a time >= 0 s (0 = none)");
  return true;
}

namespace {

double MaxOrMinusInf(const Eigen::VectorXd& v) {
  return v.size() == 0 ? -std::numeric_limits<double>::infinity() : v.maxCoeff();
}

bool AllFinite(const Eigen::VectorXd& f, const Eigen::VectorXd& g) {
  return f.allFinite() && g.allFinite();
}

// mu over the active list from the previous multipliers by piece (all zero: a cold start).
void WarmStart(const std::vector<int>& active, const Eigen::VectorXd& by_piece,
               Eigen::VectorXd* mu) {
  for (size_t a = 0; a < active.size(); ++a) (*mu)(a) = by_piece(active[a]);
}

void StoreMultipliers(const std::vector<int>& active, const Eigen::VectorXd& mu,
                      Eigen::VectorXd* by_piece) {
  for (size_t a = 0; a < active.size(); ++a) (*by_piece)(active[a]) = mu(a);
}

}  // namespace

MinimaxResult SolvePolakHe(MinimaxProblem& problem, const Eigen::VectorXd& x0,
                           const PolakHeOptions& options) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  MinimaxResult result;
  const int n = problem.NumVariables();
  const int J = problem.NumObjectives();
  const int K = problem.NumConstraints();
  auto finish = [&](SolverStatus status, std::string message) {
    result.status = status;
    result.message = std::move(message);
    result.time_s = std::chrono::duration<double>(Clock::now() - start).count();
    return result;
  };
  std::string error;
  if (!options.Validate(&error)) return finish(SolverStatus::kNumericalFailure, error);
  if (x0.size() != n || J < 1) {
    return finish(SolverStatus::kNumericalFailure,
                  "x0 has " + std::to_string(x0.size()) + " entries, expected " +
                      std::to_string(n) + "; objectives: " + std::to_string(J));
  }

  // Constraints enter the subproblem when within constraint_epsilon of psi+. When a step
  // fails with that working set, the iteration is redone with the paper's epsilon, which
  // also brings in the constraints that blocked the step.
  const double reduced_epsilon =
      options.constraint_epsilon < 0.0 ? options.epsilon : options.constraint_epsilon;
  double constraint_epsilon = reduced_epsilon;
  // Workspace, allocated once.
  Eigen::VectorXd lower, upper;
  problem.Bounds(&lower, &upper);
  Eigen::VectorXd x = x0.cwiseMax(lower).cwiseMin(upper);
  Eigen::VectorXd f(J), g(K), f_trial(J), g_trial(K), x_trial(n), h(n);
  Eigen::VectorXd h_lower(n), h_upper(n);
  // Each piece's gradient lives in its own column of G, zero outside its support; a problem
  // with sparse gradients then writes (and the QP reads) only the supports.
  const bool sparse = problem.HasSparseGradients();
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(n, J + K);
  std::vector<int> support_begin(J + K + 1, 0), support_index, range_begin(J + K + 1, 0);
  std::vector<std::pair<int, int>> ranges;
  int max_support = 0;
  if (sparse) {
    std::vector<int> indices;
    for (int piece = 0; piece < J + K; ++piece) {
      if (piece < J) {
        problem.ObjectiveSupport(piece, &indices);
      } else {
        problem.ConstraintSupport(piece - J, &indices);
      }
      support_index.insert(support_index.end(), indices.begin(), indices.end());
      support_begin[piece + 1] = static_cast<int>(support_index.size());
      max_support = std::max(max_support, static_cast<int>(indices.size()));
      for (size_t t = 0; t < indices.size(); ++t) {
        if (t == 0 || indices[t] != indices[t - 1] + 1) {
          ranges.emplace_back(indices[t], indices[t] + 1);
        } else {
          ranges.back().second = indices[t] + 1;
        }
      }
      range_begin[piece + 1] = static_cast<int>(ranges.size());
    }
  }
  Eigen::VectorXd support_values(std::max(1, max_support));
  Eigen::VectorXd c(J + K), mu(J + K);
  std::vector<int> active;  // piece index: j for objectives, J + k for constraints
  active.reserve(J + K);
  SimplexQp qp(n, J + K, options.qp);
  result.active_set_sizes.reserve(std::min(options.max_iterations, 100000));

  auto evaluate = [&](const Eigen::VectorXd& at, bool gradients, Eigen::VectorXd* fv,
                      Eigen::VectorXd* gv) {
    ++result.evaluations;
    return problem.Evaluate(at, gradients, fv, gv) && AllFinite(*fv, *gv);
  };
  auto record = [&](double psi0, double psi_plus) {
    result.x = x;
    result.objective = psi0;
    result.max_violation = psi_plus;
  };

  if (!evaluate(x, true, &f, &g)) {
    record(NAN, NAN);
    return finish(SolverStatus::kNumericalFailure, "non-finite values at the starting point");
  }
  double psi0 = f.maxCoeff();
  double psi = MaxOrMinusInf(g);
  double psi_plus = std::max(0.0, psi);
  record(psi0, psi_plus);
  // Multipliers by piece, to warm-start the next subproblem (its active set is similar).
  Eigen::VectorXd mu_by_piece = Eigen::VectorXd::Zero(J + K);

  for (int iteration = 0;; ++iteration) {
    result.iterations = iteration;
    if (iteration >= options.max_iterations) {
      return finish(SolverStatus::kIterationLimit, "iteration limit reached");
    }
    if (options.max_time_s > 0.0 &&
        std::chrono::duration<double>(Clock::now() - start).count() > options.max_time_s) {
      return finish(SolverStatus::kTimeLimit, "time limit reached");
    }
    const bool feasible = psi <= options.feasibility_tolerance;
    // Epsilon-active pieces, their offsets c and gradients (columns of G).
    active.clear();
    for (int j = 0; j < J; ++j) {
      if (f(j) >= psi0 - options.epsilon) active.push_back(j);
    }
    for (int k = 0; k < K; ++k) {
      if (g(k) >= psi_plus - constraint_epsilon) active.push_back(J + k);
    }
    const int p = static_cast<int>(active.size());
    result.active_set_sizes.push_back(p);
    bool finite = true;
    for (int a = 0; a < p; ++a) {
      const int piece = active[a];
      c(a) = piece < J ? f(piece) - psi0 - options.gamma * psi_plus : g(piece - J) - psi_plus;
      ++result.gradient_evaluations;
      if (!sparse) {
        if (piece < J) {
          problem.ObjectiveGradient(piece, G.col(piece));
        } else {
          problem.ConstraintGradient(piece - J, G.col(piece));
        }
        finite = finite && G.col(piece).allFinite();
        continue;
      }
      if (piece < J) {
        problem.ObjectiveGradientOnSupport(piece, support_values.data());
      } else {
        problem.ConstraintGradientOnSupport(piece - J, support_values.data());
      }
      double* column = G.col(piece).data();
      for (int t = support_begin[piece]; t < support_begin[piece + 1]; ++t) {
        const double value = support_values(t - support_begin[piece]);
        finite = finite && std::isfinite(value);
        column[support_index[t]] = value;
      }
    }
    if (!finite) return finish(SolverStatus::kNumericalFailure, "non-finite gradient");
    QpColumns columns;
    columns.data = G.data();
    columns.rows = n;
    columns.stride = n;
    columns.index = active.data();
    columns.count = p;
    if (sparse) {
      columns.range_begin = range_begin.data();
      columns.ranges = ranges.data();
    }
    h_lower = lower - x;
    h_upper = upper - x;
    WarmStart(active, mu_by_piece, &mu);
    const SimplexQpResult qp_result =
        qp.Solve(columns, c, options.delta, h_lower, h_upper, true, h, mu);
    mu_by_piece.setZero();
    StoreMultipliers(active, mu, &mu_by_piece);
    const double theta = qp_result.primal;  // >= theta(x); the direction's own model value
    // Multipliers, normalised so that those on the objectives sum to 1.
    double mu_objectives = 0.0;
    for (int a = 0; a < p; ++a) {
      if (active[a] < J) mu_objectives += mu(a);
    }
    result.objective_multipliers.setZero(J);
    result.constraint_multipliers.setZero(K);
    for (int a = 0; a < p; ++a) {
      const double m = mu_objectives > 0.0 ? mu(a) / mu_objectives : mu(a);
      if (active[a] < J) {
        result.objective_multipliers(active[a]) = m;
      } else {
        result.constraint_multipliers(active[a] - J) = m;
      }
    }
    result.optimality = std::max(0.0, -qp_result.dual);
    if (!std::isfinite(theta)) {
      return finish(SolverStatus::kNumericalFailure, "non-finite optimality function theta");
    }
    // Stationary: q(mu) <= theta(x) <= 0 and q(mu) close to 0 certify it.
    if (-qp_result.dual <= options.optimality_tolerance * (1.0 + std::abs(psi0))) {
      if (feasible) return finish(SolverStatus::kConverged, "theta(x) ~ 0 at a feasible point");
      return finish(SolverStatus::kInfeasible,
                    "stationary for the constraint violation with psi+ = " +
                        std::to_string(psi_plus) + ": no feasible point found");
    }
    if (theta >= 0.0) {
      return finish(SolverStatus::kStepFailure,
                    "the direction subproblem gave no descent (theta = " + std::to_string(theta) +
                        ")");
    }
    // Armijo step: largest beta^l passing the test.
    // The full step is usually accepted, so its trial is evaluated with gradients: then the
    // accepted point needs no second evaluation.
    double step = 1.0;
    bool accepted = false;
    int accepted_at = -1;
    for (int l = 0; l < options.max_step_reductions; ++l, step *= options.beta) {
      if (result.evaluations >= options.max_evaluations) {
        return finish(SolverStatus::kEvaluationLimit, "evaluation limit reached");
      }
      x_trial = (x + step * h).cwiseMax(lower).cwiseMin(upper);
      if (!evaluate(x_trial, l == 0, &f_trial, &g_trial)) continue;  // shrink past NaN regions
      accepted_at = l;
      const double psi0_t = f_trial.maxCoeff();
      const double psi_t = MaxOrMinusInf(g_trial);
      if (feasible) {
        accepted = psi0_t - psi0 <= options.alpha * step * theta &&
                   psi_t <= options.feasibility_tolerance;
      } else {
        accepted = std::max(0.0, psi_t) - psi_plus <= options.alpha * step * theta;
      }
      if (accepted) break;
    }
    if (!accepted) {
      if (constraint_epsilon < options.epsilon) {
        constraint_epsilon = options.epsilon;  // retry this iteration with every constraint
        result.active_set_sizes.pop_back();
        // The full-step trial was evaluated with gradients: the problem's gradients now refer
        // to that rejected point. Re-evaluate at x so the retry's subproblem is at x.
        if (!evaluate(x, true, &f, &g)) {
          return finish(SolverStatus::kNumericalFailure, "non-finite values at the iterate");
        }
        --iteration;
        continue;
      }
      return finish(SolverStatus::kStepFailure, "no step passed the Armijo test");
    }
    constraint_epsilon = reduced_epsilon;
    x = x_trial;
    if (accepted_at == 0) {
      f.swap(f_trial);
      g.swap(g_trial);
    } else if (!evaluate(x, true, &f, &g)) {
      return finish(SolverStatus::kNumericalFailure, "non-finite values at an accepted point");
    }
    psi0 = f.maxCoeff();
    psi = MaxOrMinusInf(g);
    psi_plus = std::max(0.0, psi);
    record(psi0, psi_plus);
  }
}

}  // namespace fleetrhc
