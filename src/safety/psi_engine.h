// One run of the psi search at one r: the batch evaluator every strategy shares (store
// lookups, parallel evaluation, confirmation of new worst cases, accounting), the pool of
// evaluated points the strategies start from, and the strategies themselves (one file each:
// psi_structured.cc, psi_descent.cc, psi_hooke_jeeves.cc).
#ifndef FLEETRHC_SRC_SAFETY_PSI_ENGINE_H_
#define FLEETRHC_SRC_SAFETY_PSI_ENGINE_H_

#include <chrono>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "fleetrhc/safety/initial_state_domain.h"
#include "fleetrhc/safety/initial_state_sampler.h"
#include "fleetrhc/safety/psi_search.h"

namespace fleetrhc::internal {

bool Usable(const Phi3Record& record);
double ValueOf(const Phi3Record& record);  // infinity when not usable

class PsiEngine {
 public:
  struct Request {
    Eigen::VectorXd zeta;
    const Eigen::VectorXd* warm = nullptr;  // controls to start from (owned by the caller)
    // m^2: the strategy needs phi3 only up to here (a poll or a line search compares with
    // its current point, whose value is at least the worst so far): the evaluation stops at
    // the first control keeping it (Phi3Record::partial). Never below the worst so far, so a
    // partial value is never a candidate worst case.
    double enough = std::numeric_limits<double>::infinity();
  };
  // An evaluated configuration a strategy may start from.
  struct Point {
    Eigen::VectorXd zeta;
    Phi3Record record;
    bool taken = false;  // a descent or poll already started from it
  };

  PsiEngine(PsiSearch& search, double r, EvaluationStore* store,
            const PsiProgressCallback& progress, const std::vector<Eigen::VectorXd>& seeds);

  PsiResult Run();

  // --- for the strategies ---
  PsiSearch& search() { return search_; }
  const PsiOptions& options() const { return search_.options(); }
  const InitialStateDomain& domain() const { return domain_; }
  const InitialStateSampler& sampler() const { return sampler_; }
  double r() const { return r_; }
  double phi3_r() const { return phi3_r_; }
  // The budget left; none once stop_when_refuted has seen psi(r) fall below rho_min^2.
  int remaining();
  // Evaluates a batch (truncated to the budget) under the current stage's name; the records
  // in request order. Values below the worst case so far are replaced by confirmed ones.
  // Every usable result joins the pool.
  std::vector<Phi3Record> Evaluate(std::vector<Request> requests);
  Phi3Record EvaluateOne(const Eigen::VectorXd& zeta, const Eigen::VectorXd* warm,
                         double enough = std::numeric_limits<double>::infinity());
  // A point to start from, evaluated in full (re-evaluated, warm, when it was partial).
  Phi3Record Complete(const Eigen::VectorXd& zeta, const Phi3Record& record);
  // For random vectors: the value of the pool's `rank`-th best point (infinity while the pool
  // is smaller): a vector above it cannot be among the starts the strategies take first.
  double PoolRank(int rank) const;
  void BeginStage(const std::string& name);
  // The pool of evaluated points, best first (stable: ties keep evaluation order); `taken`
  // marks those a strategy already started from.
  std::vector<Point>& pool() { return pool_; }
  void SortPool();
  // The next random vector of I(r) (every other one with its closest pair moved to r), after
  // the edge starts; false when none can be drawn.
  bool NextSample(Eigen::VectorXd* zeta);
  bool empty_domain() const { return result_.status == PsiStatus::kEmptyDomain; }
  // x + delta repaired into I(r); false when it cannot be, or lands back on x.
  bool Probe(const Eigen::VectorXd& x, const Eigen::VectorXd& delta, Eigen::VectorXd* y) const;
  PsiResult& result() { return result_; }
  void CountSubfleetEvaluations(int count);

 private:
  using Clock = std::chrono::steady_clock;
  std::vector<Phi3Record> Solve(std::vector<Request>& requests, bool confirm);
  void Keep(const Phi3Record& record);
  void Account(const Phi3Record& record);
  void Report();
  bool MoveClosestPairToR(Eigen::VectorXd* zeta) const;
  void Finish();
  void EndStage();  // adds the current stage's time

  PsiSearch& search_;
  double r_;       // the separation of I(r) the true states keep at sampling times
  double phi3_r_;  // (17)'s separation in phi3: r, or r + 2e with a disturbance bound
  EvaluationStore* store_;
  const PsiProgressCallback& progress_;
  InitialStateDomain domain_;
  InitialStateSampler sampler_;
  Clock::time_point start_;
  const std::vector<Eigen::VectorXd>& seeds_;
  uint64_t next_edge_ = 0;
  uint64_t next_sample_ = 0;
  bool sampling_stopped_ = false;
  bool have_best_ = false;
  bool refutation_proven_ = false;  // a record's upper bound is below rho_min^2
  std::map<std::string, size_t> candidate_index_;  // zeta's key -> result_.candidates
  std::vector<Point> pool_;
  int stage_ = -1;  // index into result_.stages
  Clock::time_point stage_started_;
  PsiResult result_;
};

// The strategies (each adds its stage(s) to the result).
void RunSeeds(PsiEngine& engine, const std::vector<Eigen::VectorXd>& seeds);
void RunPairStage(PsiEngine& engine);
void RunClusters(PsiEngine& engine);
// Random converging clusters, confirmed walks from the best (PsiOptions::attack_samples).
void RunAttack(PsiEngine& engine);
void RunEdgeStarts(PsiEngine& engine);
// Random vectors until `count` fleet evaluations were made in the stage (or the budget ends).
void RunScreening(PsiEngine& engine, int count);
// Descents from the pool's best untaken points until the budget is down to `reserve`.
void RunDescents(PsiEngine& engine, int reserve);
// Hooke-Jeeves until the budget ends, each from the pool's best untaken point when
// `from_pool` (random vectors once none are left), else from a random vector (the paper's
// general step).
void RunHookeJeeves(PsiEngine& engine, bool from_pool);

}  // namespace fleetrhc::internal

#endif  // FLEETRHC_SRC_SAFETY_PSI_ENGINE_H_
