#include "fleetrhc/discretization/time_grid.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace fleetrhc {

namespace {
std::string Num(double v) {
  std::ostringstream out;
  out.precision(12);
  out << v;
  return out.str();
}
}  // namespace

std::string ToString(Integrator integrator) {
  return integrator == Integrator::kRk4 ? "rk4" : "euler";
}

bool FromString(const std::string& name, Integrator* integrator) {
  if (name == "euler") {
    *integrator = Integrator::kEuler;
  } else if (name == "rk4") {
    *integrator = Integrator::kRk4;
  } else {
    return false;
  }
  return true;
}

bool TimeGrid::Create(double horizon, int steps, double sample_time, TimeGrid* grid,
                      std::string* error) {
  auto fail = [&](const std::string& message) {
    if (error != nullptr) *error = message;
    return false;
  };
  if (!std::isfinite(horizon) || horizon <= 0.0) {
    return fail("horizon = " + Num(horizon) + ": expected a finite time > 0 s");
  }
  if (steps < 1) return fail("steps = " + std::to_string(steps) + ": expected an integer >= 1");
  if (!std::isfinite(sample_time) || sample_time <= 0.0) {
    return fail("sample_time = " + Num(sample_time) + ": expected a finite time > 0 s");
  }
  if (sample_time > horizon * (1.0 + 1e-12)) {
    return fail("sample_time = " + Num(sample_time) + " exceeds horizon = " + Num(horizon) +
                ": expected Delta <= T");
  }
  const double step = horizon / steps;
  const double ratio = sample_time / step;
  const double rounded = std::round(ratio);
  if (rounded < 1.0 || std::abs(ratio - rounded) > 1e-9 * std::max(1.0, ratio)) {
    return fail("sample_time = " + Num(sample_time) + " is not a multiple of the step sigma = T/N = " +
                Num(step) + " s (Delta/sigma = " + Num(ratio) +
                "): expected Delta/sigma to be a positive integer");
  }
  grid->horizon_ = horizon;
  grid->steps_ = steps;
  grid->step_ = step;
  grid->sample_time_ = sample_time;
  grid->sample_steps_ = static_cast<int>(rounded);
  return true;
}

TimeGrid::TimeGrid(double horizon, int steps, double sample_time) {
  std::string error;
  if (!Create(horizon, steps, sample_time, this, &error)) throw std::invalid_argument(error);
}

}  // namespace fleetrhc
