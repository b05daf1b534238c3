// Constraint functions, all in the form g(u) <= 0.
#ifndef FLEETRHC_PROBLEM_CONSTRAINTS_H_
#define FLEETRHC_PROBLEM_CONSTRAINTS_H_

#include <Eigen/Core>

#include "fleetrhc/problem/fleet_function.h"

namespace fleetrhc {

// (17): r^2 - d^2_ij(k) <= 0, normally at k = N_Delta.
class TerminalSeparationConstraint : public FleetFunction {
 public:
  TerminalSeparationConstraint(int i, int j, int k, double r) : i_(i), j_(j), k_(k), r_(r) {}
  std::string Kind() const override { return "terminal_separation"; }
  std::vector<int> Vehicles() const override { return {i_, j_}; }
  int Step() const override { return k_; }
  int LastStateStep() const override { return k_; }
  double Evaluate(const FleetTrajectory& trajectory, Partials* partials) const override;

 private:
  int i_, j_, k_;
  double r_;
};

// |p_i(k) - c|^2 - radius^2 <= 0: the position part of the terminal set S (18)/(50) at
// k = N_Delta, and the holding-pattern constraint (22)/(38) at every k. `kind` names which.
class RegionConstraint : public FleetFunction {
 public:
  RegionConstraint(std::string kind, int i, int k, Eigen::VectorXd center, double radius)
      : kind_(std::move(kind)), i_(i), k_(k), center_(std::move(center)), radius_(radius) {}
  std::string Kind() const override { return kind_; }
  std::vector<int> Vehicles() const override { return {i_}; }
  int Step() const override { return k_; }
  int LastStateStep() const override { return k_; }
  double Evaluate(const FleetTrajectory& trajectory, Partials* partials) const override;

 private:
  std::string kind_;
  int i_, k_;
  Eigen::VectorXd center_;
  double radius_;
};

// A model state bound at step k (53)-(54) and the speed range of S (50):
// s(z_i(k)) - upper <= 0 (kUpper) or lower - s(z_i(k)) <= 0 (kLower).
class StateBoundConstraint : public FleetFunction {
 public:
  enum class Side { kLower, kUpper };
  StateBoundConstraint(std::string kind, int i, int bound_index, int k, Side side,
                       double limit)
      : kind_(std::move(kind)), i_(i), bound_(bound_index), k_(k), side_(side), limit_(limit) {}
  std::string Kind() const override { return kind_; }
  std::vector<int> Vehicles() const override { return {i_}; }
  int Step() const override { return k_; }
  int LastStateStep() const override { return k_; }
  double Evaluate(const FleetTrajectory& trajectory, Partials* partials) const override;

 private:
  std::string kind_;
  int i_, bound_, k_;
  Side side_;
  double limit_;
};

// Builders for the constraint families, one function per vehicle (pair) and step.
// (17) for every pair at step k.
FunctionList MakeTerminalSeparationConstraints(int num_vehicles, int k, double r);
// The position part of (18)/(50): every vehicle inside the disk/ball at step k.
FunctionList MakeTerminalRegionConstraints(const Fleet& fleet, int k,
                                           const Eigen::VectorXd& center, double radius);
// (18)/(50) whole: the region, and every model state bound (e.g. the speed range) at step k.
FunctionList MakeTerminalSetConstraints(const Fleet& fleet, int k, const Eigen::VectorXd& center,
                                        double radius);
// (53)-(54): every model state bound of every vehicle at steps first..last. Infinite limits
// give no function.
FunctionList MakeStateBoundConstraints(const Fleet& fleet, int first, int last);
// (38): every vehicle within the holding circle at steps first..last.
FunctionList MakeHoldingPatternConstraints(const Fleet& fleet, int first, int last,
                                           const Eigen::VectorXd& center, double radius);

}  // namespace fleetrhc

#endif  // FLEETRHC_PROBLEM_CONSTRAINTS_H_
