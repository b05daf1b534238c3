// The paper's search (Sect. 5): Hooke-Jeeves polls with a general step, from the worst points
// found so far or from random vectors of I(r).
#include <algorithm>
#include <vector>

#include "safety/psi_engine.h"

namespace fleetrhc::internal {

void RunHookeJeeves(PsiEngine& engine, bool from_pool) {
  const PsiOptions& options = engine.options();
  const Eigen::VectorXd& scales = engine.domain().scales();
  const int n = static_cast<int>(scales.size());
  if (engine.remaining() <= 0) return;
  engine.BeginStage("hooke-jeeves");
  while (engine.remaining() > 0) {
    // The general step: the best point not yet started from, else a random vector.
    Eigen::VectorXd x;
    Phi3Record base;
    bool have = false;
    if (from_pool) {
      engine.SortPool();
      for (PsiEngine::Point& p : engine.pool()) {
        if (p.taken) continue;
        p.taken = true;
        x = p.zeta;
        base = p.record;
        have = true;
        break;
      }
      if (have) base = engine.Complete(x, base);  // after the loop: the pool may grow
    }
    if (!have) {
      if (!engine.NextSample(&x)) return;
      base = engine.EvaluateOne(x, nullptr);
    }
    ++engine.result().restarts;
    if (!Usable(base)) continue;
    double step = 1.0;
    while (engine.remaining() > 0 && step >= options.min_step) {
      std::vector<PsiEngine::Request> probes;
      std::vector<int> coordinate;
      Eigen::VectorXd y;
      for (int c = 0; c < n; ++c) {
        for (double sign : {1.0, -1.0}) {
          if (engine.Probe(x, sign * step * scales(c) * Eigen::VectorXd::Unit(n, c), &y)) {
            probes.push_back({y, &base.controls, ValueOf(base)});  // a move must improve
            coordinate.push_back(c);
          }
        }
      }
      const std::vector<Phi3Record> values = engine.Evaluate(probes);
      // The best probe, and per coordinate the better improving move.
      int best = -1;
      Eigen::VectorXd combined = Eigen::VectorXd::Zero(n);
      std::vector<double> best_on(n, ValueOf(base));
      for (size_t p = 0; p < values.size(); ++p) {
        const double v = ValueOf(values[p]);
        if (v < ValueOf(base) && (best < 0 || v < ValueOf(values[best]))) {
          best = static_cast<int>(p);
        }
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
      if (improving > 1 && engine.Probe(x, combined, &y) && y != next_x) {
        Phi3Record joint = engine.EvaluateOne(y, &base.controls, ValueOf(next));
        if (ValueOf(joint) < ValueOf(next)) {
          next_x = y;
          next = std::move(joint);
        }
      }
      // Pattern move: repeat the successful move once more.
      if (engine.remaining() > 0 && engine.Probe(next_x, next_x - x, &y)) {
        Phi3Record pattern = engine.EvaluateOne(y, &next.controls, ValueOf(next));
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

}  // namespace fleetrhc::internal
