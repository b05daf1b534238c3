#include "fleetrhc/optimization/polak_he.h"

#include "fleetrhc/optimization/metric_qp.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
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
  if (std::isnan(target)) return fail("target", target, "a number (-inf: none)");
  if (!(metric_constraint_weight >= 1.0) || !std::isfinite(metric_constraint_weight)) {
    return fail("metric_constraint_weight", metric_constraint_weight, "a finite number >= 1");
  }
  if (!(metric_gamma > 0.0) || !std::isfinite(metric_gamma)) {
    return fail("metric_gamma", metric_gamma, "a finite number > 0");
  }
  if (!(metric_regularization > 0.0) || !std::isfinite(metric_regularization)) {
    return fail("metric_regularization", metric_regularization, "a finite number > 0");
  }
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

// Working-set augmentations of one metric iteration (PolakHeMetric::kProblem).
constexpr int kMaxAugmentations = 4;
constexpr size_t kAugmentationBatch = 8;  // constraints added per augmentation
constexpr int kMetricStepReductions = 20;
// The metric's Levenberg-Marquardt damping delta_B / max diag(B): up by 1000 after a failed
// metric step, down by 10 after a full step accepted.
constexpr double kMinDamping = 1e-10, kMaxDamping = 1e2, kDampingUp = 1e3, kDampingDown = 0.1;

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
  if (!options.Validate(&error)) return finish(SolverStatus::kInvalidInput, error);
  if (x0.size() != n || J < 1) {
    return finish(SolverStatus::kInvalidInput,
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
  // The metric (PolakHeMetric::kProblem): for one objective piece with a model.
  const bool with_metric =
      options.metric == PolakHeMetric::kProblem && J == 1 && problem.HasObjectiveMetric();
  std::unique_ptr<MetricQp> metric_qp;
  if (with_metric) metric_qp = std::make_unique<MetricQp>(n, J + K);
  std::vector<MinimaxProblem::MetricBlock> blocks;
  Eigen::VectorXd weights(with_metric ? J + K : 0), c_metric(with_metric ? J + K : 0);
  bool identity_only = false;  // this iteration: the metric's step failed
  std::vector<char> sticky(with_metric ? K : 0, 0);  // constraints the metric's steps met
  int augmentations = 0;  // of this iteration's working set
  std::vector<std::pair<double, int>> violated;  // (-g, k) at a rejected metric step
  double damping = kMinDamping;  // of the metric, relative to its largest diagonal entry
  result.active_set_sizes.reserve(std::min(options.max_iterations, 100000));
  result.log.reserve(std::min(options.max_iterations, 100000));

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
    if (feasible && psi0 <= options.target) {
      return finish(SolverStatus::kTargetReached, "a feasible iterate reached the target");
    }
    // Epsilon-active pieces, their offsets c and gradients (columns of G).
    active.clear();
    for (int j = 0; j < J; ++j) {
      if (f(j) >= psi0 - options.epsilon) active.push_back(j);
    }
    const bool metric_set = with_metric && !identity_only;
    for (int k = 0; k < K; ++k) {
      // The metric's steps are long: a constraint it has met stays in its working set while
      // within epsilon, so the step does not run into it again and again. (Within
      // 10 constraint_epsilon only: 32 drones 565 ms median against 107 ms.)
      if (g(k) >= psi_plus - constraint_epsilon ||
          (metric_set && sticky[k] && g(k) >= psi_plus - options.epsilon)) {
        active.push_back(J + k);
      }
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
    SimplexQpResult qp_result;
    bool used_metric = false;
    if (with_metric && !identity_only && problem.ObjectiveMetric(&blocks)) {
      // Levenberg-Marquardt: B + r diag(B) + floor I (MetricQp adds the floor). Relative to
      // each variable's own curvature, which spans N^2 from the first input to the last (a
      // scalar delta would swamp the last inputs' curvature and make their steps first-order).
      double largest = 0.0;
      for (const auto& b : blocks) {
        if (b.matrix.size() > 0) largest = std::max(largest, b.matrix.diagonal().maxCoeff());
      }
      const double floor = damping * std::max(largest, 1e-12);
      for (auto& b : blocks) {
        b.matrix.diagonal() *= 1.0 + options.metric_regularization;
      }
      // Infeasible: the pieces are the violation's own model, unweighted (phase 1).
      const double weight = feasible ? options.metric_constraint_weight : 1.0;
      for (int a = 0; a < p; ++a) weights(a) = active[a] < J ? 1.0 : weight;
      // The objective pieces' offset with gamma = metric_gamma: at gamma = 1 an infeasible
      // iterate's model drives the violated constraint's linearisation to 0 (a Newton step to
      // the feasible set), where the paper's 10 aims ten times past it.
      for (int a = 0; a < p; ++a) {
        c_metric(a) =
            active[a] < J ? f(active[a]) - psi0 - options.metric_gamma * psi_plus : c(a);
      }
      if (options.max_time_s > 0.0) {
        metric_qp->SetDeadline(start + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(options.max_time_s)));
      }
      const MetricQpResult m = metric_qp->Solve(G, active, c_metric.head(p), weights.head(p),
                                                blocks, floor, h_lower, h_upper, true, h, mu);
      // At an infeasible point a stationary violation is judged by Polak-He's own subproblem
      // (delta I): a damped metric takes short steps whose model value is small anywhere, and
      // "no feasible point found" must not rest on it. (At a feasible point theta_H = 0 is
      // the KKT condition itself; delta I would ask |grad f| to be small in its own units.)
      const bool would_stop = !feasible && m.exact &&
                              -m.primal <= options.optimality_tolerance * (1.0 + std::abs(psi0));
      if (m.solved && m.primal < 0.0 && !would_stop) {
        used_metric = true;
        qp_result.converged = true;
        qp_result.primal = m.primal;
        // theta_H = P(h) when exact; otherwise no stationarity claim from this iteration.
        qp_result.dual = m.exact ? m.primal : -std::numeric_limits<double>::infinity();
      } else {
        if (!would_stop) {
          // Its subproblem failed: start the metric's working set afresh, damped more.
          std::fill(sticky.begin(), sticky.end(), 0);
          damping = std::min(damping * kDampingUp, kMaxDamping);
        }
        WarmStart(active, mu_by_piece, &mu);
      }
    }
    if (!used_metric) {
      // A metric subproblem stopped by the deadline leaves no time for the identity one
      // (~0.2 s at 200 pieces): stop here, at the last accepted iterate.
      if (with_metric && options.max_time_s > 0.0 &&
          std::chrono::duration<double>(Clock::now() - start).count() > options.max_time_s) {
        return finish(SolverStatus::kTimeLimit, "time limit reached");
      }
      qp_result = qp.Solve(columns, c, options.delta, h_lower, h_upper, true, h, mu);
    }
    ++(used_metric ? result.metric_iterations : result.identity_iterations);
    if (used_metric) {
      for (int a = 0; a < p; ++a) {
        if (active[a] >= J && mu(a) > 0.0) sticky[active[a] - J] = 1;
      }
    }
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
      const double weighted = used_metric && active[a] >= J ? weights(a) * mu(a) : mu(a);
      const double m = mu_objectives > 0.0 ? weighted / mu_objectives : weighted;
      if (active[a] < J) {
        result.objective_multipliers(active[a]) = m;
      } else {
        result.constraint_multipliers(active[a] - J) = m;
      }
    }
    result.optimality =
        std::max(0.0, -(std::isfinite(qp_result.dual) ? qp_result.dual : qp_result.primal));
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
    bool accepted = false, augment = false;
    int accepted_at = -1;
    // A metric step cut 20 times (to 4 % with the paper's beta) is a wrong model: damp it.
    const int reductions =
        used_metric ? std::min(options.max_step_reductions, kMetricStepReductions)
                    : options.max_step_reductions;
    for (int l = 0; l < reductions; ++l, step *= options.beta) {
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
      if (l == 0 && used_metric && augmentations < kMaxAugmentations) {
        // The full metric step violates constraints its subproblem did not see: add them and
        // solve the subproblem again, rather than shortening a step that is right elsewhere.
        // The few worst ones: a subproblem with hundreds of pieces costs more than it saves.
        violated.clear();
        for (int k = 0; k < K; ++k) {
          if (g_trial(k) > std::max(psi_plus, options.feasibility_tolerance) && !sticky[k]) {
            violated.emplace_back(-g_trial(k), k);
          }
        }
        const size_t take = std::min(violated.size(), kAugmentationBatch);
        std::partial_sort(violated.begin(), violated.begin() + take, violated.end());
        for (size_t v = 0; v < take; ++v) sticky[violated[v].second] = 1;
        augment = take > 0;
        if (augment) break;
      }
    }
    // Redoing this iteration (another working set or metric): the full-step trial was
    // evaluated with gradients, so the problem's gradients refer to that rejected point;
    // re-evaluate at x so the retry's subproblem is at x.
    auto redo = [&] {
      result.active_set_sizes.pop_back();
      --(used_metric ? result.metric_iterations : result.identity_iterations);
      --iteration;
      return evaluate(x, true, &f, &g);
    };
    if (augment) {
      ++augmentations;
      if (!redo()) {
        return finish(SolverStatus::kNumericalFailure, "non-finite values at the iterate");
      }
      continue;
    }
    if (!accepted) {
      if (used_metric) {
        // Levenberg-Marquardt: redo the iteration with a more damped metric, and with delta I
        // once the damping is at its cap.
        identity_only = damping >= kMaxDamping;
        damping = std::min(damping * kDampingUp, kMaxDamping);
      } else if (constraint_epsilon < options.epsilon) {
        constraint_epsilon = options.epsilon;  // retry this iteration with every constraint
      } else {
        return finish(SolverStatus::kStepFailure, "no step passed the Armijo test");
      }
      if (!redo()) {
        return finish(SolverStatus::kNumericalFailure, "non-finite values at the iterate");
      }
      continue;
    }
    constraint_epsilon = reduced_epsilon;
    identity_only = false;
    augmentations = 0;
    if (used_metric && accepted_at == 0) damping = std::max(damping * kDampingDown, kMinDamping);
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
    result.log.push_back({iteration, psi0, psi_plus, result.optimality, step, p, used_metric});
  }
}

}  // namespace fleetrhc
