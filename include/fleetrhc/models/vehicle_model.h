// The vehicle model interface: dynamics h(x, u) of (1), its Jacobians, and the bounds the
// problem must keep. Models are immutable after construction and hold no per-evaluation
// state, so one model object may be shared by every thread.
#ifndef FLEETRHC_MODELS_VEHICLE_MODEL_H_
#define FLEETRHC_MODELS_VEHICLE_MODEL_H_

#include <functional>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "fleetrhc/models/interval.h"

namespace fleetrhc {

using VectorRef = Eigen::Ref<Eigen::VectorXd>;
using ConstVectorRef = Eigen::Ref<const Eigen::VectorXd>;
using MatrixRef = Eigen::Ref<Eigen::MatrixXd>;

// A scalar function s(x) of the state that must stay in [lower, upper] (e.g. the speed
// bounds (53)-(54) and the speed range of S (50)). Infinite bounds are allowed.
struct StateBound {
  std::string name;  // e.g. "speed"; used in messages and reports
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
};

class VehicleModel {
 public:
  virtual ~VehicleModel() = default;

  // Short identifier used in configs ("unicycle", "double_integrator_2d", ...).
  virtual std::string Name() const = 0;
  // Names of the state and input entries, in order (e.g. {"px","py","v","theta"}).
  virtual std::vector<std::string> StateNames() const = 0;
  virtual std::vector<std::string> InputNames() const = 0;

  // n and m of (1).
  virtual int StateDim() const = 0;
  virtual int InputDim() const = 0;
  // Indices of the state entries that are the Cartesian position x_P (49); d = 2 or 3.
  virtual std::vector<int> PositionIndices() const = 0;
  int PositionDim() const { return static_cast<int>(PositionIndices().size()); }

  // Per-component box on the input: lower <= u <= upper (the paper's ||u||_inf <= alpha).
  virtual const Eigen::VectorXd& InputLower() const = 0;
  virtual const Eigen::VectorXd& InputUpper() const = 0;

  // Scalar state functions the problem must keep within bounds, and their evaluation.
  virtual std::vector<StateBound> StateBounds() const { return {}; }
  // Value of state-bound function `index` at x; if grad is non-null, writes ds/dx (size n).
  virtual double EvaluateStateBound(int index, const ConstVectorRef& x, double* grad) const;

  // xdot = h(x, u).
  virtual void Dynamics(const ConstVectorRef& x, const ConstVectorRef& u,
                        VectorRef xdot) const = 0;
  // dfdx = dh/dx (n x n), dfdu = dh/du (n x m); exact. Must not allocate.
  virtual void Jacobians(const ConstVectorRef& x, const ConstVectorRef& u, MatrixRef dfdx,
                         MatrixRef dfdu) const = 0;

  // A state at `position` (size d) whose other entries are drawn with `uniform` (values in
  // [0, 1)): every state bound uniform within its range, angles uniform in [-pi, pi). The
  // samplers of I(r) (25) use it. Default: throws std::logic_error (a model must opt in).
  virtual void SampleState(const Eigen::VectorXd& position, const std::function<double()>& uniform,
                           VectorRef x) const;

  // The speeds relative to the ambient air or water the model can hold (its speed bounds), and
  // a state at `position` (d entries) moving with `velocity` (d entries, relative to the
  // ambient medium; its speed within SpeedRange), every rate at rest. The psi search builds
  // its structured worst cases with them (head-on, crossing and converging encounters at the
  // speed bounds); a model that cannot say returns false and is searched by the other stages
  // only. Defaults: false.
  virtual bool SpeedRange(double* lower, double* upper) const;
  virtual bool StateWithVelocity(const Eigen::VectorXd& position, const Eigen::VectorXd& velocity,
                                 VectorRef x) const;

  // Entries (row, col) of dh/dx that can be nonzero anywhere; the rollout propagates
  // sensitivities through these only. Default: dense.
  virtual std::vector<std::pair<int, int>> StateJacobianPattern() const;

  // Enclosures over a box (interval.h), the ground of every proven upper bound on phi3: for
  // every x in the box x[0..n) and u in the box u[0..m), h(x, u) lies in xdot[0..n) and, when
  // dfdx is non-null, dh/dx in dfdx and dh/du in dfdu (row-major n x n and n x m; both or
  // neither). False when the model cannot enclose its dynamics: bounds that need them are
  // then not proven. Default: false (AutoDiffModel provides them from the templated dynamics).
  virtual bool EncloseDynamics(const Interval* x, const Interval* u, Interval* xdot,
                               Interval* dfdx, Interval* dfdu) const;
  // Encloses state-bound function `index` over the box x: its value, and ds/dx in grad[0..n)
  // when grad is non-null. False when the model cannot (the bound is then dropped from
  // relaxations, which stay valid but looser). Default: false.
  virtual bool EncloseStateBound(int index, const Interval* x, Interval* value,
                                 Interval* grad) const;
};

}  // namespace fleetrhc

#endif  // FLEETRHC_MODELS_VEHICLE_MODEL_H_
