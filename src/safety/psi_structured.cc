// The structured stages of the psi search: given seeds, the pair stage, converging clusters
// and edge starts (psi_search.h explains why they come first).
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "fleetrhc/common/parallel_for.h"
#include "fleetrhc/safety/encounters.h"
#include "safety/psi_engine.h"
#include "safety/split_mix.h"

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


// A pattern search in a reduced space from each start, all starts' probes evaluated as one
// batch per round: moves to the best improving probe of +-step along each coordinate, halves
// the steps when none improves, ends when every step is below its minimum or `more()` says
// the budget is spent. Point has a `value` (infinity: not evaluable) and `confirmed`;
// move(p, c, delta) moves coordinate c within its range (false when it cannot move);
// evaluate(points, confirm) fills the values. Probes are screened, and a walk moves only to a
// point whose confirmed value improves (a screening value too low, an under-solved phi3,
// would otherwise draw the walk into a hole that is not a worst case): the starts and each
// walk's best `confirmed` improving probes are confirmed.
template <class Point, class Move, class EvaluateFn, class More>
void PatternSearch(std::vector<Point>* starts, std::vector<Point>* seen,
                   const std::vector<double>& initial, const std::vector<double>& minimum,
                   Move move, EvaluateFn evaluate, More more, int confirmed = 4) {
  const int n = static_cast<int>(initial.size());
  struct Walk {
    Point at;
    std::vector<double> step;
    bool active = true;
  };
  evaluate(starts, true);
  std::vector<Walk> walks;
  for (const Point& s : *starts) walks.push_back({s, initial, std::isfinite(s.value)});
  while (more()) {
    std::vector<Point> probes;
    std::vector<int> owner;
    for (size_t w = 0; w < walks.size(); ++w) {
      if (!walks[w].active) continue;
      for (int c = 0; c < n; ++c) {
        for (double sign : {1.0, -1.0}) {
          Point p = walks[w].at;
          p.enough = walks[w].at.value;  // a probe counts only when it improves on the walk
          if (move(&p, c, sign * walks[w].step[c])) {
            probes.push_back(p);
            owner.push_back(static_cast<int>(w));
          }
        }
      }
    }
    if (probes.empty()) break;
    std::vector<int> coordinate;  // what each probe moved, for the expansion below
    for (size_t w = 0, q = 0; w < walks.size(); ++w) {
      if (!walks[w].active) continue;
      for (int c = 0; c < n; ++c) {
        for (double sign : {1.0, -1.0}) {
          Point p = walks[w].at;
          if (move(&p, c, sign * walks[w].step[c])) {
            coordinate.push_back(c);
            ++q;
          }
        }
      }
    }
    evaluate(&probes, false);
    seen->insert(seen->end(), probes.begin(), probes.end());
    // Each walk's best improving probes, confirmed.
    std::vector<Point> candidates;
    std::vector<int> candidate_owner, candidate_coordinate;
    for (size_t w = 0; w < walks.size(); ++w) {
      std::vector<int> improving;
      for (size_t q = 0; q < probes.size(); ++q) {
        if (owner[q] == static_cast<int>(w) && probes[q].value < walks[w].at.value) {
          improving.push_back(static_cast<int>(q));
        }
      }
      std::stable_sort(improving.begin(), improving.end(),
                       [&](int a, int b) { return probes[a].value < probes[b].value; });
      for (size_t k = 0; k < improving.size() && static_cast<int>(k) < confirmed; ++k) {
        candidates.push_back(probes[improving[k]]);
        candidate_owner.push_back(static_cast<int>(w));
        candidate_coordinate.push_back(coordinate[improving[k]]);
      }
    }
    evaluate(&candidates, true);
    seen->insert(seen->end(), candidates.begin(), candidates.end());
    std::vector<int> best(walks.size(), -1);
    for (size_t q = 0; q < candidates.size(); ++q) {
      if (!candidates[q].confirmed) continue;  // past the budget: only confirmed moves
      const int w = candidate_owner[q];
      const double current = best[w] >= 0 ? candidates[best[w]].value : walks[w].at.value;
      if (candidates[q].value < current) best[w] = static_cast<int>(q);
    }
    for (size_t w = 0; w < walks.size(); ++w) {
      if (!walks[w].active) continue;
      if (best[w] >= 0) {
        // A move that improved is tried twice as long next round (a valley is followed
        // along, not only entered).
        walks[w].at = candidates[best[w]];
        walks[w].step[candidate_coordinate[best[w]]] *= 2.0;
        continue;
      }
      bool any = false;
      for (int c = 0; c < n; ++c) {
        walks[w].step[c] *= 0.5;
        any = any || walks[w].step[c] >= minimum[c];
      }
      walks[w].active = any;
    }
  }
  for (size_t w = 0; w < walks.size(); ++w) (*starts)[w] = walks[w].at;
}

// Orders points for the embeddings: full confirmed values first, then full screened ones,
// then partial ones (lower bounds of probes that lost), least first.
template <class Point>
void SortConfirmedFirst(std::vector<Point>* points) {
  std::stable_sort(points->begin(), points->end(), [](const Point& a, const Point& b) {
    if (a.partial != b.partial) return b.partial;
    if (a.confirmed != b.confirmed) return a.confirmed;
    return a.value < b.value;
  });
}

// Evaluates sub-fleet configurations in parallel within a budget, screened or confirmed, each
// only up to its `enough` (PsiOptions::partial_evaluations); counts them in the result. Past
// the budget a probe is not evaluated (infinity) and a point to confirm keeps its screened
// value, unconfirmed: the grid of a small budget must not erase the starts it found (their
// fleet embeddings are confirmed by the engine anyway). A configuration that cannot be built
// is infinity.
template <class Point, class Build>
void EvaluateSubfleet(PsiEngine& engine, const std::vector<int>& vehicles, int budget, int* used,
                      std::vector<Point>* points, bool confirm, Build build) {
  const int count = std::min<int>(static_cast<int>(points->size()), budget - *used);
  for (int q = std::max(0, count); q < static_cast<int>(points->size()); ++q) {
    if (!confirm) (*points)[q].value = kInf;
    (*points)[q].confirmed = false;
    (*points)[q].partial = false;
  }
  if (count <= 0) return;
  PsiSearch& search = engine.search();
  const double r = engine.phi3_r();
  ParallelFor(count, search.threads(), [&](int q, int thread) {
    Point& p = (*points)[q];
    Eigen::VectorXd zeta;
    p.confirmed = confirm;
    if (!build(p, &zeta)) {
      p.value = kInf;
      p.partial = false;
      return;
    }
    const double enough = engine.options().partial_evaluations ? p.enough : kInf;
    const Phi3Result res =
        search.SubfleetSolver(vehicles, thread, confirm).Solve(zeta, r, nullptr, enough);
    p.value = res.status == Phi3Status::kFailed ? kInf : res.phi3;
    p.partial = enough < kInf && p.value >= enough && std::isfinite(p.value);
  });
  *used += count;
  engine.CountSubfleetEvaluations(count);
}

// One kind of pair: two vehicles whose models the fleet has (a representative of each).
struct PairKind {
  int a = 0, b = 0;
  double lo_a = 0, hi_a = 0, lo_b = 0, hi_b = 0;
  bool same = false;  // one model: swapping the two is a symmetry
};

// A point of a structured stage: the encounter and where it is in S (`radius` from S's centre
// along +x, turned by `heading`), with its sub-fleet phi3.
template <class Encounter>
struct StagePoint {
  Encounter e;
  double radius = 0.0, heading = 0.0;
  double value = kInf;
  bool confirmed = false;  // value from the confirming phi3
  // m^2: a screening needs the value only up to here (a walk's probe: the walk's value).
  double enough = kInf;
  bool partial = false;  // stopped there: `value` is a lower bound at least `enough`
};

// The pair stage's variables: the encounter (D, angle, miss, speed_a, speed_b), its midpoint
// `radius` from the centre, A moving along `heading` (0: straight out of S). At the centre the
// heading does not matter; near the edge S limits the evasion.
using PairPoint = StagePoint<PairEncounter>;

class PairStage {
 public:
  PairStage(PsiEngine& engine, const PairKind& kind, int budget)
      : engine_(engine), kind_(kind), budget_(budget) {
    const double sigma = engine.search().grid().step();
    closure_ = (kind.hi_a + kind.hi_b) * sigma;  // one step of head-on closure at full speed
    separation_ = engine.domain().r();
  }

  // Evaluates the two-vehicle phi3 of every point (in parallel), within the budget.
  void Evaluate(std::vector<PairPoint>* points, bool confirm) {
    EvaluateSubfleet(engine_, {kind_.a, kind_.b}, budget_, &used_, points, confirm,
                     [&](const PairPoint& p, Eigen::VectorXd* zeta) { return PairZeta(p, zeta); });
  }

  // The pair alone where the point puts it; false when a vehicle would be outside S.
  bool PairZeta(const PairPoint& p, Eigen::VectorXd* zeta) const {
    const Fleet& fleet = engine_.search().fleet();
    const TerminalSet& region = engine_.domain().region();
    Eigen::VectorXd pa, va, pb, vb;
    PairGeometry(p.e, Centre(p.radius), p.heading, &pa, &va, &pb, &vb);
    if ((pa - region.center).norm() > region.radius || (pb - region.center).norm() > region.radius) {
      return false;
    }
    const int na = fleet.state_dim(kind_.a), nb = fleet.state_dim(kind_.b);
    zeta->resize(na + nb);
    auto xa = zeta->head(na);
    auto xb = zeta->tail(nb);
    return fleet.model(kind_.a).StateWithVelocity(pa, va, xa) &&
           fleet.model(kind_.b).StateWithVelocity(pb, vb, xb);
  }

  Eigen::VectorXd Centre(double radius) const {
    Eigen::VectorXd c = engine_.domain().region().center;
    c(0) += radius;
    return c;
  }

  // The largest midpoint radius at which the pair fits in S with this heading.
  double EdgeRadius(const PairPoint& p) const {
    const double R = engine_.domain().region().radius;
    double lo = 0.0, hi = R;
    Eigen::VectorXd zeta;
    PairPoint q = p;
    for (int k = 0; k < 50; ++k) {
      q.radius = 0.5 * (lo + hi);
      (PairZeta(q, &zeta) ? lo : hi) = q.radius;
    }
    return lo;
  }

  // The grid: speeds at their bounds, encounter angles from head-on to shallow, collision
  // courses, distances over one step of closure (the aliasing phase), at the centre of S;
  // and the steeper encounters against the edge of S, A moving out of it, along it and in.
  std::vector<PairPoint> Grid() const {
    std::vector<PairPoint> grid = CentreGrid();
    for (const PairPoint& c : CentreGrid()) {
      if (c.e.angle < 2.0 * M_PI / 3.0 - 1e-9) continue;
      const int phase = static_cast<int>(std::lround(8.0 * (c.e.distance - separation_) /
                                                     std::max(1e-12, Period(c.e))));
      if (phase % 2 != 0) continue;
      for (double heading : {0.0, M_PI / 2.0, M_PI}) {
        PairPoint p = c;
        p.heading = heading;
        p.radius = EdgeRadius(p);
        grid.push_back(p);
      }
    }
    return grid;
  }

  double Period(const PairEncounter& e) const {
    const double relative = std::hypot(e.speed_b * std::cos(e.angle) - e.speed_a,
                                       e.speed_b * std::sin(e.angle));
    return relative * engine_.search().grid().step();
  }

  std::vector<PairPoint> CentreGrid() const {
    std::vector<PairPoint> grid;
    const std::vector<double> angles = {M_PI, 5.0 * M_PI / 6.0, 2.0 * M_PI / 3.0, M_PI / 2.0,
                                        M_PI / 3.0};
    for (double sa : {kind_.lo_a, kind_.hi_a}) {
      for (double sb : {kind_.lo_b, kind_.hi_b}) {
        if (kind_.same && sa > sb) continue;  // the same pair with the roles swapped
        for (double angle : angles) {
          const double period = Period({separation_, angle, 0.0, sa, sb});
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
    const double speed_a = std::max(kind_.hi_a - kind_.lo_a, 1e-9);
    const double speed_b = std::max(kind_.hi_b - kind_.lo_b, 1e-9);
    const double R = engine_.domain().region().radius;
    PatternSearch(
        starts, seen,
        {closure_ / 16.0, M_PI / 24.0, separation_ / 40.0, speed_a / 4.0, speed_b / 4.0, R / 16.0,
         M_PI / 12.0},
        {1e-4, 1e-4, 1e-4 * separation_, 1e-4 * speed_a, 1e-4 * speed_b, 1e-4 * separation_, 1e-4},
        [&](PairPoint* p, int c, double delta) { return Move(p, c, delta); },
        [&](std::vector<PairPoint>* probes, bool confirm) { Evaluate(probes, confirm); },
        [&] { return used_ < budget_; });
  }

  int used() const { return used_; }

 private:
  // Moves coordinate c of the point by delta within its range; false when it cannot move.
  // (A move that takes a vehicle out of S evaluates to infinity: never an improvement.)
  bool Move(PairPoint* p, int c, double delta) const {
    auto clamp = [&](double* x, double lo, double hi) {
      const double old = *x;
      *x = std::clamp(*x + delta, lo, hi);
      return *x != old;
    };
    PairEncounter* e = &p->e;
    switch (c) {
      case 0: return clamp(&e->distance, separation_, separation_ + 2.0 * closure_);
      case 1: return clamp(&e->angle, 0.0, M_PI);
      case 2: return clamp(&e->miss, -e->distance, e->distance);
      case 3: return clamp(&e->speed_a, kind_.lo_a, kind_.hi_a);
      case 4: return clamp(&e->speed_b, kind_.lo_b, kind_.hi_b);
      case 5: return clamp(&p->radius, 0.0, engine_.domain().region().radius);
      default: {
        p->heading += delta;  // periodic
        return true;
      }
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
    stage.Evaluate(&seen, false);
    std::stable_sort(seen.begin(), seen.end(),
                     [](const PairPoint& a, const PairPoint& b) { return a.value < b.value; });
    // Refine the best distinct grid points (distinct speeds and angle).
    std::vector<PairPoint> starts;
    for (const PairPoint& p : seen) {
      if (!std::isfinite(p.value) || static_cast<int>(starts.size()) >= o.pair_cases) break;
      const bool repeat = std::any_of(starts.begin(), starts.end(), [&](const PairPoint& s) {
        return s.e.speed_a == p.e.speed_a && s.e.speed_b == p.e.speed_b &&
               s.e.angle == p.e.angle && s.heading == p.heading && (s.radius > 0) == (p.radius > 0);
      });
      if (!repeat) starts.push_back(p);
    }
    stage.Refine(&starts, &seen);
    seen.insert(seen.end(), starts.begin(), starts.end());
    SortConfirmedFirst(&seen);
    for (const PairPoint& p : seen) {
      if (!std::isfinite(p.value)) break;
      const bool repeat = std::any_of(cases.begin(), cases.end(), [&](const Case& c) {
        return c.kind.a == kind.a && c.kind.b == kind.b && Near(c.point.e, p.e, scale) &&
               std::abs(c.point.radius - p.radius) < 0.02 * scale &&
               std::abs(c.point.heading - p.heading) < 0.02;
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
    Eigen::VectorXd at = region.center;
    at(0) += c.point.radius;
    if (EmbedPair(domain, c.kind.a, c.kind.b, c.point.e, at, c.point.heading, &zeta)) {
      configurations.push_back(zeta);
    }
    if (c.point.radius > 0.0) continue;  // found at the edge: placed as found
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

namespace {

// The cluster stage's points: the encounter (side, twists, speeds), the polygon's centre
// `radius` from S's, the polygon rotated by `heading`.
using ClusterPoint = StagePoint<ClusterEncounter>;

class ClusterStage {
 public:
  ClusterStage(PsiEngine& engine, const std::vector<int>& members, int budget)
      : engine_(engine), budget_(budget), separation_(engine.domain().r()), members_(members) {
    const Fleet& fleet = engine.search().fleet();
    for (int m : members_) {
      double lo = 0.0, hi = 0.0;
      fleet.model(m).SpeedRange(&lo, &hi);
      lo_.push_back(lo);
      hi_.push_back(hi);
      closure_ = std::max(closure_, 2.0 * hi * engine.search().grid().step());
    }
  }

  void Evaluate(std::vector<ClusterPoint>* points, bool confirm) {
    EvaluateSubfleet(engine_, members_, budget_, &used_, points, confirm,
                     [&](const ClusterPoint& p, Eigen::VectorXd* zeta) { return Zeta(p, zeta); });
    for (const ClusterPoint& p : *points) {
      if (p.confirmed) least_confirmed_ = std::min(least_confirmed_, p.value);
    }
  }

  // Under PsiOptions::stop_when_refuted, a confirmed value below rho_min^2 settles that r is
  // not certified: the fleet with the others far can do no better than the members alone
  // (phi3 is a max of a min over more pairs), so the stage embeds it and stops.
  bool Refuting() const {
    const double rho = engine_.search().planning().problem().safety.rho_min;
    return engine_.options().stop_when_refuted && least_confirmed_ < rho * rho;
  }

  // The members alone where the point puts them; false when one would be outside S.
  bool Zeta(const ClusterPoint& p, Eigen::VectorXd* zeta) const {
    const Fleet& fleet = engine_.search().fleet();
    const TerminalSet& region = engine_.domain().region();
    Eigen::VectorXd centre = region.center;
    centre(0) += p.radius;
    std::vector<Eigen::VectorXd> positions, velocities;
    ClusterGeometry(p.e, centre, p.heading, &positions, &velocities);
    if (!p.e.polygon.empty()) {  // the vertices are free: every pair must keep r
      for (size_t a = 0; a < positions.size(); ++a) {
        for (size_t b = a + 1; b < positions.size(); ++b) {
          if (!((positions[a] - positions[b]).norm() >= separation_)) return false;
        }
      }
    }
    int size = 0;
    for (int m : members_) size += fleet.state_dim(m);
    zeta->resize(size);
    int offset = 0;
    for (size_t m = 0; m < members_.size(); ++m) {
      if ((positions[m] - region.center).norm() > region.radius) return false;
      const int n = fleet.state_dim(members_[m]);
      auto x = zeta->segment(offset, n);
      if (!fleet.model(members_[m]).StateWithVelocity(positions[m], velocities[m], x)) {
        return false;
      }
      offset += n;
    }
    return true;
  }

  // The grid: every pattern of turns in {-t, 0, +t} (both senses: turning toward the next
  // vehicle and away from it are different encounters), t = 0.07 and 0.14 rad, one per orbit
  // of the polygon's rotations and mirror when the members are alike; two opposite unequal
  // turns with the third small, both senses (the converging triangles' valleys); all at the
  // upper speed bounds; straight at the centre also at the lower ones and with the first
  // vehicle slow. Regular polygons (Shapes() then varies the shape), their side exactly r
  // and half a step of closure more, at the centre of S. Five or more vehicles: t = 0.1 and
  // the side r only (their patterns multiply).
  std::vector<ClusterPoint> Grid() const {
    const int k = static_cast<int>(members_.size());
    const bool alike = std::all_of(members_.begin(), members_.end(), [&](int m) {
      return &engine_.search().fleet().model(m) == &engine_.search().fleet().model(members_[0]);
    });
    std::vector<std::vector<double>> patterns;
    std::vector<std::vector<double>> canonical;  // the orbits already in `patterns`
    auto add = [&](const std::vector<double>& twists) {
      std::vector<double> key = twists;
      if (alike) {
        for (int shift = 0; shift < k; ++shift) {
          std::vector<double> turned(k), mirrored(k);
          for (int m = 0; m < k; ++m) {
            turned[m] = twists[(m + shift) % k];
            // The mirror image: vertex m goes to -m, every turn changes sense.
            mirrored[m] = -twists[(k - m + shift) % k];
          }
          key = std::min({key, turned, mirrored});
        }
      }
      if (std::find(canonical.begin(), canonical.end(), key) != canonical.end()) return;
      canonical.push_back(key);
      patterns.push_back(twists);
    };
    const std::vector<double> amplitudes =
        k <= 4 ? std::vector<double>{0.07, 0.14} : std::vector<double>{0.1};
    add(std::vector<double>(k, 0.0));
    for (double t : amplitudes) {
      std::vector<int> signs(k, -1);
      for (;;) {
        std::vector<double> twists(k);
        for (int m = 0; m < k; ++m) twists[m] = signs[m] * t;
        if (std::any_of(signs.begin(), signs.end(), [](int x) { return x != 0; })) add(twists);
        int m = 0;
        while (m < k && signs[m] == 1) signs[m++] = -1;
        if (m == k) break;
        ++signs[m];
      }
    }
    if (k <= 4) {
      for (double a : {0.12, 0.16}) {
        for (double b : {0.12, 0.16}) {
          for (double c : {-0.04, 0.0, 0.04}) {
            for (double sense : {1.0, -1.0}) {
              std::vector<double> twisted(k, 0.0);
              twisted[0] = sense * a;
              twisted[1] = -sense * b;
              twisted[2] = c;
              add(twisted);
            }
          }
        }
      }
    }
    const std::vector<double> sides = k <= 4 ? std::vector<double>{separation_,
                                                                   separation_ + 0.5 * closure_}
                                             : std::vector<double>{separation_};
    std::vector<ClusterPoint> grid;
    auto point = [&](const std::vector<double>& twists, int speeds, double side) {
      ClusterPoint p;
      p.e.side = side;
      p.e.twists = twists;
      p.e.offsets.assign(k, 0.0);
      for (int m = 0; m < k; ++m) {
        // All at the upper bound, all at the lower one, or the first at the lower.
        const bool low = speeds == 1 || (speeds == 2 && m == 0);
        p.e.speeds.push_back(low ? lo_[m] : hi_[m]);
      }
      grid.push_back(p);
    };
    for (double side : sides) {
      for (const std::vector<double>& twists : patterns) point(twists, 0, side);
      point(patterns[0], 1, side);
      point(patterns[0], 2, side);
    }
    return grid;
  }

  // The second grid: the best `patterns` distinct turn patterns of the first (evaluated, least
  // first), each in every rotation against polygons squeezed or stretched (vertex m moved
  // delta sin(2 pi m / k) along the circle, delta = +-0.15 and +-0.3 rad: isosceles triangles
  // with apex angles of about 45 to 75 degrees). A shape breaks the polygon's symmetry, so
  // which vehicle turns which way against it matters: at 27.5 m the worst triangle found has
  // its apex flying straight and the other two turning 0.13 rad opposite ways.
  std::vector<ClusterPoint> Shapes(const std::vector<ClusterPoint>& evaluated, int patterns) const {
    const int k = static_cast<int>(members_.size());
    std::vector<std::vector<double>> chosen;
    std::vector<ClusterPoint> bases;
    for (const ClusterPoint& p : evaluated) {
      if (static_cast<int>(bases.size()) >= patterns) break;
      if (!std::isfinite(p.value)) continue;
      if (std::find(chosen.begin(), chosen.end(), p.e.twists) != chosen.end()) continue;
      chosen.push_back(p.e.twists);
      bases.push_back(p);
    }
    std::vector<ClusterPoint> shaped;
    for (const ClusterPoint& base : bases) {
      for (int shift = 0; shift < k; ++shift) {
        for (double delta : {-0.3, -0.15, 0.15, 0.3}) {
          ClusterPoint p = base;
          p.value = kInf;
          p.confirmed = false;
          p.e.side = separation_;
          for (int m = 0; m < k; ++m) {
            p.e.twists[m] = base.e.twists[(m + shift) % k];
            p.e.offsets[m] = delta * std::sin(2.0 * M_PI * m / k);
          }
          shaped.push_back(p);
        }
      }
    }
    return shaped;
  }

  // `count` random polygons (the attack; ClusterEncounter::polygon): a triangle with its two
  // sides from vertex 0 each exactly r or up to half a step of closure more and the angle
  // between them 60 deg +- 0.3 rad, at least what keeps the third side r; four vehicles on a
  // parallelogram of such sides with an angle of 60 to 95 deg, half of them with the fourth
  // vertex moved up to r / 10 (squeezed and stretched); five or more on a circle, each vertex
  // moved up to 0.35 rad along it. Each vehicle turned up to 0.3 rad from the centroid, at its
  // upper speed bound or anywhere in its range; at the centre of S. Reproducible from `seed`.
  std::vector<ClusterPoint> RandomPolygons(int count, uint64_t seed) const {
    const int k = static_cast<int>(members_.size());
    uint64_t draws = 0;
    auto uniform = [&](double lo, double hi) {
      const uint64_t bits = SplitMix64(seed ^ SplitMix64(draws++));
      return lo + (hi - lo) * static_cast<double>(bits >> 11) * 0x1.0p-53;
    };
    auto side = [&] {
      return uniform(0.0, 1.0) < 0.7 ? separation_ + uniform(0.0, 0.5 * closure_) : separation_;
    };
    std::vector<ClusterPoint> points;
    for (int q = 0; q < count; ++q) {
      ClusterPoint p;
      if (k == 3) {
        // The angle at vertex 0 no smaller than keeps the third side r (law of cosines).
        const double a = side(), b = side();
        const double least = std::acos(std::clamp(
            (a * a + b * b - separation_ * separation_) / (2.0 * a * b), -1.0, 1.0)) + 1e-9;
        const double lo = std::max(M_PI / 3.0 - 0.3, least);
        p.e.polygon = {a, b, uniform(lo, std::max(lo, M_PI / 3.0 + 0.3))};
      } else if (k == 4) {
        const double a = side(), b = side(), angle = uniform(M_PI / 3.0, 95.0 * M_PI / 180.0);
        const double jitter = uniform(0.0, 1.0) < 0.5 ? 0.1 * separation_ : 0.0;
        const double x2 = a + b * std::cos(angle) + uniform(-jitter, jitter);
        const double y2 = b * std::sin(angle) + uniform(-jitter, jitter);
        p.e.polygon = {a, std::hypot(x2, y2), std::atan2(y2, x2), b, angle};
      } else {
        ClusterEncounter circle;
        circle.side = side();
        for (int m = 0; m < k; ++m) circle.offsets.push_back(uniform(-0.35, 0.35));
        circle.speeds.assign(k, 1.0);
        std::vector<Eigen::VectorXd> at, velocities;
        ClusterGeometry(circle, Eigen::Vector2d::Zero(), 0.0, &at, &velocities);
        const Eigen::Vector2d base = at[0].head<2>(), one = at[1].head<2>() - base;
        const double reference = std::atan2(one.y(), one.x());
        p.e.polygon.push_back(one.norm());
        for (int m = 2; m < k; ++m) {
          const Eigen::Vector2d v = at[m].head<2>() - base;
          p.e.polygon.push_back(v.norm());
          p.e.polygon.push_back(std::atan2(v.y(), v.x()) - reference);
        }
      }
      for (int m = 0; m < k; ++m) p.e.twists.push_back(uniform(-0.3, 0.3));
      for (int m = 0; m < k; ++m) {
        p.e.speeds.push_back(uniform(0.0, 1.0) < 0.5 ? hi_[m] : uniform(lo_[m], hi_[m]));
      }
      p.e.side = separation_;
      p.e.offsets.assign(k, 0.0);
      points.push_back(p);
    }
    return points;
  }

  // The attack's walks, in the polygon's coordinates: each distance from vertex 0 (held at r
  // or more: two sides of a triangle can sit exactly at r), each angle, twist and speed; at
  // the centre of S. `confirmed` as for Refine.
  void RefinePolygons(std::vector<ClusterPoint>* starts, std::vector<ClusterPoint>* seen,
                      int confirmed) {
    const int k = static_cast<int>(members_.size()), shape = 2 * k - 3;
    std::vector<double> initial, minimum;
    for (int c = 0; c < shape; ++c) {
      const bool distance = c == 0 || c % 2 == 1;
      initial.push_back(distance ? closure_ / 12.0 : 0.03);
      minimum.push_back(distance ? 1e-4 * closure_ : 1e-4);
    }
    MotionSteps(1.0 / 6.0, &initial, &minimum);
    auto move = [&](ClusterPoint* p, int c, double delta) {
      auto clamp = [&](double* x, double lo, double hi) {
        const double old = *x;
        *x = std::clamp(*x + delta, lo, hi);
        return *x != old;
      };
      if (c < shape) {
        const bool distance = c == 0 || c % 2 == 1;
        return distance ? clamp(&p->e.polygon[c], separation_, kInf)
                        : clamp(&p->e.polygon[c], -2.0 * M_PI, 2.0 * M_PI);
      }
      if (c < shape + k) return clamp(&p->e.twists[c - shape], -M_PI / 2.0, M_PI / 2.0);
      const int m = c - shape - k;
      return clamp(&p->e.speeds[m], lo_[m], hi_[m]);
    };
    PatternSearch(starts, seen, initial, minimum, move,
                  [&](std::vector<ClusterPoint>* probes, bool confirm) {
                    Evaluate(probes, confirm);
                  },
                  [&] { return used_ < budget_ && !Refuting(); }, confirmed);
  }

  // The walks. `placed`: also where in S the cluster is and its heading (else it stays where
  // it starts: at S's centre its heading is a symmetry). `confirmed`: improving probes
  // confirmed per walk and round.
  void Refine(std::vector<ClusterPoint>* starts, std::vector<ClusterPoint>* seen,
              bool placed = true, int confirmed = 4) {
    const int k = static_cast<int>(members_.size());
    const double R = engine_.domain().region().radius;
    std::vector<double> initial = {closure_ / 8.0}, minimum = {1e-4};
    MotionSteps(1.0 / 4.0, &initial, &minimum);
    for (int mode = 0; mode < 2; ++mode) {  // the shape: two modes of moving the vertices
      initial.push_back(0.06);
      minimum.push_back(1e-4);
    }
    if (placed) {
      initial.push_back(R / 16.0);
      minimum.push_back(1e-4 * separation_);
      initial.push_back(M_PI / 12.0);
      minimum.push_back(1e-4);
    }
    // The shape's modes: vertex m moves by sin(2 pi m / k) or cos(2 pi m / k).
    auto mode = [&](int which, int m) {
      const double phase = 2.0 * M_PI * m / k;
      return which == 1 ? std::sin(phase) : std::cos(phase);
    };
    auto move = [&](ClusterPoint* p, int c, double delta) {
      auto clamp = [&](double* x, double lo, double hi) {
        const double old = *x;
        *x = std::clamp(*x + delta, lo, hi);
        return *x != old;
      };
      if (c == 0) return clamp(&p->e.side, separation_, separation_ + 2.0 * closure_);
      if (c <= k) return clamp(&p->e.twists[c - 1], -M_PI / 2.0, M_PI / 2.0);
      if (c <= 2 * k) return clamp(&p->e.speeds[c - 1 - k], lo_[c - 1 - k], hi_[c - 1 - k]);
      if (c <= 2 * k + 2) {
        // Every vertex moves along the circle by delta sin(2 pi m / k) (the polygon squeezed
        // symmetrically about vertex 0) or delta cos(2 pi m / k): together with the heading
        // they reach every triangle, and a symmetric squeeze is one move, not k.
        std::vector<double> moved = p->e.offsets;
        for (int m = 0; m < k; ++m) {
          moved[m] += delta * mode(c - 2 * k, m);
          if (std::abs(moved[m]) > kMaxOffset) return false;
        }
        p->e.offsets = moved;
        return true;
      }
      if (c == 2 * k + 3) return clamp(&p->radius, 0.0, R);
      p->heading += delta;  // periodic
      return true;
    };
    PatternSearch(starts, seen, initial, minimum, move,
                  [&](std::vector<ClusterPoint>* probes, bool confirm) {
                    Evaluate(probes, confirm);
                  },
                  [&] { return used_ < budget_ && !Refuting(); }, confirmed);
  }

  const std::vector<int>& members() const { return members_; }

 private:
  // The walks' first and least steps of each twist (rad) and speed (`fraction` of its range).
  void MotionSteps(double fraction, std::vector<double>* initial,
                   std::vector<double>* minimum) const {
    const int k = static_cast<int>(members_.size());
    for (int m = 0; m < k; ++m) {
      initial->push_back(0.04);
      minimum->push_back(1e-4);
    }
    for (int m = 0; m < k; ++m) {
      initial->push_back(std::max(hi_[m] - lo_[m], 1e-9) * fraction);
      minimum->push_back(1e-4 * std::max(hi_[m] - lo_[m], 1e-9));
    }
  }

  // rad: a vertex moves at most this far along the circle (its neighbours stay distinct for
  // k <= 6, whose vertices are pi / 3 apart at least).
  static constexpr double kMaxOffset = 0.5;
  PsiEngine& engine_;
  int budget_, used_ = 0;
  double separation_, closure_ = 0.0;
  double least_confirmed_ = kInf;
  std::vector<int> members_;
  std::vector<double> lo_, hi_;
};

// The cluster stage's second grid varies the shape under this many of the best turn patterns.
constexpr int kShapePatterns = 4;
// Of each grid, the least this many screened points are confirmed before anything starts
// from them.
constexpr int kConfirmedGridPoints = 8;

// The search's clusters that can converge on a point: aiming needs a velocity, so every
// member must have a speed range.
std::vector<std::vector<int>> AimableClusters(PsiEngine& engine) {
  const Fleet& fleet = engine.search().fleet();
  std::vector<std::vector<int>> clusters;
  for (const std::vector<int>& members : engine.search().clusters()) {
    const bool speeds = std::all_of(members.begin(), members.end(), [&](int v) {
      double lo = 0.0, hi = 0.0;
      return fleet.model(v).SpeedRange(&lo, &hi);
    });
    if (speeds) clusters.push_back(members);
  }
  return clusters;
}

// Screens `points`, then confirms the least `confirmed` finite ones; confirmed first after.
// In batches: once 4 x `confirmed` are screened, the rest only as far as they could still be
// among that many least (the confirmed ones and the walks' starts come from there).
void ScreenThenConfirm(ClusterStage& stage, std::vector<ClusterPoint>* points, int confirmed) {
  const int rank = 4 * confirmed;
  const size_t batch_size = static_cast<size_t>(std::max(kBatch, rank));
  std::vector<double> screened;
  for (size_t start = 0; start < points->size(); start += batch_size) {
    double enough = kInf;
    if (static_cast<int>(screened.size()) >= rank) {
      std::nth_element(screened.begin(), screened.begin() + (rank - 1), screened.end());
      enough = screened[rank - 1];
    }
    std::vector<ClusterPoint> batch(
        points->begin() + start, points->begin() + std::min(points->size(), start + batch_size));
    for (ClusterPoint& p : batch) p.enough = enough;
    stage.Evaluate(&batch, false);
    for (size_t q = 0; q < batch.size(); ++q) {
      batch[q].enough = kInf;
      (*points)[start + q] = batch[q];
      screened.push_back(batch[q].value);
    }
  }
  std::stable_sort(points->begin(), points->end(),
                   [](const ClusterPoint& a, const ClusterPoint& b) { return a.value < b.value; });
  std::vector<ClusterPoint> best;
  for (const ClusterPoint& p : *points) {
    if (static_cast<int>(best.size()) >= confirmed || !std::isfinite(p.value)) break;
    best.push_back(p);
  }
  stage.Evaluate(&best, true);
  std::copy(best.begin(), best.end(), points->begin());
  SortConfirmedFirst(points);
}

// The walks' ends, each embedded where it was found (the others far).
void EmbedEnds(PsiEngine& engine, const ClusterStage& stage,
               const std::vector<ClusterPoint>& ends, std::vector<Eigen::VectorXd>* out) {
  const InitialStateDomain& domain = engine.domain();
  for (const ClusterPoint& p : ends) {
    if (!std::isfinite(p.value)) continue;
    Eigen::VectorXd centre = domain.region().center, zeta;
    centre(0) += p.radius;
    if (EmbedCluster(domain, stage.members(), p.e, centre, p.heading, &zeta)) {
      out->push_back(zeta);
    }
  }
}

}  // namespace

void RunClusters(PsiEngine& engine) {
  const PsiOptions& o = engine.options();
  const Fleet& fleet = engine.search().fleet();
  if (o.ClusterBudget() <= 0 || o.cluster_cases <= 0 || fleet.size() < 3 ||
      engine.remaining() <= 0) {
    return;
  }
  const std::vector<std::vector<int>> clusters = AimableClusters(engine);
  if (clusters.empty()) return;
  engine.BeginStage("clusters");
  std::vector<Eigen::VectorXd> configurations;
  // Each kind of cluster as deep as a homogeneous fleet's: of the budget, a triangle gets two
  // thirds and every larger cluster one third when the fleet has more than three vehicles (the
  // triangles' valley, with its shape, is the deeper search), all of it otherwise. A fleet of
  // several kinds, or of more than four vehicles, takes longer rather than each cluster being
  // searched shallower.
  for (const std::vector<int>& members : clusters) {
    const int per_cluster = fleet.size() < 4       ? o.ClusterBudget()
                            : members.size() == 3 ? 2 * o.ClusterBudget() / 3
                                                  : o.ClusterBudget() / 3;
    ClusterStage stage(engine, members, per_cluster);
    // Screened, then the least few confirmed: a screening value may be an under-solved hole,
    // and the shapes and the walks start from what the confirmations keep.
    std::vector<ClusterPoint> seen = stage.Grid();
    ScreenThenConfirm(stage, &seen, kConfirmedGridPoints);
    if (!stage.Refuting()) {
      std::vector<ClusterPoint> shaped = stage.Shapes(seen, kShapePatterns);
      ScreenThenConfirm(stage, &shaped, kConfirmedGridPoints);
      seen.insert(seen.end(), shaped.begin(), shaped.end());
    }
    SortConfirmedFirst(&seen);
    std::vector<ClusterPoint> starts;
    for (const ClusterPoint& p : seen) {
      if (!std::isfinite(p.value) || static_cast<int>(starts.size()) >= o.cluster_cases) break;
      const bool repeat = std::any_of(starts.begin(), starts.end(), [&](const ClusterPoint& q) {
        return q.e.twists == p.e.twists && q.e.speeds == p.e.speeds &&
               q.e.offsets == p.e.offsets;
      });
      if (!repeat) starts.push_back(p);
    }
    stage.Refine(&starts, &seen);
    EmbedEnds(engine, stage, starts, &configurations);
    if (stage.Refuting()) {  // evaluated now: the rest need not be searched
      EvaluateAll(engine, configurations);
      configurations.clear();
      if (engine.remaining() <= 0) return;
    }
  }
  EvaluateAll(engine, configurations);
}

void RunAttack(PsiEngine& engine) {
  const PsiOptions& o = engine.options();
  if (o.attack_samples <= 0 || engine.search().fleet().size() < 3 || engine.remaining() <= 0) {
    return;
  }
  const std::vector<std::vector<int>> clusters = AimableClusters(engine);
  if (clusters.empty()) return;
  engine.BeginStage("attack");
  std::vector<Eigen::VectorXd> configurations;
  for (size_t c = 0; c < clusters.size(); ++c) {
    // A triangle gets the samples, a larger cluster a quarter as many (the cluster stage's grid
    // covers them; the triangles' valleys are the narrow ones); twice as many again for the
    // walks, which are deep: a valley is followed far, two confirmations per round.
    const int samples = clusters[c].size() == 3 ? o.attack_samples
                                                : std::max(1, o.attack_samples / 4);
    ClusterStage stage(engine, clusters[c], 3 * samples);
    std::vector<ClusterPoint> seen =
        stage.RandomPolygons(samples, SplitMix64(o.seed ^ 0xa77ac4ULL) + c);
    ScreenThenConfirm(stage, &seen, 2 * o.attack_walks);
    std::vector<ClusterPoint> starts;
    for (const ClusterPoint& p : seen) {
      if (!p.confirmed || !std::isfinite(p.value) ||
          static_cast<int>(starts.size()) >= o.attack_walks) {
        break;
      }
      starts.push_back(p);
    }
    stage.RefinePolygons(&starts, &seen, 2);
    EmbedEnds(engine, stage, starts, &configurations);
    if (stage.Refuting()) {
      EvaluateAll(engine, configurations);
      configurations.clear();
      if (engine.remaining() <= 0) return;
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
