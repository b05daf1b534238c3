// Write the dynamics once, templated on the scalar, and get exact Jacobians by forward-mode
// automatic differentiation (Eigen's AutoDiffScalar with a fixed-size derivative vector, so
// nothing is allocated).
//
//   class MyModel : public AutoDiffModel<MyModel, 4, 2> {
//    public:
//     template <typename T>
//     void EvaluateDynamics(const Eigen::Matrix<T, 4, 1>& x, const Eigen::Matrix<T, 2, 1>& u,
//                           Eigen::Matrix<T, 4, 1>& xdot) const { ... }
//     ... the rest of VehicleModel (names, bounds) ...
//   };
//
// A model may still override Jacobians() with a hand-written fast path; the tests compare
// both against finite differences. The same templated dynamics, instantiated with Interval and
// IntervalJet (interval.h), enclose h and its Jacobians over boxes (EncloseDynamics); they may
// use + - * /, sin, cos, tan, sqrt and constants.
#ifndef FLEETRHC_MODELS_AUTODIFF_MODEL_H_
#define FLEETRHC_MODELS_AUTODIFF_MODEL_H_

#include <Eigen/Core>
#include <unsupported/Eigen/AutoDiff>

#include "fleetrhc/models/vehicle_model.h"

namespace fleetrhc {

template <class Derived, int kStateDim, int kInputDim>
class AutoDiffModel : public VehicleModel {
 public:
  static constexpr int kN = kStateDim;
  static constexpr int kM = kInputDim;

  int StateDim() const final { return kN; }
  int InputDim() const final { return kM; }

  void Dynamics(const ConstVectorRef& x, const ConstVectorRef& u,
                VectorRef xdot) const override {
    const Eigen::Matrix<double, kN, 1> xs = x;
    const Eigen::Matrix<double, kM, 1> us = u;
    Eigen::Matrix<double, kN, 1> out;
    static_cast<const Derived&>(*this).EvaluateDynamics(xs, us, out);
    xdot = out;
  }

  void Jacobians(const ConstVectorRef& x, const ConstVectorRef& u, MatrixRef dfdx,
                 MatrixRef dfdu) const override {
    AutoDiffJacobians(x, u, dfdx, dfdu);
  }

  bool EncloseDynamics(const Interval* x, const Interval* u, Interval* xdot, Interval* dfdx,
                       Interval* dfdu) const override {
    if (dfdx == nullptr) {
      Eigen::Matrix<Interval, kN, 1> xs, out;
      Eigen::Matrix<Interval, kM, 1> us;
      for (int i = 0; i < kN; ++i) xs(i) = x[i];
      for (int i = 0; i < kM; ++i) us(i) = u[i];
      static_cast<const Derived&>(*this).EvaluateDynamics(xs, us, out);
      for (int i = 0; i < kN; ++i) xdot[i] = out(i);
      return true;
    }
    using Jet = IntervalJet<kN + kM>;
    Eigen::Matrix<Jet, kN, 1> xs, out;
    Eigen::Matrix<Jet, kM, 1> us;
    for (int i = 0; i < kN; ++i) xs(i) = Jet::Variable(x[i], i);
    for (int i = 0; i < kM; ++i) us(i) = Jet::Variable(u[i], kN + i);
    static_cast<const Derived&>(*this).EvaluateDynamics(xs, us, out);
    for (int r = 0; r < kN; ++r) {
      xdot[r] = out(r).value;
      for (int c = 0; c < kN; ++c) dfdx[r * kN + c] = out(r).d[c];
      for (int c = 0; c < kM; ++c) dfdu[r * kM + c] = out(r).d[kN + c];
    }
    return true;
  }

  // The automatic-differentiation Jacobians, also available when Derived overrides
  // Jacobians() with a hand-written version (tests compare the two).
  void AutoDiffJacobians(const ConstVectorRef& x, const ConstVectorRef& u, MatrixRef dfdx,
                         MatrixRef dfdu) const {
    using Derivative = Eigen::Matrix<double, kN + kM, 1>;
    using AD = Eigen::AutoDiffScalar<Derivative>;
    Eigen::Matrix<AD, kN, 1> xa;
    Eigen::Matrix<AD, kM, 1> ua;
    for (int i = 0; i < kN; ++i) {
      xa(i) = AD(x(i), Derivative::Unit(i));
    }
    for (int i = 0; i < kM; ++i) {
      ua(i) = AD(u(i), Derivative::Unit(kN + i));
    }
    Eigen::Matrix<AD, kN, 1> out;
    static_cast<const Derived&>(*this).EvaluateDynamics(xa, ua, out);
    for (int r = 0; r < kN; ++r) {
      dfdx.row(r) = out(r).derivatives().template head<kN>().transpose();
      dfdu.row(r) = out(r).derivatives().template tail<kM>().transpose();
    }
  }
};

}  // namespace fleetrhc

#endif  // FLEETRHC_MODELS_AUTODIFF_MODEL_H_
