// Compares analytic derivatives with central finite differences. Public so that users adding
// a model or a function can check it the way our tests do.
#ifndef FLEETRHC_TESTING_GRADIENT_CHECK_H_
#define FLEETRHC_TESTING_GRADIENT_CHECK_H_

#include <functional>
#include <string>

#include <Eigen/Core>

namespace fleetrhc {

struct GradientCheckOptions {
  // Central-difference step for entry i: relative_step * max(1, |x_i|).
  double relative_step = 1e-6;
  // Entry (r, c) passes when |analytic - numeric| <= tolerance * scale, with
  // scale = max(|analytic|, |numeric|, floor_fraction * max |analytic| over the matrix):
  // a relative error, except for entries far below the matrix's largest.
  double tolerance = 1e-6;
  double floor_fraction = 1e-3;
};

struct GradientCheckResult {
  bool ok = true;
  double max_relative_error = 0.0;
  int worst_row = -1, worst_col = -1;
  double analytic = 0.0, numeric = 0.0;  // at the worst entry
  std::string Report() const;
};

// Vector function y = f(x) (y's size fixed), analytic Jacobian J = dy/dx (rows: y).
using VectorFunction = std::function<void(const Eigen::VectorXd& x, Eigen::VectorXd* y)>;
GradientCheckResult CheckJacobian(const VectorFunction& f, const Eigen::VectorXd& x,
                                  const Eigen::MatrixXd& jacobian,
                                  const GradientCheckOptions& options = {});

// Scalar function and its analytic gradient.
using ScalarFunction = std::function<double(const Eigen::VectorXd& x)>;
GradientCheckResult CheckGradient(const ScalarFunction& f, const Eigen::VectorXd& x,
                                  const Eigen::VectorXd& gradient,
                                  const GradientCheckOptions& options = {});

// The central-difference Jacobian itself.
Eigen::MatrixXd NumericJacobian(const VectorFunction& f, const Eigen::VectorXd& x,
                                double relative_step = 1e-6);

}  // namespace fleetrhc

#endif  // FLEETRHC_TESTING_GRADIENT_CHECK_H_
