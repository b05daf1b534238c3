#include "fleetrhc/safety/psi_search.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <sstream>

#include "fleetrhc/common/hash.h"
#include "fleetrhc/common/parallel_for.h"
#include "fleetrhc/safety/initial_state_domain.h"
#include "safety/psi_engine.h"
#include "safety/split_mix.h"

namespace fleetrhc {

std::string ToString(PsiMethod method) {
  switch (method) {
    case PsiMethod::kCombined: return "combined";
    case PsiMethod::kDescent: return "descent";
    case PsiMethod::kHookeJeeves: return "hooke-jeeves";
  }
  return "combined";
}

bool FromString(const std::string& name, PsiMethod* method) {
  for (PsiMethod m : {PsiMethod::kCombined, PsiMethod::kDescent, PsiMethod::kHookeJeeves}) {
    if (name == ToString(m)) {
      *method = m;
      return true;
    }
  }
  return false;
}

std::string ToString(PsiStatus status) {
  switch (status) {
    case PsiStatus::kOk: return "ok";
    case PsiStatus::kEmptyDomain: return "empty_domain";
    case PsiStatus::kNoVerifiedValue: return "no_verified_value";
  }
  return "no_verified_value";
}

bool PsiOptions::Validate(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error != nullptr) *error = m;
    return false;
  };
  if (samples < 1) return fail("samples = " + std::to_string(samples) + ": expected >= 1");
  if (threads < 0) return fail("threads = " + std::to_string(threads) + ": expected >= 0");
  if (!(min_step > 0.0 && min_step < 1.0)) return fail("min_step: expected a number in (0, 1)");
  if (!(screen_fraction > 0.0 && screen_fraction <= 1.0)) {
    return fail("screen_fraction: expected a number in (0, 1]");
  }
  if (descents < 1) return fail("descents = " + std::to_string(descents) + ": expected >= 1");
  if (sampler_attempts < 1) return fail("sampler_attempts: expected >= 1");
  if (confirm_starts < 1) return fail("confirm_starts: expected >= 1");
  if (edge_starts < 0) {
    return fail("edge_starts = " + std::to_string(edge_starts) + ": expected >= 0");
  }
  if (pair_evaluations < -1) return fail("pair_evaluations: expected >= 0 (or -1: automatic)");
  if (pair_cases < 0) return fail("pair_cases: expected >= 0");
  if (cluster_evaluations < -1) {
    return fail("cluster_evaluations: expected >= 0 (or -1: automatic)");
  }
  if (cluster_cases < 0) return fail("cluster_cases: expected >= 0");
  if (attack_samples < 0) {
    return fail("attack_samples = " + std::to_string(attack_samples) + ": expected >= 0");
  }
  if (attack_walks < 1) {
    return fail("attack_walks = " + std::to_string(attack_walks) + ": expected >= 1");
  }
  if (!(hooke_jeeves_fraction >= 0.0 && hooke_jeeves_fraction <= 1.0)) {
    return fail("hooke_jeeves_fraction: expected a number in [0, 1]");
  }
  std::string sub;
  if (!phi3.Validate(&sub)) return fail("phi3." + sub);
  return true;
}

namespace {

uint64_t Fnv1a(const unsigned char* data, size_t size, uint64_t h) {
  for (size_t i = 0; i < size; ++i) h = (h ^ data[i]) * 0x100000001b3ULL;
  return h;
}

void HashDoubles(const double* values, size_t count, uint64_t* a, uint64_t* b) {
  for (size_t i = 0; i < count; ++i) {
    uint64_t bits;
    std::memcpy(&bits, &values[i], sizeof(bits));
    *a = Fnv1a(reinterpret_cast<const unsigned char*>(&bits), sizeof(bits), *a);
    *b = internal::SplitMix64(*b ^ bits);
  }
}

}  // namespace

std::string EvaluationKey(double r, const Eigen::VectorXd& zeta, const Eigen::VectorXd* warm) {
  uint64_t a = 0xcbf29ce484222325ULL, b = 0x243f6a8885a308d3ULL;
  HashDoubles(&r, 1, &a, &b);
  const double size = static_cast<double>(zeta.size());
  HashDoubles(&size, 1, &a, &b);
  HashDoubles(zeta.data(), zeta.size(), &a, &b);
  const double marker = warm == nullptr ? -1.0 : static_cast<double>(warm->size());
  HashDoubles(&marker, 1, &a, &b);
  if (warm != nullptr) HashDoubles(warm->data(), warm->size(), &a, &b);
  char text[33];
  std::snprintf(text, sizeof(text), "%016llx%016llx", static_cast<unsigned long long>(a),
                static_cast<unsigned long long>(b));
  return text;
}

std::string StoreFingerprint(const std::string& config_hash, const ProblemSpec& spec,
                             const PsiOptions& options) {
  // 3: upper bounds, status local; 4: confirmations prove only below rho_min^2; 5: partial
  // evaluations (their keys carry `enough`)
  constexpr const char* kFormat = "psi-store-5";
  std::ostringstream text;
  text.precision(17);
  auto phi3 = [&](const char* name, const Phi3Options& o) {
    const PolakHeOptions& ph = o.polak_he;
    text << name << " " << ToString(o.backend) << " " << ToString(o.starts) << " " << o.seed
         << " " << o.random_starts << " " << o.local_solves << " "
         << o.min_local_solves << " " << o.adaptive << " " << o.agreement << " "
         << o.max_combinations << " " << o.feasibility_tolerance << " " << o.prove << " "
         << o.optimality_gap << " " << o.prove_below << " " << o.refutation_nodes << " bound " << o.bound.max_nodes
         << " " << o.bound.max_triples << " " << o.bound.max_variables
         << " " << o.bound.extra_steps << " " << o.bound.rounds << " " << o.bound.max_pairs
         << " polak-he " << ph.delta << " " << ph.gamma << " " << ph.alpha << " " << ph.beta
         << " " << ph.epsilon << " " << ph.constraint_epsilon << " " << ph.optimality_tolerance
         << " " << ph.max_iterations << " " << ph.max_evaluations << " "
         << ph.max_step_reductions << "\n";
  };
  text << kFormat << "\nconfig " << config_hash << "\nseparation "
       << ToString(spec.safety.separation) << "\nwarm " << options.warm_start << "\npartial "
       << options.partial_evaluations << "\n";
  phi3("phi3", options.phi3);
  phi3("confirm", ConfirmingPhi3Options(options, spec.safety.rho_min));
  return HashHex(text.str());
}

Phi3Options ConfirmingPhi3Options(const PsiOptions& options, double rho_min) {
  Phi3Options confirm = options.phi3;
  confirm.local_solves = std::max(options.confirm_starts, options.phi3.local_solves);
  confirm.min_local_solves = std::min(confirm.local_solves, 8);
  confirm.adaptive = true;
  confirm.prove = true;
  confirm.random_starts = 16;
  confirm.prove_below = rho_min * rho_min;
  return confirm;
}

namespace {

// For k = 3 .. max_size (at most the fleet's size): one member list per distinct multiset of
// models (the first vehicles of each kind, in vehicle order); those whose top speeds sum
// highest first (the fastest converge hardest), at most `per_size` of each k. The kinds are
// enumerated as counts per kind, so a large fleet of few kinds costs little; of many kinds
// only the kMaxKinds fastest take part. A homogeneous fleet gets {0, 1, 2}, {0, 1, 2, 3}, ...
std::vector<std::vector<int>> ChooseClusters(const Fleet& fleet, int max_size, int per_size) {
  constexpr int kMaxKinds = 8;
  struct Kind {
    const VehicleModel* model;
    std::vector<int> vehicles;
    double speed = 0.0;  // the top speed (0 without a speed range)
  };
  std::vector<Kind> kinds;
  for (int v = 0; v < fleet.size(); ++v) {
    auto it = std::find_if(kinds.begin(), kinds.end(),
                           [&](const Kind& k) { return k.model == &fleet.model(v); });
    if (it == kinds.end()) {
      double lo = 0.0, hi = 0.0;
      kinds.push_back({&fleet.model(v), {}, fleet.model(v).SpeedRange(&lo, &hi) ? hi : 0.0});
      it = kinds.end() - 1;
    }
    it->vehicles.push_back(v);
  }
  std::stable_sort(kinds.begin(), kinds.end(),
                   [](const Kind& a, const Kind& b) { return a.speed > b.speed; });
  if (static_cast<int>(kinds.size()) > kMaxKinds) kinds.resize(kMaxKinds);
  std::vector<std::vector<int>> out;
  for (int k = 3; k <= std::min(max_size, fleet.size()); ++k) {
    std::vector<std::pair<double, std::vector<int>>> candidates;  // (speed, members)
    std::vector<int> counts(kinds.size(), 0);
    std::function<void(size_t, int)> choose = [&](size_t kind, int left) {
      if (kind == kinds.size()) {
        if (left != 0) return;
        std::vector<int> members;
        double speed = 0.0;
        for (size_t i = 0; i < kinds.size(); ++i) {
          members.insert(members.end(), kinds[i].vehicles.begin(),
                         kinds[i].vehicles.begin() + counts[i]);
          speed += counts[i] * kinds[i].speed;
        }
        std::sort(members.begin(), members.end());
        candidates.emplace_back(speed, std::move(members));
        return;
      }
      const int most = std::min<int>(left, static_cast<int>(kinds[kind].vehicles.size()));
      for (int c = most; c >= 0; --c) {
        counts[kind] = c;
        choose(kind + 1, left - c);
      }
      counts[kind] = 0;
    };
    choose(0, k);
    // Fastest first; ties in vehicle order.
    std::stable_sort(candidates.begin(), candidates.end(), [](const auto& a, const auto& b) {
      return a.first > b.first || (a.first == b.first && a.second < b.second);
    });
    for (int c = 0; c < std::min<int>(per_size, static_cast<int>(candidates.size())); ++c) {
      out.push_back(candidates[c].second);
    }
  }
  return out;
}

}  // namespace

PsiSearch::PsiSearch(const Fleet& fleet, const TimeGrid& grid, const ProblemSpec& spec,
                     const PsiOptions& options)
    : fleet_(&fleet),
      grid_(grid),
      spec_(spec),
      planning_(spec, grid.sample_time()),
      options_(options) {
  std::string error;
  if (!options_.Validate(&error)) throw std::invalid_argument("psi options: " + error);
  if (!(planning_.problem().safety.terminal_set.radius > 0.0)) {
    throw std::invalid_argument("psi: the disturbance bound's deviation leaves no terminal set");
  }
  threads_ = options_.threads > 0 ? options_.threads : HardwareThreads();
  // A confirmed value below the planning problem's rho_min^2 is worth a proof; one above it
  // refutes nothing, and the relaxation is not run there (ConfirmingPhi3Options).
  const double rho_planned = planning_.problem().safety.rho_min;
  Phi3Options confirm = ConfirmingPhi3Options(options_, rho_planned);
  const Phi3Options settled = confirm;
  confirm.refutation_threshold = rho_planned * rho_planned;
  descriptions_ = std::make_shared<Phi3Descriptions>(fleet, grid, planning_.problem());
  for (int t = 0; t < threads_; ++t) {
    solvers_.push_back(
        std::make_unique<Phi3Solver>(fleet, grid, planning_, options_.phi3, descriptions_));
    confirm_solvers_.push_back(
        std::make_unique<Phi3Solver>(fleet, grid, planning_, confirm, descriptions_));
    settled_solvers_.push_back(
        std::make_unique<Phi3Solver>(fleet, grid, planning_, settled, descriptions_));
  }
  // The structured stages' sub-fleets: one per kind of pair and one per cluster (their solvers
  // on first use: SubfleetSolver is called from the worker threads, so the slots exist from
  // the start).
  Phi3Options robust = options_.phi3;
  robust.random_starts = std::max(robust.random_starts, 8);
  auto add = [&](const std::vector<int>& vehicles) {
    auto p = std::make_unique<Subfleet>();
    std::vector<std::shared_ptr<const VehicleModel>> models;
    for (int v : vehicles) {
      p->models.push_back(&fleet.model(v));
      models.push_back(fleet.model_ptr(v));
    }
    const bool known = std::any_of(subfleets_.begin(), subfleets_.end(),
                                   [&](const std::unique_ptr<Subfleet>& q) {
                                     return q->models == p->models;
                                   });
    if (known) return;
    p->fleet = std::make_unique<Fleet>(std::move(models));
    p->descriptions = std::make_shared<Phi3Descriptions>(*p->fleet, grid, planning_.problem());
    p->options = options_.phi3;
    p->confirm = robust;
    p->solvers.resize(threads_);
    p->confirm_solvers.resize(threads_);
    subfleets_.push_back(std::move(p));
  };
  for (int i = 0; i < fleet.size(); ++i) {
    for (int j = i + 1; j < fleet.size(); ++j) add({i, j});
  }
  clusters_ = ChooseClusters(fleet, kMaxClusterSize, kMaxClustersPerSize);
  for (const std::vector<int>& members : clusters_) add(members);
}

PsiSearch::~PsiSearch() = default;

Phi3Solver& PsiSearch::SubfleetSolver(const std::vector<int>& vehicles, int thread,
                                      bool confirm) {
  std::vector<const VehicleModel*> models;
  for (int v : vehicles) models.push_back(&fleet_->model(v));
  for (const std::unique_ptr<Subfleet>& p : subfleets_) {
    if (p->models != models) continue;
    std::unique_ptr<Phi3Solver>& solver = (confirm ? p->confirm_solvers : p->solvers).at(thread);
    if (!solver) {
      solver = std::make_unique<Phi3Solver>(*p->fleet, grid_, planning_,
                                            confirm ? p->confirm : p->options, p->descriptions);
    }
    return *solver;
  }
  throw std::invalid_argument("psi: no sub-fleet problem for these vehicles");
}

Phi3Record PsiSearch::EvaluateTask(const Phi3Task& task, int thread) {
  Phi3Solver& solver = !task.confirm ? *solvers_.at(thread)
                       : task.refute  ? *confirm_solvers_.at(thread)
                                      : *settled_solvers_.at(thread);
  const Phi3Result phi3 =
      solver.Solve(task.zeta, task.r, task.warm.size() > 0 ? &task.warm : nullptr, task.enough);
  Phi3Record record;
  record.r = task.r;
  record.zeta = task.zeta;
  record.status = phi3.status;
  // A feasible value is a lower bound whatever the status; none (failed) is kept as 0 and
  // never used as phi3.
  record.value = phi3.status == Phi3Status::kFailed || phi3.status == Phi3Status::kInfeasible
                     ? 0.0
                     : phi3.phi3;
  record.upper_bound = phi3.upper_bound;
  record.min_distance_grid = phi3.min_distance_grid;
  record.min_distance_continuous = phi3.min_distance_continuous;
  record.controls = phi3.controls;
  record.zeta_gradient = phi3.zeta_gradient;
  record.time_s = phi3.time_s;
  return record;
}

PsiResult PsiSearch::Run(double r, EvaluationStore* store, const PsiProgressCallback& progress,
                         const std::vector<Eigen::VectorXd>& seeds) {
  if (!(r > 0.0) || !std::isfinite(r)) {
    throw std::invalid_argument("psi: r = " + std::to_string(r) + ": expected a finite r > 0 m");
  }
  InitialStateDomain domain(*fleet_, spec_, r);
  for (size_t k = 0; k < seeds.size(); ++k) {
    if (!domain.Contains(seeds[k])) {
      throw std::invalid_argument("psi: seed " + std::to_string(k) + " is not in I(r) for r = " +
                                  std::to_string(r) + " m");
    }
  }
  internal::PsiEngine engine(*this, r, store, progress, seeds);
  return engine.Run();
}

}  // namespace fleetrhc
