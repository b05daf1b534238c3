// The fleet's min-max problem, one description for phi3 (45) and OCP 2.1 (14)-(18):
//
//   kCost:           min_u  s f^0(zeta, u)
//                    s.t.   rho_min^2 - d^2_ij(k) <= 0 over [0, Delta]     (16)
//                           r^2 - d^2_ij(N_Delta) <= 0                     (17)
//                           x_i(N_Delta) in S                              (18)
//                           state bounds (53)-(54) at k = 1..N, [(22)/(38)] (15)
//   kMaxSeparation:  min_u  max_{ij,k} -d^2_ij(k)  s.t. (17), (18), (15)   (phi3's (45))
//
// Both are built from one function list (BuildProblemFunctions) and a variable map: the
// controls of the `commanded` vehicles are the solver's variables; every other vehicle is an
// obstacle whose controls are fixed (its predicted motion), and only the functions that
// involve at least one commanded vehicle are kept. phi3 (42) is kMaxSeparation with every
// vehicle commanded (Phi3Problem); the controller's problems are OcpProblem.
//
// FleetMinimax is immutable once built and may be shared by any number of threads. What an
// evaluation needs (the initial state, the obstacles' controls, rollouts, the reachability
// filter's kept pieces, scalings) lives in a FleetMinimaxWorkspace, one per thread or solve,
// made by CreateWorkspace(): the workspace is the MinimaxProblem a solver sees.
#ifndef FLEETRHC_SAFETY_FLEET_MINIMAX_H_
#define FLEETRHC_SAFETY_FLEET_MINIMAX_H_

#include <memory>
#include <string>
#include <vector>

#include "fleetrhc/discretization/interval_rollout.h"
#include "fleetrhc/discretization/rollout.h"
#include "fleetrhc/optimization/minimax_problem.h"
#include "fleetrhc/problem/fleet_problem.h"

namespace fleetrhc {

enum class OcpObjective { kCost, kMaxSeparation };

class FleetMinimaxWorkspace;

class FleetMinimax : public std::enable_shared_from_this<FleetMinimax> {
 public:
  // `fleet` must outlive the problem and its workspaces. `commanded`: fleet indices,
  // ascending, at least one. `margin` (m, >= 0) tightens (16) and (17) in the solver's
  // constraints to rho_min + margin and r + margin (Check() keeps the nominal values): room
  // for what the model does not see. The cost (kCost) charges the commanded vehicles only.
  static std::shared_ptr<const FleetMinimax> Create(const Fleet& fleet, const TimeGrid& grid,
                                                    const ProblemSpec& spec,
                                                    std::vector<int> commanded,
                                                    OcpObjective objective,
                                                    double margin = 0.0);
  // Every vehicle of `fleet`, ascending.
  static std::vector<int> EveryVehicle(const Fleet& fleet);

  // A new evaluation state for this problem (it keeps the problem alive), with the
  // reachability filter on or off (FleetMinimaxWorkspace::SetPairFilter; phi3's Phi3Problem
  // keeps it off, the controller's OcpProblem on).
  std::unique_ptr<FleetMinimaxWorkspace> CreateWorkspace(bool pair_filter) const;

  const Fleet& fleet() const { return *fleet_; }
  const TimeGrid& grid() const { return grid_; }
  const ProblemSpec& spec() const { return spec_; }
  const ProblemFunctions& functions() const { return functions_; }
  const std::vector<int>& commanded() const { return commanded_; }
  OcpObjective objective() const { return objective_; }
  int NumVariables() const { return num_variables_; }
  int NumPairs() const { return num_pairs_; }  // pairs with at least one commanded vehicle
  // kCost with a cost that has a Gauss-Newton model (every cost of problem/costs.h).
  bool HasObjectiveMetric() const { return has_metric_; }

 private:
  friend class FleetMinimaxWorkspace;
  FleetMinimax(const Fleet& fleet, const TimeGrid& grid, const ProblemSpec& spec,
               std::vector<int> commanded, OcpObjective objective, double margin);

  // value = scale * f + offset, or the constant `offset` when f is null; `cost` terms are
  // multiplied by the workspace's cost scale as well.
  struct Term {
    const FleetFunction* f = nullptr;
    double scale = 1.0, offset = 0.0;
    bool cost = false;
    GradientSupport support;       // of f over the full stacked controls
    std::vector<int> kept;         // positions in the support's values that are variables
    std::vector<int> indices;      // their variable indices, ascending
    // For the reachability filter: the pair of a separation piece or (17) (i < j; -1 for any
    // other function), the grid points it reads, and its threshold on d^2 (constraints).
    enum class Role { kOther, kSeparation, kTerminal } role = Role::kOther;
    int pair_i = -1, pair_j = -1, first_step = 0, last_step = 0;
    double threshold2 = 0.0;
  };
  Term MakeTerm(const FleetFunction* f, double scale, double offset, bool cost) const;
  bool Involves(const FleetFunction& f) const;

  const Fleet* fleet_;
  TimeGrid grid_;
  ProblemSpec spec_;
  std::vector<int> commanded_;
  std::vector<bool> is_commanded_;
  OcpObjective objective_;
  ProblemFunctions functions_;
  FunctionList tightened_terminal_;  // (17) at r + margin, when margin > 0
  std::unique_ptr<FleetFunction> cost_;
  std::vector<Term> objective_terms_, constraint_terms_;  // every function that involves x
  std::vector<int> variable_of_;  // full stacked index -> variable index, or -1
  int num_variables_ = 0, num_pairs_ = 0;
  bool has_metric_ = false;
};

// One thread's evaluation of a FleetMinimax: the MinimaxProblem a solver works on.
class FleetMinimaxWorkspace : public MinimaxProblem {
 public:
  // `pair_filter`: whether the reachability filter (SetPairFilter) starts on. `problem` must
  // not be null (std::invalid_argument).
  FleetMinimaxWorkspace(std::shared_ptr<const FleetMinimax> problem, bool pair_filter);

  const FleetMinimax& problem() const { return *problem_; }
  const Fleet& fleet() const { return problem_->fleet(); }
  const TimeGrid& grid() const { return problem_->grid(); }
  const ProblemSpec& spec() const { return problem_->spec(); }
  const std::vector<int>& commanded() const { return problem_->commanded(); }
  OcpObjective objective() const { return problem_->objective(); }
  int NumPairs() const { return problem_->NumPairs(); }

  // The measured states of every vehicle (stacked, fleet.h).
  void SetInitialState(const Eigen::VectorXd& zeta);
  const Eigen::VectorXd& initial_state() const { return zeta_; }
  // Full stacked controls over the horizon; the obstacles' entries are their predicted
  // inputs (the commanded vehicles' entries are ignored).
  void SetObstacleControls(const Eigen::VectorXd& controls);
  void SetCostScale(double scale) { cost_scale_ = scale; }

  // The solver's variables are x = u_commanded / d (entrywise), d > 0: a diagonal change of
  // variables that conditions the first-order Polak-He step (default d = 1).
  void SetVariableScaling(const Eigen::VectorXd& scaling);
  // A scaling that evens out how far each input moves the positions over the horizon, at
  // full controls `controls` (from the current initial state).
  Eigen::VectorXd LeverageScaling(const Eigen::VectorXd& controls);

  // Replaces the box on x of the next solves, e.g. with lower = upper on controls that must
  // stay as they are (a repair of late controls that keeps an evasive manoeuvre); the empty
  // call restores the input box.
  void SetControlBox(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper);
  void ResetControlBox() { box_lower_.resize(0); box_upper_.resize(0); }

  // x (scaled commanded controls) <-> full stacked controls (obstacles' entries from
  // SetObstacleControls).
  Eigen::VectorXd Expand(const Eigen::VectorXd& x) const;
  Eigen::VectorXd Restrict(const Eigen::VectorXd& controls) const;

  // f^0 of the commanded vehicles at full controls (unscaled; 0 without a cost).
  double Cost(const Eigen::VectorXd& controls);
  // Every constraint of kCost ((15)-(18), (16) included) at full controls: the violated ones
  // (g > tolerance), independently of any solver's bookkeeping. Empty when feasible.
  std::vector<Violation> Check(const Eigen::VectorXd& controls, double tolerance);
  // min over the kept pairs of the separation over [0, Delta] (by the separation in force),
  // m, and over the kept pairs of the distance at Delta, m (+inf without pairs).
  struct Separations {
    double min_distance = 0.0, terminal_distance = 0.0;
  };
  Separations SeparationsOf(const Eigen::VectorXd& controls);

  // d phi / d zeta at the solution x of kMaxSeparation, by the envelope theorem (phi3 is the
  // optimal value of a problem parametrised by zeta): with the solution's multipliers
  // (objective ones summing to 1, indexed like this workspace's pieces), sum_j mu_j grad
  // d^2_j - sum_k lambda_k grad g_k over every initial state (stacked). Exact where phi3 is
  // differentiable; where it is not (ties, degenerate multipliers) a descent heuristic.
  // Empty when the objective multipliers carry no weight.
  Eigen::VectorXd InitialStateGradient(const Eigen::VectorXd& x,
                                       const Eigen::VectorXd& objective_multipliers,
                                       const Eigen::VectorXd& constraint_multipliers);

  // The reachability filter. Over every control in the input box (the obstacles at their
  // predicted controls), IntervalRollout encloses each vehicle's positions at every grid
  // point of [0, Delta]. A pair's (16) piece at step k is left out of the solver's problem
  // when the two enclosures (of steps k and k + 1 for a segment piece) are farther apart
  // than rho_min + margin, and its (17) when they are farther apart than r + margin at
  // Delta: such a constraint holds at every point of the box, so the problem the solvers
  // see has the same feasible set and the same solutions, and its size grows with the pairs
  // that can meet within the horizon, not with N_v^2. For kMaxSeparation a piece is left
  // out when its enclosures' least distance exceeds the greatest distance of another
  // piece: it can never be the minimum. Recomputed by SetInitialState and
  // SetObstacleControls; a vehicle whose model cannot enclose its dynamics keeps every
  // piece. Check(), Cost() and SeparationsOf() always use every function.
  void SetPairFilter(bool enabled);
  bool pair_filter() const { return filter_enabled_; }
  struct FilterStats {
    int separation_total = 0, separation_kept = 0;  // (16) pieces (kMaxSeparation: objective)
    int terminal_total = 0, terminal_kept = 0;      // (17)
  };
  const FilterStats& filter_stats() const { return filter_stats_; }
  // Whether the solver's problem has pair (i, j)'s separation piece of step k (a grid point,
  // or the segment of step k under the continuous separation), and its (17).
  bool SeparationKept(int i, int j, int k) const;
  bool TerminalKept(int i, int j) const;

  int NumVariables() const override { return problem_->num_variables_; }
  int NumObjectives() const override { return static_cast<int>(objectives_.size()); }
  int NumConstraints() const override { return static_cast<int>(constraints_.size()); }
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
  // kCost with a Gauss-Newton model: one block per commanded vehicle, scaled like the
  // objective (cost scale, variable scaling).
  bool HasObjectiveMetric() const override { return problem_->has_metric_; }
  bool ObjectiveMetric(std::vector<MetricBlock>* blocks) override;
  std::string ObjectiveName(int j) const override;
  std::string ConstraintName(int k) const override;

 private:
  using Term = FleetMinimax::Term;
  // What a kept term's value needs, contiguous for the evaluation loop.
  struct KeptValue {
    const FleetFunction* f;
    double scale, offset;
    bool cost;
  };
  double Value(const KeptValue& term, const FleetTrajectory& t) const;
  void Gradient(const Term& term, double* values);  // on term.indices
  void DenseGradient(const Term& term, Eigen::Ref<Eigen::VectorXd> grad);
  // Encloses the positions of every vehicle (of the obstacles only, when only their
  // controls changed) and rebuilds the kept lists.
  void UpdateFilter(bool obstacles_only);
  // Least and greatest d^2 between the enclosures of term's pair over its steps.
  struct DistanceBounds {
    double least2 = 0.0, greatest2 = 0.0;
  };
  DistanceBounds BoundsOf(const Term& term) const;

  std::shared_ptr<const FleetMinimax> problem_;
  const FleetMinimax& p_;  // *problem_
  std::vector<const Term*> objectives_, constraints_;  // the pieces the filter keeps
  std::vector<KeptValue> objective_values_, constraint_values_;  // the same, for Evaluate
  double cost_scale_ = 1.0;
  Eigen::VectorXd scaling_;  // d, per variable
  bool unit_scaling_ = true;  // d = 1
  Eigen::VectorXd box_lower_, box_upper_;  // empty: the input box
  Eigen::VectorXd zeta_, full_controls_;
  FleetTrajectory values_, sensitivities_;
  std::unique_ptr<FleetTrajectory> zeta_sensitivities_;  // built on first use
  Partials partials_;
  std::vector<double> scratch_, dense_values_;
  // The filter: per vehicle its rollout enclosure, whether it holds, and its position boxes
  // (lo, hi) at k = 0..N_Delta, d entries per step.
  bool filter_enabled_ = true;
  bool every_term_kept_ = false;  // the lists hold every term (built with the filter off)
  FilterStats filter_stats_;
  std::vector<std::unique_ptr<IntervalRollout>> enclosures_;
  std::vector<bool> enclosed_;
  std::vector<std::vector<double>> box_lo_, box_hi_;
  std::vector<double> input_lo_, input_hi_;
};

}  // namespace fleetrhc

#endif  // FLEETRHC_SAFETY_FLEET_MINIMAX_H_
