// IpoptOptions::Validate, shared by the IPOPT backend and its stand-in for builds without
// IPOPT (ipopt_unavailable.cc).
#include <cmath>
#include <sstream>
#include <string>

#include "fleetrhc/optimization/ipopt_backend.h"

namespace fleetrhc {

bool IpoptOptions::Validate(std::string* error) const {
  std::ostringstream out;
  if (!(tolerance > 0.0 && std::isfinite(tolerance))) {
    out << "IpoptOptions.tolerance = " << tolerance << "; expected a finite value > 0";
  } else if (!(constraint_tolerance > 0.0 && std::isfinite(constraint_tolerance))) {
    out << "IpoptOptions.constraint_tolerance = " << constraint_tolerance
        << "; expected a finite value > 0";
  } else if (max_iterations < 0) {
    out << "IpoptOptions.max_iterations = " << max_iterations << "; expected >= 0";
  } else if (!(max_cpu_time_s > 0.0 && std::isfinite(max_cpu_time_s))) {
    out << "IpoptOptions.max_cpu_time_s = " << max_cpu_time_s
        << "; expected a finite value > 0 (seconds)";
  } else if (print_level < 0 || print_level > 12) {
    out << "IpoptOptions.print_level = " << print_level << "; expected 0..12";
  } else {
    return true;
  }
  if (error != nullptr) *error = out.str();
  return false;
}

}  // namespace fleetrhc
