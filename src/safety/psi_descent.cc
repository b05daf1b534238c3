// Random screening of I(r) and descents along the scaled negative gradient of phi3.
#include <algorithm>
#include <cmath>
#include <vector>

#include "safety/psi_engine.h"

namespace fleetrhc::internal {

namespace {
constexpr int kScreenBatch = 16;

// One batch of random vectors; false when no vector could be drawn. Each is evaluated only
// as far as it could still be among the 4 x descents best points of the pool (the starts the
// descents and polls take first; one taken past them is completed then).
bool ScreenBatch(PsiEngine& engine, int count) {
  const double enough = engine.PoolRank(4 * engine.options().descents);
  std::vector<PsiEngine::Request> batch;
  for (int s = 0; s < count; ++s) {
    Eigen::VectorXd zeta;
    if (!engine.NextSample(&zeta)) break;
    batch.push_back({zeta, nullptr, enough});
  }
  if (batch.empty()) return false;
  engine.Evaluate(batch);
  return true;
}
}  // namespace

void RunScreening(PsiEngine& engine, int count) {
  if (count <= 0 || engine.remaining() <= 0) return;
  engine.BeginStage("random");
  int done = 0;
  while (done < count && engine.remaining() > 0) {
    const int batch = std::min(kScreenBatch, count - done);
    if (!ScreenBatch(engine, batch)) return;
    done += batch;
  }
}

void RunDescents(PsiEngine& engine, int reserve) {
  const PsiOptions& options = engine.options();
  const Eigen::VectorXd& scales = engine.domain().scales();
  const int n = static_cast<int>(scales.size());
  struct Slot {
    bool active = false;
    Eigen::VectorXd zeta;
    Phi3Record record;
    double step = 0.25;
  };
  std::vector<Slot> slots(options.descents);
  auto budget = [&] { return engine.remaining() - reserve; };
  while (budget() > 0) {
    // Fill idle slots from the pool's best untaken points, screening more when it runs dry.
    for (Slot& slot : slots) {
      if (slot.active) continue;
      engine.SortPool();
      std::vector<PsiEngine::Point>& pool = engine.pool();
      auto next = std::find_if(pool.begin(), pool.end(),
                               [](const PsiEngine::Point& p) { return !p.taken; });
      if (next == pool.end()) {
        engine.BeginStage("random");
        if (!ScreenBatch(engine, std::min(kScreenBatch, budget()))) return;
        engine.SortPool();
        next = std::find_if(engine.pool().begin(), engine.pool().end(),
                            [](const PsiEngine::Point& p) { return !p.taken; });
        if (next == engine.pool().end()) continue;
      }
      next->taken = true;
      slot.zeta = next->zeta;
      slot.record = engine.Complete(next->zeta, next->record);  // `next` may move: pool grows
      slot.active = Usable(slot.record);
      slot.step = 0.25;
      ++engine.result().restarts;
      if (budget() <= 0) break;
    }
    if (budget() <= 0) break;
    engine.BeginStage("descent");
    std::vector<PsiEngine::Request> trials;
    std::vector<int> owner;
    for (int s = 0; s < static_cast<int>(slots.size()); ++s) {
      Slot& slot = slots[s];
      if (!slot.active) continue;
      const Eigen::VectorXd& g = slot.record.zeta_gradient;
      Eigen::VectorXd direction = Eigen::VectorXd::Zero(n);
      if (g.size() == n && g.allFinite()) {
        direction = -(scales.array().square() * g.array()).matrix();
      }
      const double size = (direction.array() / scales.array()).abs().maxCoeff();
      Eigen::VectorXd y;
      while (slot.active) {
        if (!(size > 0.0) || slot.step < options.min_step) {
          slot.active = false;
          break;
        }
        if (engine.Probe(slot.zeta, (slot.step / size) * direction, &y)) break;
        slot.step *= 0.25;
      }
      if (!slot.active) continue;
      // A trial counts only when it improves on the slot's point.
      trials.push_back({y, &slot.record.controls, ValueOf(slot.record)});
      owner.push_back(s);
    }
    if (trials.empty()) continue;
    if (static_cast<int>(trials.size()) > budget()) {
      trials.resize(budget());
      owner.resize(budget());
    }
    const std::vector<Phi3Record> values = engine.Evaluate(trials);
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

}  // namespace fleetrhc::internal
