#include "safety/psi_engine.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "fleetrhc/common/parallel_for.h"

namespace fleetrhc::internal {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

// A record of a request with `enough` that stopped there (Phi3Solver::Solve stops at the
// first value reaching it, so every such value did; one the a-priori bound proved as well
// counts too: it has no zeta-gradient).
bool IsPartial(const Phi3Record& record, double enough) {
  return enough < kInf && Usable(record) && record.value >= enough;
}
}  // namespace

bool Usable(const Phi3Record& record) { return record.status != Phi3Status::kFailed; }

double ValueOf(const Phi3Record& record) { return Usable(record) ? record.value : kInf; }

PsiEngine::PsiEngine(PsiSearch& search, double r, EvaluationStore* store,
                     const PsiProgressCallback& progress, const std::vector<Eigen::VectorXd>& seeds)
    : search_(search),
      r_(r),
      phi3_r_(search.PlanningSeparation(r)),
      store_(store),
      progress_(progress),
      domain_(search.fleet(), search.spec(), r),
      sampler_(search.fleet(), search.spec(), r, search.options().seed,
               search.options().sampler_attempts),
      start_(Clock::now()),
      seeds_(seeds) {
  result_.r = r;
}

PsiResult PsiEngine::Run() {
  const PsiOptions& o = options();
  RunSeeds(*this, seeds_);
  switch (o.method) {
    case PsiMethod::kCombined: {
      RunPairStage(*this);
      RunClusters(*this);
      RunAttack(*this);
      RunEdgeStarts(*this);
      RunScreening(*this, static_cast<int>(std::lround(o.screen_fraction * remaining())));
      const int reserve = static_cast<int>(std::lround(o.hooke_jeeves_fraction * remaining()));
      RunDescents(*this, reserve);
      RunHookeJeeves(*this, true);
      break;
    }
    case PsiMethod::kDescent: {
      RunAttack(*this);
      RunEdgeStarts(*this);
      const int screen = std::max(std::min(o.samples, o.descents),
                                  static_cast<int>(std::lround(o.screen_fraction * o.samples)));
      RunScreening(*this, screen - result_.evaluations);
      RunDescents(*this, 0);
      break;
    }
    case PsiMethod::kHookeJeeves:
      RunAttack(*this);
      RunEdgeStarts(*this);
      RunHookeJeeves(*this, false);
      break;
  }
  Finish();
  return result_;
}

int PsiEngine::remaining() {
  const int left = options().samples - result_.evaluations;
  if (left > 0 && options().stop_when_proven_refuted && refutation_proven_) {
    result_.refuted_early = true;
    return 0;
  }
  if (left > 0 && options().stop_when_refuted) {
    const double rho = search_.planning().problem().safety.rho_min;
    if (result_.unresolved > 0 || (have_best_ && result_.worst.value < rho * rho)) {
      result_.refuted_early = true;
      return 0;
    }
  }
  return std::max(0, left);
}

void PsiEngine::BeginStage(const std::string& name) {
  EndStage();
  stage_started_ = Clock::now();
  for (size_t s = 0; s < result_.stages.size(); ++s) {
    if (result_.stages[s].name == name) {
      stage_ = static_cast<int>(s);
      return;
    }
  }
  PsiStage stage;
  stage.name = name;
  result_.stages.push_back(stage);
  stage_ = static_cast<int>(result_.stages.size()) - 1;
}

void PsiEngine::EndStage() {
  if (stage_ < 0) return;
  result_.stages[stage_].time_s +=
      std::chrono::duration<double>(Clock::now() - stage_started_).count();
  stage_ = -1;
}

void PsiEngine::CountSubfleetEvaluations(int count) {
  result_.subfleet_evaluations += count;
  if (stage_ >= 0) result_.stages[stage_].subfleet_evaluations += count;
  Report();  // the structured stages take minutes before the first fleet evaluation
}

bool PsiEngine::NextSample(Eigen::VectorXd* zeta) {
  if (sampler_.Sample(next_sample_++, zeta)) {
    // Every other vector: its closest pair moved to exactly r apart (the boundary of I(r),
    // where the worst cases sit).
    if ((next_sample_ & 1) == 0) {
      Eigen::VectorXd moved = *zeta;
      if (MoveClosestPairToR(&moved)) *zeta = moved;
    }
    return true;
  }
  if (next_sample_ == 1 && result_.evaluations == 0) {
    result_.status = PsiStatus::kEmptyDomain;
    result_.message = "no vector of I(r) found in " +
                      std::to_string(options().sampler_attempts) + " draws. " +
                      sampler_.Diagnose();
  } else {
    sampling_stopped_ = true;
  }
  return false;
}

std::vector<Phi3Record> PsiEngine::Solve(std::vector<Request>& requests, bool confirm) {
  const int count = static_cast<int>(requests.size());
  std::vector<Phi3Record> records(count);
  std::vector<std::string> keys(count);
  std::vector<int> todo;
  for (int q = 0; q < count; ++q) {
    const Eigen::VectorXd* warm = options().warm_start || confirm ? requests[q].warm : nullptr;
    if (warm != nullptr && warm->size() == 0) warm = nullptr;
    requests[q].warm = warm;
    // No request needs more than the strategy asked for, nor less than the worst so far (a
    // value must beat it to be a candidate worst case).
    double& enough = requests[q].enough;
    enough = !(enough < kInf) || !options().partial_evaluations
                 ? kInf
                 : std::max(enough, have_best_ ? result_.worst.value : kInf);
    keys[q] = (confirm ? "confirm:" : "") + EvaluationKey(phi3_r_, requests[q].zeta, warm);
    if (enough < kInf) {
      std::ostringstream suffix;
      suffix.precision(17);
      suffix << "|enough=" << enough;
      keys[q] += suffix.str();
    }
    Phi3Record found;
    if (store_ != nullptr && store_->Find(keys[q], &found) && found.r == phi3_r_ &&
        found.zeta.size() == requests[q].zeta.size() && found.zeta == requests[q].zeta) {
      found.partial = IsPartial(found, enough);
      records[q] = std::move(found);
      if (!confirm) ++result_.reused;
    } else {
      todo.push_back(q);
    }
  }
  std::vector<Phi3Task> tasks(todo.size());
  for (size_t t = 0; t < todo.size(); ++t) {
    const Request& q = requests[todo[t]];
    tasks[t] = {phi3_r_, q.zeta, q.warm != nullptr ? *q.warm : Eigen::VectorXd(), confirm,
                !refutation_proven_, q.enough};
  }
  auto finish = [&](int t, Phi3Record record) {
    const int q = todo[t];
    record.partial = IsPartial(record, requests[q].enough);
    records[q] = std::move(record);
    if (store_ != nullptr) store_->Save(keys[q], records[q]);
  };
  if (search_.task_runner() != nullptr) {
    search_.task_runner()->Run(search_, search_.task_problem(), tasks, finish);
    return records;
  }
  // Each thread writes its own records; the store serialises its saves.
  ParallelFor(static_cast<int>(tasks.size()), search_.threads(), [&](int t, int thread) {
    finish(t, search_.EvaluateTask(tasks[t], thread));
  });
  return records;
}

std::vector<Phi3Record> PsiEngine::Evaluate(std::vector<Request> requests) {
  if (static_cast<int>(requests.size()) > remaining()) requests.resize(remaining());
  std::vector<Phi3Record> records = Solve(requests, false);
  const double best = have_best_ ? result_.worst.value : kInf;
  std::vector<Request> confirm;
  std::vector<int> which;
  for (size_t q = 0; q < records.size(); ++q) {
    // Failed evaluations are confirmed too: the search must not be blind where the first
    // multi-start found no feasible control.
    if (records[q].value < best || !Usable(records[q])) {
      // Only as far as the strategy needs, as the first evaluation (a confirmation that
      // stops there would not have gone below it).
      confirm.push_back({records[q].zeta, &records[q].controls, requests[q].enough});
      which.push_back(static_cast<int>(q));
    }
  }
  if (!confirm.empty()) {
    std::vector<Phi3Record> confirmed = Solve(confirm, true);
    for (size_t c = 0; c < confirmed.size(); ++c) {
      Phi3Record& original = records[which[c]];
      ++result_.confirmations;
      // The wider multi-start starts from the first solution too, so it can only find more;
      // where it failed, a verified first value stands (psi stays conservative there).
      if (Usable(confirmed[c]) &&
          (!Usable(original) || confirmed[c].value >= original.value)) {
        if (Usable(original) && confirmed[c].value > original.value * (1.0 + 1e-6) + 1e-12) {
          ++result_.corrected;
        }
        original = std::move(confirmed[c]);
      }
    }
  }
  for (size_t q = 0; q < records.size(); ++q) {
    Account(records[q]);
    if (Usable(records[q])) pool_.push_back({requests[q].zeta, records[q], false});
  }
  Report();
  return records;
}

Phi3Record PsiEngine::EvaluateOne(const Eigen::VectorXd& zeta, const Eigen::VectorXd* warm,
                                   double enough) {
  std::vector<Phi3Record> records = Evaluate({Request{zeta, warm, enough}});
  return records.empty() ? Phi3Record{} : records[0];
}

Phi3Record PsiEngine::Complete(const Eigen::VectorXd& zeta, const Phi3Record& record) {
  if (!record.partial) return record;
  if (remaining() <= 0) return Phi3Record{};
  // Copies: the arguments may live in the pool, which the evaluation grows.
  const Eigen::VectorXd at = zeta, warm = record.controls;
  // The full record joins the pool untaken: another strategy may start from it too (it is
  // in the store, so that costs no solve).
  return EvaluateOne(at, &warm);
}

double PsiEngine::PoolRank(int rank) const {
  std::vector<double> values;
  for (const Point& p : pool_) values.push_back(p.record.value);
  if (rank < 1 || static_cast<int>(values.size()) < rank) return kInf;
  std::nth_element(values.begin(), values.begin() + (rank - 1), values.end());
  return values[rank - 1];
}

void PsiEngine::SortPool() {
  // By value, partial ones among the full: a partial value (just above what its probe had to
  // beat) ranks as the full one would, next to the worst points (ordering them last cut the
  // descents and polls off the valleys: on the paper's fleet their bests went from 4.09 to
  // 4.22 and 6.80 m).
  std::stable_sort(pool_.begin(), pool_.end(), [](const Point& a, const Point& b) {
    return a.record.value < b.record.value;
  });
}

// A worst-case candidate per configuration: the best estimate of phi3 there (a higher
// verified value is the better one; phi3 is a max) and the least upper bound.
void PsiEngine::Keep(const Phi3Record& record) {
  const double rho = search_.planning().problem().safety.rho_min;
  if (record.upper_bound < rho * rho) refutation_proven_ = true;
  if (!Usable(record) && record.controls.size() == 0 && !std::isfinite(record.upper_bound)) return;
  const std::string key = EvaluationKey(r_, record.zeta, nullptr);
  auto [it, inserted] = candidate_index_.emplace(key, result_.candidates.size());
  if (inserted) {
    result_.candidates.push_back(record);
    return;
  }
  Phi3Record& known = result_.candidates[it->second];
  const double bound = std::min(known.upper_bound, record.upper_bound);
  const bool better =
      Usable(record) != Usable(known) ? Usable(record) : record.value > known.value;
  if (better) known = record;
  known.upper_bound = bound;
}

void PsiEngine::Account(const Phi3Record& record) {
  ++result_.evaluations;
  if (stage_ >= 0) ++result_.stages[stage_].evaluations;
  Keep(record);
  switch (record.status) {
    case Phi3Status::kOptimal: ++result_.optimal; break;
    case Phi3Status::kLocal: ++result_.local; break;
    case Phi3Status::kInfeasible: ++result_.infeasible; break;
    case Phi3Status::kFailed: ++result_.failed; break;
  }
  result_.partial += record.partial ? 1 : 0;
  if (record.status == Phi3Status::kFailed) ++result_.unresolved;
  if (!Usable(record)) return;
  if (stage_ >= 0) {
    result_.stages[stage_].best = std::min(result_.stages[stage_].best, record.value);
  }
  // Strictly lower only: the first of equal values wins, in request order.
  if (!have_best_ || record.value < result_.worst.value) {
    have_best_ = true;
    result_.worst = record;
    result_.history.emplace_back(result_.evaluations, record.value);
  }
}

void PsiEngine::Report() {
  if (!progress_) return;
  PsiProgress p;
  p.r = r_;
  p.done = result_.evaluations;
  p.budget = options().samples;
  p.reused = result_.reused;
  p.best = have_best_ ? result_.worst.value : kInf;
  p.elapsed_s = std::chrono::duration<double>(Clock::now() - start_).count();
  p.stage = stage_ >= 0 ? result_.stages[stage_].name : "";
  p.subfleet = result_.subfleet_evaluations;
  progress_(p);
}

bool PsiEngine::Probe(const Eigen::VectorXd& x, const Eigen::VectorXd& delta,
                      Eigen::VectorXd* y) const {
  *y = x + delta;
  return domain_.Repair(y) && *y != x;
}

// Moves the second vehicle of the closest pair along their connecting line to exactly r
// from the first (then repairs). False when the result is not in I(r).
bool PsiEngine::MoveClosestPairToR(Eigen::VectorXd* zeta) const {
  const Fleet& fleet = search_.fleet();
  auto position = [&](int i) { return fleet.PositionOf(*zeta, i); };
  int bi = -1, bj = -1;
  double closest = kInf;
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

void PsiEngine::Finish() {
  EndStage();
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
  const double rho = search_.planning().problem().safety.rho_min;
  result_.psi_upper_bound = kInf;
  for (const Phi3Record& c : result_.candidates) {
    result_.psi_upper_bound = std::min(result_.psi_upper_bound, c.upper_bound);
  }
  result_.refuted = result_.psi_upper_bound < rho * rho;
  result_.certified = result_.psi >= rho * rho && result_.unresolved == 0 &&
                      !result_.refuted_early && !result_.refuted;
  std::ostringstream out;
  out << ToString(options().method) << ": " << result_.evaluations << " phi3 evaluations ("
      << result_.optimal << " optimal, " << result_.local << " local (" << result_.partial
      << " stopped once above what the search needed), " << result_.infeasible
      << " infeasible, " << result_.failed << " failed; " << result_.confirmations
      << " candidate worst cases re-solved with " << options().confirm_starts << " starts, "
      << result_.corrected << " raised)";
  if (result_.subfleet_evaluations > 0) {
    out << ", " << result_.subfleet_evaluations << " sub-fleet evaluations";
  }
  if (sampling_stopped_) {
    out << "; stopped early: a vector of I(r) could not be drawn in " << options().sampler_attempts
        << " attempts (I(r) is nearly empty)";
  }
  if (result_.refuted) {
    out << "; REFUTED: a configuration of I(r) has phi3 <= " << result_.psi_upper_bound
        << " m^2 < rho_min^2, proven by an upper bound";
  }
  if (result_.refuted_early && result_.refuted && !options().stop_when_refuted) {
    out << "; stopped once the refutation was proven: psi is an upper estimate";
  } else if (result_.refuted_early) {
    out << (result_.unresolved > 0
                ? "; stopped at the first unresolved evaluation (stop_when_refuted)"
                : "; stopped at the first value below rho_min^2 (stop_when_refuted): psi is an "
                  "upper estimate")
        << "; not certified whatever verification finds";
  }
  if (result_.unresolved > 0) {
    out << "; NOT certified: " << result_.unresolved
        << " evaluations found no control at all (phi3 unknown, possibly 0)";
  }
  result_.message = out.str();
}

}  // namespace fleetrhc::internal
