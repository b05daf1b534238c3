#include "fleetrhc/problem/costs.h"

#include <algorithm>

namespace fleetrhc {

namespace {
// Calls visit(i) for each vehicle of `vehicles`, or of the whole fleet when it is empty.
template <class Visit>
void ForEachVehicle(const std::vector<int>& vehicles, int fleet_size, Visit visit) {
  if (vehicles.empty()) {
    for (int i = 0; i < fleet_size; ++i) visit(i);
  } else {
    for (int i : vehicles) visit(i);
  }
}
bool Charges(const std::vector<int>& vehicles, int vehicle) {
  return vehicles.empty() || std::find(vehicles.begin(), vehicles.end(), vehicle) != vehicles.end();
}
}  // namespace

double ControlEnergyCost::Evaluate(const FleetTrajectory& t, Partials* partials) const {
  const double sigma = t.grid().step();
  double value = 0.0;
  ForEachVehicle(vehicles_, t.fleet().size(), [&](int i) {
    for (int k = 0; k < t.steps(); ++k) {
      const auto u = t.Control(i, k);
      value += u.squaredNorm();
      if (partials != nullptr) {
        for (int c = 0; c < u.size(); ++c) {
          partials->AddControl(i, k, c, 2.0 * weight_ * sigma * u(c));
        }
      }
    }
  });
  return weight_ * sigma * value;
}

bool ControlEnergyCost::AddGaussNewtonBlock(const FleetTrajectory& t, int vehicle,
                                            Eigen::Ref<Eigen::MatrixXd> block) const {
  // Exact: the Hessian of w sigma sum_k |u(k)|^2 is 2 w sigma I.
  if (Charges(vehicles_, vehicle)) block.diagonal().array() += 2.0 * weight_ * t.grid().step();
  return true;
}

int CircleTrackingCost::LastStateStep() const { return kAllSteps; }

double CircleTrackingCost::Evaluate(const FleetTrajectory& t, Partials* partials) const {
  const double sigma = t.grid().step();
  const int d = t.fleet().position_dim();
  double value = 0.0;
  ForEachVehicle(vehicles_, t.fleet().size(), [&](int i) {
    for (int k = 1; k <= t.steps(); ++k) {
      double r2 = 0.0;
      for (int a = 0; a < d; ++a) {
        const double diff = t.Position(i, k, a) - center_(a);
        r2 += diff * diff;
      }
      const double e = r2 - radius_ * radius_;
      value += e * e;
      if (partials != nullptr) {
        for (int a = 0; a < d; ++a) {
          const double diff = t.Position(i, k, a) - center_(a);
          partials->AddState(i, k, t.fleet().position_indices(i)[a],
                             weight_ * sigma * 4.0 * e * diff);
        }
      }
    }
  });
  return weight_ * sigma * value;
}

bool CircleTrackingCost::AddGaussNewtonBlock(const FleetTrajectory& t, int vehicle,
                                             Eigen::Ref<Eigen::MatrixXd> block) const {
  // w sigma sum_k e_k^2 with e_k = |p(k) - c|^2 - radius^2: 2 w sigma sum_k grad e_k grad e_k^T,
  // grad e_k = 2 (p(k) - c)^T dp(k)/du (the first k m columns; z(k) needs no later input).
  if (!Charges(vehicles_, vehicle)) return true;
  const double sigma = t.grid().step();
  const int d = t.fleet().position_dim();
  const std::vector<int>& position = t.fleet().position_indices(vehicle);
  const int m = t.fleet().input_dim(vehicle);
  Eigen::VectorXd grad(block.rows());
  for (int k = 1; k <= t.steps(); ++k) {
    const auto s = t.ControlSensitivity(vehicle, k);
    const int columns = k * m;
    grad.head(columns).setZero();
    for (int a = 0; a < d; ++a) {
      const double diff = t.Position(vehicle, k, a) - center_(a);
      grad.head(columns) += 2.0 * diff * s.row(position[a]).transpose();
    }
    block.topLeftCorner(columns, columns).selfadjointView<Eigen::Lower>().rankUpdate(
        grad.head(columns), 2.0 * weight_ * sigma);
  }
  block.triangularView<Eigen::StrictlyUpper>() = block.transpose();
  return true;
}

double ArrivalTimeCost::Evaluate(const FleetTrajectory& t, Partials* /*partials*/) const {
  const double e = t.grid().horizon() - target_;
  return weight_ * e * e;
}

bool ArrivalTimeCost::AddGaussNewtonBlock(const FleetTrajectory& /*t*/, int /*vehicle*/,
                                          Eigen::Ref<Eigen::MatrixXd> /*block*/) const {
  return true;  // constant in the controls at a fixed horizon
}

int SumCost::LastStateStep() const {
  int last = 0;
  for (const auto& term : terms_) last = std::max(last, term->LastStateStep());
  return last;
}

double SumCost::Evaluate(const FleetTrajectory& t, Partials* partials) const {
  double value = 0.0;
  for (const auto& term : terms_) value += term->Evaluate(t, partials);
  return value;
}

bool SumCost::AddGaussNewtonBlock(const FleetTrajectory& t, int vehicle,
                                  Eigen::Ref<Eigen::MatrixXd> block) const {
  for (const auto& term : terms_) {
    if (!term->AddGaussNewtonBlock(t, vehicle, block)) return false;
  }
  return true;
}

std::unique_ptr<FleetFunction> MakeFuelCost(const std::vector<int>& vehicles) {
  return std::make_unique<ControlEnergyCost>(1.0, vehicles);
}

std::unique_ptr<FleetFunction> MakeArrivalCost(double weight, double target_time,
                                               const std::vector<int>& vehicles) {
  FunctionList terms;
  terms.push_back(std::make_unique<ControlEnergyCost>(1.0, vehicles));
  terms.push_back(std::make_unique<ArrivalTimeCost>(weight, target_time));
  return std::make_unique<SumCost>(std::move(terms));
}

std::unique_ptr<FleetFunction> MakeJoinHoldingCost(double weight, const Eigen::VectorXd& center,
                                                   double radius,
                                                   const std::vector<int>& vehicles) {
  FunctionList terms;
  terms.push_back(std::make_unique<ControlEnergyCost>(1.0, vehicles));
  terms.push_back(std::make_unique<CircleTrackingCost>(weight, center, radius, vehicles));
  return std::make_unique<SumCost>(std::move(terms));
}

std::unique_ptr<FleetFunction> MakeFormationCost(int position_dim, double radius,
                                                 const std::vector<int>& vehicles) {
  FunctionList terms;  // (55): 1/2 sum_i int (|u_i|^2 + (|p_i|^2 - r_hat^2)^2)
  terms.push_back(std::make_unique<ControlEnergyCost>(0.5, vehicles));
  terms.push_back(std::make_unique<CircleTrackingCost>(0.5, Eigen::VectorXd::Zero(position_dim),
                                                       radius, vehicles));
  return std::make_unique<SumCost>(std::move(terms));
}

}  // namespace fleetrhc
