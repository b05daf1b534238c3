#include "safety/phi3_starts.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>

#include "fleetrhc/problem/separation.h"

namespace fleetrhc::internal {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Vehicles in play up to which the combination search is exhaustive (with pruning).
constexpr int kExhaustiveVehicles = 5;

// Constant input levels of a vehicle: each input at 0 (clamped into the box), its lower or its
// upper bound; duplicates removed. Level 0 is the zero input. `codes` says which per input.
void InputLevels(const VehicleModel& model, std::vector<Eigen::VectorXd>* levels,
                 std::vector<std::vector<int>>* codes) {
  const Eigen::VectorXd& lo = model.InputLower();
  const Eigen::VectorXd& hi = model.InputUpper();
  const int m = model.InputDim();
  int combos = 1;
  for (int c = 0; c < m; ++c) combos *= 3;
  for (int code = 0; code < combos; ++code) {
    Eigen::VectorXd u(m);
    std::vector<int> which(m);
    int rest = code;
    for (int c = 0; c < m; ++c) {
      which[c] = rest % 3;
      rest /= 3;
      u(c) = which[c] == 0 ? std::clamp(0.0, lo(c), hi(c)) : (which[c] == 1 ? lo(c) : hi(c));
    }
    if (std::find(levels->begin(), levels->end(), u) == levels->end()) {
      levels->push_back(u);
      codes->push_back(which);
    }
  }
}

// The score a combination must beat to enter `list` (-inf while it is not full).
double EntryThreshold(const std::vector<Combination>& list, double Combination::*score,
                      int capacity) {
  if (static_cast<int>(list.size()) < capacity) return -kInf;
  double worst = kInf;
  for (const Combination& c : list) worst = std::min(worst, c.*score);
  return worst;
}

// Squared closest approach over the segment q0 -> q1 (d entries each).
double SegmentDistanceSq(const double* q0, const double* q1, int d) {
  double dot = 0.0, len2 = 0.0;
  for (int a = 0; a < d; ++a) {
    const double e = q1[a] - q0[a];
    dot += q0[a] * e;
    len2 += e * e;
  }
  const double s = len2 > 0.0 ? std::clamp(-dot / len2, 0.0, 1.0) : 0.0;
  double out = 0.0;
  for (int a = 0; a < d; ++a) {
    const double x = q0[a] + s * (q1[a] - q0[a]);
    out += x * x;
  }
  return out;
}

}  // namespace

StartLibrary::StartLibrary(const Fleet& fleet, const TimeGrid& grid)
    : fleet_(&fleet), grid_(grid) {
  vehicles_.resize(fleet.size());
  for (int i = 0; i < fleet.size(); ++i) {
    Vehicle& v = vehicles_[i];
    v.alone = std::make_unique<Fleet>(std::vector<std::shared_ptr<const VehicleModel>>{
        fleet.model_ptr(i)});
    v.trajectory =
        std::make_unique<FleetTrajectory>(*v.alone, grid_, RolloutOptions{false, false, -1});
    InputLevels(fleet.model(i), &v.levels, &v.level_codes);
    // Whether the position rows of dh/du vanish (checked at a sampled state): then under Euler
    // z(k)'s position does not depend on u(k - 1).
    const VehicleModel& model = fleet.model(i);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(model.StateDim());
    const Eigen::VectorXd where = Eigen::VectorXd::Zero(fleet.position_dim());
    model.SampleState(where, [] { return 0.37; }, x);
    Eigen::MatrixXd dfdx(model.StateDim(), model.StateDim()), dfdu(model.StateDim(),
                                                                    model.InputDim());
    model.Jacobians(x, v.levels[0], dfdx, dfdu);
    bool ignores = grid_.integrator() == Integrator::kEuler;
    for (int row : fleet.position_indices(i)) ignores = ignores && dfdu.row(row).isZero(0.0);
    v.position_lags_input = ignores;
    v.state_bounds = model.StateBounds();
    const int n = model.StateDim();
    for (Eigen::VectorXd* buffer : {&v.step.k1, &v.step.k2, &v.step.k3, &v.step.k4,
                                    &v.step.stage, &v.step.x, &v.step.next}) {
      buffer->resize(n);
    }
    v.step.level.resize(model.InputDim());
    v.step.blend.resize(model.InputDim());
    v.step.controls.resize(static_cast<Eigen::Index>(grid_.steps()) * model.InputDim());
  }
}

namespace {

// One step of the grid's integrator for a single vehicle (as the rollout does it), in
// buffers sized once: the start library rolls out hundreds of manoeuvres per phi3.
void StepOnce(const VehicleModel& model, const TimeGrid& grid, const Eigen::VectorXd& x,
              const Eigen::VectorXd& u, StepBuffers& b, Eigen::VectorXd* next) {
  const double sigma = grid.step();
  model.Dynamics(x, u, b.k1);
  if (grid.integrator() == Integrator::kEuler) {
    *next = x + sigma * b.k1;
    return;
  }
  b.stage = x + 0.5 * sigma * b.k1;
  model.Dynamics(b.stage, u, b.k2);
  b.stage = x + 0.5 * sigma * b.k2;
  model.Dynamics(b.stage, u, b.k3);
  b.stage = x + sigma * b.k3;
  model.Dynamics(b.stage, u, b.k4);
  *next = x + (sigma / 6.0) * (b.k1 + 2.0 * b.k2 + 2.0 * b.k3 + b.k4);
}

bool WithinStateBounds(const VehicleModel& model, const std::vector<StateBound>& bounds,
                       const Eigen::VectorXd& x) {
  for (int b = 0; b < static_cast<int>(bounds.size()); ++b) {
    const double s = model.EvaluateStateBound(b, x, nullptr);
    if (s < bounds[b].lower || s > bounds[b].upper) return false;
  }
  return true;
}

}  // namespace

double StartLibrary::Rollout(Vehicle& v, const Eigen::VectorXd& zeta_i, const Manoeuvre& m,
                             double* positions, double* controls) {
  const int N = grid_.steps(), nd = grid_.sample_steps();
  const int dim = static_cast<int>(v.levels[0].size());
  const VehicleModel& model = v.alone->model(0);
  const std::vector<StateBound>& bounds = v.state_bounds;
  const Eigen::VectorXd& zero = v.levels[0];
  StepBuffers& b = v.step;
  // A governor keeps the state bounds where it can: an input that would break one at the next
  // step is blended toward the zero input (e.g. no more acceleration at v_max), so that a
  // manoeuvre's evasive side is not spoilt by a violation the repair could not undo.
  Eigen::VectorXd& u = b.controls;
  Eigen::VectorXd& x = b.x;
  Eigen::VectorXd& next = b.next;
  Eigen::VectorXd& level = b.level;
  x = zeta_i;
  for (int k = 0; k < N; ++k) {
    level = v.levels[k < m.hold ? m.level : m.rest];
    StepOnce(model, grid_, x, level, b, &next);
    if (!bounds.empty() && !WithinStateBounds(model, bounds, next)) {
      double lo = 0.0, hi = 1.0;  // the blend that keeps the bounds, by bisection
      for (int it = 0; it < 12; ++it) {
        const double mid = 0.5 * (lo + hi);
        b.blend = zero + mid * (level - zero);
        StepOnce(model, grid_, x, b.blend, b, &next);
        (WithinStateBounds(model, bounds, next) ? lo : hi) = mid;
      }
      b.blend = zero + lo * (level - zero);
      level = b.blend;
      StepOnce(model, grid_, x, level, b, &next);
    }
    u.segment(k * dim, dim) = level;
    x.swap(next);
  }
  if (controls != nullptr) std::copy(u.data(), u.data() + u.size(), controls);
  v.trajectory->Compute(zeta_i, u);
  double violation = -kInf;
  for (const auto& g : v.functions.constraints) {
    violation = std::max(violation, g->Evaluate(*v.trajectory, nullptr));
  }
  if (positions != nullptr) {
    const int d = fleet_->position_dim();
    for (int k = 0; k <= nd; ++k) {
      for (int a = 0; a < d; ++a) positions[k * d + a] = v.trajectory->Position(0, k, a);
    }
  }
  return std::isfinite(violation) ? violation : (violation == -kInf ? 0.0 : kInf);
}

void StartLibrary::Build(const Eigen::VectorXd& zeta, const ProblemSpec& spec, double cap,
                         double tolerance) {
  const Fleet& fleet = *fleet_;
  const int nv = fleet.size(), N = grid_.steps(), nd = grid_.sample_steps();
  const int d = fleet.position_dim();
  const double sigma = grid_.step(), delta = grid_.sample_time();
  kind_ = spec.safety.separation;
  tolerance_ = tolerance;
  // Each vehicle's own constraints (S, state bounds, holding pattern): the one-vehicle
  // problem's, which has no pairs. Built once per spec and r (a solver's problem at each r).
  const std::pair<const ProblemSpec*, double> key(&spec, spec.safety.r);
  if (key != functions_for_) {
    for (int i = 0; i < nv; ++i) {
      vehicles_[i].functions = BuildProblemFunctions(*vehicles_[i].alone, grid_, spec, 1);
    }
    functions_for_ = key;
  }
  // Velocities at the zero input, and how far each vehicle can get: straight-line encounter
  // times give the evasive holds.
  std::vector<Eigen::VectorXd> position(nv), velocity(nv);
  for (int i = 0; i < nv; ++i) {
    const VehicleModel& model = fleet.model(i);
    const Eigen::VectorXd x = zeta.segment(fleet.state_offset(i), fleet.state_dim(i));
    Eigen::VectorXd xdot(model.StateDim());
    model.Dynamics(x, vehicles_[i].levels[0], xdot);
    position[i] = fleet.PositionOf(zeta, i);
    velocity[i].resize(d);
    for (int a = 0; a < d; ++a) velocity[i](a) = xdot(fleet.position_indices(i)[a]);
  }
  std::vector<int> encounter(nv, -1);
  for (int i = 0; i < nv; ++i) {
    for (int j = 0; j < nv; ++j) {
      if (i == j) continue;
      const Eigen::VectorXd q = position[j] - position[i];
      const Eigen::VectorXd w = velocity[j] - velocity[i];
      const double w2 = w.squaredNorm();
      const double t = w2 > 0.0 ? std::clamp(-q.dot(w) / w2, 0.0, delta) : 0.0;
      // Only encounters that could come within the current bound.
      const double miss = (q + t * w).norm();
      if (std::isfinite(cap) && miss > std::sqrt(cap) + 0.25 * q.norm()) continue;
      const int steps = static_cast<int>(std::ceil(t / sigma)) + 2;
      if (encounter[i] < 0 || steps < encounter[i]) encounter[i] = steps;
    }
  }
  // The manoeuvres, rolled out.
  std::vector<double> reach(nv, 0.0);
  for (int i = 0; i < nv; ++i) {
    Vehicle& v = vehicles_[i];
    v.manoeuvres.clear();
    v.positions.clear();
    v.in_play = false;
    std::vector<int> holds = {std::max(1, nd / 4), std::max(1, nd / 2), N};
    if (encounter[i] > 0) {
      // Through the encounter, up to it, and half of it: the shorter the evasion, the freer the
      // vehicle to return into S (near its edge the longer turns cannot).
      for (int hold : {encounter[i], encounter[i] - 2, encounter[i] / 2}) {
        holds.insert(holds.begin(), std::min(std::max(1, hold), N));
      }
    }
    std::sort(holds.begin(), holds.end());
    holds.erase(std::unique(holds.begin(), holds.end()), holds.end());
    const Eigen::VectorXd zi = zeta.segment(fleet.state_offset(i), fleet.state_dim(i));
    std::vector<double> buffer((nd + 1) * d);
    const size_t control_size = static_cast<size_t>(N) * fleet.input_dim(i);
    std::vector<double> used(control_size);
    std::vector<double> trial((nd + 1) * d), trial_controls(control_size);
    v.controls.clear();
    for (int level = 0; level < static_cast<int>(v.levels.size()); ++level) {
      for (int hold : holds) {
        if (level == 0 && hold != N) continue;  // the zero input is one manoeuvre
        Manoeuvre m{level, hold, 0, 0.0};
        m.violation = Rollout(v, zi, m, buffer.data(), used.data());
        if (m.violation > tolerance && hold < N) {
          // Back into S: the rest level that ends least outside it.
          Manoeuvre best = m;
          for (int rest = 1; rest < static_cast<int>(v.levels.size()); ++rest) {
            Manoeuvre c{level, hold, rest, 0.0};
            c.violation = Rollout(v, zi, c, trial.data(), trial_controls.data());
            if (c.violation < best.violation) {
              best = c;
              buffer = trial;
              used = trial_controls;
            }
          }
          m = best;
        }
        v.manoeuvres.push_back(m);
        v.positions.insert(v.positions.end(), buffer.begin(), buffer.end());
        v.controls.insert(v.controls.end(), used.begin(), used.end());
        for (int k = 0; k <= nd; ++k) {
          double r2 = 0.0;
          for (int a = 0; a < d; ++a) {
            const double e = buffer[k * d + a] - position[i](a);
            r2 += e * e;
          }
          reach[i] = std::max(reach[i], std::sqrt(r2));
        }
      }
    }
  }
  // The evasive side of every manoeuvre, at the vehicle's encounter (or the end of its hold).
  for (int i = 0; i < nv; ++i) {
    Vehicle& v = vehicles_[i];
    Eigen::Vector2d dir(velocity[i](0), velocity[i](1));
    if (dir.norm() > 0.0) dir.normalize();
    for (size_t x = 0; x < v.manoeuvres.size(); ++x) {
      Manoeuvre& m = v.manoeuvres[x];
      const int k = std::min(nd, std::max(1, encounter[i] > 0 ? encounter[i] : m.hold));
      const double* p = &v.positions[(x * (nd + 1) + k) * d];
      const double* p0 = &v.positions[static_cast<size_t>(k) * d];  // manoeuvre 0: zero input
      const double lateral = dir(0) * (p[1] - p0[1]) - dir(1) * (p[0] - p0[0]);
      const double threshold = 1e-6 * (1.0 + velocity[i].norm() * sigma * k);
      auto sign = [&](double value) { return value > threshold ? 1 : (value < -threshold ? -1 : 0); };
      m.side = 3 * sign(lateral) + (d == 3 ? sign(p[2] - p0[2]) : 0);
    }
  }
  // Pair tables for the pairs that can come within the bound.
  const double r2 = spec.safety.r * spec.safety.r;
  r2_ = r2;
  pairs_.clear();
  for (int i = 0; i < nv; ++i) {
    for (int j = i + 1; j < nv; ++j) {
      const double apart = (position[i] - position[j]).norm() - reach[i] - reach[j];
      const double limit = std::isfinite(cap) ? std::max(std::sqrt(cap), spec.safety.r) : kInf;
      if (apart > limit) continue;  // never within the bound, and always r apart at Delta
      PairTable t;
      t.i = i;
      t.j = j;
      const Vehicle& a = vehicles_[i];
      const Vehicle& b = vehicles_[j];
      const int na = static_cast<int>(a.manoeuvres.size());
      const int nb = static_cast<int>(b.manoeuvres.size());
      t.columns = nb;
      t.separation.resize(static_cast<size_t>(na) * nb);
      t.committed.resize(static_cast<size_t>(na) * nb);
      t.violation.resize(static_cast<size_t>(na) * nb);
      t.step.resize(static_cast<size_t>(na) * nb);
      t.committed_step.resize(static_cast<size_t>(na) * nb);
      double least = kInf;
      double q0[3], q1[3];
      // The committed window: the longer evasive hold of the two, and a reaction time after it
      // in which a turning vehicle cannot yet get out of the way.
      const int react = std::max(2, nd / 6);
      for (int x = 0; x < na; ++x) {
        const double* pa = &a.positions[static_cast<size_t>(x) * (nd + 1) * d];
        for (int y = 0; y < nb; ++y) {
          const double* pb = &b.positions[static_cast<size_t>(y) * (nd + 1) * d];
          const int window =
              std::min(nd, std::max(a.manoeuvres[x].hold, b.manoeuvres[y].hold) + react);
          double committed = kInf;
          double best = kInf;
          int at = 0, committed_at = 0;
          for (int axis = 0; axis < d; ++axis) q0[axis] = pa[axis] - pb[axis];
          double previous = 0.0;
          for (int axis = 0; axis < d; ++axis) previous += q0[axis] * q0[axis];
          if (kind_ == SeparationKind::kGrid) best = committed = previous;
          for (int k = 1; k <= nd; ++k) {
            double d2 = 0.0;
            for (int axis = 0; axis < d; ++axis) {
              q1[axis] = pa[k * d + axis] - pb[k * d + axis];
              d2 += q1[axis] * q1[axis];
            }
            const double piece = kind_ == SeparationKind::kGrid ? d2 : SegmentDistanceSq(q0, q1, d);
            if (k <= window && piece < committed) {
              committed = piece;
              committed_at = kind_ == SeparationKind::kGrid ? k : k - 1;
            }
            if (piece < best) {
              best = piece;
              at = kind_ == SeparationKind::kGrid ? k : k - 1;
            }
            std::copy(q1, q1 + d, q0);
            previous = d2;
          }
          const size_t e = static_cast<size_t>(x) * nb + y;
          t.separation[e] = static_cast<float>(best);
          t.committed_step[e] = static_cast<unsigned char>(std::min(committed_at, 255));
          t.committed[e] = static_cast<float>(committed);
          t.violation[e] = static_cast<float>(r2 - previous);
          t.step[e] = static_cast<unsigned char>(std::min(at, 255));
          least = std::min(least, best);
        }
      }
      t.in_play = !(least >= cap);
      if (t.in_play) {
        vehicles_[i].in_play = true;
        vehicles_[j].in_play = true;
      }
      pairs_.push_back(std::move(t));
    }
  }
}

void StartLibrary::Search(int depth, double separation, double committed, double violation,
                          int step) {
  if (++visits_ > max_visits_) return;
  if (depth == static_cast<int>(order_.size())) {
    Combination c;
    c.manoeuvre = choice_;
    c.separation = separation;
    c.committed = committed;
    c.violation = violation;
    c.binding_step = step;
    c.feasible = violation <= tolerance_;
    Offer(c);
    return;
  }
  // A completion can enter a list only if it beats that list's worst (a full list).
  auto threshold = [&](const std::vector<Combination>& list, double Combination::*score) {
    return EntryThreshold(list, score, capacity_);
  };
  const double all_threshold = threshold(all_, &Combination::separation);
  const double feasible_threshold = threshold(feasible_, &Combination::separation);
  const double committed_threshold = threshold(committed_, &Combination::committed);
  auto hopeless = [&](double sep, double com, double viol) {
    return sep <= all_threshold && (sep <= feasible_threshold || viol > tolerance_) &&
           com <= committed_threshold;
  };
  const int i = order_[depth];
  const Vehicle& v = vehicles_[i];
  // Every manoeuvre of vehicle i against those placed, best first.
  std::vector<Option>& options = options_[depth];
  options.clear();
  for (int x = 0; x < static_cast<int>(v.manoeuvres.size()); ++x) {
    Option o{x, separation, committed, std::max(violation, v.manoeuvres[x].violation), step};
    for (int p : partners_[depth]) {
      const PairTable& t = pairs_[p];
      const size_t e = t.Entry(i, x, choice_[t.i == i ? t.j : t.i]);
      if (t.in_play && t.separation[e] < o.separation) {
        o.separation = t.separation[e];
        o.step = t.step[e];
      }
      if (t.in_play) o.committed = std::min(o.committed, static_cast<double>(t.committed[e]));
      o.violation = std::max(o.violation, static_cast<double>(t.violation[e]));
    }
    if (!hopeless(o.separation, o.committed, o.violation)) options.push_back(o);
  }
  std::stable_sort(options.begin(), options.end(), [](const Option& a, const Option& b) {
    return std::max(a.separation, a.committed) > std::max(b.separation, b.committed);
  });
  placed_[i] = 1;
  for (const Option& o : options) {
    choice_[i] = o.manoeuvre;
    // Forward check: each vehicle still to place can do no better than its best manoeuvre
    // against those placed.
    double sep = o.separation, com = o.committed;
    for (size_t later = depth + 1;
         later + 1 < order_.size() && later <= static_cast<size_t>(depth) + 2 &&
         !hopeless(sep, com, o.violation);
         ++later) {
      const int u = order_[later];
      double best_sep = -kInf, best_com = -kInf;
      for (int y = 0; y < static_cast<int>(vehicles_[u].manoeuvres.size()); ++y) {
        double ys = kInf, yc = kInf;
        for (int p : touching_[u]) {
          const PairTable& t = pairs_[p];
          const int other = t.i == u ? t.j : t.i;
          if (!t.in_play || !placed_[other]) continue;
          const size_t e = t.Entry(u, y, choice_[other]);
          ys = std::min(ys, static_cast<double>(t.separation[e]));
          yc = std::min(yc, static_cast<double>(t.committed[e]));
        }
        best_sep = std::max(best_sep, ys);
        best_com = std::max(best_com, yc);
      }
      sep = std::min(sep, best_sep);
      com = std::min(com, best_com);
    }
    if (!hopeless(sep, com, o.violation)) {
      Search(depth + 1, o.separation, o.committed, o.violation, o.step);
    }
    if (visits_ > max_visits_) break;
  }
  placed_[i] = 0;
}

void StartLibrary::Offer(const Combination& offered) {
  // A combination no better than a full list's worst changes nothing in it (neither a new
  // entry nor a replacement of one with the same sides): checked before the sides are.
  auto below = [&](const std::vector<Combination>& list, double Combination::*score) {
    return offered.*score <= EntryThreshold(list, score, capacity_);
  };
  if (below(all_, &Combination::separation) && below(committed_, &Combination::committed) &&
      (!offered.feasible || below(feasible_, &Combination::separation))) {
    return;
  }
  // The combination's critical vehicles: those of the pairs within twice its least squared
  // separation (full or committed). Two combinations are the same start when their critical
  // vehicles evade to the same sides: variants that differ only in how hard or how long, or
  // in vehicles far from every close encounter, lead a local solve to the same maximum.
  Combination c = offered;
  c.critical.assign(fleet_->size(), 0);
  for (const PairTable& t : pairs_) {
    if (!t.in_play) continue;
    const size_t e = t.Entry(t.i, c.manoeuvre[t.i], c.manoeuvre[t.j]);
    if (t.separation[e] <= 2.0 * c.separation + 1e-9 ||
        t.committed[e] <= 2.0 * c.committed + 1e-9) {
      c.critical[t.i] = c.critical[t.j] = 1;
    }
  }
  auto same_sides = [&](const Combination& o) {
    for (int i : order_) {
      if (!c.critical[i] && !o.critical[i]) continue;
      if (vehicles_[i].manoeuvres[o.manoeuvre[i]].side !=
          vehicles_[i].manoeuvres[c.manoeuvre[i]].side) {
        return false;
      }
    }
    return true;
  };
  auto insert = [&](std::vector<Combination>* list, double Combination::*score) {
    for (Combination& o : *list) {
      if (same_sides(o)) {
        if (c.*score > o.*score) o = c;
        return;
      }
    }
    if (static_cast<int>(list->size()) < capacity_) {
      list->push_back(c);
      return;
    }
    auto worst = std::min_element(list->begin(), list->end(),
                                  [&](const Combination& a, const Combination& b) {
                                    return a.*score < b.*score;
                                  });
    if (c.*score > (*worst).*score) *worst = c;
  };
  insert(&all_, &Combination::separation);
  insert(&committed_, &Combination::committed);
  if (c.feasible) insert(&feasible_, &Combination::separation);
}

// A beam over the vehicles in play, for fleets where the exhaustive search would not finish:
// at each depth the best `width` partial combinations by separation, by committed separation
// and (of the feasible ones) by separation are kept.
void StartLibrary::Beam(int width) {
  struct Partial {
    std::vector<int> choice;
    double separation, committed, violation;
    int step;
  };
  std::vector<Partial> beam = {{choice_, kInf, kInf, free_violation_, 0}};
  std::vector<int> placed = placed_;
  for (size_t depth = 0; depth < order_.size(); ++depth) {
    const int i = order_[depth];
    const Vehicle& v = vehicles_[i];
    std::vector<Partial> next;
    for (const Partial& p : beam) {
      for (int x = 0; x < static_cast<int>(v.manoeuvres.size()); ++x) {
        Partial q = p;
        q.choice[i] = x;
        q.violation = std::max(q.violation, v.manoeuvres[x].violation);
        for (int t_index : partners_[depth]) {
          const PairTable& t = pairs_[t_index];
          const size_t e = t.Entry(i, x, p.choice[t.i == i ? t.j : t.i]);
          if (t.in_play && t.separation[e] < q.separation) {
            q.separation = t.separation[e];
            q.step = t.step[e];
          }
          if (t.in_play) q.committed = std::min(q.committed, static_cast<double>(t.committed[e]));
          q.violation = std::max(q.violation, static_cast<double>(t.violation[e]));
        }
        next.push_back(std::move(q));
        ++visits_;
      }
    }
    placed[i] = 1;
    // Keep the best by each score.
    std::vector<int> keep;
    std::vector<char> kept(next.size(), 0);
    auto take = [&](auto better, bool feasible_only) {
      std::vector<int> idx(next.size());
      for (size_t k = 0; k < next.size(); ++k) idx[k] = static_cast<int>(k);
      std::stable_sort(idx.begin(), idx.end(), [&](int a, int b) { return better(next[a], next[b]); });
      int taken = 0;
      for (int k : idx) {
        if (taken >= width) break;
        if (feasible_only && next[k].violation > tolerance_) continue;
        if (!kept[k]) {
          kept[k] = 1;
          keep.push_back(k);
        }
        ++taken;
      }
    };
    take([](const Partial& a, const Partial& b) { return a.separation > b.separation; }, false);
    take([](const Partial& a, const Partial& b) { return a.committed > b.committed; }, false);
    take([](const Partial& a, const Partial& b) { return a.separation > b.separation; }, true);
    std::sort(keep.begin(), keep.end());
    beam.clear();
    for (int k : keep) beam.push_back(std::move(next[k]));
  }
  for (const Partial& p : beam) {
    Combination c;
    c.manoeuvre = p.choice;
    c.separation = p.separation;
    c.committed = p.committed;
    c.violation = p.violation;
    c.binding_step = p.step;
    c.feasible = p.violation <= tolerance_;
    Offer(c);
  }
}

std::vector<Combination> StartLibrary::Best(int count, int max_visits, int* visits) {
  const int nv = fleet_->size();
  // Vehicles not in play take their least-violating manoeuvre; the others are searched, the
  // most connected first.
  choice_.assign(nv, 0);
  order_.clear();
  std::vector<int> degree(nv, 0);
  for (const PairTable& t : pairs_) {
    if (!t.in_play) continue;
    ++degree[t.i];
    ++degree[t.j];
  }
  double free_violation = -kInf;
  for (int i = 0; i < nv; ++i) {
    const Vehicle& v = vehicles_[i];
    if (v.in_play) {
      order_.push_back(i);
      continue;
    }
    int best = 0;
    for (int x = 1; x < static_cast<int>(v.manoeuvres.size()); ++x) {
      if (v.manoeuvres[x].violation < v.manoeuvres[best].violation - 1e-12) best = x;
    }
    choice_[i] = best;
    free_violation = std::max(free_violation, v.manoeuvres[best].violation);
  }
  std::stable_sort(order_.begin(), order_.end(), [&](int a, int b) { return degree[a] > degree[b]; });
  // Per depth, the tables linking its vehicle to those placed before it or not in play.
  std::vector<int> placed(nv, 0);
  for (int i = 0; i < nv; ++i) placed[i] = vehicles_[i].in_play ? 0 : 1;
  placed_ = placed;
  touching_.assign(nv, {});
  for (size_t p = 0; p < pairs_.size(); ++p) {
    touching_[pairs_[p].i].push_back(static_cast<int>(p));
    touching_[pairs_[p].j].push_back(static_cast<int>(p));
  }
  options_.assign(order_.size() + 1, {});
  partners_.assign(order_.size(), {});
  for (size_t depth = 0; depth < order_.size(); ++depth) {
    const int i = order_[depth];
    for (size_t p = 0; p < pairs_.size(); ++p) {
      const int other = pairs_[p].i == i ? pairs_[p].j : (pairs_[p].j == i ? pairs_[p].i : -1);
      if (other >= 0 && placed[other]) partners_[depth].push_back(static_cast<int>(p));
    }
    placed[i] = 1;
  }
  capacity_ = std::max(1, count);
  max_visits_ = std::max(1, max_visits);
  visits_ = 0;
  all_.clear();
  feasible_.clear();
  committed_.clear();
  free_violation_ = free_violation;
  // Exhaustive with pruning for a few vehicles in play, a beam beyond (the search grows as
  // manoeuvres^vehicles). With nothing in play: one combination.
  if (static_cast<int>(order_.size()) <= kExhaustiveVehicles) {
    Search(0, kInf, kInf, free_violation, 0);
  } else {
    Beam(std::max(8, 2 * capacity_));
  }
  if (visits != nullptr) *visits = std::min(visits_, max_visits_);
  auto by_separation = [](const Combination& a, const Combination& b) {
    return a.separation > b.separation;
  };
  std::stable_sort(all_.begin(), all_.end(), by_separation);
  std::stable_sort(feasible_.begin(), feasible_.end(), by_separation);
  std::stable_sort(committed_.begin(), committed_.end(),
                   [](const Combination& a, const Combination& b) {
                     return a.committed > b.committed;
                   });
  std::vector<Combination> out;
  const size_t longest = std::max({all_.size(), feasible_.size(), committed_.size()});
  for (size_t k = 0; k < longest; ++k) {
    for (const std::vector<Combination>* list : {&feasible_, &committed_, &all_}) {
      if (k >= list->size()) continue;
      const Combination& c = (*list)[k];
      const bool known = std::any_of(out.begin(), out.end(), [&](const Combination& o) {
        return o.manoeuvre == c.manoeuvre;
      });
      if (!known) out.push_back(c);
    }
  }
  if (static_cast<int>(out.size()) > count) out.resize(count);
  return out;
}

std::vector<Combination> StartLibrary::Rotations(const std::vector<Combination>& known) const {
  std::vector<Combination> out;
  if (known.empty()) return out;
  // The cluster: the vehicles of the pairs that come within r of each other under the best
  // combination (pairs start at least r apart, so these are converging), and its critical ones.
  const Combination& best = known.front();
  std::vector<char> cluster = best.critical;
  cluster.resize(fleet_->size(), 0);
  for (const PairTable& t : pairs_) {
    if (!t.in_play) continue;
    const size_t e = t.Entry(t.i, best.manoeuvre[t.i], best.manoeuvre[t.j]);
    if (t.separation[e] <= r2_) cluster[t.i] = cluster[t.j] = 1;
  }
  // A pair's two senses are the combinations' own business.
  if (std::count(cluster.begin(), cluster.end(), 1) < 3) return out;
  for (int sense : {1, -1}) {
    Combination c;
    c.manoeuvre = best.manoeuvre;
    c.critical = best.critical;
    bool complete = true;
    for (int i = 0; i < fleet_->size() && complete; ++i) {
      if (!cluster[i]) continue;
      const Vehicle& v = vehicles_[i];
      int pick = -1;
      for (int x = 0; x < static_cast<int>(v.manoeuvres.size()); ++x) {
        const Manoeuvre& m = v.manoeuvres[x];
        const int lateral = m.side > 1 ? 1 : (m.side < -1 ? -1 : 0);  // side = 3 lateral + vertical
        if (lateral != sense) continue;
        // Feasible first (a vehicle near S's edge may turn one way only briefly), then the
        // longest hold, then the least violation.
        const Manoeuvre* p = pick < 0 ? nullptr : &v.manoeuvres[pick];
        const bool ok = m.violation <= tolerance_;
        const bool p_ok = p != nullptr && p->violation <= tolerance_;
        if (p == nullptr || (ok && !p_ok) ||
            (ok == p_ok && (m.hold > p->hold ||
                            (m.hold == p->hold && m.violation < p->violation - 1e-12)))) {
          pick = x;
        }
      }
      complete = pick >= 0;  // false: a vehicle that cannot turn this way
      if (complete) c.manoeuvre[i] = pick;
    }
    if (!complete) continue;
    const bool seen = std::any_of(known.begin(), known.end(), [&](const Combination& o) {
      return o.manoeuvre == c.manoeuvre;
    });
    if (!seen) out.push_back(std::move(c));
  }
  return out;
}

void StartLibrary::Controls(const Combination& c, Eigen::VectorXd* u,
                            std::vector<int>* pinned) const {
  const Fleet& fleet = *fleet_;
  const int N = grid_.steps();
  u->resize(fleet.total_control_dim(N));
  pinned->assign(fleet.size(), 0);
  for (int i = 0; i < fleet.size(); ++i) {
    const Vehicle& v = vehicles_[i];
    const size_t size = static_cast<size_t>(N) * fleet.input_dim(i);
    const double* governed = &v.controls[static_cast<size_t>(c.manoeuvre[i]) * size];
    std::copy(governed, governed + size, u->data() + fleet.control_offset(i, N));
  }
  // Hold the critical encounter's manoeuvres (the pair in play with the least committed
  // separation) as far as that encounter depends on them: the positions at step k depend on
  // the controls before k (a segment k's on those before k + 1; under explicit Euler, with
  // positions that ignore the input, those before k - 1). Everything else is the repair's.
  const PairTable* critical = nullptr;
  size_t entry = 0;
  for (const PairTable& t : pairs_) {
    if (!t.in_play) continue;
    const size_t e = static_cast<size_t>(c.manoeuvre[t.i]) * t.columns + c.manoeuvre[t.j];
    if (critical == nullptr || t.committed[e] < critical->committed[entry]) {
      critical = &t;
      entry = e;
    }
  }
  if (critical == nullptr) return;
  const int segment = kind_ == SeparationKind::kContinuous ? 1 : 0;
  for (int i : {critical->i, critical->j}) {
    const int lag = vehicles_[i].position_lags_input ? 1 : 0;
    const int until = std::max(1, critical->committed_step[entry] + segment - lag);
    const int hold = vehicles_[i].manoeuvres[c.manoeuvre[i]].hold;
    (*pinned)[i] = std::min(hold, until);
  }
}

std::string StartLibrary::Describe(const Combination& c) const {
  std::ostringstream out;
  bool first = true;
  for (int i = 0; i < fleet_->size(); ++i) {
    const Vehicle& v = vehicles_[i];
    if (!v.in_play) continue;
    const Manoeuvre& m = v.manoeuvres[c.manoeuvre[i]];
    out << (first ? "" : " ") << i << ":(";
    for (size_t a = 0; a < v.level_codes[m.level].size(); ++a) {
      out << (a > 0 ? "," : "") << v.level_codes[m.level][a];
    }
    out << ")x" << m.hold;
    first = false;
  }
  return first ? "no encounter" : out.str();
}

}  // namespace fleetrhc::internal
