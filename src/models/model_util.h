// Shared pieces of the built-in models' implementations.
#ifndef FLEETRHC_SRC_MODELS_MODEL_UTIL_H_
#define FLEETRHC_SRC_MODELS_MODEL_UTIL_H_

#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "fleetrhc/models/interval.h"

namespace fleetrhc::internal {

// Throws std::invalid_argument("<model>: <error>") unless params.Validate() passes.
template <class Params>
void RequireValid(const char* model, const Params& params) {
  std::string error;
  if (!params.Validate(&error)) throw std::invalid_argument(std::string(model) + ": " + error);
}

// A symmetric box [-bound, bound] per component.
inline Eigen::VectorXd SymmetricBox(std::initializer_list<double> bounds, double sign) {
  Eigen::VectorXd out(static_cast<Eigen::Index>(bounds.size()));
  Eigen::Index i = 0;
  for (double b : bounds) out(i++) = sign * b;
  return out;
}

// State bound that is the state entry x(index) itself: value and unit gradient.
inline double StateEntryBound(const Eigen::Ref<const Eigen::VectorXd>& x, int index,
                              double* grad) {
  if (grad != nullptr) {
    for (Eigen::Index i = 0; i < x.size(); ++i) grad[i] = 0.0;
    grad[index] = 1.0;
  }
  return x(index);
}

// Its enclosure over a box of n states.
inline bool EncloseStateEntry(const Interval* x, int n, int index, Interval* value,
                              Interval* grad) {
  *value = x[index];
  if (grad != nullptr) {
    for (int i = 0; i < n; ++i) grad[i] = Interval(0.0);
    grad[index] = Interval(1.0);
  }
  return true;
}

}  // namespace fleetrhc::internal

#endif  // FLEETRHC_SRC_MODELS_MODEL_UTIL_H_
