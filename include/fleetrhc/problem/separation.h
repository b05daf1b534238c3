// Pairwise separation functions: d^2_ij(k) (39) at grid points, the exact closest approach
// of the straight Euler segments between grid points, and phi1 (40) / phi2 (41).
#ifndef FLEETRHC_PROBLEM_SEPARATION_H_
#define FLEETRHC_PROBLEM_SEPARATION_H_

#include <string>

#include "fleetrhc/problem/fleet_function.h"

namespace fleetrhc {

// How the separation over [0, Delta] is measured.
enum class SeparationKind {
  kGrid,        // the paper's (41): grid points k = 0..N_Delta only
  kContinuous,  // also between samples: each step's straight segments, closest approach
};
std::string ToString(SeparationKind kind);
// Returns false for an unknown name ("grid" | "continuous").
bool FromString(const std::string& name, SeparationKind* kind);

// (39): d^2_ij(k) = |p_i(k) - p_j(k)|^2.
class PairDistanceSquared : public FleetFunction {
 public:
  PairDistanceSquared(int i, int j, int k) : i_(i), j_(j), k_(k) {}
  std::string Kind() const override { return "pair_distance_sq"; }
  std::vector<int> Vehicles() const override { return {i_, j_}; }
  int Step() const override { return k_; }
  int LastStateStep() const override { return k_; }
  double Evaluate(const FleetTrajectory& trajectory, Partials* partials) const override;

 private:
  int i_, j_, k_;
};

// min over s in [0, 1] of |q(k) + s (q(k+1) - q(k))|^2 with q = p_i - p_j: the exact closest
// approach over step k, since both Euler positions move in straight lines at constant
// velocity between grid points. Its gradient follows from the envelope theorem.
class SegmentDistanceSquared : public FleetFunction {
 public:
  SegmentDistanceSquared(int i, int j, int k) : i_(i), j_(j), k_(k) {}
  std::string Kind() const override { return "segment_distance_sq"; }
  std::vector<int> Vehicles() const override { return {i_, j_}; }
  int Step() const override { return k_; }
  int LastStateStep() const override { return k_ + 1; }
  double Evaluate(const FleetTrajectory& trajectory, Partials* partials) const override;
  // Parameter s* in [0, 1] of the closest approach at the trajectory.
  double ClosestParameter(const FleetTrajectory& trajectory) const;

 private:
  int i_, j_, k_;
};

// Every pairwise separation piece over [0, Delta], in a stable order (pairs (i < j) in
// lexicographic order, then steps): for kGrid, d^2_ij(k) for k = 0..last_step
// (N_v (N_v - 1) / 2 x (last_step + 1) functions); for kContinuous, the segments of steps
// 0..last_step-1.
FunctionList MakeSeparationPieces(int num_vehicles, int last_step, SeparationKind kind);

// phi2 (41) (or its continuous counterpart) as one function: the minimum of the pieces.
std::unique_ptr<ExtremumFunction> MakeMinSeparation(int num_vehicles, int last_step,
                                                    SeparationKind kind);

// The minimum separation over steps 0..last_step and where it binds.
struct SeparationSummary {
  double distance_squared = 0.0;  // m^2
  int vehicle_i = -1, vehicle_j = -1;
  int step = -1;             // grid point (kGrid) or step whose segment binds (kContinuous)
  double segment_parameter = 0.0;  // s* in [0, 1] within the step (kContinuous)
};
SeparationSummary SummarizeSeparation(const FleetTrajectory& trajectory, int last_step,
                                      SeparationKind kind);

}  // namespace fleetrhc

#endif  // FLEETRHC_PROBLEM_SEPARATION_H_
