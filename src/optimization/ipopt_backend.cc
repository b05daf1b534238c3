#include "fleetrhc/optimization/ipopt_backend.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <limits>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

// IPOPT's headers come in as SYSTEM includes through the imported target; this guards builds
// that include them otherwise (they have unused parameters and old-style casts).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-parameter"
#pragma GCC diagnostic ignored "-Wold-style-cast"
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wnon-virtual-dtor"
#pragma GCC diagnostic ignored "-Woverloaded-virtual"
#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#pragma GCC diagnostic pop

namespace fleetrhc {

namespace {

using Ipopt::Index;
using Ipopt::Number;

// IPOPT treats bounds at or beyond +-1e19 (nlp_{lower,upper}_bound_inf) as absent.
constexpr double kIpoptInfinity = 2e19;

// Debian's IPOPT uses a sequential MUMPS that is not thread-safe: one solve at a time per
// process.
std::mutex& IpoptMutex() {
  static std::mutex mutex;
  return mutex;
}

double ToIpoptBound(double value) { return std::clamp(value, -kIpoptInfinity, kIpoptInfinity); }

const char* ReturnStatusName(Ipopt::ApplicationReturnStatus status) {
  switch (status) {
    case Ipopt::Solve_Succeeded:
      return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level:
      return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected:
      return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small:
      return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates:
      return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop:
      return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found:
      return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded:
      return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed:
      return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation:
      return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded:
      return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom:
      return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition:
      return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option:
      return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected:
      return "Invalid_Number_Detected";
    case Ipopt::Unrecoverable_Exception:
      return "Unrecoverable_Exception";
    case Ipopt::NonIpopt_Exception_Thrown:
      return "NonIpopt_Exception_Thrown";
    case Ipopt::Insufficient_Memory:
      return "Insufficient_Memory";
    case Ipopt::Internal_Error:
      return "Internal_Error";
  }
  return "unknown IPOPT status";
}

SolverStatus ToSolverStatus(Ipopt::ApplicationReturnStatus status) {
  switch (status) {
    case Ipopt::Solve_Succeeded:
    case Ipopt::Solved_To_Acceptable_Level:
      return SolverStatus::kConverged;
    case Ipopt::Infeasible_Problem_Detected:
      return SolverStatus::kInfeasible;
    case Ipopt::Maximum_Iterations_Exceeded:
      return SolverStatus::kIterationLimit;
    case Ipopt::Maximum_CpuTime_Exceeded:
      return SolverStatus::kTimeLimit;
    case Ipopt::Restoration_Failed:
    case Ipopt::Error_In_Step_Computation:
      return SolverStatus::kStepFailure;
    default:
      return SolverStatus::kNumericalFailure;
  }
}

// The NLP (44) over z = (x, s): minimize s s.t. f_j(x) - s <= 0, g_k(x) <= 0, box on x.
// Constraint rows 0..J-1 are f_j - s, rows J..J+K-1 are g_k.
class MinimaxTnlp final : public Ipopt::TNLP {
 public:
  // `rows` holds the support of every constraint row (J objective rows, then K constraint
  // rows); f0, g0 are the problem's values at x0.
  MinimaxTnlp(MinimaxProblem& problem, Eigen::VectorXd lower, Eigen::VectorXd upper,
              Eigen::VectorXd x0, const Eigen::VectorXd& f0, const Eigen::VectorXd& g0,
              std::vector<std::vector<int>> rows)
      : problem_(problem),
        n_(problem.NumVariables()),
        num_objectives_(problem.NumObjectives()),
        num_constraints_(problem.NumConstraints()),
        lower_(std::move(lower)),
        upper_(std::move(upper)),
        x0_(std::move(x0)),
        s0_(f0.maxCoeff()),
        rows_(std::move(rows)),
        x_values_(x0_),
        f_(f0),
        g_(g0),
        values_valid_(true),
        values_ok_(true),
        x_jacobian_(n_),
        grad_(n_) {
    for (const std::vector<int>& row : rows_) nnz_ += static_cast<Index>(row.size());
    nnz_ += num_objectives_;  // the s column of each objective row
    jacobian_.resize(static_cast<std::size_t>(nnz_));
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = n_ + 1;
    m = num_objectives_ + num_constraints_;
    nnz_jac_g = nnz_;
    nnz_h_lag = nnz_hessian_;  // 0: limited-memory quasi-Newton
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                       Number* g_u) override {
    if (n != n_ + 1 || m != num_objectives_ + num_constraints_) return false;
    for (Index i = 0; i < n_; ++i) {
      x_l[i] = ToIpoptBound(lower_[i]);
      x_u[i] = ToIpoptBound(upper_[i]);
    }
    x_l[n_] = -kIpoptInfinity;  // s is free
    x_u[n_] = kIpoptInfinity;
    for (Index r = 0; r < m; ++r) {
      g_l[r] = -kIpoptInfinity;
      g_u[r] = 0.0;
    }
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number* /*z_L*/,
                          Number* /*z_U*/, Index /*m*/, bool init_lambda,
                          Number* /*lambda*/) override {
    // Only a primal start is available (IPOPT asks for duals only with warm_start_init_point).
    if (!init_x || init_z || init_lambda || n != n_ + 1) return false;
    for (Index i = 0; i < n_; ++i) x[i] = x0_[i];
    x[n_] = s0_;  // s starts at max_j f_j(x0)
    return true;
  }

  bool eval_f(Index /*n*/, const Number* x, bool /*new_x*/, Number& obj_value) override {
    obj_value = x[n_];
    return true;
  }

  bool eval_grad_f(Index /*n*/, const Number* /*x*/, bool /*new_x*/, Number* grad_f) override {
    std::fill(grad_f, grad_f + n_, 0.0);
    grad_f[n_] = 1.0;
    return true;
  }

  bool eval_g(Index /*n*/, const Number* x, bool /*new_x*/, Index /*m*/, Number* g) override {
    if (!UpdateValues(x)) return false;
    for (Index j = 0; j < num_objectives_; ++j) g[j] = f_[j] - x[n_];
    for (Index k = 0; k < num_constraints_; ++k) g[num_objectives_ + k] = g_[k];
    return true;
  }

  bool eval_jac_g(Index /*n*/, const Number* x, bool /*new_x*/, Index /*m*/, Index nele_jac,
                  Index* i_row, Index* j_col, Number* values) override {
    if (nele_jac != nnz_) return false;
    if (values == nullptr) {  // first call: the structure only
      Index e = 0;
      for (std::size_t r = 0; r < rows_.size(); ++r) {
        const Index row = static_cast<Index>(r);
        for (const int col : rows_[r]) {
          i_row[e] = row;
          j_col[e] = col;
          ++e;
        }
        if (row < num_objectives_) {
          i_row[e] = row;
          j_col[e] = n_;
          ++e;
        }
      }
      return true;
    }
    if (!UpdateJacobian(x)) return false;
    std::copy(jacobian_.begin(), jacobian_.end(), values);
    return true;
  }

  // The Lagrangian's Hessian from the problem's model of its one objective piece:
  // lambda_0 B(x) (the epigraph objective s is linear; the constraints' curvature is left
  // out, as in Gauss-Newton). Lower triangles of the blocks, in block order.
  void UseMetric(const std::vector<MinimaxProblem::MetricBlock>& blocks) {
    metric_sizes_.clear();
    nnz_hessian_ = 0;
    for (const auto& b : blocks) {
      const Index size = static_cast<Index>(b.matrix.rows());
      metric_sizes_.emplace_back(b.begin, size);
      nnz_hessian_ += size * (size + 1) / 2;
    }
  }

  bool eval_h(Index /*n*/, const Number* x, bool /*new_x*/, Number /*obj_factor*/, Index /*m*/,
              const Number* lambda, bool /*new_lambda*/, Index nele_hess, Index* i_row,
              Index* j_col, Number* values) override {
    if (nele_hess != nnz_hessian_) return false;
    Index e = 0;
    if (values == nullptr) {
      for (const auto& [begin, size] : metric_sizes_) {
        for (Index r = 0; r < size; ++r) {
          for (Index c = 0; c <= r; ++c, ++e) {
            i_row[e] = begin + r;
            j_col[e] = begin + c;
          }
        }
      }
      return true;
    }
    if (!UpdateJacobian(x) || !problem_.ObjectiveMetric(&blocks_) ||
        blocks_.size() != metric_sizes_.size()) {
      return false;
    }
    for (const auto& b : blocks_) {
      const Index size = static_cast<Index>(b.matrix.rows());
      for (Index r = 0; r < size; ++r) {
        for (Index c = 0; c <= r; ++c) values[e++] = lambda[0] * b.matrix(r, c);
      }
    }
    return true;
  }

  Index get_number_of_nonlinear_variables() override { return n_; }

  bool get_list_of_nonlinear_variables(Index num_nonlin_vars, Index* pos_nonlin_vars) override {
    // s enters linearly: the quasi-Newton approximation lives in x only.
    if (num_nonlin_vars != n_) return false;
    for (Index i = 0; i < n_; ++i) pos_nonlin_vars[i] = i;
    return true;
  }

  bool intermediate_callback(Ipopt::AlgorithmMode /*mode*/, Index iter, Number obj_value,
                             Number inf_pr, Number inf_du, Number /*mu*/, Number /*d_norm*/,
                             Number /*regularization_size*/, Number /*alpha_du*/,
                             Number alpha_pr, Index /*ls_trials*/,
                             const Ipopt::IpoptData* /*ip_data*/,
                             Ipopt::IpoptCalculatedQuantities* /*ip_cq*/) override {
    last_iteration_ = iter;
    IterationLog entry;
    entry.iteration = static_cast<int>(iter);
    entry.objective = obj_value;
    entry.violation = inf_pr;
    entry.optimality = inf_du;
    entry.step = alpha_pr;
    log_.push_back(entry);
    return true;
  }
  std::vector<IterationLog>& log() { return log_; }

  void finalize_solution(Ipopt::SolverReturn /*status*/, Index n, const Number* x,
                         const Number* /*z_L*/, const Number* /*z_U*/, Index m, const Number* /*g*/,
                         const Number* lambda, Number /*obj_value*/,
                         const Ipopt::IpoptData* /*ip_data*/,
                         Ipopt::IpoptCalculatedQuantities* /*ip_cq*/) override {
    if (n != n_ + 1 || m != num_objectives_ + num_constraints_) return;
    finalized_ = true;
    x_final_ = Eigen::Map<const Eigen::VectorXd>(x, n_);
    objective_multipliers_ = Eigen::Map<const Eigen::VectorXd>(lambda, num_objectives_);
    constraint_multipliers_ =
        Eigen::Map<const Eigen::VectorXd>(lambda + num_objectives_, num_constraints_);
  }

  bool finalized() const { return finalized_; }
  const Eigen::VectorXd& x_final() const { return x_final_; }
  const Eigen::VectorXd& objective_multipliers() const { return objective_multipliers_; }
  const Eigen::VectorXd& constraint_multipliers() const { return constraint_multipliers_; }
  int evaluations() const { return evaluations_; }
  int gradient_evaluations() const { return gradient_evaluations_; }
  int last_iteration() const { return last_iteration_; }
  const std::string& error() const { return error_; }

 private:
  bool SameX(const Number* x, const Eigen::VectorXd& cached) const {
    return std::equal(x, x + n_, cached.data());
  }

  // Calls problem_.Evaluate and checks what comes back; the results land in f_, g_.
  bool CallEvaluate(const Number* x, bool with_gradients) {
    x_values_ = Eigen::Map<const Eigen::VectorXd>(x, n_);
    ++evaluations_;
    if (with_gradients) ++gradient_evaluations_;
    values_valid_ = true;
    values_ok_ = false;
    if (!problem_.Evaluate(x_values_, with_gradients, &f_, &g_)) return false;
    if (f_.size() != num_objectives_ || g_.size() != num_constraints_) {
      std::ostringstream out;
      out << "Evaluate returned " << f_.size() << " objective and " << g_.size()
          << " constraint values, expected " << num_objectives_ << " and " << num_constraints_;
      error_ = out.str();
      return false;
    }
    values_ok_ = f_.allFinite() && g_.allFinite();
    return values_ok_;
  }

  // Values once per x. IPOPT's new_x cannot be trusted on its own here: it is relative to the
  // last eval_* call of any kind, and eval_f (which never touches the cache, f = s) may have
  // consumed it. Comparing with the cached x is exact and costs O(n).
  bool UpdateValues(const Number* x) {
    if (values_valid_ && SameX(x, x_values_)) return values_ok_;
    return CallEvaluate(x, /*with_gradients=*/false);
  }

  // Gradients only when the Jacobian is asked for, at most once per x.
  bool UpdateJacobian(const Number* x) {
    if (jacobian_valid_ && SameX(x, x_jacobian_)) return jacobian_ok_;
    x_jacobian_ = Eigen::Map<const Eigen::VectorXd>(x, n_);
    jacobian_valid_ = true;
    jacobian_ok_ = false;
    if (!CallEvaluate(x, /*with_gradients=*/true)) return false;
    // The sparse path writes the support entries straight into the Jacobian row; the dense
    // one costs O(n) per piece.
    const bool sparse = problem_.HasSparseGradients();
    std::size_t e = 0;
    for (std::size_t r = 0; r < rows_.size(); ++r) {
      const int row = static_cast<int>(r);
      const bool objective = row < num_objectives_;
      if (sparse) {
        if (objective) {
          problem_.ObjectiveGradientOnSupport(row, jacobian_.data() + e);
        } else {
          problem_.ConstraintGradientOnSupport(row - num_objectives_, jacobian_.data() + e);
        }
        e += rows_[r].size();
      } else {
        if (objective) {
          problem_.ObjectiveGradient(row, grad_);
        } else {
          problem_.ConstraintGradient(row - num_objectives_, grad_);
        }
        for (const int col : rows_[r]) jacobian_[e++] = grad_[col];
      }
      if (objective) jacobian_[e++] = -1.0;  // d(f_j - s)/ds
    }
    jacobian_ok_ =
        std::all_of(jacobian_.begin(), jacobian_.end(), [](double v) { return std::isfinite(v); });
    return jacobian_ok_;
  }

  MinimaxProblem& problem_;
  const int n_;
  const int num_objectives_;
  const int num_constraints_;
  const Eigen::VectorXd lower_, upper_, x0_;
  const double s0_;
  const std::vector<std::vector<int>> rows_;
  Index nnz_ = 0;
  Index nnz_hessian_ = 0;
  std::vector<std::pair<Index, Index>> metric_sizes_;  // (begin, size) per block
  std::vector<MinimaxProblem::MetricBlock> blocks_;

  // Value cache: f_, g_ at x_values_; values_ok_ says whether that evaluation succeeded.
  Eigen::VectorXd x_values_, f_, g_;
  bool values_valid_ = false;
  bool values_ok_ = false;
  // Jacobian cache: jacobian_ (in the structure's order) at x_jacobian_.
  Eigen::VectorXd x_jacobian_;
  std::vector<IterationLog> log_;
  std::vector<double> jacobian_;
  bool jacobian_valid_ = false;
  bool jacobian_ok_ = false;
  Eigen::VectorXd grad_;  // one piece's dense gradient

  int evaluations_ = 0;
  int gradient_evaluations_ = 0;
  int last_iteration_ = 0;
  std::string error_;

  bool finalized_ = false;
  Eigen::VectorXd x_final_, objective_multipliers_, constraint_multipliers_;
};

// Supports of every constraint row of (44), checked: ascending, no repeats, in [0, n).
std::vector<std::vector<int>> CollectSupports(const MinimaxProblem& problem) {
  const int n = problem.NumVariables();
  const int num_objectives = problem.NumObjectives();
  const int num_constraints = problem.NumConstraints();
  std::vector<std::vector<int>> rows(static_cast<std::size_t>(num_objectives + num_constraints));
  for (int r = 0; r < num_objectives + num_constraints; ++r) {
    std::vector<int>& row = rows[static_cast<std::size_t>(r)];
    const bool objective = r < num_objectives;
    if (objective) {
      problem.ObjectiveSupport(r, &row);
    } else {
      problem.ConstraintSupport(r - num_objectives, &row);
    }
    for (std::size_t i = 0; i < row.size(); ++i) {
      const bool in_range = row[i] >= 0 && row[i] < n;
      const bool ascending = i == 0 || row[i] > row[i - 1];
      if (!in_range || !ascending) {
        std::ostringstream out;
        out << "SolveWithIpopt: support of "
            << (objective ? problem.ObjectiveName(r) : problem.ConstraintName(r - num_objectives))
            << " has entry " << row[i] << " at position " << i
            << "; expected strictly ascending indices in [0, " << n << ")";
        throw std::invalid_argument(out.str());
      }
    }
  }
  return rows;
}

// Fills objective and max_violation from the problem's own values at result->x.
bool RecomputeValues(MinimaxProblem& problem, MinimaxResult* result) {
  Eigen::VectorXd f(problem.NumObjectives()), g(problem.NumConstraints());
  ++result->evaluations;
  const bool ok = problem.Evaluate(result->x, /*with_gradients=*/false, &f, &g) &&
                  f.size() == problem.NumObjectives() && g.size() == problem.NumConstraints() &&
                  f.size() > 0 && f.allFinite() && g.allFinite();
  if (!ok) {
    result->objective = std::numeric_limits<double>::quiet_NaN();
    result->max_violation = std::numeric_limits<double>::quiet_NaN();
    return false;
  }
  result->objective = f.maxCoeff();
  result->max_violation = g.size() > 0 ? std::max(0.0, g.maxCoeff()) : 0.0;
  return true;
}

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

MinimaxResult SolveWithIpopt(MinimaxProblem& problem, const Eigen::VectorXd& x0,
                             const IpoptOptions& options) {
  std::string error;
  if (!options.Validate(&error)) throw std::invalid_argument("SolveWithIpopt: " + error);
  const int n = problem.NumVariables();
  const int num_objectives = problem.NumObjectives();
  const int num_constraints = problem.NumConstraints();
  if (num_objectives < 1 || num_constraints < 0 || n < 0) {
    std::ostringstream out;
    out << "SolveWithIpopt: the problem has " << n << " variables, " << num_objectives
        << " objective pieces and " << num_constraints
        << " constraints; expected n >= 0, J >= 1, K >= 0";
    throw std::invalid_argument(out.str());
  }
  if (x0.size() != n) {
    std::ostringstream out;
    out << "SolveWithIpopt: x0 has " << x0.size() << " entries; expected NumVariables() = " << n;
    throw std::invalid_argument(out.str());
  }
  Eigen::VectorXd lower(n), upper(n);
  problem.Bounds(&lower, &upper);
  if (lower.size() != n || upper.size() != n) {
    throw std::invalid_argument("SolveWithIpopt: Bounds() returned vectors of the wrong size");
  }
  Eigen::VectorXd x_start(n);
  for (int i = 0; i < n; ++i) {
    if (std::isnan(lower[i]) || std::isnan(upper[i]) || lower[i] > upper[i] ||
        !std::isfinite(x0[i])) {
      std::ostringstream out;
      out << "SolveWithIpopt: at index " << i << " lower = " << lower[i] << ", upper = " << upper[i]
          << ", x0 = " << x0[i] << "; expected lower <= upper and a finite x0";
      throw std::invalid_argument(out.str());
    }
    x_start[i] = std::clamp(x0[i], lower[i], upper[i]);
  }
  std::vector<std::vector<int>> rows = CollectSupports(problem);

  MinimaxResult result;
  result.x = x_start;
  const auto start = std::chrono::steady_clock::now();

  Eigen::VectorXd f0(num_objectives), g0(num_constraints);
  ++result.evaluations;
  if (!problem.Evaluate(x_start, /*with_gradients=*/false, &f0, &g0) ||
      f0.size() != num_objectives || g0.size() != num_constraints || !f0.allFinite() ||
      !g0.allFinite()) {
    result.status = SolverStatus::kNumericalFailure;
    result.message = "the problem could not be evaluated (or gave non-finite values) at x0";
    result.objective = std::numeric_limits<double>::quiet_NaN();
    result.max_violation = std::numeric_limits<double>::quiet_NaN();
    result.time_s = SecondsSince(start);
    return result;
  }

  auto* adapter = new MinimaxTnlp(problem, lower, upper, x_start, f0, g0, std::move(rows));
  const Ipopt::SmartPtr<Ipopt::TNLP> tnlp = adapter;  // owns adapter
  bool exact_hessian = false;
  if (options.use_problem_metric && num_objectives == 1 && problem.HasObjectiveMetric()) {
    std::vector<MinimaxProblem::MetricBlock> blocks;
    ++result.evaluations;
    if (problem.Evaluate(x_start, /*with_gradients=*/true, &f0, &g0) &&
        problem.ObjectiveMetric(&blocks)) {
      adapter->UseMetric(blocks);
      exact_hessian = true;
    }
  }

  Ipopt::ApplicationReturnStatus status = Ipopt::Internal_Error;
  int iterations = 0;
  double wait_s = 0.0;
  {
    // Everything that touches IPOPT runs under the lock: the application is created and
    // destroyed inside it.
    const auto wait_start = std::chrono::steady_clock::now();
    const std::lock_guard<std::mutex> lock(IpoptMutex());
    wait_s = SecondsSince(wait_start);

    Ipopt::SmartPtr<Ipopt::IpoptApplication> app = new Ipopt::IpoptApplication();
    Ipopt::SmartPtr<Ipopt::OptionsList> ipopt_options = app->Options();
    bool options_ok = true;
    options_ok &= ipopt_options->SetIntegerValue("print_level", options.print_level);
    options_ok &= ipopt_options->SetStringValue("sb", "yes");  // no banner
    options_ok &= ipopt_options->SetNumericValue("tol", options.tolerance);
    options_ok &= ipopt_options->SetNumericValue("constr_viol_tol", options.constraint_tolerance);
    options_ok &=
        ipopt_options->SetNumericValue("acceptable_constr_viol_tol", options.constraint_tolerance);
    options_ok &= ipopt_options->SetIntegerValue("max_iter", options.max_iterations);
    options_ok &= ipopt_options->SetNumericValue("max_cpu_time", options.max_cpu_time_s);
    options_ok &= ipopt_options->SetStringValue("hessian_approximation",
                                                exact_hessian ? "exact" : "limited-memory");
    options_ok &= ipopt_options->SetStringValue("mu_strategy", "adaptive");
    // Bounds at or beyond +-1e19 are absent; ToIpoptBound maps infinities to +-2e19.
    options_ok &= ipopt_options->SetNumericValue("nlp_lower_bound_inf", -1e19);
    options_ok &= ipopt_options->SetNumericValue("nlp_upper_bound_inf", 1e19);
    if (!options_ok) {
      status = Ipopt::Invalid_Option;
    } else {
      // "" skips the options file (ipopt.opt in the working directory would otherwise apply).
      status = app->Initialize("");
      if (status == Ipopt::Solve_Succeeded) status = app->OptimizeTNLP(tnlp);
    }
    const Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics();
    iterations = Ipopt::IsValid(stats) ? stats->IterationCount() : adapter->last_iteration();
  }

  result.status = ToSolverStatus(status);
  result.iterations = iterations;
  result.log = std::move(adapter->log());
  std::ostringstream message;
  message << "IPOPT " << ReturnStatusName(status) << " after " << iterations << " iterations";
  if (!adapter->error().empty()) message << "; " << adapter->error();

  if (adapter->finalized()) {
    result.x = adapter->x_final();
    result.objective_multipliers = adapter->objective_multipliers();
    result.constraint_multipliers = adapter->constraint_multipliers();
  } else {
    message << "; no final iterate (x is the clipped x0, multipliers are zero)";
    result.objective_multipliers = Eigen::VectorXd::Zero(num_objectives);
    result.constraint_multipliers = Eigen::VectorXd::Zero(num_constraints);
  }
  result.evaluations += adapter->evaluations();
  result.gradient_evaluations = adapter->gradient_evaluations();

  // Independent check of what IPOPT claims, with the problem's own values (not IPOPT's s).
  bool values_ok = false;
  if (result.x.allFinite()) {
    values_ok = RecomputeValues(problem, &result);
  } else {
    result.objective = std::numeric_limits<double>::quiet_NaN();
    result.max_violation = std::numeric_limits<double>::quiet_NaN();
  }
  const bool multipliers_finite =
      result.objective_multipliers.allFinite() && result.constraint_multipliers.allFinite();
  if (result.status == SolverStatus::kConverged) {
    if (!adapter->finalized() || !values_ok || !multipliers_finite) {
      result.status = SolverStatus::kNumericalFailure;
      message << "; IPOPT reported success but the final point has non-finite values";
    } else if (result.max_violation > options.constraint_tolerance) {
      result.status = SolverStatus::kNumericalFailure;
      message << "; IPOPT reported success but max_k g_k = " << result.max_violation
              << " exceeds constraint_tolerance = " << options.constraint_tolerance;
    }
  }
  result.message = message.str();
  result.time_s = SecondsSince(start) - wait_s;
  return result;
}

}  // namespace fleetrhc
