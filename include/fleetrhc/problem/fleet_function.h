// Scalar functions of the fleet's controls, evaluated on a rollout. A function reports its
// value and its partial derivatives with respect to the states z_i(k) and controls u_i(k)
// it reads; the gradient with respect to the stacked controls (or the initial state) then
// follows by the chain rule through the rollout's sensitivities (ChainRule below). This
// keeps each function short (like Crocoddyl's calc/calcDiff) and makes its gradient
// support explicit: only the vehicles and steps it touches.
#ifndef FLEETRHC_PROBLEM_FLEET_FUNCTION_H_
#define FLEETRHC_PROBLEM_FLEET_FUNCTION_H_

#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "fleetrhc/discretization/rollout.h"

namespace fleetrhc {

// Sparse partial derivatives of one scalar function. Reuse one object across evaluations:
// Clear() keeps the capacity, so the hot loop does not allocate.
class Partials {
 public:
  struct Entry {
    int vehicle, step, index;
    double value;
  };
  Partials() {
    state_.reserve(256);
    control_.reserve(256);
  }
  void Clear() {
    state_.clear();
    control_.clear();
  }
  // Adds value to df/dz_vehicle(step)[index].
  void AddState(int vehicle, int step, int index, double value) {
    state_.push_back({vehicle, step, index, value});
  }
  // Adds value to df/du_vehicle(step)[index].
  void AddControl(int vehicle, int step, int index, double value) {
    control_.push_back({vehicle, step, index, value});
  }
  // Scales every entry added since Mark() returned `mark` (to build f = c g from g).
  struct Mark {
    size_t state, control;
  };
  Mark GetMark() const { return {state_.size(), control_.size()}; }
  void ScaleSince(const Mark& mark, double factor) {
    for (size_t i = mark.state; i < state_.size(); ++i) state_[i].value *= factor;
    for (size_t i = mark.control; i < control_.size(); ++i) control_[i].value *= factor;
  }
  const std::vector<Entry>& state() const { return state_; }
  const std::vector<Entry>& control() const { return control_; }

 private:
  std::vector<Entry> state_, control_;
};

class FleetFunction {
 public:
  // LastStateStep() value of a function that reads the whole trajectory, k = 0..N.
  static constexpr int kAllSteps = std::numeric_limits<int>::max();

  virtual ~FleetFunction() = default;
  // Machine-readable kind ("pair_distance_sq", "terminal_separation", ...).
  virtual std::string Kind() const = 0;
  // Vehicles the function reads (gradient support), and the step it refers to (-1: many).
  virtual std::vector<int> Vehicles() const = 0;
  virtual int Step() const { return -1; }
  // Highest step k whose state z(k) the function reads (its gradient needs sensitivities up
  // to there).
  virtual int LastStateStep() const = 0;
  // True when the function has partials in the controls themselves (a cost like (21)), at
  // any step k = 0..N-1.
  virtual bool ReadsControls() const { return false; }
  // f at the trajectory; when partials is non-null, the partials are added to it (it is not
  // cleared here).
  virtual double Evaluate(const FleetTrajectory& trajectory, Partials* partials) const = 0;

  // A second-order model for solvers with a metric: adds vehicle i's block of a positive-
  // semidefinite approximation of the Hessian in u_i(0..N-1) (N m_i square, ordered like the
  // stacked controls: entry j m_i + c is u_i(j)_c) to *block, at the trajectory (it needs
  // control sensitivities over the whole grid). Sums of squares add their Gauss-Newton matrix
  // 2 sum_k grad e_k grad e_k^T. Returns false when the function has no such model.
  virtual bool AddGaussNewtonBlock(const FleetTrajectory& /*trajectory*/, int /*vehicle*/,
                                   Eigen::Ref<Eigen::MatrixXd> /*block*/) const {
    return false;
  }

  // "kind[i,j]@k" for messages and reports.
  std::string Name() const;
};

using FunctionList = std::vector<std::unique_ptr<FleetFunction>>;

// grad = df/du (stacked controls, size fleet.total_control_dim(N)) from the partials, by the
// chain rule through the rollout sensitivities. Overwrites grad.
void ChainRule(const FleetTrajectory& trajectory, const Partials& partials,
               Eigen::Ref<Eigen::VectorXd> grad);
// grad = df/dzeta (stacked initial state). Needs options.initial_state_sensitivities.
void ChainRuleInitialState(const FleetTrajectory& trajectory, const Partials& partials,
                           Eigen::Ref<Eigen::VectorXd> grad);

// The structural support of a function's gradient with respect to the stacked controls:
// for each (vehicle, steps) block in order, the controls u_vehicle(0..steps-1). From
// Vehicles() (all vehicles when it is empty) and LastStateStep() (z(k) depends on u(0..k-1)).
// Functions with direct control partials (ReadsControls(), or no vehicle list: costs) cover
// all N steps.
struct GradientSupport {
  std::vector<std::pair<int, int>> blocks;  // (vehicle, steps), vehicles ascending
  int size = 0;                             // sum of steps * m_vehicle
};
GradientSupport SupportOf(const FleetFunction& f, const Fleet& fleet, int steps);
// The stacked-control indices of a support, ascending.
std::vector<int> SupportIndices(const GradientSupport& support, const Fleet& fleet, int steps);
// values[0..support.size) = the gradient's entries on the support, by the chain rule (the
// compressed counterpart of ChainRule). Throws std::logic_error if a partial falls outside.
void ChainRuleOnSupport(const FleetTrajectory& trajectory, const Partials& partials,
                        const GradientSupport& support, double* values);

// Value and gradient with respect to the controls in one call; `scratch` is cleared.
double EvaluateWithGradient(const FleetFunction& f, const FleetTrajectory& trajectory,
                            Partials* scratch, Eigen::Ref<Eigen::VectorXd> grad);

// The pointwise maximum or minimum of a list of functions (e.g. (38), (40), (41), (53)). Its
// partials are those of the first piece attaining the extremum: a gradient where that piece
// is the unique extremum, a subgradient-like element elsewhere. The min-max solvers consume
// the pieces themselves, not this.
class ExtremumFunction : public FleetFunction {
 public:
  enum class Type { kMax, kMin };
  ExtremumFunction(Type type, std::string kind, FunctionList pieces);
  std::string Kind() const override { return kind_; }
  std::vector<int> Vehicles() const override;
  int LastStateStep() const override;
  double Evaluate(const FleetTrajectory& trajectory, Partials* partials) const override;
  // Index of the piece attaining the extremum at the trajectory.
  int ArgExtremum(const FleetTrajectory& trajectory) const;
  const FunctionList& pieces() const { return pieces_; }

 private:
  Type type_;
  std::string kind_;
  FunctionList pieces_;
};

}  // namespace fleetrhc

#endif  // FLEETRHC_PROBLEM_FLEET_FUNCTION_H_
