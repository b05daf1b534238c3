#include "fleetrhc/testing/gradient_check.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace fleetrhc {

std::string GradientCheckResult::Report() const {
  std::ostringstream out;
  out.precision(10);
  out << (ok ? "ok" : "FAILED") << ": max relative error " << max_relative_error << " at ("
      << worst_row << ", " << worst_col << "): analytic " << analytic << ", numeric " << numeric;
  return out.str();
}

Eigen::MatrixXd NumericJacobian(const VectorFunction& f, const Eigen::VectorXd& x,
                                double relative_step) {
  Eigen::VectorXd y0;
  f(x, &y0);
  Eigen::MatrixXd jac(y0.size(), x.size());
  Eigen::VectorXd xp = x, yp, ym;
  for (Eigen::Index c = 0; c < x.size(); ++c) {
    const double h = relative_step * std::max(1.0, std::abs(x(c)));
    xp(c) = x(c) + h;
    f(xp, &yp);
    xp(c) = x(c) - h;
    f(xp, &ym);
    xp(c) = x(c);
    jac.col(c) = (yp - ym) / (2.0 * h);
  }
  return jac;
}

GradientCheckResult CheckJacobian(const VectorFunction& f, const Eigen::VectorXd& x,
                                  const Eigen::MatrixXd& jacobian,
                                  const GradientCheckOptions& options) {
  const Eigen::MatrixXd numeric = NumericJacobian(f, x, options.relative_step);
  GradientCheckResult result;
  if (numeric.rows() != jacobian.rows() || numeric.cols() != jacobian.cols()) {
    result.ok = false;
    result.max_relative_error = INFINITY;
    return result;
  }
  const double floor =
      std::max(options.floor_fraction * jacobian.cwiseAbs().maxCoeff(), 1e-300);
  for (Eigen::Index r = 0; r < jacobian.rows(); ++r) {
    for (Eigen::Index c = 0; c < jacobian.cols(); ++c) {
      const double a = jacobian(r, c), n = numeric(r, c);
      const double scale = std::max({std::abs(a), std::abs(n), floor});
      double err = std::abs(a - n) / scale;
      if (!std::isfinite(a) || !std::isfinite(n)) err = INFINITY;
      if (err > result.max_relative_error || result.worst_row < 0) {
        result.max_relative_error = err;
        result.worst_row = static_cast<int>(r);
        result.worst_col = static_cast<int>(c);
        result.analytic = a;
        result.numeric = n;
      }
    }
  }
  result.ok = result.max_relative_error <= options.tolerance;
  return result;
}

GradientCheckResult CheckGradient(const ScalarFunction& f, const Eigen::VectorXd& x,
                                  const Eigen::VectorXd& gradient,
                                  const GradientCheckOptions& options) {
  const VectorFunction vf = [&f](const Eigen::VectorXd& xv, Eigen::VectorXd* y) {
    y->resize(1);
    (*y)(0) = f(xv);
  };
  return CheckJacobian(vf, x, gradient.transpose(), options);
}

}  // namespace fleetrhc
