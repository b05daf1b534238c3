// Cost terms f^0 of the optimal control problem: (20), (21), (23), (55). Integrals over
// [0, T] of piecewise-constant controls are exact; integrals of state functions use the
// right-endpoint rule sigma * sum_{k=1..N} (z(0) is fixed by zeta, so every step's control
// is weighted).
#ifndef FLEETRHC_PROBLEM_COSTS_H_
#define FLEETRHC_PROBLEM_COSTS_H_

#include <Eigen/Core>

#include "fleetrhc/problem/fleet_function.h"

namespace fleetrhc {

// Cost terms sum over `vehicles` (ascending fleet indices; empty: the whole fleet), so that a
// controller can charge only the vehicles it commands.

// weight * sum_i int_0^T |u_i(t)|^2 dt = weight * sigma * sum_i sum_k |u_i(k)|^2  (21).
class ControlEnergyCost : public FleetFunction {
 public:
  explicit ControlEnergyCost(double weight, std::vector<int> vehicles = {})
      : weight_(weight), vehicles_(std::move(vehicles)) {}
  std::string Kind() const override { return "control_energy"; }
  std::vector<int> Vehicles() const override { return vehicles_; }
  int LastStateStep() const override { return 0; }
  bool ReadsControls() const override { return true; }
  double Evaluate(const FleetTrajectory& trajectory, Partials* partials) const override;
  bool AddGaussNewtonBlock(const FleetTrajectory& trajectory, int vehicle,
                           Eigen::Ref<Eigen::MatrixXd> block) const override;

 private:
  double weight_;
  std::vector<int> vehicles_;
};

// weight * sum_i int_0^T (|p_i(t) - c|^2 - radius^2)^2 dt, by sigma * sum_{k=1..N}: the
// penalty for straying from the holding circle in (23) and (55).
class CircleTrackingCost : public FleetFunction {
 public:
  CircleTrackingCost(double weight, Eigen::VectorXd center, double radius,
                     std::vector<int> vehicles = {})
      : weight_(weight), center_(std::move(center)), radius_(radius),
        vehicles_(std::move(vehicles)) {}
  std::string Kind() const override { return "circle_tracking"; }
  std::vector<int> Vehicles() const override { return vehicles_; }
  int LastStateStep() const override;  // kAllSteps
  double Evaluate(const FleetTrajectory& trajectory, Partials* partials) const override;
  bool AddGaussNewtonBlock(const FleetTrajectory& trajectory, int vehicle,
                           Eigen::Ref<Eigen::MatrixXd> block) const override;

 private:
  double weight_;
  Eigen::VectorXd center_;
  double radius_;
  std::vector<int> vehicles_;
};

// weight * (T - T*)^2 of (20), with T the grid's horizon. It does not depend on the controls
// at a fixed horizon; its derivative in T is 2 weight (T - T*).
class ArrivalTimeCost : public FleetFunction {
 public:
  ArrivalTimeCost(double weight, double target) : weight_(weight), target_(target) {}
  std::string Kind() const override { return "arrival_time"; }
  std::vector<int> Vehicles() const override { return {}; }
  int LastStateStep() const override { return 0; }
  double Evaluate(const FleetTrajectory& trajectory, Partials* partials) const override;
  bool AddGaussNewtonBlock(const FleetTrajectory& trajectory, int vehicle,
                           Eigen::Ref<Eigen::MatrixXd> block) const override;
  double HorizonDerivative(double horizon) const { return 2.0 * weight_ * (horizon - target_); }

 private:
  double weight_, target_;
};

// Sum of terms.
class SumCost : public FleetFunction {
 public:
  explicit SumCost(FunctionList terms) : terms_(std::move(terms)) {}
  std::string Kind() const override { return "cost"; }
  std::vector<int> Vehicles() const override { return {}; }
  int LastStateStep() const override;
  double Evaluate(const FleetTrajectory& trajectory, Partials* partials) const override;
  bool AddGaussNewtonBlock(const FleetTrajectory& trajectory, int vehicle,
                           Eigen::Ref<Eigen::MatrixXd> block) const override;
  const FunctionList& terms() const { return terms_; }

 private:
  FunctionList terms_;
};

// The paper's named costs over `vehicles` (empty: all). `center` has the fleet's position
// dimension.
std::unique_ptr<FleetFunction> MakeFuelCost(const std::vector<int>& vehicles = {});  // (21)
std::unique_ptr<FleetFunction> MakeArrivalCost(double weight, double target_time,
                                               const std::vector<int>& vehicles = {});  // (20)
std::unique_ptr<FleetFunction> MakeJoinHoldingCost(double weight, const Eigen::VectorXd& center,
                                                   double radius,
                                                   const std::vector<int>& vehicles = {});  // (23)
std::unique_ptr<FleetFunction> MakeFormationCost(int position_dim, double radius,
                                                 const std::vector<int>& vehicles = {});  // (55)

}  // namespace fleetrhc

#endif  // FLEETRHC_PROBLEM_COSTS_H_
