// The built-in vehicle models. Each has a plain parameter struct with SI units and a
// Validate() that names the offending field; constructors throw std::invalid_argument with
// that message when the parameters are invalid.
#ifndef FLEETRHC_MODELS_BUILTIN_MODELS_H_
#define FLEETRHC_MODELS_BUILTIN_MODELS_H_

#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "fleetrhc/models/autodiff_model.h"

namespace fleetrhc {

// ---------------------------------------------------------------------------------------
// The paper's drone (46)-(48): x = (px, py, v, theta), u = (a, delta),
// h = (v cos theta, v sin theta, a, delta). State bound: speed v in [v_min, v_max].
struct UnicycleParams {
  double v_min = 13.0;          // m/s, lower speed bound (53)-(54)
  double v_max = 16.0;          // m/s, upper speed bound
  double accel_max = 0.5;       // m/s^2, |a| <= accel_max
  double yaw_rate_max = 0.5235987755982988;  // rad/s, |delta| <= yaw_rate_max (30 deg/s)
  // m/s: the known, uniform velocity of the air (wind) added to the ground velocity.
  Eigen::Vector2d ambient = Eigen::Vector2d::Zero();
  bool Validate(std::string* error) const;
};

class UnicycleModel : public AutoDiffModel<UnicycleModel, 4, 2> {
 public:
  explicit UnicycleModel(const UnicycleParams& params = {});
  const UnicycleParams& params() const { return params_; }

  std::string Name() const override { return "unicycle"; }
  std::vector<std::string> StateNames() const override { return {"px", "py", "v", "theta"}; }
  std::vector<std::string> InputNames() const override { return {"a", "delta"}; }
  std::vector<int> PositionIndices() const override { return {0, 1}; }
  const Eigen::VectorXd& InputLower() const override { return lower_; }
  const Eigen::VectorXd& InputUpper() const override { return upper_; }
  std::vector<StateBound> StateBounds() const override;
  double EvaluateStateBound(int index, const ConstVectorRef& x, double* grad) const override;
  bool EncloseStateBound(int index, const Interval* x, Interval* value,
                         Interval* grad) const override;
  std::vector<std::pair<int, int>> StateJacobianPattern() const override;
  void SampleState(const Eigen::VectorXd& position, const std::function<double()>& uniform,
                   VectorRef x) const override;
  bool SpeedRange(double* lower, double* upper) const override;
  bool StateWithVelocity(const Eigen::VectorXd& position, const Eigen::VectorXd& velocity,
                         VectorRef x) const override;

  template <typename T>
  void EvaluateDynamics(const Eigen::Matrix<T, 4, 1>& x, const Eigen::Matrix<T, 2, 1>& u,
                        Eigen::Matrix<T, 4, 1>& xdot) const {
    using std::cos;
    using std::sin;
    xdot(0) = x(2) * cos(x(3)) + params_.ambient(0);
    xdot(1) = x(2) * sin(x(3)) + params_.ambient(1);
    xdot(2) = u(0);
    xdot(3) = u(1);
  }
  // Hand-written fast path (the model is simple enough that it pays).
  void Jacobians(const ConstVectorRef& x, const ConstVectorRef& u, MatrixRef dfdx,
                 MatrixRef dfdu) const override;

 private:
  UnicycleParams params_;
  Eigen::VectorXd lower_, upper_;
};

// ---------------------------------------------------------------------------------------
// Double integrator in D = 2 or 3 dimensions: x = (p, v), u = acceleration,
// h = (v, u). State bound: squared speed |v|^2 in [v_min^2, v_max^2] (squared so that it is
// smooth at v = 0).
struct DoubleIntegratorParams {
  double v_min = 0.0;       // m/s, lower speed bound (0 = none)
  double v_max = 10.0;      // m/s, upper speed bound
  double accel_max = 1.0;   // m/s^2, per component |u_i| <= accel_max
  bool Validate(std::string* error) const;
};

template <int D>
class DoubleIntegratorModel : public AutoDiffModel<DoubleIntegratorModel<D>, 2 * D, D> {
  static_assert(D == 2 || D == 3, "double integrator is 2-D or 3-D");

 public:
  explicit DoubleIntegratorModel(const DoubleIntegratorParams& params = {});
  const DoubleIntegratorParams& params() const { return params_; }

  std::string Name() const override { return D == 2 ? "double_integrator_2d" : "double_integrator_3d"; }
  std::vector<std::string> StateNames() const override;
  std::vector<std::string> InputNames() const override;
  std::vector<int> PositionIndices() const override;
  const Eigen::VectorXd& InputLower() const override { return lower_; }
  const Eigen::VectorXd& InputUpper() const override { return upper_; }
  std::vector<StateBound> StateBounds() const override;
  double EvaluateStateBound(int index, const ConstVectorRef& x, double* grad) const override;
  bool EncloseStateBound(int index, const Interval* x, Interval* value,
                         Interval* grad) const override;
  std::vector<std::pair<int, int>> StateJacobianPattern() const override;
  void SampleState(const Eigen::VectorXd& position, const std::function<double()>& uniform,
                   VectorRef x) const override;
  bool SpeedRange(double* lower, double* upper) const override;
  bool StateWithVelocity(const Eigen::VectorXd& position, const Eigen::VectorXd& velocity,
                         VectorRef x) const override;

  template <typename T>
  void EvaluateDynamics(const Eigen::Matrix<T, 2 * D, 1>& x, const Eigen::Matrix<T, D, 1>& u,
                        Eigen::Matrix<T, 2 * D, 1>& xdot) const {
    xdot.template head<D>() = x.template tail<D>();
    xdot.template tail<D>() = u;
  }

 private:
  DoubleIntegratorParams params_;
  Eigen::VectorXd lower_, upper_;
};
using DoubleIntegrator2dModel = DoubleIntegratorModel<2>;
using DoubleIntegrator3dModel = DoubleIntegratorModel<3>;

// ---------------------------------------------------------------------------------------
// Kinematic bicycle (cars, tugs), rear-axle reference: x = (px, py, theta, v),
// u = (a, steer), h = (v cos theta, v sin theta, v tan(steer) / wheelbase, a).
// State bound: speed v in [v_min, v_max] (v_min < 0 allows reversing).
struct KinematicBicycleParams {
  double wheelbase = 2.5;   // m, distance between axles
  double v_min = 0.0;       // m/s
  double v_max = 10.0;      // m/s
  double accel_max = 1.0;   // m/s^2, |a| <= accel_max
  double steer_max = 0.5;   // rad, |steer| <= steer_max, must be < pi/2
  // m/s: a known, uniform drift of the ground or water (a current, for a vessel).
  Eigen::Vector2d ambient = Eigen::Vector2d::Zero();
  bool Validate(std::string* error) const;
};

class KinematicBicycleModel : public AutoDiffModel<KinematicBicycleModel, 4, 2> {
 public:
  explicit KinematicBicycleModel(const KinematicBicycleParams& params = {});
  const KinematicBicycleParams& params() const { return params_; }

  std::string Name() const override { return "kinematic_bicycle"; }
  std::vector<std::string> StateNames() const override { return {"px", "py", "theta", "v"}; }
  std::vector<std::string> InputNames() const override { return {"a", "steer"}; }
  std::vector<int> PositionIndices() const override { return {0, 1}; }
  const Eigen::VectorXd& InputLower() const override { return lower_; }
  const Eigen::VectorXd& InputUpper() const override { return upper_; }
  std::vector<StateBound> StateBounds() const override;
  double EvaluateStateBound(int index, const ConstVectorRef& x, double* grad) const override;
  bool EncloseStateBound(int index, const Interval* x, Interval* value,
                         Interval* grad) const override;
  std::vector<std::pair<int, int>> StateJacobianPattern() const override;
  void SampleState(const Eigen::VectorXd& position, const std::function<double()>& uniform,
                   VectorRef x) const override;
  bool SpeedRange(double* lower, double* upper) const override;
  bool StateWithVelocity(const Eigen::VectorXd& position, const Eigen::VectorXd& velocity,
                         VectorRef x) const override;

  template <typename T>
  void EvaluateDynamics(const Eigen::Matrix<T, 4, 1>& x, const Eigen::Matrix<T, 2, 1>& u,
                        Eigen::Matrix<T, 4, 1>& xdot) const {
    using std::cos;
    using std::sin;
    using std::tan;
    xdot(0) = x(3) * cos(x(2)) + params_.ambient(0);
    xdot(1) = x(3) * sin(x(2)) + params_.ambient(1);
    xdot(2) = x(3) * tan(u(1)) / params_.wheelbase;
    xdot(3) = u(0);
  }

 private:
  KinematicBicycleParams params_;
  Eigen::VectorXd lower_, upper_;
};

// ---------------------------------------------------------------------------------------
// 3-D fixed-wing with an autopilot holding attitude: x = (px, py, pz, v, psi),
// u = (a, yaw_rate, climb_rate), h = (v cos psi, v sin psi, climb_rate, a, yaw_rate), with v
// the horizontal speed. State bounds: speed v in [v_min, v_max]; altitude pz in
// [altitude_min, altitude_max] when either is finite.
struct FixedWingParams {
  double v_min = 13.0;            // m/s
  double v_max = 16.0;            // m/s
  double accel_max = 0.5;         // m/s^2
  double yaw_rate_max = 0.5235987755982988;  // rad/s
  double climb_rate_max = 2.0;    // m/s, |climb_rate| <= climb_rate_max
  double altitude_min = -std::numeric_limits<double>::infinity();  // m
  double altitude_max = std::numeric_limits<double>::infinity();   // m
  // m/s: the known, uniform wind added to the ground velocity.
  Eigen::Vector3d ambient = Eigen::Vector3d::Zero();
  bool Validate(std::string* error) const;
};

class FixedWingModel : public AutoDiffModel<FixedWingModel, 5, 3> {
 public:
  explicit FixedWingModel(const FixedWingParams& params = {});
  const FixedWingParams& params() const { return params_; }

  std::string Name() const override { return "fixed_wing"; }
  std::vector<std::string> StateNames() const override { return {"px", "py", "pz", "v", "psi"}; }
  std::vector<std::string> InputNames() const override { return {"a", "yaw_rate", "climb_rate"}; }
  std::vector<int> PositionIndices() const override { return {0, 1, 2}; }
  const Eigen::VectorXd& InputLower() const override { return lower_; }
  const Eigen::VectorXd& InputUpper() const override { return upper_; }
  std::vector<StateBound> StateBounds() const override;
  double EvaluateStateBound(int index, const ConstVectorRef& x, double* grad) const override;
  bool EncloseStateBound(int index, const Interval* x, Interval* value,
                         Interval* grad) const override;
  std::vector<std::pair<int, int>> StateJacobianPattern() const override;
  void SampleState(const Eigen::VectorXd& position, const std::function<double()>& uniform,
                   VectorRef x) const override;
  bool SpeedRange(double* lower, double* upper) const override;
  bool StateWithVelocity(const Eigen::VectorXd& position, const Eigen::VectorXd& velocity,
                         VectorRef x) const override;

  template <typename T>
  void EvaluateDynamics(const Eigen::Matrix<T, 5, 1>& x, const Eigen::Matrix<T, 3, 1>& u,
                        Eigen::Matrix<T, 5, 1>& xdot) const {
    using std::cos;
    using std::sin;
    xdot(0) = x(3) * cos(x(4)) + params_.ambient(0);
    xdot(1) = x(3) * sin(x(4)) + params_.ambient(1);
    xdot(2) = u(2) + params_.ambient(2);
    xdot(3) = u(0);
    xdot(4) = u(1);
  }

 private:
  FixedWingParams params_;
  Eigen::VectorXd lower_, upper_;
};

// Names accepted by configs, in a stable order.
std::vector<std::string> BuiltinModelNames();

}  // namespace fleetrhc

#endif  // FLEETRHC_MODELS_BUILTIN_MODELS_H_
