// Small helpers for the Validate() methods of model parameter structs.
#ifndef FLEETRHC_SRC_MODELS_PARAM_CHECKS_H_
#define FLEETRHC_SRC_MODELS_PARAM_CHECKS_H_

#include <cmath>
#include <sstream>
#include <string>

namespace fleetrhc::internal {

inline bool Fail(std::string* error, const std::string& message) {
  if (error != nullptr) *error = message;
  return false;
}

inline std::string Num(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

// value must be finite and > 0.
inline bool CheckPositive(const char* field, double value, std::string* error) {
  if (std::isfinite(value) && value > 0.0) return true;
  return Fail(error, std::string(field) + " = " + Num(value) + ": expected a finite number > 0");
}

inline bool CheckFinite(const char* field, double value, std::string* error) {
  if (std::isfinite(value)) return true;
  return Fail(error, std::string(field) + " = " + Num(value) + ": expected a finite number");
}

// lower <= upper, both finite.
inline bool CheckOrdered(const char* lower_field, double lower, const char* upper_field,
                         double upper, std::string* error) {
  if (!CheckFinite(lower_field, lower, error) || !CheckFinite(upper_field, upper, error)) {
    return false;
  }
  if (lower <= upper) return true;
  return Fail(error, std::string(lower_field) + " = " + Num(lower) + " exceeds " + upper_field +
                         " = " + Num(upper) + ": expected " + lower_field + " <= " + upper_field);
}

}  // namespace fleetrhc::internal

#endif  // FLEETRHC_SRC_MODELS_PARAM_CHECKS_H_
