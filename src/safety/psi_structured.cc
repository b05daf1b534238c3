// The structured stages of the psi search: given seeds, the pair stage, converging clusters
// and edge starts (psi_search.h explains why they come first).
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "fleetrhc/common/parallel_for.h"
#include "fleetrhc/safety/encounters.h"
#include "safety/psi_engine.h"

namespace fleetrhc::internal {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kBatch = 16;

// Evaluates configurations in batches of kBatch under the current stage.
void EvaluateAll(PsiEngine& engine, const std::vector<Eigen::VectorXd>& configurations) {
  for (size_t start = 0; start < configurations.size() && engine.remaining() > 0;
       start += kBatch) {
    std::vector<PsiEngine::Request> batch;
    for (size_t q = start; q < std::min(configurations.size(), start + kBatch); ++q) {
      batch.push_back({configurations[q], nullptr});
    }
    engine.Evaluate(batch);
  }
}

// One kind of pair: two vehicles whose models the fleet has (a representative of each).
struct PairKind {
  int a = 0, b = 0;
  double lo_a = 0, hi_a = 0, lo_b = 0, hi_b = 0;
  bool same = false;  // one model: swapping the two is a symmetry
};

// The pair stage's variables: (D, angle, miss, speed_a, speed_b).
struct PairPoint {
  PairEncounter e;
  double value = kInf;
};

class PairStage {
 public:
  PairStage(PsiEngine& engine, const PairKind& kind, int budget)
      : engine_(engine), kind_(kind), budget_(budget) {
    const double sigma = engine.search().grid().step();
    closure_ = (kind.hi_a + kind.hi_b) * sigma;  // one step of head-on closure at full speed
    separation_ = engine.domain().r();
  }

  // Evaluates the two-vehicle phi3 of every point (in parallel), within the budget.
  void Evaluate(std::vector<PairPoint>* points) {
    const int count = std::min<int>(static_cast<int>(points->size()), budget_ - used_);
    if (count <= 0) {
      for (PairPoint& p : *points) p.value = kInf;
      return;
    }
    PsiSearch& search = engine_.search();
    const double r = engine_.phi3_r();
    ParallelFor(count, search.threads(), [&](int q, int thread) {
      PairPoint& p = (*points)[q];
      Eigen::VectorXd zeta;
      if (!PairZeta(p.e, &zeta)) {
        p.value = kInf;
        return;
      }
      const Phi3Result res = search.PairSolver(kind_.a, kind_.b, thread).Solve(zeta, r);
      p.value = res.status == Phi3Status::kFailed ? kInf : res.phi3;
    });
    for (int q = count; q < static_cast<int>(points->size()); ++q) (*points)[q].value = kInf;
    used_ += count;
    engine_.CountPairEvaluations(count);
  }

  // The pair alone, its midpoint at the centre of S.
  bool PairZeta(const PairEncounter& e, Eigen::VectorXd* zeta) const {
    const Fleet& fleet = engine_.search().fleet();
    Eigen::VectorXd pa, va, pb, vb;
    PairGeometry(e, engine_.domain().region().center, 0.0, &pa, &va, &pb, &vb);
    const int na = fleet.state_dim(kind_.a), nb = fleet.state_dim(kind_.b);
    zeta->resize(na + nb);
    auto xa = zeta->head(na);
    auto xb = zeta->tail(nb);
    return fleet.model(kind_.a).StateWithVelocity(pa, va, xa) &&
           fleet.model(kind_.b).StateWithVelocity(pb, vb, xb);
  }

  // The grid: speeds at their bounds, encounter angles from head-on to shallow, collision
  // courses, distances over one step of closure (the aliasing phase).
  std::vector<PairPoint> Grid() const {
    std::vector<PairPoint> grid;
    const std::vector<double> angles = {M_PI, 5.0 * M_PI / 6.0, 2.0 * M_PI / 3.0, M_PI / 2.0,
                                        M_PI / 3.0};
    for (double sa : {kind_.lo_a, kind_.hi_a}) {
      for (double sb : {kind_.lo_b, kind_.hi_b}) {
        if (kind_.same && sa > sb) continue;  // the same pair with the roles swapped
        for (double angle : angles) {
          const double relative = std::hypot(sb * std::cos(angle) - sa, sb * std::sin(angle));
          const double period = relative * engine_.search().grid().step();
          for (int phase = 0; phase <= 8; ++phase) {
            PairPoint p;
            p.e = {separation_ + period * phase / 8.0, angle, 0.0, sa, sb};
            grid.push_back(p);
          }
        }
      }
    }
    return grid;
  }

  // A pattern search from each start, all starts' probes evaluated as one batch per round.
  void Refine(std::vector<PairPoint>* starts, std::vector<PairPoint>* seen) {
    struct Walk {
      PairPoint at;
      double step[5];
      bool active = true;
    };
    const double speed_a = std::max(kind_.hi_a - kind_.lo_a, 1e-9);
    const double speed_b = std::max(kind_.hi_b - kind_.lo_b, 1e-9);
    const double initial[5] = {closure_ / 16.0, M_PI / 24.0, separation_ / 40.0, speed_a / 4.0,
                               speed_b / 4.0};
    const double minimum[5] = {1e-4, 1e-4, 1e-4 * separation_, 1e-4 * speed_a, 1e-4 * speed_b};
    std::vector<Walk> walks;
    for (const PairPoint& s : *starts) {
      Walk w;
      w.at = s;
      std::copy(initial, initial + 5, w.step);
      walks.push_back(w);
    }
    while (used_ < budget_) {
      std::vector<PairPoint> probes;
      std::vector<int> owner;
      for (size_t w = 0; w < walks.size(); ++w) {
        if (!walks[w].active) continue;
        for (int c = 0; c < 5; ++c) {
          for (double sign : {1.0, -1.0}) {
            PairPoint p = walks[w].at;
            if (Move(&p.e, c, sign * walks[w].step[c])) {
              probes.push_back(p);
              owner.push_back(static_cast<int>(w));
            }
          }
        }
      }
      if (probes.empty()) break;
      Evaluate(&probes);
      seen->insert(seen->end(), probes.begin(), probes.end());
      std::vector<int> best(walks.size(), -1);
      for (size_t q = 0; q < probes.size(); ++q) {
        const int w = owner[q];
        const double current = best[w] >= 0 ? probes[best[w]].value : walks[w].at.value;
        if (probes[q].value < current) best[w] = static_cast<int>(q);
      }
      for (size_t w = 0; w < walks.size(); ++w) {
        if (!walks[w].active) continue;
        if (best[w] >= 0) {
          walks[w].at = probes[best[w]];
          continue;
        }
        bool any = false;
        for (int c = 0; c < 5; ++c) {
          walks[w].step[c] *= 0.5;
          any = any || walks[w].step[c] >= minimum[c];
        }
        walks[w].active = any;
      }
    }
    for (size_t w = 0; w < walks.size(); ++w) (*starts)[w] = walks[w].at;
  }

  int used() const { return used_; }

 private:
  // Moves coordinate c of the encounter by delta within its range; false when it cannot move.
  bool Move(PairEncounter* e, int c, double delta) const {
    auto clamp = [&](double* x, double lo, double hi) {
      const double old = *x;
      *x = std::clamp(*x + delta, lo, hi);
      return *x != old;
    };
    switch (c) {
      case 0: return clamp(&e->distance, separation_, separation_ + 2.0 * closure_);
      case 1: return clamp(&e->angle, 0.0, M_PI);
      case 2: return clamp(&e->miss, -e->distance, e->distance);
      case 3: return clamp(&e->speed_a, kind_.lo_a, kind_.hi_a);
      default: return clamp(&e->speed_b, kind_.lo_b, kind_.hi_b);
    }
  }

  PsiEngine& engine_;
  PairKind kind_;
  int budget_, used_ = 0;
  double closure_ = 0.0, separation_ = 0.0;
};

// Whether two encounters are the same case for the embeddings (scaled coordinates).
bool Near(const PairEncounter& a, const PairEncounter& b, double scale) {
  return std::abs(a.distance - b.distance) < 0.02 * scale && std::abs(a.angle - b.angle) < 0.02 &&
         std::abs(a.miss - b.miss) < 0.02 * scale && std::abs(a.speed_a - b.speed_a) < 0.05 &&
         std::abs(a.speed_b - b.speed_b) < 0.05;
}

}  // namespace

void RunSeeds(PsiEngine& engine, const std::vector<Eigen::VectorXd>& seeds) {
  if (seeds.empty()) return;
  engine.BeginStage("seeds");
  EvaluateAll(engine, seeds);
}

void RunPairStage(PsiEngine& engine) {
  const PsiOptions& o = engine.options();
  if (o.PairBudget() <= 0 || o.pair_cases <= 0 || engine.remaining() <= 0) return;
  const Fleet& fleet = engine.search().fleet();
  std::vector<PairKind> kinds;
  for (int i = 0; i < fleet.size(); ++i) {
    for (int j = i + 1; j < fleet.size(); ++j) {
      const VehicleModel* a = &fleet.model(i);
      const VehicleModel* b = &fleet.model(j);
      const bool known = std::any_of(kinds.begin(), kinds.end(), [&](const PairKind& k) {
        const VehicleModel* ka = &fleet.model(k.a);
        const VehicleModel* kb = &fleet.model(k.b);
        return (ka == a && kb == b) || (ka == b && kb == a);
      });
      PairKind kind;
      kind.a = i;
      kind.b = j;
      kind.same = a == b;
      if (known || !a->SpeedRange(&kind.lo_a, &kind.hi_a) ||
          !b->SpeedRange(&kind.lo_b, &kind.hi_b)) {
        continue;
      }
      kinds.push_back(kind);
    }
  }
  if (kinds.empty()) return;
  engine.BeginStage("pairs");
  const double scale = engine.domain().r();
  struct Case {
    PairKind kind;
    PairPoint point;
  };
  std::vector<Case> cases;
  for (const PairKind& kind : kinds) {
    PairStage stage(engine, kind, o.PairBudget() / static_cast<int>(kinds.size()));
    std::vector<PairPoint> seen = stage.Grid();
    stage.Evaluate(&seen);
    std::stable_sort(seen.begin(), seen.end(),
                     [](const PairPoint& a, const PairPoint& b) { return a.value < b.value; });
    // Refine the best distinct grid points (distinct speeds and angle).
    std::vector<PairPoint> starts;
    for (const PairPoint& p : seen) {
      if (!std::isfinite(p.value) || static_cast<int>(starts.size()) >= o.pair_cases) break;
      const bool repeat = std::any_of(starts.begin(), starts.end(), [&](const PairPoint& s) {
        return s.e.speed_a == p.e.speed_a && s.e.speed_b == p.e.speed_b && s.e.angle == p.e.angle;
      });
      if (!repeat) starts.push_back(p);
    }
    stage.Refine(&starts, &seen);
    seen.insert(seen.end(), starts.begin(), starts.end());
    std::stable_sort(seen.begin(), seen.end(),
                     [](const PairPoint& a, const PairPoint& b) { return a.value < b.value; });
    for (const PairPoint& p : seen) {
      if (!std::isfinite(p.value)) break;
      const bool repeat = std::any_of(cases.begin(), cases.end(), [&](const Case& c) {
        return c.kind.a == kind.a && c.kind.b == kind.b && Near(c.point.e, p.e, scale);
      });
      if (repeat) continue;
      cases.push_back({kind, p});
      if (static_cast<int>(cases.size()) >= o.pair_cases * static_cast<int>(kinds.size())) break;
    }
  }
  std::stable_sort(cases.begin(), cases.end(), [](const Case& a, const Case& b) {
    return a.point.value < b.point.value;
  });
  if (static_cast<int>(cases.size()) > o.pair_cases) cases.resize(o.pair_cases);
  // The fleet configurations: each case at the centre of S, and at its edge moving out and
  // along it (S then limits the evasion).
  const InitialStateDomain& domain = engine.domain();
  const TerminalSet& region = domain.region();
  std::vector<Eigen::VectorXd> configurations;
  for (const Case& c : cases) {
    Eigen::VectorXd zeta;
    if (EmbedPair(domain, c.kind.a, c.kind.b, c.point.e, region.center, 0.0, &zeta)) {
      configurations.push_back(zeta);
    }
    for (double heading : {0.0, M_PI / 2.0}) {
      // The midpoint on the +x axis, the pair's extent just inside the region.
      for (double inset = 0.5 * c.point.e.distance + 1e-6; inset < region.radius;
           inset += 0.05 * region.radius) {
        Eigen::VectorXd centre = region.center;
        centre(0) += region.radius - inset;
        if (EmbedPair(domain, c.kind.a, c.kind.b, c.point.e, centre, heading, &zeta)) {
          configurations.push_back(zeta);
          break;
        }
      }
    }
  }
  EvaluateAll(engine, configurations);
}

void RunClusters(PsiEngine& engine) {
  const PsiOptions& o = engine.options();
  const Fleet& fleet = engine.search().fleet();
  if (o.clusters <= 0 || fleet.size() < 3 || engine.remaining() <= 0) return;
  engine.BeginStage("clusters");
  const InitialStateDomain& domain = engine.domain();
  double closure = 0.0;
  for (int i = 0; i < fleet.size(); ++i) {
    double lo = 0.0, hi = 0.0;
    if (!fleet.model(i).SpeedRange(&lo, &hi)) return;
    closure = std::max(closure, 2.0 * hi * engine.search().grid().step());
  }
  std::vector<Eigen::VectorXd> configurations;
  for (int k = 3; k <= std::min(4, fleet.size()); ++k) {
    std::vector<int> members(k);
    for (int m = 0; m < k; ++m) members[m] = m;
    for (int family = 0; family < o.clusters; ++family) {
      for (double side : {domain.r(), domain.r() + 0.5 * closure}) {
        for (double speed : {1.0, 0.0}) {
          for (double twist : {0.0, 0.2, -0.2}) {
            Eigen::VectorXd zeta;
            const double rotation = family * M_PI / (3.0 * k);
            if (ConvergingCluster(domain, members, side, speed, twist, domain.region().center,
                                  rotation, &zeta)) {
              configurations.push_back(zeta);
            }
          }
        }
      }
    }
  }
  EvaluateAll(engine, configurations);
}

void RunEdgeStarts(PsiEngine& engine) {
  const int count = engine.options().edge_starts;
  if (count <= 0 || engine.remaining() <= 0) return;
  engine.BeginStage("edges");
  std::vector<Eigen::VectorXd> configurations;
  for (int k = 0; k < count; ++k) {
    Eigen::VectorXd zeta;
    if (engine.sampler().EdgeSample(static_cast<uint64_t>(k), static_cast<uint64_t>(count),
                                    &zeta) &&
        engine.domain().Repair(&zeta)) {
      configurations.push_back(zeta);
    }
  }
  EvaluateAll(engine, configurations);
}

}  // namespace fleetrhc::internal
