#include "fleetrhc/safety/fleet_minimax.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#include "fleetrhc/problem/constraints.h"

namespace fleetrhc {

std::shared_ptr<const FleetMinimax> FleetMinimax::Create(const Fleet& fleet,
                                                         const TimeGrid& grid,
                                                         const ProblemSpec& spec,
                                                         std::vector<int> commanded,
                                                         OcpObjective objective, double margin) {
  return std::shared_ptr<const FleetMinimax>(
      new FleetMinimax(fleet, grid, spec, std::move(commanded), objective, margin));
}

std::vector<int> FleetMinimax::EveryVehicle(const Fleet& fleet) {
  std::vector<int> all(fleet.size());
  std::iota(all.begin(), all.end(), 0);
  return all;
}

std::unique_ptr<FleetMinimaxWorkspace> FleetMinimax::CreateWorkspace(bool pair_filter) const {
  return std::make_unique<FleetMinimaxWorkspace>(shared_from_this(), pair_filter);
}

FleetMinimax::FleetMinimax(const Fleet& fleet, const TimeGrid& grid, const ProblemSpec& spec,
                           std::vector<int> commanded, OcpObjective objective, double margin)
    : fleet_(&fleet),
      grid_(grid),
      spec_(spec),
      commanded_(std::move(commanded)),
      is_commanded_(fleet.size(), false),
      objective_(objective) {
  if (commanded_.empty() || !std::is_sorted(commanded_.begin(), commanded_.end()) ||
      std::adjacent_find(commanded_.begin(), commanded_.end()) != commanded_.end() ||
      commanded_.front() < 0 || commanded_.back() >= fleet.size()) {
    throw std::invalid_argument("FleetMinimax: commanded vehicles must be distinct fleet indices, "
                                "ascending, at least one");
  }
  for (int i : commanded_) is_commanded_[i] = true;

  const int N = grid.steps();
  variable_of_.assign(fleet.total_control_dim(N), -1);
  for (int i : commanded_) {
    const int begin = fleet.control_offset(i, N), size = fleet.input_dim(i) * N;
    for (int c = 0; c < size; ++c) variable_of_[begin + c] = num_variables_++;
  }

  ProblemSpec without_cost = spec;
  without_cost.cost.type = CostType::kNone;
  functions_ = BuildProblemFunctions(fleet, grid, without_cost, 1);
  cost_ = MakeCost(spec.cost, fleet.position_dim(), commanded_);

  if (!(margin >= 0.0) || !std::isfinite(margin)) {
    throw std::invalid_argument("FleetMinimax: margin must be finite and >= 0");
  }
  const double rho = spec.safety.rho_min + margin;
  const double rho2 = rho * rho;
  if (margin > 0.0) {
    tightened_terminal_ = MakeTerminalSeparationConstraints(fleet.size(), grid.sample_steps(),
                                                            spec.safety.r + margin);
  }
  std::vector<Term> separations, constraints;
  // A pair function's filter data: its pair, the grid points it reads, its threshold.
  auto pair_term = [](Term t, const FleetFunction& f, Term::Role role, double threshold2) {
    const std::vector<int> v = f.Vehicles();
    t.role = role;
    t.pair_i = std::min(v[0], v[1]);
    t.pair_j = std::max(v[0], v[1]);
    t.first_step = f.Step();
    t.last_step = f.LastStateStep();
    t.threshold2 = threshold2;
    return t;
  };
  for (const auto& piece : functions_.separations) {
    if (Involves(*piece)) {
      separations.push_back(pair_term(MakeTerm(piece.get(), -1.0, 0.0, false), *piece,
                                      Term::Role::kSeparation, rho2));
    }
  }
  const double r_tight = spec.safety.r + margin;
  size_t tightened = 0;
  for (const auto& g : functions_.constraints) {
    // (17) comes first in the list, pair by pair, like tightened_terminal_.
    const bool terminal = g->Kind() == "terminal_separation";
    const FleetFunction* f =
        terminal && margin > 0.0 ? tightened_terminal_[tightened++].get() : g.get();
    if (!Involves(*g)) continue;
    Term t = MakeTerm(f, 1.0, 0.0, false);
    if (terminal) {
      t = pair_term(std::move(t), *g, Term::Role::kTerminal, r_tight * r_tight);
      ++num_pairs_;
    }
    constraints.push_back(std::move(t));
  }
  if (objective == OcpObjective::kCost) {
    objective_terms_.push_back(MakeTerm(cost_.get(), 1.0, 0.0, true));
    for (Term& s : separations) {  // (16): rho_min^2 - d^2 <= 0
      s.offset = rho2;
      constraint_terms_.push_back(std::move(s));
    }
  } else {
    objective_terms_ = std::move(separations);  // (45): max of -d^2
    if (objective_terms_.empty()) objective_terms_.push_back(MakeTerm(nullptr, 0.0, 0.0, false));
  }
  for (Term& g : constraints) constraint_terms_.push_back(std::move(g));

  if (objective == OcpObjective::kCost && cost_ != nullptr) {
    // Whether the cost has a model: try it on the zero trajectory.
    FleetTrajectory zero(fleet, grid);
    zero.Compute(Eigen::VectorXd::Zero(fleet.total_state_dim()),
                 Eigen::VectorXd::Zero(fleet.total_control_dim(N)));
    const int i = commanded_.front(), size = fleet.input_dim(i) * N;
    Eigen::MatrixXd probe = Eigen::MatrixXd::Zero(size, size);
    has_metric_ = cost_->AddGaussNewtonBlock(zero, i, probe);
  }
}

bool FleetMinimax::Involves(const FleetFunction& f) const {
  const std::vector<int> vehicles = f.Vehicles();
  if (vehicles.empty()) return true;
  return std::any_of(vehicles.begin(), vehicles.end(), [&](int i) { return is_commanded_[i]; });
}

FleetMinimax::Term FleetMinimax::MakeTerm(const FleetFunction* f, double scale, double offset,
                                          bool cost) const {
  Term t;
  t.f = f;
  t.scale = scale;
  t.offset = offset;
  t.cost = cost;
  if (f == nullptr) return t;
  const int N = grid_.steps();
  t.support = SupportOf(*f, *fleet_, N);
  int position = 0;
  for (const auto& [vehicle, steps] : t.support.blocks) {
    const int begin = fleet_->control_offset(vehicle, N);
    for (int c = 0; c < steps * fleet_->input_dim(vehicle); ++c, ++position) {
      const int v = variable_of_[begin + c];
      if (v >= 0) {
        t.kept.push_back(position);
        t.indices.push_back(v);
      }
    }
  }
  return t;
}

FleetMinimaxWorkspace::FleetMinimaxWorkspace(std::shared_ptr<const FleetMinimax> problem,
                                             bool pair_filter)
    : problem_(std::move(problem)),
      p_(problem_ != nullptr ? *problem_
                             : throw std::invalid_argument("FleetMinimaxWorkspace: no problem")),
      scaling_(Eigen::VectorXd::Ones(p_.num_variables_)),
      zeta_(Eigen::VectorXd::Zero(p_.fleet_->total_state_dim())),
      full_controls_(Eigen::VectorXd::Zero(p_.variable_of_.size())),
      values_(*p_.fleet_, p_.grid_, RolloutOptions{false, false, -1}),
      sensitivities_(*p_.fleet_, p_.grid_),
      scratch_(p_.variable_of_.size()),
      filter_enabled_(pair_filter) {
  UpdateFilter(false);
}

bool FleetMinimaxWorkspace::ObjectiveMetric(std::vector<MetricBlock>* blocks) {
  if (!p_.has_metric_) return false;
  const int N = p_.grid_.steps();
  blocks->resize(p_.commanded_.size());
  for (size_t b = 0; b < p_.commanded_.size(); ++b) {
    const int i = p_.commanded_[b], size = p_.fleet_->input_dim(i) * N;
    MetricBlock& block = (*blocks)[b];
    block.begin = p_.variable_of_[p_.fleet_->control_offset(i, N)];
    block.matrix.setZero(size, size);
    if (!p_.cost_->AddGaussNewtonBlock(sensitivities_, i, block.matrix)) return false;
    // In the solver's variables x = u / d: B_x = s D B_u D.
    const auto d = scaling_.segment(block.begin, size);
    block.matrix = cost_scale_ * (d.asDiagonal() * block.matrix * d.asDiagonal());
  }
  return true;
}

void FleetMinimaxWorkspace::SetVariableScaling(const Eigen::VectorXd& scaling) {
  if (scaling.size() != p_.num_variables_ || !scaling.allFinite() || !(scaling.minCoeff() > 0.0)) {
    throw std::invalid_argument("FleetMinimax: scaling needs " + std::to_string(p_.num_variables_) +
                                " finite entries > 0");
  }
  scaling_ = scaling;
  unit_scaling_ = (scaling.array() == 1.0).all();
}

Eigen::VectorXd FleetMinimaxWorkspace::LeverageScaling(const Eigen::VectorXd& controls) {
  // L_c = sum_k |dp_i(k)/du_c|^2 over the horizon: the Gauss-Newton curvature of any cost
  // that tracks positions, up to its weight. Early inputs move every later position and
  // have ~N^2 times the curvature of the last ones, which is what makes a first-order
  // method crawl; y = x / d with d = sqrt(L_max / (L + 1e-4 L_max)) evens it out.
  sensitivities_.Compute(zeta_, controls);
  const int N = p_.grid_.steps();
  Eigen::VectorXd leverage = Eigen::VectorXd::Zero(p_.num_variables_);
  for (int i : p_.commanded_) {
    const int offset = p_.fleet_->control_offset(i, N);
    const std::vector<int>& p = p_.fleet_->position_indices(i);
    for (int k = 1; k <= N; ++k) {
      const auto s = sensitivities_.ControlSensitivity(i, k);
      for (int col = 0; col < s.cols(); ++col) {
        double sum = 0.0;
        for (int a : p) sum += s(a, col) * s(a, col);
        leverage(p_.variable_of_[offset + col]) += sum;
      }
    }
  }
  const double max = leverage.maxCoeff();
  if (!(max > 0.0)) return Eigen::VectorXd::Ones(p_.num_variables_);
  return (max / (leverage.array() + 1e-3 * max)).sqrt().matrix();
}

void FleetMinimaxWorkspace::SetPairFilter(bool enabled) {
  filter_enabled_ = enabled;
  UpdateFilter(false);
}

void FleetMinimaxWorkspace::UpdateFilter(bool obstacles_only) {
  // Without the filter the lists are every term whatever the initial state: built once.
  if (!filter_enabled_ && every_term_kept_) return;
  const int N = p_.grid_.steps(), d = p_.fleet_->position_dim();
  if (filter_enabled_ && enclosures_.empty()) {  // built on first use
    const Fleet& fleet = *p_.fleet_;
    const int last = std::max(1, std::min(p_.grid_.sample_steps(), N));
    enclosed_.assign(fleet.size(), false);
    box_lo_.resize(fleet.size());
    box_hi_.resize(fleet.size());
    for (int i = 0; i < fleet.size(); ++i) {
      enclosures_.push_back(std::make_unique<IntervalRollout>(fleet.model(i), p_.grid_, last));
    }
    obstacles_only = false;
  }
  if (filter_enabled_) {
    for (int i = 0; i < p_.fleet_->size(); ++i) {
      if (obstacles_only && p_.is_commanded_[i]) continue;
      IntervalRollout& rollout = *enclosures_[i];
      const VehicleModel& model = p_.fleet_->model(i);
      const int m = model.InputDim(), K = rollout.steps(), offset = p_.fleet_->control_offset(i, N);
      input_lo_.resize(static_cast<size_t>(K) * m);
      input_hi_.resize(input_lo_.size());
      for (int k = 0; k < K; ++k) {
        for (int c = 0; c < m; ++c) {
          // A commanded vehicle: every input of the box; an obstacle: its predicted input.
          const size_t e = static_cast<size_t>(k) * m + c;
          input_lo_[e] = p_.is_commanded_[i] ? model.InputLower()(c) : full_controls_(offset + e);
          input_hi_[e] = p_.is_commanded_[i] ? model.InputUpper()(c) : full_controls_(offset + e);
        }
      }
      enclosed_[i] = zeta_.allFinite() &&
                     rollout.Compute(zeta_.data() + p_.fleet_->state_offset(i), input_lo_.data(),
                                     input_hi_.data(), false);
      if (!enclosed_[i]) continue;
      const std::vector<int>& p = p_.fleet_->position_indices(i);
      box_lo_[i].resize(static_cast<size_t>(K + 1) * d);
      box_hi_[i].resize(box_lo_[i].size());
      for (int k = 0; k <= K; ++k) {
        for (int a = 0; a < d; ++a) {
          const Interval& x = rollout.State(k, p[a]);
          enclosed_[i] = enclosed_[i] && std::isfinite(x.lo()) && std::isfinite(x.hi());
          box_lo_[i][k * d + a] = x.lo();
          box_hi_[i][k * d + a] = x.hi();
        }
      }
    }
  }
  // A dropped constraint holds with room to spare: d^2 > threshold by a relative 1e-9 on
  // top of the enclosures' outward rounding.
  auto holds_everywhere = [&](const Term& t) {
    return filter_enabled_ && t.pair_i >= 0 && enclosed_[t.pair_i] && enclosed_[t.pair_j] &&
           BoundsOf(t).least2 > t.threshold2 * (1.0 + 1e-9) + 1e-12;
  };
  filter_stats_ = FilterStats{};
  constraints_.clear();
  for (const Term& t : p_.constraint_terms_) {
    const bool terminal = t.role == Term::Role::kTerminal;
    const bool separation = t.role == Term::Role::kSeparation;
    const bool kept = !holds_everywhere(t);
    if (kept) constraints_.push_back(&t);
    filter_stats_.separation_total += separation;
    filter_stats_.separation_kept += separation && kept;
    filter_stats_.terminal_total += terminal;
    filter_stats_.terminal_kept += terminal && kept;
  }
  objectives_.clear();
  if (p_.objective_ == OcpObjective::kCost || !filter_enabled_) {
    for (const Term& t : p_.objective_terms_) objectives_.push_back(&t);
  } else {
    // (45) is the max of -d^2 over the pieces: a piece whose least d^2 exceeds some piece's
    // greatest d^2 is never the max.
    double least_greatest = std::numeric_limits<double>::infinity();
    for (const Term& t : p_.objective_terms_) {
      const bool bounded = t.pair_i >= 0 && enclosed_[t.pair_i] && enclosed_[t.pair_j];
      least_greatest = std::min(least_greatest, bounded ? BoundsOf(t).greatest2
                                                        : std::numeric_limits<double>::infinity());
    }
    for (const Term& t : p_.objective_terms_) {
      const bool bounded = t.pair_i >= 0 && enclosed_[t.pair_i] && enclosed_[t.pair_j];
      const bool kept = !(bounded && BoundsOf(t).least2 > least_greatest * (1.0 + 1e-9) + 1e-12);
      if (kept) objectives_.push_back(&t);
      filter_stats_.separation_total += t.pair_i >= 0;
      filter_stats_.separation_kept += t.pair_i >= 0 && kept;
    }
  }
  auto values_of = [](const std::vector<const Term*>& terms, std::vector<KeptValue>* out) {
    out->clear();
    for (const Term* t : terms) out->push_back({t->f, t->scale, t->offset, t->cost});
  };
  values_of(objectives_, &objective_values_);
  values_of(constraints_, &constraint_values_);
  every_term_kept_ = !filter_enabled_;
}

FleetMinimaxWorkspace::DistanceBounds FleetMinimaxWorkspace::BoundsOf(const Term& t) const {
  // The boxes of each vehicle's positions over the term's grid points (their hull, which
  // holds a straight segment between them); per axis the gap between the two boxes bounds
  // the distance below and their span bounds it above.
  const int d = p_.fleet_->position_dim();
  DistanceBounds bounds;
  for (int a = 0; a < d; ++a) {
    double lo_i = std::numeric_limits<double>::infinity(), hi_i = -lo_i, lo_j = lo_i, hi_j = hi_i;
    for (int k = t.first_step; k <= t.last_step; ++k) {
      lo_i = std::min(lo_i, box_lo_[t.pair_i][k * d + a]);
      hi_i = std::max(hi_i, box_hi_[t.pair_i][k * d + a]);
      lo_j = std::min(lo_j, box_lo_[t.pair_j][k * d + a]);
      hi_j = std::max(hi_j, box_hi_[t.pair_j][k * d + a]);
    }
    const double gap = std::max({0.0, lo_i - hi_j, lo_j - hi_i});
    const double span = std::max(hi_i - lo_j, hi_j - lo_i);
    bounds.least2 += gap * gap;
    bounds.greatest2 += span * span;
  }
  return bounds;
}

bool FleetMinimaxWorkspace::SeparationKept(int i, int j, int k) const {
  if (i > j) std::swap(i, j);
  const auto& list = p_.objective_ == OcpObjective::kCost ? constraints_ : objectives_;
  return std::any_of(list.begin(), list.end(), [&](const Term* t) {
    return t->role == Term::Role::kSeparation && t->pair_i == i && t->pair_j == j &&
           t->first_step == k;
  });
}

bool FleetMinimaxWorkspace::TerminalKept(int i, int j) const {
  if (i > j) std::swap(i, j);
  return std::any_of(constraints_.begin(), constraints_.end(), [&](const Term* t) {
    return t->role == Term::Role::kTerminal && t->pair_i == i && t->pair_j == j;
  });
}

void FleetMinimaxWorkspace::SetInitialState(const Eigen::VectorXd& zeta) {
  if (zeta.size() != p_.fleet_->total_state_dim()) {
    throw std::invalid_argument("FleetMinimax: initial state has " + std::to_string(zeta.size()) +
                                " entries, expected " +
                                std::to_string(p_.fleet_->total_state_dim()));
  }
  zeta_ = zeta;
  UpdateFilter(false);
}

void FleetMinimaxWorkspace::SetObstacleControls(const Eigen::VectorXd& controls) {
  if (controls.size() != full_controls_.size()) {
    throw std::invalid_argument("FleetMinimax: controls have " + std::to_string(controls.size()) +
                                " entries, expected " + std::to_string(full_controls_.size()));
  }
  full_controls_ = controls;
  UpdateFilter(true);
}

Eigen::VectorXd FleetMinimaxWorkspace::Expand(const Eigen::VectorXd& x) const {
  Eigen::VectorXd u = full_controls_;
  for (int c = 0; c < u.size(); ++c) {
    if (p_.variable_of_[c] >= 0) u(c) = scaling_(p_.variable_of_[c]) * x(p_.variable_of_[c]);
  }
  return u;
}

Eigen::VectorXd FleetMinimaxWorkspace::Restrict(const Eigen::VectorXd& controls) const {
  Eigen::VectorXd x(p_.num_variables_);
  for (int c = 0; c < controls.size(); ++c) {
    if (p_.variable_of_[c] >= 0) x(p_.variable_of_[c]) = controls(c) / scaling_(p_.variable_of_[c]);
  }
  return x;
}

void FleetMinimaxWorkspace::SetControlBox(const Eigen::VectorXd& lower,
                                          const Eigen::VectorXd& upper) {
  if (lower.size() != NumVariables() || upper.size() != NumVariables()) {
    throw std::invalid_argument("FleetMinimax: control box of " + std::to_string(lower.size()) +
                                " entries, expected " + std::to_string(NumVariables()));
  }
  box_lower_ = lower;
  box_upper_ = upper;
}

void FleetMinimaxWorkspace::Bounds(Eigen::VectorXd* lower, Eigen::VectorXd* upper) const {
  if (box_lower_.size() == NumVariables()) {
    *lower = box_lower_;
    *upper = box_upper_;
    return;
  }
  Eigen::VectorXd full_lower, full_upper;
  p_.fleet_->ControlBounds(p_.grid_.steps(), &full_lower, &full_upper);
  *lower = Restrict(full_lower);
  *upper = Restrict(full_upper);
}

double FleetMinimaxWorkspace::Value(const KeptValue& term, const FleetTrajectory& t) const {
  if (term.f == nullptr) return term.offset;
  const double s = term.cost ? term.scale * cost_scale_ : term.scale;
  return s * term.f->Evaluate(t, nullptr) + term.offset;
}

bool FleetMinimaxWorkspace::Evaluate(const Eigen::VectorXd& x, bool with_gradients,
                                     Eigen::VectorXd* f, Eigen::VectorXd* g) {
  for (int c = 0; c < full_controls_.size(); ++c) {
    const int v = p_.variable_of_[c];
    if (v >= 0) full_controls_(c) = scaling_(v) * x(v);
  }
  FleetTrajectory& t = with_gradients ? sensitivities_ : values_;
  t.Compute(zeta_, full_controls_);
  for (int j = 0; j < NumObjectives(); ++j) (*f)(j) = Value(objective_values_[j], t);
  for (int k = 0; k < NumConstraints(); ++k) (*g)(k) = Value(constraint_values_[k], t);
  return f->allFinite() && g->allFinite();
}

void FleetMinimaxWorkspace::Gradient(const Term& term, double* values) {
  if (term.f == nullptr) return;
  partials_.Clear();
  term.f->Evaluate(sensitivities_, &partials_);
  const double s = term.cost ? term.scale * cost_scale_ : term.scale;
  if (static_cast<int>(term.kept.size()) == term.support.size) {
    // Every entry of the support is a variable (no obstacle in the term): in place.
    ChainRuleOnSupport(sensitivities_, partials_, term.support, values);
    if (unit_scaling_) {
      if (s != 1.0) {
        for (int t = 0; t < term.support.size; ++t) values[t] *= s;
      }
      return;
    }
    for (int t = 0; t < term.support.size; ++t) values[t] *= s * scaling_(term.indices[t]);
    return;
  }
  ChainRuleOnSupport(sensitivities_, partials_, term.support, scratch_.data());
  for (size_t t = 0; t < term.kept.size(); ++t) {
    values[t] = s * scaling_(term.indices[t]) * scratch_[term.kept[t]];
  }
}

void FleetMinimaxWorkspace::ObjectiveGradientOnSupport(int j, double* values) {
  Gradient(*objectives_[j], values);
}

void FleetMinimaxWorkspace::ConstraintGradientOnSupport(int k, double* values) {
  Gradient(*constraints_[k], values);
}

void FleetMinimaxWorkspace::DenseGradient(const Term& term, Eigen::Ref<Eigen::VectorXd> grad) {
  grad.setZero();
  dense_values_.resize(term.indices.size());
  Gradient(term, dense_values_.data());
  for (size_t t = 0; t < dense_values_.size(); ++t) grad(term.indices[t]) = dense_values_[t];
}

void FleetMinimaxWorkspace::ObjectiveGradient(int j, Eigen::Ref<Eigen::VectorXd> grad) {
  DenseGradient(*objectives_[j], grad);
}

void FleetMinimaxWorkspace::ConstraintGradient(int k, Eigen::Ref<Eigen::VectorXd> grad) {
  DenseGradient(*constraints_[k], grad);
}

void FleetMinimaxWorkspace::ObjectiveSupport(int j, std::vector<int>* indices) const {
  *indices = objectives_[j]->indices;
}

void FleetMinimaxWorkspace::ConstraintSupport(int k, std::vector<int>* indices) const {
  *indices = constraints_[k]->indices;
}

std::string FleetMinimaxWorkspace::ObjectiveName(int j) const {
  const Term& t = *objectives_[j];
  return t.f == nullptr ? "zero" : t.f->Name();
}

std::string FleetMinimaxWorkspace::ConstraintName(int k) const {
  const Term& t = *constraints_[k];
  if (t.offset != 0.0 && t.f->Kind() != "terminal_separation") {
    std::string name = t.f->Name();  // (16) from a separation piece
    return "min_separation" + name.substr(t.f->Kind().size());
  }
  return t.f->Name();
}

double FleetMinimaxWorkspace::Cost(const Eigen::VectorXd& controls) {
  if (p_.cost_ == nullptr) return 0.0;
  values_.Compute(zeta_, controls);
  return p_.cost_->Evaluate(values_, nullptr);
}

std::vector<Violation> FleetMinimaxWorkspace::Check(const Eigen::VectorXd& controls,
                                                    double tolerance) {
  values_.Compute(zeta_, controls);
  std::vector<Violation> violations;
  auto check = [&](const FleetFunction& f, double value, const std::string& name,
                   const std::string& kind) {
    if (!(value <= tolerance)) violations.push_back({name, kind, f.Vehicles(), f.Step(), value});
  };
  const double rho2 = p_.spec_.safety.rho_min * p_.spec_.safety.rho_min;
  for (const auto& piece : p_.functions_.separations) {
    if (!p_.Involves(*piece)) continue;
    const std::string name = piece->Name();
    check(*piece, rho2 - piece->Evaluate(values_, nullptr),
          "min_separation" + name.substr(piece->Kind().size()), "min_separation");
  }
  for (const auto& g : p_.functions_.constraints) {
    if (p_.Involves(*g)) check(*g, g->Evaluate(values_, nullptr), g->Name(), g->Kind());
  }
  // The input box (the solvers keep it; a fallback plan might not).
  for (int i : p_.commanded_) {
    const VehicleModel& model = p_.fleet_->model(i);
    for (int k = 0; k < p_.grid_.steps(); ++k) {
      const auto u = values_.Control(i, k);
      for (int c = 0; c < u.size(); ++c) {
        const double excess =
            std::max(u(c) - model.InputUpper()(c), model.InputLower()(c) - u(c));
        if (!(excess <= tolerance)) {
          violations.push_back({"input_bound[" + std::to_string(i) + "]@" + std::to_string(k),
                                "input_bound", {i}, k, excess});
        }
      }
    }
  }
  return violations;
}

FleetMinimaxWorkspace::Separations FleetMinimaxWorkspace::SeparationsOf(
    const Eigen::VectorXd& controls) {
  values_.Compute(zeta_, controls);
  Separations s;
  double min_sep = std::numeric_limits<double>::infinity();
  for (const auto& piece : p_.functions_.separations) {
    if (p_.Involves(*piece)) min_sep = std::min(min_sep, piece->Evaluate(values_, nullptr));
  }
  double min_terminal = std::numeric_limits<double>::infinity();
  const int nd = p_.grid_.sample_steps();
  const int d = p_.fleet_->position_dim();
  for (int i = 0; i < p_.fleet_->size(); ++i) {
    for (int j = i + 1; j < p_.fleet_->size(); ++j) {
      if (!p_.is_commanded_[i] && !p_.is_commanded_[j]) continue;
      double d2 = 0.0;
      for (int a = 0; a < d; ++a) {
        const double diff = values_.Position(i, nd, a) - values_.Position(j, nd, a);
        d2 += diff * diff;
      }
      min_terminal = std::min(min_terminal, d2);
    }
  }
  s.min_distance = std::sqrt(std::max(0.0, min_sep));
  s.terminal_distance = std::sqrt(min_terminal);
  return s;
}

Eigen::VectorXd FleetMinimaxWorkspace::InitialStateGradient(
    const Eigen::VectorXd& x, const Eigen::VectorXd& objective_multipliers,
    const Eigen::VectorXd& constraint_multipliers) {
  const Fleet& fleet = *p_.fleet_;
  if (zeta_sensitivities_ == nullptr) {
    RolloutOptions options;
    options.control_sensitivities = false;
    options.initial_state_sensitivities = true;
    zeta_sensitivities_ = std::make_unique<FleetTrajectory>(fleet, p_.grid_, options);
  }
  // Without weight on the objective the multipliers do not describe phi's sensitivity.
  if (!(objective_multipliers.sum() > 0.0)) return Eigen::VectorXd();
  FleetTrajectory& t = *zeta_sensitivities_;
  t.Compute(zeta_, Expand(x));
  // The optimal value v of min max f_j s.t. g_k <= 0 moves with zeta as the Lagrangian
  // sum mu_j f_j + sum lambda_k g_k does; phi = -v (for (45), f_j = -d^2_j).
  Eigen::VectorXd gradient = Eigen::VectorXd::Zero(fleet.total_state_dim());
  Eigen::VectorXd piece(fleet.total_state_dim());
  auto add = [&](const Term& term, double multiplier) {
    const double weight = -multiplier * (term.cost ? term.scale * cost_scale_ : term.scale);
    if (weight == 0.0 || term.f == nullptr) return;
    partials_.Clear();
    term.f->Evaluate(t, &partials_);
    ChainRuleInitialState(t, partials_, piece);
    gradient += weight * piece;
  };
  for (int j = 0; j < objective_multipliers.size() && j < NumObjectives(); ++j) {
    add(*objectives_[j], objective_multipliers(j));
  }
  for (int k = 0; k < constraint_multipliers.size() && k < NumConstraints(); ++k) {
    add(*constraints_[k], constraint_multipliers(k));
  }
  return gradient;
}

}  // namespace fleetrhc
