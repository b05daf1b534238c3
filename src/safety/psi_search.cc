#include "fleetrhc/safety/psi_search.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <exception>
#include <limits>
#include <mutex>
#include <sstream>
#include <thread>

#include "fleetrhc/safety/initial_state_domain.h"
#include "fleetrhc/safety/initial_state_sampler.h"
#include "safety/split_mix.h"

namespace fleetrhc {

std::string ToString(PsiMethod method) {
  return method == PsiMethod::kDescent ? "descent" : "hooke-jeeves";
}

bool FromString(const std::string& name, PsiMethod* method) {
  if (name == "descent") {
    *method = PsiMethod::kDescent;
  } else if (name == "hooke-jeeves") {
    *method = PsiMethod::kHookeJeeves;
  } else {
    return false;
  }
  return true;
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
  if (edge_starts < 0 || edge_starts > samples) {
    return fail("edge_starts = " + std::to_string(edge_starts) + ": expected 0 to samples = " +
                std::to_string(samples));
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

bool Usable(const Phi3Record& record) { return record.status != Phi3Status::kFailed; }

double ValueOf(const Phi3Record& record) {
  return Usable(record) ? record.value : std::numeric_limits<double>::infinity();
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

PsiSearch::PsiSearch(const Fleet& fleet, const TimeGrid& grid, const ProblemSpec& spec,
                     const PsiOptions& options)
    : fleet_(&fleet),
      grid_(grid),
      spec_(spec),
      planning_spec_(PlanningSpec(spec, grid.sample_time())),
      options_(options) {
  std::string error;
  if (!options_.Validate(&error)) throw std::invalid_argument("psi options: " + error);
  if (spec.safety.initial_region_slack != 0.0) {
    throw std::invalid_argument("psi: expected the problem with its disturbance bound, not a "
                                "planning spec (PlanningSpec is applied here)");
  }
  if (!(planning_spec_.safety.terminal_set.radius > 0.0)) {
    throw std::invalid_argument("psi: the disturbance bound's deviation leaves no terminal set");
  }
  threads_ = options_.threads > 0
                 ? options_.threads
                 : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  Phi3Options confirm = options_.phi3;
  confirm.local_solves = std::max(options_.confirm_starts, options_.phi3.local_solves);
  for (int t = 0; t < threads_; ++t) {
    solvers_.push_back(std::make_unique<Phi3Solver>(fleet, grid, planning_spec_, options_.phi3));
    confirm_solvers_.push_back(std::make_unique<Phi3Solver>(fleet, grid, planning_spec_, confirm));
  }
}

PsiSearch::~PsiSearch() = default;

Phi3Record PsiSearch::EvaluateTask(const Phi3Task& task, int thread) {
  Phi3Solver& solver = task.confirm ? *confirm_solvers_.at(thread) : *solvers_.at(thread);
  const Phi3Result phi3 =
      solver.Solve(task.zeta, task.r, task.warm.size() > 0 ? &task.warm : nullptr);
  Phi3Record record;
  record.r = task.r;
  record.zeta = task.zeta;
  record.status = phi3.status;
  // kFailed with a feasible solution: its value is a lower bound, kept so that the
  // configuration can still be confirmed; it never enters psi unconfirmed.
  record.value = phi3.status == Phi3Status::kInfeasible ? 0.0 : phi3.phi3;
  record.min_distance_grid = phi3.min_distance_grid;
  record.min_distance_continuous = phi3.min_distance_continuous;
  record.controls = phi3.controls;
  record.zeta_gradient = phi3.zeta_gradient;
  record.time_s = phi3.time_s;
  return record;
}

// One run of the search at one r: the batch evaluator and the two strategies.
class PsiSearch::Engine {
 public:
  Engine(PsiSearch& search, double r, EvaluationStore* store, const PsiProgressCallback& progress,
         const std::vector<Eigen::VectorXd>& seeds)
      : search_(search),
        r_(r),
        phi3_r_(search.PlanningSeparation(r)),
        store_(store),
        progress_(progress),
        domain_(*search.fleet_, search.spec_, r),
        sampler_(*search.fleet_, search.spec_, r, search.options_.seed,
                 search.options_.sampler_attempts),
        start_(Clock::now()),
        seeds_(seeds) {
    result_.r = r;
  }

  PsiResult Run() {
    if (search_.options_.method == PsiMethod::kHookeJeeves) {
      HookeJeeves();
    } else {
      Descent();
    }
    Finish();
    return result_;
  }

 private:
  using Clock = std::chrono::steady_clock;

  struct Request {
    Eigen::VectorXd zeta;
    const Eigen::VectorXd* warm = nullptr;  // controls to start from (owned by the caller)
  };

  // The budget left; none once stop_when_refuted has seen psi(r) fall below rho_min^2.
  int remaining() {
    const int left = search_.options_.samples - result_.evaluations;
    if (left > 0 && search_.options_.stop_when_refuted) {
      const double rho = search_.planning_spec_.safety.rho_min;
      if (result_.unresolved > 0 || (have_best_ && result_.worst.value < rho * rho)) {
        result_.refuted_early = true;
        return 0;
      }
    }
    return left;
  }
  bool empty_domain() const { return result_.status == PsiStatus::kEmptyDomain; }

  // The next given seed, else random vector `next_sample_` of I(r); false when none could be
  // drawn. When the very first draw fails, I(r) is (nearly) empty; a later failure only ends
  // the search early (it keeps what it found and says so).
  bool NextSample(Eigen::VectorXd* zeta, bool* seeded = nullptr) {
    if (seeded != nullptr) *seeded = next_seed_ < seeds_.size();
    if (next_seed_ < seeds_.size()) {
      *zeta = seeds_[next_seed_++];
      return true;
    }
    const auto edges = static_cast<uint64_t>(search_.options_.edge_starts);
    while (next_edge_ < edges) {
      const uint64_t k = next_edge_++;
      if (sampler_.EdgeSample(k, edges, zeta) && domain_.Repair(zeta)) {
        if (seeded != nullptr) *seeded = true;  // kept as built (no pair moved to r)
        return true;
      }
    }
    if (sampler_.Sample(next_sample_++, zeta)) return true;
    if (next_sample_ == 1) {
      result_.status = PsiStatus::kEmptyDomain;
      result_.message = "no vector of I(r) found in " +
                        std::to_string(search_.options_.sampler_attempts) + " draws. " +
                        sampler_.Diagnose();
    } else {
      sampling_stopped_ = true;
    }
    return false;
  }

  // Solves the requests not found in the store, in parallel (`confirm`: with the wider
  // multi-start), saving each as it finishes; records in request order.
  std::vector<Phi3Record> Solve(std::vector<Request>& requests, bool confirm) {
    const int count = static_cast<int>(requests.size());
    std::vector<Phi3Record> records(count);
    std::vector<std::string> keys(count);
    std::vector<int> todo;
    for (int q = 0; q < count; ++q) {
      const Eigen::VectorXd* warm = search_.options_.warm_start || confirm ? requests[q].warm : nullptr;
      if (warm != nullptr && warm->size() == 0) warm = nullptr;
      requests[q].warm = warm;
      keys[q] = (confirm ? "confirm:" : "") + EvaluationKey(phi3_r_, requests[q].zeta, warm);
      Phi3Record found;
      if (store_ != nullptr && store_->Find(keys[q], &found) && found.r == phi3_r_ &&
          found.zeta.size() == requests[q].zeta.size() && found.zeta == requests[q].zeta) {
        records[q] = std::move(found);
        if (!confirm) ++result_.reused;
      } else {
        todo.push_back(q);
      }
    }
    std::vector<Phi3Task> tasks(todo.size());
    for (size_t t = 0; t < todo.size(); ++t) {
      const Request& q = requests[todo[t]];
      tasks[t] = {phi3_r_, q.zeta, q.warm != nullptr ? *q.warm : Eigen::VectorXd(), confirm};
    }
    auto finish = [&](int t, Phi3Record record) {
      const int q = todo[t];
      records[q] = std::move(record);
      if (store_ != nullptr) store_->Save(keys[q], records[q]);
    };
    std::exception_ptr failure;
    if (search_.runner_ != nullptr) {
      search_.runner_->Run(search_, search_.problem_, tasks, finish);
      return records;
    }
    std::atomic<int> next{0};
    std::mutex failure_mutex;
    auto work = [&](int thread) {
      try {
        for (int t = next++; t < static_cast<int>(todo.size()); t = next++) {
          finish(t, search_.EvaluateTask(tasks[t], thread));
        }
      } catch (...) {
        std::lock_guard<std::mutex> lock(failure_mutex);
        if (!failure) failure = std::current_exception();
        next = static_cast<int>(todo.size());
      }
    };
    const int threads = std::min<int>(search_.threads_, static_cast<int>(todo.size()));
    if (threads <= 1) {
      work(0);
    } else {
      std::vector<std::thread> pool;
      for (int t = 0; t < threads; ++t) pool.emplace_back(work, t);
      for (auto& thread : pool) thread.join();
    }
    if (failure) std::rethrow_exception(failure);
    return records;
  }

  // Evaluates a batch (truncated to the budget); the records in request order. Values below
  // the worst case so far are replaced by their confirmed values.
  std::vector<Phi3Record> Evaluate(std::vector<Request> requests) {
    if (static_cast<int>(requests.size()) > remaining()) requests.resize(std::max(0, remaining()));
    std::vector<Phi3Record> records = Solve(requests, false);
    const double best = have_best_ ? result_.worst.value : std::numeric_limits<double>::infinity();
    std::vector<Request> confirm;
    std::vector<int> which;
    for (size_t q = 0; q < records.size(); ++q) {
      // Failed evaluations are confirmed too, with or without a feasible manoeuvre: the
      // search must not be blind where the first multi-start stopped early.
      if (records[q].value < best) {
        confirm.push_back({records[q].zeta, &records[q].controls});
        which.push_back(static_cast<int>(q));
      }
    }
    if (!confirm.empty()) {
      std::vector<Phi3Record> confirmed = Solve(confirm, true);
      for (size_t c = 0; c < confirmed.size(); ++c) {
        Phi3Record& original = records[which[c]];
        ++result_.confirmations;
        // A wider multi-start can only find more (it starts from the first solution too).
        // Where it failed, a verified first value stands (psi stays conservative there); an
        // unverified one stays failed and waits for the final verification.
        if (Usable(confirmed[c]) && confirmed[c].value >= original.value) {
          if (confirmed[c].value > original.value * (1.0 + 1e-6) + 1e-12) ++result_.corrected;
          original = std::move(confirmed[c]);
        }
      }
    }
    for (const Phi3Record& record : records) Account(record);
    Report();
    return records;
  }

  Phi3Record EvaluateOne(const Eigen::VectorXd& zeta, const Eigen::VectorXd* warm) {
    std::vector<Phi3Record> records = Evaluate({Request{zeta, warm}});
    return records.empty() ? Phi3Record{} : records[0];
  }

  // Keeps a record as a worst-case candidate: one per configuration, the best estimate of
  // phi3 there (phi3 is a max: a higher verified value is the better one).
  void Keep(const Phi3Record& record) {
    if (!Usable(record) && record.controls.size() == 0) return;
    const std::string key = EvaluationKey(r_, record.zeta, nullptr);
    auto [it, inserted] = candidate_index_.emplace(key, result_.candidates.size());
    if (inserted) {
      result_.candidates.push_back(record);
      return;
    }
    Phi3Record& known = result_.candidates[it->second];
    const bool better = Usable(record) != Usable(known) ? Usable(record)
                                                        : record.value > known.value;
    if (better) known = record;
  }

  void Account(const Phi3Record& record) {
    ++result_.evaluations;
    Keep(record);
    switch (record.status) {
      case Phi3Status::kOptimal: ++result_.optimal; break;
      case Phi3Status::kInfeasible: ++result_.infeasible; break;
      case Phi3Status::kFailed: ++result_.failed; break;
    }
    const double rho = search_.planning_spec_.safety.rho_min;
    if (record.status == Phi3Status::kFailed && !(record.value >= rho * rho)) {
      ++result_.unresolved;

    }
    // Strictly lower only: the first of equal values wins, in request order.
    if (Usable(record) && (!have_best_ || record.value < result_.worst.value)) {
      have_best_ = true;
      result_.worst = record;
      result_.history.emplace_back(result_.evaluations, record.value);
    }
  }

  void Report() {
    if (!progress_) return;
    PsiProgress p;
    p.r = r_;
    p.done = result_.evaluations;
    p.budget = search_.options_.samples;
    p.reused = result_.reused;
    p.best = have_best_ ? result_.worst.value : std::numeric_limits<double>::infinity();
    p.elapsed_s = std::chrono::duration<double>(Clock::now() - start_).count();
    progress_(p);
  }

  // x + delta along coordinate c, repaired into I(r); false when it cannot be, or when the
  // repair lands back on x.
  bool Probe(const Eigen::VectorXd& x, const Eigen::VectorXd& delta, Eigen::VectorXd* y) const {
    *y = x + delta;
    return domain_.Repair(y) && *y != x;
  }

  // The paper's search (Sect. 5): Hooke-Jeeves with a random general step.
  void HookeJeeves() {
    const Eigen::VectorXd& scales = domain_.scales();
    const int n = static_cast<int>(scales.size());
    while (remaining() > 0) {
      Eigen::VectorXd x;
      if (!NextSample(&x)) return;
      ++result_.restarts;
      Phi3Record base = EvaluateOne(x, nullptr);
      if (!Usable(base)) continue;
      double step = 1.0;
      while (remaining() > 0 && step >= search_.options_.min_step) {
        std::vector<Request> probes;
        std::vector<int> coordinate;
        Eigen::VectorXd y;
        for (int c = 0; c < n; ++c) {
          for (double sign : {1.0, -1.0}) {
            if (Probe(x, sign * step * scales(c) * Eigen::VectorXd::Unit(n, c), &y)) {
              probes.push_back({y, &base.controls});
              coordinate.push_back(c);
            }
          }
        }
        const std::vector<Phi3Record> values = Evaluate(probes);
        // The best probe, and per coordinate the better improving move.
        int best = -1;
        Eigen::VectorXd combined = Eigen::VectorXd::Zero(n);
        std::vector<double> best_on(n, ValueOf(base));
        for (size_t p = 0; p < values.size(); ++p) {
          const double v = ValueOf(values[p]);
          if (v < ValueOf(base) && (best < 0 || v < ValueOf(values[best]))) best = static_cast<int>(p);
          const int c = coordinate[p];
          if (v < best_on[c]) {
            best_on[c] = v;
            combined(c) = probes[p].zeta(c) - x(c);
          }
        }
        if (best < 0) {
          step *= 0.5;
          continue;
        }
        Eigen::VectorXd next_x = probes[best].zeta;
        Phi3Record next = values[best];
        const int improving = static_cast<int>((combined.array() != 0.0).count());
        if (improving > 1 && Probe(x, combined, &y) && y != next_x) {
          Phi3Record joint = EvaluateOne(y, &base.controls);
          if (ValueOf(joint) < ValueOf(next)) {
            next_x = y;
            next = std::move(joint);
          }
        }
        // Pattern move: repeat the successful move once more.
        if (remaining() > 0 && Probe(next_x, next_x - x, &y)) {
          Phi3Record pattern = EvaluateOne(y, &next.controls);
          if (ValueOf(pattern) < ValueOf(next)) {
            next_x = y;
            next = std::move(pattern);
          }
        }
        x = next_x;
        base = std::move(next);
      }
    }
  }

  // Screening, then parallel descents along the scaled negative gradient of phi3.
  void Descent() {
    const PsiOptions& options = search_.options_;
    const Eigen::VectorXd& scales = domain_.scales();
    const int n = static_cast<int>(scales.size());
    struct Point {
      Eigen::VectorXd zeta;
      Phi3Record record;
    };
    std::vector<Point> pool;  // screened points, best first
    size_t pool_next = 0;
    const int screen = std::max(
        std::min(options.samples, options.descents),
        static_cast<int>(std::lround(options.screen_fraction * options.samples)));
    auto screen_batch = [&](int count) {
      std::vector<Request> batch;
      for (int s = 0; s < count; ++s) {
        Eigen::VectorXd zeta;
        bool seeded = false;
        if (!NextSample(&zeta, &seeded)) return false;
        // Every other vector: its closest pair moved to exactly r apart (a pair at the
        // boundary of I(r) is where the worst cases of the paper sit).
        if (!seeded && (next_sample_ & 1) == 0) {
          Eigen::VectorXd moved = zeta;
          if (MoveClosestPairToR(&moved)) zeta = moved;
        }
        batch.push_back({zeta, nullptr});
      }
      const std::vector<Phi3Record> values = Evaluate(batch);
      for (size_t q = 0; q < values.size(); ++q) {
        if (Usable(values[q])) pool.push_back({batch[q].zeta, values[q]});
      }
      std::stable_sort(pool.begin() + static_cast<long>(pool_next), pool.end(),
                       [](const Point& a, const Point& b) { return a.record.value < b.record.value; });
      return true;
    };
    constexpr int kScreenBatch = 16;
    while (result_.evaluations < screen && remaining() > 0) {
      if (!screen_batch(std::min(kScreenBatch, screen - result_.evaluations))) return;
    }

    struct Slot {
      bool active = false;
      Eigen::VectorXd zeta;
      Phi3Record record;
      double step = 0.25;
    };
    std::vector<Slot> slots(options.descents);
    while (remaining() > 0) {
      for (Slot& slot : slots) {
        if (slot.active) continue;
        if (pool_next >= pool.size()) {
          if (!screen_batch(std::min(kScreenBatch, remaining()))) return;
          if (pool_next >= pool.size()) continue;
        }
        slot.active = true;
        slot.zeta = pool[pool_next].zeta;
        slot.record = pool[pool_next].record;
        slot.step = 0.25;
        ++pool_next;
        ++result_.restarts;
      }
      if (remaining() <= 0) break;
      std::vector<Request> trials;
      std::vector<int> owner;
      for (int s = 0; s < static_cast<int>(slots.size()); ++s) {
        Slot& slot = slots[s];
        if (!slot.active) continue;
        const Eigen::VectorXd& g = slot.record.zeta_gradient;
        Eigen::VectorXd direction = Eigen::VectorXd::Zero(n);
        if (g.size() == n && g.allFinite()) direction = -(scales.array().square() * g.array()).matrix();
        const double size = (direction.array() / scales.array()).abs().maxCoeff();
        Eigen::VectorXd y;
        while (slot.active) {
          if (!(size > 0.0) || slot.step < options.min_step) {
            slot.active = false;
            break;
          }
          if (Probe(slot.zeta, (slot.step / size) * direction, &y)) break;
          slot.step *= 0.25;
        }
        if (!slot.active) continue;
        trials.push_back({y, &slot.record.controls});
        owner.push_back(s);
      }
      if (trials.empty()) continue;
      const std::vector<Phi3Record> values = Evaluate(trials);
      for (size_t q = 0; q < values.size(); ++q) {
        Slot& slot = slots[owner[q]];
        if (ValueOf(values[q]) < ValueOf(slot.record)) {
          slot.zeta = trials[q].zeta;
          slot.record = values[q];
          slot.step = std::min(1.0, 2.0 * slot.step);
        } else {
          slot.step *= 0.25;
        }
      }
    }
  }

  // Moves the second vehicle of the closest pair along their connecting line to exactly r
  // from the first (then repairs). False when the result is not in I(r).
  bool MoveClosestPairToR(Eigen::VectorXd* zeta) const {
    const Fleet& fleet = *search_.fleet_;
    auto position = [&](int i) { return fleet.PositionOf(*zeta, i); };
    int bi = -1, bj = -1;
    double closest = std::numeric_limits<double>::infinity();
    for (int i = 0; i < fleet.size(); ++i) {
      for (int j = i + 1; j < fleet.size(); ++j) {
        const double distance = (position(i) - position(j)).norm();
        if (distance < closest) {
          closest = distance;
          bi = i;
          bj = j;
        }
      }
    }
    if (bi < 0 || !(closest > 0.0)) return false;
    const Eigen::VectorXd target =
        position(bi) + (position(bj) - position(bi)) * ((domain_.r() * (1.0 + 1e-9)) / closest);
    fleet.SetPositionOf(bj, target, zeta);
    return domain_.Repair(zeta);
  }

  void Finish() {
    std::stable_sort(result_.candidates.begin(), result_.candidates.end(),
                     [](const Phi3Record& a, const Phi3Record& b) { return a.value < b.value; });
    result_.time_s = std::chrono::duration<double>(Clock::now() - start_).count();
    if (empty_domain()) return;
    // The worst case: the least best-estimate over configurations (not the search's running
    // minimum, which may have seen a configuration's lower estimate first).
    have_best_ = false;
    for (const Phi3Record& candidate : result_.candidates) {
      if (Usable(candidate)) {
        result_.worst = candidate;
        have_best_ = true;
        break;
      }
    }
    if (!have_best_) {
      result_.status = PsiStatus::kNoVerifiedValue;
      result_.message = "no verified phi3 among " + std::to_string(result_.evaluations) +
                        " evaluations (" + std::to_string(result_.failed) + " failed)";
      return;
    }
    result_.status = PsiStatus::kOk;
    result_.psi = result_.worst.value;
    result_.psi_distance = std::sqrt(std::max(0.0, result_.psi));
    const double rho = search_.planning_spec_.safety.rho_min;
    result_.certified = result_.psi >= rho * rho && result_.unresolved == 0 &&
                        !result_.refuted_early;
    std::ostringstream out;
    out << ToString(search_.options_.method) << ": " << result_.evaluations
        << " phi3 evaluations (" << result_.optimal << " optimal, " << result_.infeasible
        << " infeasible, " << result_.failed << " failed; " << result_.confirmations
        << " candidate worst cases re-solved with " << search_.options_.confirm_starts
        << " starts, " << result_.corrected << " raised), " << result_.restarts
        << (search_.options_.method == PsiMethod::kDescent ? " descents" : " general steps");
    if (sampling_stopped_) {
      out << "; stopped early: a vector of I(r) could not be drawn in "
          << search_.options_.sampler_attempts << " attempts (I(r) is nearly empty)";
    }
    if (result_.refuted_early) {
      out << (result_.unresolved > 0
                  ? "; stopped at the first unresolved evaluation (stop_when_refuted)"
                  : "; stopped at the first value below rho_min^2 (stop_when_refuted): psi is "
                    "an upper estimate")
          << "; not certified whatever verification finds";
    }
    if (result_.unresolved > 0) {
      out << "; NOT certified: " << result_.unresolved
          << " evaluations found no control keeping rho_min (phi3 unknown, possibly 0)";
    }
    result_.message = out.str();
  }

  PsiSearch& search_;
  double r_;       // the separation of I(r) the true states keep at sampling times
  double phi3_r_;  // (17)'s separation in phi3: r, or r + 2e with a disturbance bound
  EvaluationStore* store_;
  const PsiProgressCallback& progress_;
  InitialStateDomain domain_;
  InitialStateSampler sampler_;
  Clock::time_point start_;
  const std::vector<Eigen::VectorXd>& seeds_;
  size_t next_seed_ = 0;
  uint64_t next_edge_ = 0;
  uint64_t next_sample_ = 0;
  bool sampling_stopped_ = false;
  bool have_best_ = false;
  std::map<std::string, size_t> candidate_index_;  // zeta's key -> result_.candidates
  PsiResult result_;
};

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
  Engine engine(*this, r, store, progress, seeds);
  return engine.Run();
}

void VerifyWorstCases(const Fleet& fleet, const TimeGrid& grid, const ProblemSpec& spec,
                      const std::vector<Phi3Options>& verifiers, int max_checks,
                      double tolerance, PsiResult* result) {
  PsiVerification& v = result->verification;
  v = PsiVerification{};
  if (result->status != PsiStatus::kOk || result->candidates.empty() || verifiers.empty()) {
    v.message = "nothing to verify";
    return;
  }
  if (spec.safety.initial_region_slack != 0.0) {
    throw std::invalid_argument("VerifyWorstCases: expected the search's spec(), not a planning "
                                "spec");
  }
  v.performed = true;
  // phi3's problem, as in PsiSearch: the robust one under a disturbance bound.
  const ProblemSpec planning = PlanningSpec(spec, grid.sample_time());
  const double phi3_r = result->r + (planning.safety.r - spec.safety.r);
  std::vector<std::unique_ptr<Phi3Solver>> solvers;
  for (const Phi3Options& options : verifiers) {
    solvers.push_back(std::make_unique<Phi3Solver>(fleet, grid, planning, options));
  }
  const size_t nv = solvers.size();
  std::vector<Phi3Record>& list = result->candidates;
  // next[c]: the first verifier candidate c has yet to face. A verifier that raises a value
  // supplies its own; those before it found no more than the old (smaller) value. solved[c]
  // counts the verifiers that returned a phi3 there (a failed verifier vouches for nothing).
  std::vector<size_t> next(list.size(), 0), solved(list.size(), 0);
  std::vector<double> verifier_value(list.size(), 0.0), excess_at(list.size(), 0.0);
  auto lowest = [&] {
    return static_cast<size_t>(std::min_element(list.begin(), list.end(),
                                                [](const Phi3Record& a, const Phi3Record& b) {
                                                  return a.value < b.value;
                                                }) -
                               list.begin());
  };
  size_t at = lowest();
  while (next[at] < nv && v.checked < max_checks) {
    Phi3Record& record = list[at];
    ++v.checked;
    while (next[at] < nv) {
      const Phi3Result check = solvers[next[at]++]->Solve(record.zeta, phi3_r);
      if (check.status != Phi3Status::kOptimal) continue;
      ++solved[at];
      const double excess = (check.phi3 - record.value) / std::max(record.value, 1e-12);
      verifier_value[at] = std::max(verifier_value[at], check.phi3);
      excess_at[at] = std::max(excess_at[at], excess);
      if (excess > tolerance) {
        ++v.corrected;
        record.value = check.phi3;
        record.status = Phi3Status::kOptimal;
        record.controls = check.controls;
        record.min_distance_grid = check.min_distance_grid;
        record.min_distance_continuous = check.min_distance_continuous;
        record.zeta_gradient = check.zeta_gradient;
        excess_at[at] = 0.0;
        solved[at] = 1;  // the raising verifier's own value; those after it still to come
        break;
      }
    }
    at = lowest();
  }
  // A candidate that was only first-pass (kFailed, a lower bound) and survives every
  // verifier becomes a verified value.
  v.verified = next[at] >= nv && solved[at] == nv;
  if (v.verified) list[at].status = Phi3Status::kOptimal;
  v.verifier_phi3 = verifier_value[at];
  v.relative_excess = excess_at[at];
  const Phi3Record worst = list[at];
  if (!(worst.zeta == result->worst.zeta) || v.corrected > 0) {
    result->worst = worst;
    result->psi = worst.value;
    result->psi_distance = std::sqrt(std::max(0.0, worst.value));
    const double rho = planning.safety.rho_min;
    result->certified =
        result->psi >= rho * rho && result->unresolved == 0 && !result->refuted_early;
  }
  std::ostringstream m;
  m << v.checked << " worst-case candidates re-solved by " << nv << " verifiers, " << v.corrected
    << " raised; ";
  if (v.verified) {
    m << "the worst case holds (every verifier within " << tolerance << " relative)";
  } else {
    m << "not verified within " << max_checks << " candidates: psi is a lower estimate";
  }
  v.message = m.str();
  std::stable_sort(list.begin(), list.end(),
                   [](const Phi3Record& a, const Phi3Record& b) { return a.value < b.value; });
}

CertifyResult CertifySeparation(PsiSearch& search, double r_min, double r_max, double resolution,
                                EvaluationStore* store, const PsiProgressCallback& progress,
                                const SeedsForR& seeds_for) {
  if (!(r_min > 0.0) || !(r_max >= r_min) || !(resolution > 0.0) || !std::isfinite(r_max)) {
    throw std::invalid_argument("certify: expected 0 < r_min <= r_max and resolution > 0");
  }
  CertifyResult out;
  auto evaluate = [&](double r) -> const PsiResult& {
    out.evaluated.push_back(
        search.Run(r, store, progress, seeds_for ? seeds_for(r) : std::vector<Eigen::VectorXd>{}));
    return out.evaluated.back();
  };
  auto usable = [](const PsiResult& p) { return p.status == PsiStatus::kOk; };
  const PsiResult high = evaluate(r_max);
  if (!usable(high)) {
    out.message = "psi(" + std::to_string(r_max) + ") could not be computed: " + high.message;
    return out;
  }
  if (!high.certified) {
    std::ostringstream m;
    m << "psi(r_max = " << r_max << " m) = " << high.psi_distance << " m is not certified (";
    if (high.unresolved > 0) {
      m << "unresolved evaluations";
    } else {
      m << "below rho_min = " << search.planning_spec().safety.rho_min << " m";
    }
    m << "): no r <= r_max is certified; raise --r-max";
    out.message = m.str();
    return out;
  }
  PsiResult hi = high, lo;
  bool have_lo = false;
  const PsiResult low = evaluate(r_min);
  if (!usable(low)) {
    out.message = "psi(" + std::to_string(r_min) + ") could not be computed: " + low.message;
    return out;
  }
  if (low.certified) {
    hi = low;
  } else {
    lo = low;
    have_lo = true;
    while (hi.r - lo.r > resolution) {
      const double middle = 0.5 * (lo.r + hi.r);
      if (!(middle > lo.r && middle < hi.r)) break;  // adjacent doubles: nothing between
      const PsiResult mid = evaluate(middle);
      if (!usable(mid)) {
        out.message = "psi(" + std::to_string(mid.r) + ") could not be computed: " + mid.message;
        return out;
      }
      if (mid.certified) {
        hi = mid;
      } else {
        lo = mid;
      }
    }
  }
  out.found = true;
  out.r_star = hi.r;
  out.at_r_star = hi;
  if (have_lo) {
    out.r_below = lo.r;
    out.below_r_star = lo;
  }
  // Pairs r1 < r2 with psi(r1) > psi(r2) contradict monotonicity.
  for (const PsiResult& a : out.evaluated) {
    for (const PsiResult& b : out.evaluated) {
      // An early-stopped psi(a) is only an upper estimate: a.psi > b.psi says nothing then.
      if (a.r < b.r && usable(a) && usable(b) && !a.refuted_early && a.psi > b.psi) {
        std::ostringstream m;
        m << "psi(" << a.r << " m) = " << a.psi << " m^2 > psi(" << b.r << " m) = " << b.psi
          << " m^2";
        out.monotonicity_violations.push_back(m.str());
      }
    }
  }
  std::ostringstream m;
  m << "smallest certified r = " << out.r_star << " m (psi = " << hi.psi_distance
    << " m >= rho_min = " << search.planning_spec().safety.rho_min << " m"
    << (search.spec().safety.disturbance.active() ? ", the robust problem's" : "") << ")";
  out.message = m.str();
  return out;
}

}  // namespace fleetrhc
