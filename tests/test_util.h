// Shared helpers for the core-layer tests: the paper's fleet and grid, the built-in models,
// seeded random states and controls, and finite-difference checks of whole rollouts.
#ifndef FLEETRHC_TESTS_TEST_UTIL_H_
#define FLEETRHC_TESTS_TEST_UTIL_H_

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <map>
#include <memory>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "fleetrhc/discretization/fleet.h"
#include "fleetrhc/discretization/rollout.h"
#include "fleetrhc/discretization/time_grid.h"
#include "fleetrhc/models/builtin_models.h"
#include "fleetrhc/problem/fleet_function.h"
#include "fleetrhc/problem/fleet_problem.h"
#include "fleetrhc/testing/gradient_check.h"

namespace fleetrhc::test {

// Sect. 5: T = Delta = 7 s, N = N_Delta = 35, sigma = 0.2 s.
inline TimeGrid PaperGrid() { return TimeGrid(7.0, 35, 7.0); }

// Sect. 5's safety problem: rho_min = 4 m, S the disk of 150 m about the origin; r and the
// separation in force as given. No cost, no holding pattern, no disturbance bound.
inline ProblemSpec PaperSafetySpec(double r, SeparationKind kind) {
  ProblemSpec spec;
  spec.safety.rho_min = 4.0;
  spec.safety.r = r;
  spec.safety.separation = kind;
  spec.safety.terminal_set.center = Eigen::Vector2d::Zero();
  spec.safety.terminal_set.radius = 150.0;
  return spec;
}

// Sect. 5: N_v = 4 drones with the default (paper) unicycle parameters.
inline Fleet MakePaperFleet(int num_vehicles = 4) {
  auto model = std::make_shared<const UnicycleModel>();
  return Fleet(std::vector<std::shared_ptr<const VehicleModel>>(num_vehicles, model));
}

// A built-in model with default parameters, by its config name.
inline std::shared_ptr<const VehicleModel> MakeBuiltinModel(const std::string& name) {
  if (name == "unicycle") return std::make_shared<const UnicycleModel>();
  if (name == "double_integrator_2d") return std::make_shared<const DoubleIntegrator2dModel>();
  if (name == "double_integrator_3d") return std::make_shared<const DoubleIntegrator3dModel>();
  if (name == "kinematic_bicycle") return std::make_shared<const KinematicBicycleModel>();
  if (name == "fixed_wing") return std::make_shared<const FixedWingModel>();
  throw std::invalid_argument("test: unknown model " + name);
}

// A unicycle with its state stored as (v, theta, py, px): the position entries are neither
// leading nor in axis order, so code that confuses a position axis with a state index fails.
class ReorderedUnicycleModel : public AutoDiffModel<ReorderedUnicycleModel, 4, 2> {
 public:
  ReorderedUnicycleModel() : lower_(-unicycle_.InputUpper()), upper_(unicycle_.InputUpper()) {}
  std::string Name() const override { return "reordered_unicycle"; }
  std::vector<std::string> StateNames() const override { return {"v", "theta", "py", "px"}; }
  std::vector<std::string> InputNames() const override { return {"a", "delta"}; }
  std::vector<int> PositionIndices() const override { return {3, 2}; }
  const Eigen::VectorXd& InputLower() const override { return lower_; }
  const Eigen::VectorXd& InputUpper() const override { return upper_; }
  std::vector<StateBound> StateBounds() const override { return unicycle_.StateBounds(); }
  double EvaluateStateBound(int index, const ConstVectorRef& x, double* grad) const override {
    if (index != 0) return VehicleModel::EvaluateStateBound(index, x, grad);
    if (grad != nullptr) {
      for (int r = 0; r < 4; ++r) grad[r] = r == 0 ? 1.0 : 0.0;
    }
    return x(0);
  }
  std::vector<std::pair<int, int>> StateJacobianPattern() const override {
    return {{2, 0}, {2, 1}, {3, 0}, {3, 1}};
  }
  template <typename T>
  void EvaluateDynamics(const Eigen::Matrix<T, 4, 1>& x, const Eigen::Matrix<T, 2, 1>& u,
                        Eigen::Matrix<T, 4, 1>& xdot) const {
    using std::cos;
    using std::sin;
    xdot(0) = u(0);
    xdot(1) = u(1);
    xdot(2) = x(0) * sin(x(1));
    xdot(3) = x(0) * cos(x(1));
  }

 private:
  UnicycleModel unicycle_;
  Eigen::VectorXd lower_, upper_;
};

// A 2-D fleet with positions at different state indices per vehicle.
inline Fleet MakeReorderedFleet() {
  return Fleet({MakeBuiltinModel("unicycle"), std::make_shared<const ReorderedUnicycleModel>(),
                MakeBuiltinModel("double_integrator_2d"),
                std::make_shared<const ReorderedUnicycleModel>()});
}

// A 2-D point mass with quadratic drag, x = (px, py, vx, vy), u = acceleration:
// dv/dt = u - c |v| v. It keeps the default (dense) StateJacobianPattern() and has diagonal
// and cross-coupled entries in dh/dx, which no built-in has.
class QuadraticDragModel : public AutoDiffModel<QuadraticDragModel, 4, 2> {
 public:
  QuadraticDragModel() : lower_(Eigen::Vector2d(-1.0, -1.0)), upper_(Eigen::Vector2d(1.0, 1.0)) {}
  std::string Name() const override { return "quadratic_drag"; }
  std::vector<std::string> StateNames() const override { return {"px", "py", "vx", "vy"}; }
  std::vector<std::string> InputNames() const override { return {"ax", "ay"}; }
  std::vector<int> PositionIndices() const override { return {0, 1}; }
  const Eigen::VectorXd& InputLower() const override { return lower_; }
  const Eigen::VectorXd& InputUpper() const override { return upper_; }
  template <typename T>
  void EvaluateDynamics(const Eigen::Matrix<T, 4, 1>& x, const Eigen::Matrix<T, 2, 1>& u,
                        Eigen::Matrix<T, 4, 1>& xdot) const {
    using std::sqrt;
    const T speed = sqrt(x(2) * x(2) + x(3) * x(3));
    xdot(0) = x(2);
    xdot(1) = x(3);
    xdot(2) = u(0) - 0.05 * speed * x(2);
    xdot(3) = u(1) - 0.05 * speed * x(3);
  }

 private:
  Eigen::VectorXd lower_, upper_;
};

inline Fleet MakeDenseFleet() {
  return Fleet({std::make_shared<const QuadraticDragModel>(), MakeBuiltinModel("unicycle"),
                std::make_shared<const QuadraticDragModel>()});
}

// Every 2-D built-in model in one fleet (a fleet shares its position dimension).
inline Fleet MakeMixed2dFleet() {
  return Fleet({MakeBuiltinModel("unicycle"), MakeBuiltinModel("double_integrator_2d"),
                MakeBuiltinModel("kinematic_bicycle")});
}

// Every 3-D built-in model in one fleet.
inline Fleet MakeMixed3dFleet() {
  return Fleet({MakeBuiltinModel("fixed_wing"), MakeBuiltinModel("double_integrator_3d")});
}

inline double Uniform(double lo, double hi, std::mt19937* rng) {
  return std::uniform_real_distribution<double>(lo, hi)(*rng);
}

// A realistic state of a built-in model: position within `position_radius` of the origin
// (per axis; altitude within 50 m), speed inside the model's speed bounds, any heading.
inline Eigen::VectorXd RandomState(const VehicleModel& model, std::mt19937* rng,
                                   double position_radius = 100.0) {
  const std::vector<std::string> names = model.StateNames();
  Eigen::VectorXd x(model.StateDim());
  double speed_lo = 0.0, speed_hi = 10.0;
  for (const StateBound& b : model.StateBounds()) {
    if (b.name == "speed") {
      speed_lo = b.lower;
      speed_hi = b.upper;
    } else if (b.name == "speed_squared") {
      speed_lo = b.lower > 0.0 ? std::sqrt(b.lower) : 0.0;  // -inf: no lower bound
      speed_hi = std::sqrt(b.upper);
    }
  }
  // Double-integrator velocity: a random direction scaled to a speed inside the bounds.
  Eigen::VectorXd velocity_direction = Eigen::VectorXd::Zero(3);
  for (int a = 0; a < 3; ++a) velocity_direction(a) = Uniform(-1.0, 1.0, rng);
  velocity_direction.normalize();
  const double di_speed = Uniform(std::max(speed_lo, 0.5), 0.9 * speed_hi, rng);
  for (int r = 0; r < model.StateDim(); ++r) {
    const std::string& name = names[r];
    if (name == "px" || name == "py") {
      x(r) = Uniform(-position_radius, position_radius, rng);
    } else if (name == "pz") {
      x(r) = Uniform(-50.0, 50.0, rng);
    } else if (name == "v") {
      x(r) = Uniform(speed_lo, speed_hi, rng);
    } else if (name == "theta" || name == "psi") {
      x(r) = Uniform(-std::numbers::pi, std::numbers::pi, rng);
    } else if (name == "vx" || name == "vy" || name == "vz") {
      x(r) = di_speed * velocity_direction(name[1] - 'x');
    } else {
      throw std::invalid_argument("test: no random rule for state " + name);
    }
  }
  return x;
}

// An input uniformly inside the model's box, scaled by `fraction` (1 = the whole box).
inline Eigen::VectorXd RandomInput(const VehicleModel& model, std::mt19937* rng,
                                   double fraction = 1.0) {
  Eigen::VectorXd u(model.InputDim());
  for (int c = 0; c < model.InputDim(); ++c) {
    u(c) = fraction * Uniform(model.InputLower()(c), model.InputUpper()(c), rng);
  }
  return u;
}

// The stacked initial state zeta of a fleet (fleet.h layout).
inline Eigen::VectorXd RandomInitialState(const Fleet& fleet, std::mt19937* rng,
                                          double position_radius = 100.0) {
  Eigen::VectorXd zeta(fleet.total_state_dim());
  for (int i = 0; i < fleet.size(); ++i) {
    zeta.segment(fleet.state_offset(i), fleet.state_dim(i)) =
        RandomState(fleet.model(i), rng, position_radius);
  }
  return zeta;
}

// Stacked controls for `steps` steps, every u_i(k) inside its box (scaled by `fraction`).
inline Eigen::VectorXd RandomControls(const Fleet& fleet, int steps, std::mt19937* rng,
                                      double fraction = 1.0) {
  Eigen::VectorXd u(fleet.total_control_dim(steps));
  for (int i = 0; i < fleet.size(); ++i) {
    const int m = fleet.input_dim(i);
    for (int k = 0; k < steps; ++k) {
      u.segment(fleet.control_offset(i, steps) + k * m, m) =
          RandomInput(fleet.model(i), rng, fraction);
    }
  }
  return u;
}

// Central-difference steps for whole rollouts, chosen where the error is smallest (the
// tolerance stays at the library default, 1e-6 relative). The step is relative_step *
// max(1, |x_i|). Controls are O(1): 1e-4 balances truncation (~h^2) against round-off
// (~eps |f| / h, large for the quartic circle-tracking cost). Initial states hold positions of
// ~100 m, so 1e-5 already moves them by 1e-3 m.
inline GradientCheckOptions ControlCheckOptions() {
  GradientCheckOptions options;
  options.relative_step = 1e-4;
  return options;
}
inline GradientCheckOptions InitialStateCheckOptions() {
  GradientCheckOptions options;
  options.relative_step = 1e-5;
  return options;
}

// f evaluated on a fresh rollout from (zeta, controls), without derivatives.
inline double EvaluateOnRollout(const FleetFunction& f, const Fleet& fleet, const TimeGrid& grid,
                                const Eigen::VectorXd& zeta, const Eigen::VectorXd& controls) {
  RolloutOptions options;
  options.control_sensitivities = false;
  FleetTrajectory trajectory(fleet, grid, options);
  trajectory.Compute(zeta, controls);
  return f.Evaluate(trajectory, nullptr);
}

// Compares EvaluateWithGradient (partials + ChainRule) with central differences of
// rollout + Evaluate in the stacked controls. Also checks that the value with gradient equals
// the value without.
inline ::testing::AssertionResult ControlGradientMatches(
    const FleetFunction& f, const Fleet& fleet, const TimeGrid& grid, const Eigen::VectorXd& zeta,
    const Eigen::VectorXd& controls, const GradientCheckOptions& options = ControlCheckOptions()) {
  FleetTrajectory trajectory(fleet, grid);
  trajectory.Compute(zeta, controls);
  Partials partials;
  Eigen::VectorXd grad(fleet.total_control_dim(grid.steps()));
  const double value = EvaluateWithGradient(f, trajectory, &partials, grad);
  const double plain = f.Evaluate(trajectory, nullptr);
  if (value != plain) {
    return ::testing::AssertionFailure()
           << f.Name() << ": value with partials " << value << " != value without " << plain;
  }
  const GradientCheckResult result = CheckGradient(
      [&](const Eigen::VectorXd& u) { return EvaluateOnRollout(f, fleet, grid, zeta, u); },
      controls, grad, options);
  if (!result.ok) return ::testing::AssertionFailure() << f.Name() << ": " << result.Report();
  return ::testing::AssertionSuccess();
}

// The same in the stacked initial state zeta, through ChainRuleInitialState.
inline ::testing::AssertionResult InitialStateGradientMatches(
    const FleetFunction& f, const Fleet& fleet, const TimeGrid& grid, const Eigen::VectorXd& zeta,
    const Eigen::VectorXd& controls,
    const GradientCheckOptions& options = InitialStateCheckOptions()) {
  RolloutOptions rollout_options;
  rollout_options.initial_state_sensitivities = true;
  FleetTrajectory trajectory(fleet, grid, rollout_options);
  trajectory.Compute(zeta, controls);
  Partials partials;
  f.Evaluate(trajectory, &partials);
  Eigen::VectorXd grad(fleet.total_state_dim());
  ChainRuleInitialState(trajectory, partials, grad);
  const GradientCheckResult result = CheckGradient(
      [&](const Eigen::VectorXd& z) { return EvaluateOnRollout(f, fleet, grid, z, controls); },
      zeta, grad, options);
  if (!result.ok) return ::testing::AssertionFailure() << f.Name() << ": " << result.Report();
  return ::testing::AssertionSuccess();
}

// Passes when `text` contains `needle` (for error messages that must name a field).
inline ::testing::AssertionResult Contains(const std::string& text, const std::string& needle) {
  if (text.find(needle) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "\"" << text << "\" does not contain \"" << needle << "\"";
}

// A unicycle state (px, py, v, theta).
inline Eigen::VectorXd UnicycleState(double px, double py, double v, double theta) {
  Eigen::VectorXd x(4);
  x << px, py, v, theta;
  return x;
}

// How many functions of each Kind() a list holds.
inline std::map<std::string, int> CountKinds(const FunctionList& functions) {
  std::map<std::string, int> counts;
  for (const auto& f : functions) ++counts[f->Kind()];
  return counts;
}

}  // namespace fleetrhc::test

#endif  // FLEETRHC_TESTS_TEST_UTIL_H_
