#include "fleetrhc/problem/separation.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace fleetrhc {

std::string ToString(SeparationKind kind) {
  return kind == SeparationKind::kGrid ? "grid" : "continuous";
}

bool FromString(const std::string& name, SeparationKind* kind) {
  if (name == "grid") {
    *kind = SeparationKind::kGrid;
  } else if (name == "continuous") {
    *kind = SeparationKind::kContinuous;
  } else {
    return false;
  }
  return true;
}

double PairDistanceSquared::Evaluate(const FleetTrajectory& t, Partials* partials) const {
  const int d = t.fleet().position_dim();
  double value = 0.0;
  for (int a = 0; a < d; ++a) {
    const double diff = t.Position(i_, k_, a) - t.Position(j_, k_, a);
    value += diff * diff;
    if (partials != nullptr) {
      partials->AddState(i_, k_, t.fleet().position_indices(i_)[a], 2.0 * diff);
      partials->AddState(j_, k_, t.fleet().position_indices(j_)[a], -2.0 * diff);
    }
  }
  return value;
}

namespace {
// Relative positions q0 = q(k), q1 = q(k+1) and the closest parameter s*.
struct Segment {
  std::array<double, 3> q0{}, q1{};
  double s = 0.0;
};

Segment MakeSegment(const FleetTrajectory& t, int i, int j, int k) {
  Segment seg;
  const int d = t.fleet().position_dim();
  double dot = 0.0, len2 = 0.0;
  for (int a = 0; a < d; ++a) {
    seg.q0[a] = t.Position(i, k, a) - t.Position(j, k, a);
    seg.q1[a] = t.Position(i, k + 1, a) - t.Position(j, k + 1, a);
    const double dq = seg.q1[a] - seg.q0[a];
    dot += seg.q0[a] * dq;
    len2 += dq * dq;
  }
  // Parallel motion (len2 ~ 0): the distance is constant, any s is a minimiser; take 0.
  seg.s = len2 > 1e-300 ? std::clamp(-dot / len2, 0.0, 1.0) : 0.0;
  return seg;
}
}  // namespace

double SegmentDistanceSquared::ClosestParameter(const FleetTrajectory& t) const {
  return MakeSegment(t, i_, j_, k_).s;
}

double SegmentDistanceSquared::Evaluate(const FleetTrajectory& t, Partials* partials) const {
  const Segment seg = MakeSegment(t, i_, j_, k_);
  const int d = t.fleet().position_dim();
  double value = 0.0;
  for (int a = 0; a < d; ++a) {
    const double q = seg.q0[a] + seg.s * (seg.q1[a] - seg.q0[a]);
    value += q * q;
    if (partials != nullptr) {
      // Envelope theorem: d/dq0 = 2 q(s*) (1 - s*), d/dq1 = 2 q(s*) s*.
      const int pi = t.fleet().position_indices(i_)[a];
      const int pj = t.fleet().position_indices(j_)[a];
      const double g0 = 2.0 * q * (1.0 - seg.s), g1 = 2.0 * q * seg.s;
      partials->AddState(i_, k_, pi, g0);
      partials->AddState(j_, k_, pj, -g0);
      partials->AddState(i_, k_ + 1, pi, g1);
      partials->AddState(j_, k_ + 1, pj, -g1);
    }
  }
  return value;
}

FunctionList MakeSeparationPieces(int num_vehicles, int last_step, SeparationKind kind) {
  FunctionList pieces;
  for (int i = 0; i < num_vehicles; ++i) {
    for (int j = i + 1; j < num_vehicles; ++j) {
      if (kind == SeparationKind::kGrid) {
        for (int k = 0; k <= last_step; ++k) {
          pieces.push_back(std::make_unique<PairDistanceSquared>(i, j, k));
        }
      } else {
        for (int k = 0; k < last_step; ++k) {
          pieces.push_back(std::make_unique<SegmentDistanceSquared>(i, j, k));
        }
      }
    }
  }
  return pieces;
}

std::unique_ptr<ExtremumFunction> MakeMinSeparation(int num_vehicles, int last_step,
                                                    SeparationKind kind) {
  return std::make_unique<ExtremumFunction>(
      ExtremumFunction::Type::kMin,
      kind == SeparationKind::kGrid ? "min_distance_sq" : "min_distance_sq_continuous",
      MakeSeparationPieces(num_vehicles, last_step, kind));
}

SeparationSummary SummarizeSeparation(const FleetTrajectory& t, int last_step,
                                      SeparationKind kind) {
  SeparationSummary best;
  best.distance_squared = std::numeric_limits<double>::infinity();
  const int nv = t.fleet().size();
  for (int i = 0; i < nv; ++i) {
    for (int j = i + 1; j < nv; ++j) {
      if (kind == SeparationKind::kGrid) {
        for (int k = 0; k <= last_step; ++k) {
          const double v = PairDistanceSquared(i, j, k).Evaluate(t, nullptr);
          if (std::isnan(v) || v < best.distance_squared) best = {v, i, j, k, 0.0};
          if (std::isnan(v)) return best;  // NaN propagates: never a finite minimum
        }
      } else {
        for (int k = 0; k < last_step; ++k) {
          const SegmentDistanceSquared seg(i, j, k);
          const double v = seg.Evaluate(t, nullptr);
          if (std::isnan(v) || v < best.distance_squared) {
            best = {v, i, j, k, seg.ClosestParameter(t)};
          }
          if (std::isnan(v)) return best;
        }
      }
    }
  }
  return best;
}

}  // namespace fleetrhc
