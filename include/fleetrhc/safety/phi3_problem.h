// phi3(r, zeta) (42) as the constrained min-max problem (45):
//
//   phi3 = - min_u max_{i<j, k} -d^2_ij(k)   s.t.  (17), (18)/(50), (53)-(54), [(38)],  u in U,
//
// with the separation pieces of the config (grid points (39) or the continuous segments).
// Values come from one rollout per point; gradients from the rollout's sensitivities, only
// for the pieces the solver asks for.
#ifndef FLEETRHC_SAFETY_PHI3_PROBLEM_H_
#define FLEETRHC_SAFETY_PHI3_PROBLEM_H_

#include <memory>
#include <vector>

#include "fleetrhc/discretization/rollout.h"
#include "fleetrhc/optimization/minimax_problem.h"
#include "fleetrhc/problem/fleet_problem.h"

namespace fleetrhc {

class Phi3Problem : public MinimaxProblem {
 public:
  // `fleet` must outlive the problem. spec.safety.r is the terminal separation in force.
  Phi3Problem(const Fleet& fleet, const TimeGrid& grid, const ProblemSpec& spec);

  // The initial states zeta (stacked) of the next solves.
  void SetInitialState(const Eigen::VectorXd& zeta);
  const Eigen::VectorXd& initial_state() const { return zeta_; }

  // Replaces the control box of the next solves, e.g. with lower = upper on controls that must
  // stay as they are (a repair of late controls that keeps an evasive manoeuvre); the empty
  // call restores the fleet's input box.
  void SetControlBox(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper);
  void ResetControlBox() { box_lower_.resize(0); box_upper_.resize(0); }

  int NumVariables() const override { return num_variables_; }
  int NumObjectives() const override { return static_cast<int>(functions_.separations.size()); }
  int NumConstraints() const override { return static_cast<int>(functions_.constraints.size()); }
  void Bounds(Eigen::VectorXd* lower, Eigen::VectorXd* upper) const override;
  bool Evaluate(const Eigen::VectorXd& x, bool with_gradients, Eigen::VectorXd* f,
                Eigen::VectorXd* g) override;
  void ObjectiveGradient(int j, Eigen::Ref<Eigen::VectorXd> grad) override;
  void ConstraintGradient(int k, Eigen::Ref<Eigen::VectorXd> grad) override;
  void ObjectiveSupport(int j, std::vector<int>* indices) const override;
  void ConstraintSupport(int k, std::vector<int>* indices) const override;
  bool HasSparseGradients() const override { return true; }
  void ObjectiveGradientOnSupport(int j, double* values) override;
  void ConstraintGradientOnSupport(int k, double* values) override;
  std::string ObjectiveName(int j) const override { return functions_.separations[j]->Name(); }
  std::string ConstraintName(int k) const override { return functions_.constraints[k]->Name(); }

  // d phi3 / d zeta at the solution x of (45), by the envelope theorem (phi3 is the optimal
  // value of a problem parametrised by zeta): with the solution's multipliers (objective
  // ones summing to 1), sum_j mu_j grad d^2_j - sum_k lambda_k grad g_k. Exact where phi3
  // is differentiable; where it is not (ties, degenerate multipliers) a descent heuristic.
  // Empty when the objective multipliers carry no weight.
  Eigen::VectorXd InitialStateGradient(const Eigen::VectorXd& x,
                                       const Eigen::VectorXd& objective_multipliers,
                                       const Eigen::VectorXd& constraint_multipliers);

  const Fleet& fleet() const { return *fleet_; }
  const TimeGrid& grid() const { return grid_; }
  const ProblemSpec& spec() const { return spec_; }
  const ProblemFunctions& functions() const { return functions_; }

 private:

  const Fleet* fleet_;
  TimeGrid grid_;
  ProblemSpec spec_;
  ProblemFunctions functions_;
  int num_variables_;
  Eigen::VectorXd zeta_;
  Eigen::VectorXd box_lower_, box_upper_;  // empty: the fleet's input box
  FleetTrajectory values_, sensitivities_;
  std::unique_ptr<FleetTrajectory> zeta_sensitivities_;  // built on first use
  Partials partials_;
  std::vector<GradientSupport> objective_support_, constraint_support_;
};

}  // namespace fleetrhc

#endif  // FLEETRHC_SAFETY_PHI3_PROBLEM_H_
