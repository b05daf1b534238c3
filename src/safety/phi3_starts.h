// The starts of phi3's multi-start, built on the problem's structure.
//
// At a close encounter which way each vehicle evades (left, right, not at all; early or late)
// is a combinatorial choice that a local solve cannot make. So every vehicle gets a library of
// evasive manoeuvres: each input level (every input at its lower bound, 0 or its upper bound)
// held for the vehicle's earliest encounter (its time of closest approach flying straight,
// plus two steps), a quarter, half or all of the horizon, then a rest level that keeps it in S
// (0 when that does, else the level that ends least outside S). Vehicles roll out alone, so
// a manoeuvre costs one vehicle rollout; a pair's table of separations (and of the terminal
// separation) over all manoeuvre pairs costs one distance per step and entry. A fleet's
// separation under a combination is the least of its pairs' entries, so a branch and bound
// over the vehicles that can meet finds the best combinations, pruning on the pairs assigned
// so far. Combinations are kept distinct by the levels of those vehicles (the evasive sides):
// nearby variants would all lead a local solve to the same maximum.
#ifndef FLEETRHC_SRC_SAFETY_PHI3_STARTS_H_
#define FLEETRHC_SRC_SAFETY_PHI3_STARTS_H_

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "fleetrhc/discretization/fleet.h"
#include "fleetrhc/discretization/rollout.h"
#include "fleetrhc/problem/fleet_problem.h"

namespace fleetrhc::internal {

// Input level `level` for steps 0..hold-1, then level `rest` (indices into the vehicle's
// levels; level 0 is the zero input).
struct Manoeuvre {
  int level = 0, hold = 0, rest = 0;
  double violation = 0.0;  // the vehicle's own largest constraint value (S, state bounds, (38))
  // Which way it evades: the sign of its lateral offset from the straight (zero-input) path
  // at its encounter, and for 3-D fleets of the vertical one (3 lateral + vertical, each
  // -1, 0 or 1). Combinations are distinct by the sides of their critical vehicles.
  int side = 0;
};

struct Combination {
  std::vector<int> manoeuvre;  // per vehicle, into its manoeuvres
  double separation = 0.0;     // m^2: least pair entry over the pairs in play
  // m^2: the same over each pair's committed window only (its evasive holds and a reaction
  // time after them): what the pinned repair cannot change.
  double committed = 0.0;
  double violation = 0.0;      // largest own or terminal-separation violation (<= tol: feasible)
  int binding_step = 0;        // step where the least entry binds
  bool feasible = false;
  std::vector<char> critical;  // per vehicle: in a pair near the least separation
};

// Work vectors of one vehicle's rollouts (sized once).
struct StepBuffers {
  Eigen::VectorXd k1, k2, k3, k4, stage, x, next, level, blend, controls;
};

class StartLibrary {
 public:
  // `fleet` must outlive the library.
  StartLibrary(const Fleet& fleet, const TimeGrid& grid);

  // Manoeuvres and tables at zeta for `spec` (its r, S, state bounds, holding pattern and
  // separation). Pairs whose every entry exceeds `cap` (an upper bound on phi3) cannot bind
  // and are left out of the search. The vehicles' own constraints are rebuilt only when
  // `spec` is another object or has another r: a spec must not change while it is in use.
  void Build(const Eigen::VectorXd& zeta, const ProblemSpec& spec, double cap, double tolerance);

  // Up to `count` combinations with distinct evasive levels, in turn the best feasible
  // (violation <= tolerance) by separation, the best by committed separation (later
  // encounters and violations are the repair's business), and the best of all by separation;
  // at most max_visits search nodes (the number visited in *visits).
  std::vector<Combination> Best(int count, int max_visits, int* visits);

  // After Best: the roundabouts of the best combination (the first of `known`) when three or
  // more vehicles converge under it (their pairs come within r, or are critical). In each,
  // every converging vehicle turns the same way
  // (first left, then right, as seen from above: its longest feasible hold of that lateral
  // side, else the least violating one), the others as in the best combination. A converging
  // cluster's best escape is often such a rotation, which the pair tables score poorly (their
  // constant turns meet again late in the horizon) and a local solve from it reaches in a few
  // dozen iterations. Those equal to one of `known` are left out.
  std::vector<Combination> Rotations(const std::vector<Combination>& known) const;

  // The stacked controls of a combination, and per vehicle the steps to hold fixed while a
  // violation later in the horizon is repaired (its evasive part, up to its encounters).
  void Controls(const Combination& c, Eigen::VectorXd* u, std::vector<int>* pinned) const;
  // Its evasive levels, e.g. "0:(1,2) 1:(1,0)" (per vehicle in play: the level of each input,
  // 0 zero, 1 lower bound, 2 upper bound).
  std::string Describe(const Combination& c) const;

 private:
  struct Vehicle {
    std::unique_ptr<Fleet> alone;            // the vehicle as a one-vehicle fleet
    std::unique_ptr<FleetTrajectory> trajectory;
    ProblemFunctions functions;              // its own constraints
    std::vector<Eigen::VectorXd> levels;
    std::vector<std::vector<int>> level_codes;  // per level, per input: 0 zero, 1 lower, 2 upper
    std::vector<Manoeuvre> manoeuvres;
    std::vector<double> positions;           // per manoeuvre: (N_Delta + 1) x d
    std::vector<double> controls;            // per manoeuvre: N x m, as governed
    bool in_play = false;
    bool position_lags_input = false;  // Euler, and h's position rows ignore u
    std::vector<StateBound> state_bounds;   // the model's
    StepBuffers step;
  };
  struct PairTable {
    int i = 0, j = 0;
    bool in_play = false;
    int columns = 0;
    std::vector<float> separation;  // [a * columns + b], m^2
    std::vector<float> committed;   // over the committed window only
    std::vector<float> violation;   // r^2 - d^2(N_Delta)
    std::vector<unsigned char> step;            // where `separation` binds
    std::vector<unsigned char> committed_step;  // where `committed` binds
    // The entry for manoeuvre x of vehicle `v` (one of the pair) and y of the other.
    size_t Entry(int v, int x, int y) const {
      return v == i ? static_cast<size_t>(x) * columns + y : static_cast<size_t>(y) * columns + x;
    }
  };
  // A manoeuvre of the vehicle being placed, with the combination's values so far.
  struct Option {
    int manoeuvre = 0;
    double separation = 0.0, committed = 0.0, violation = 0.0;
    int step = 0;
  };
  // Rolls manoeuvre m out (its inputs governed to keep the state bounds); its positions over
  // k = 0..N_Delta and controls (may be null); returns its own largest constraint value.
  double Rollout(Vehicle& v, const Eigen::VectorXd& zeta_i, const Manoeuvre& m, double* positions,
                 double* controls);
  void Search(int depth, double separation, double committed, double violation, int step);
  void Beam(int width);
  void Offer(const Combination& c);  // into the lists of the best

  const Fleet* fleet_;
  TimeGrid grid_;
  std::vector<Vehicle> vehicles_;
  std::vector<PairTable> pairs_;
  std::pair<const ProblemSpec*, double> functions_for_{nullptr, 0.0};  // Vehicle::functions'
  SeparationKind kind_ = SeparationKind::kGrid;
  double tolerance_ = 1e-6;
  double r2_ = 0.0;  // m^2, the terminal separation's r^2
  // Search state.
  std::vector<int> order_;                 // vehicles in play, most connected first
  std::vector<std::vector<int>> partners_; // per depth: pair indices to vehicles already placed
  std::vector<int> choice_;
  std::vector<int> placed_;                // 1: the vehicle's manoeuvre is chosen
  std::vector<std::vector<int>> touching_; // per vehicle: the pair tables it is in
  std::vector<std::vector<Option>> options_;  // per depth (no allocation while searching)
  int visits_ = 0, max_visits_ = 0, capacity_ = 0;
  double free_violation_ = 0.0;
  std::vector<Combination> feasible_, committed_, all_;
};

}  // namespace fleetrhc::internal

#endif  // FLEETRHC_SRC_SAFETY_PHI3_STARTS_H_
