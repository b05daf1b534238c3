// psi(r) (43): the minimum of phi3(r, zeta) over zeta in I(r) (25), by a global search over
// initial configurations (Proposition 3.2: psi(r) >= rho_min^2 keeps the fleet collision-free
// for ever).
//
// What a result means. Every value entering psi is a verified phi3 from below (a feasible
// control proves phi3(zeta) >= value), and psi is the least of them over the configurations
// the search evaluated: an upper estimate of the true minimum over I(r) that survived the
// search's stages, not a proof that no configuration is worse. The other direction is proven:
// psi(r) <= phi3(zeta_worst) <= upper_bound(zeta_worst) (phi3_bound.h), so a worst case whose
// upper bound is below rho_min^2 *refutes* r.
//
// The worst cases sit on structured sets of measure zero (a pair exactly r apart on a
// collision course at its speed bounds, the crossing falling on a grid point; clusters
// converging on one point; vehicles on the edge of S), which random vectors and local descent
// essentially never reach. The default search (kCombined) therefore covers them first:
//   1. the pair stage: the two-vehicle problem in reduced coordinates (encounters.h), a grid
//      over speeds at their bounds, encounter angles and distances r to r + one step of
//      closure (the aliasing phase), refined by a pattern search; its worst pairs embedded
//      into the fleet (the others out of reach; at the centre and at the edge of S);
//   2. converging clusters of 3 and 4 vehicles on polygons of side r;
//   3. edge starts: a vehicle on the edge of S moving straight out;
//   4. random vectors of I(r) (half with their closest pair moved to exactly r);
//   5. descents along -d phi3/d zeta, then Hooke-Jeeves polls, from the worst points so far.
// Each stage's count and best are in the result.
//
// Determinism: the search is a sequence of batches whose contents depend only on the options
// and on earlier results, never on the thread count; the threads only share out a batch.
// Every fleet evaluation goes through an EvaluationStore first, so a restarted run replays the
// finished ones and ends identically.
#ifndef FLEETRHC_SAFETY_PSI_SEARCH_H_
#define FLEETRHC_SAFETY_PSI_SEARCH_H_

#include <algorithm>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "fleetrhc/safety/evaluation_store.h"
#include "fleetrhc/safety/phi3.h"

namespace fleetrhc {

enum class PsiMethod {
  kCombined,     // the structured stages, then screening, descents and Hooke-Jeeves (default)
  kDescent,      // screening, then descents along -d phi3/d zeta
  kHookeJeeves,  // the paper's: coordinate polls with a random general step
};
std::string ToString(PsiMethod method);  // "combined" | "descent" | "hooke-jeeves"
bool FromString(const std::string& name, PsiMethod* method);

struct PsiOptions {
  PsiMethod method = PsiMethod::kCombined;
  int samples = 5000;  // fleet phi3 evaluations per r (every stage's, confirmations aside)
  uint64_t seed = 1;   // of the random vectors of I(r)
  int threads = 0;     // 0: every hardware thread
  // Start each phi3 also from the controls of the point a move leaves (one more local solve):
  // neighbouring configurations have neighbouring optimal manoeuvres.
  bool warm_start = true;
  // A poll's probe, a line search's trial, a walk's probe or a random vector is evaluated only
  // as far as the strategy needs: it stops at the first control keeping the value it must
  // beat (Phi3Record::partial; at least the worst so far, so never a candidate worst case). A
  // value above that changes no move of the search. False: every evaluation to the end.
  bool partial_evaluations = true;
  // Hooke-Jeeves: from a vector of I(r), poll +-step*scale along every coordinate; move to the
  // best improving probe (or the combination of the improving moves), then try the pattern
  // move; halve the step when nothing improves, and take a new start once it falls below
  // min_step. Descent: step along the scaled negative gradient of phi3, kept inside I(r);
  // a descent ends when its step falls below min_step.
  double min_step = 1.0 / 32.0;
  double screen_fraction = 0.4;  // of the budget after the structured stages: random vectors
  int descents = 8;              // descents run side by side
  // kCombined: the share of the budget left after screening that goes to Hooke-Jeeves polls
  // (the rest to descents).
  double hooke_jeeves_fraction = 0.3;
  int sampler_attempts = 100000;  // rejections allowed per random vector of I(r)
  // The pair stage (kCombined): two-vehicle phi3 evaluations (not counted in `samples`; -1:
  // samples / 4 within [min(samples, 300), 1500]), and the worst distinct pairs embedded into
  // the fleet, each at the centre of S and at its edge.
  int pair_evaluations = -1;
  int PairBudget() const {
    return pair_evaluations >= 0 ? pair_evaluations
                                 : std::clamp(samples / 4, std::min(samples, 300), 1500);
  }
  int pair_cases = 8;
  // The cluster stage (kCombined): 3 to 6 vehicles converging on one point, one cluster per
  // kind of triple, quadruple, ... (PsiSearch::clusters(); sub-fleet evaluations, not counted
  // in `samples`; -1: as many as the pair stage's; with four vehicles or more a triangle gets
  // two thirds of it and each larger cluster one third), the worst distinct ones embedded. Each
  // cluster varies its side, twists, speeds and shape (where each vertex sits on the circle),
  // where in S it is and its heading. 0: none. Each
  // stage screens its probes and confirms the points it moves to (PsiSearch::SubfleetSolver).
  // Few walks, each refined deep: the converging worst cases sit in a narrow valley of twists
  // and speeds.
  int cluster_evaluations = -1;
  int cluster_cases = 2;
  int ClusterBudget() const { return cluster_evaluations >= 0 ? cluster_evaluations : PairBudget(); }
  // The attack (a stage of any method, after the clusters; 0: none, the default of a plain
  // search, certify runs it at its r*): converging clusters drawn at random rather than from a
  // grid (general triangles and polygons at S's centre: every side, twist, speed and heading of
  // its own), `attack_samples` of each kind screened (a larger cluster a quarter as many), the
  // least confirmed, then `attack_walks` confirmed pattern searches from the best of them with
  // twice as many evaluations again; each walk's end embedded into the fleet. Another way into
  // the converging valleys than the cluster stage's grid: where it goes lower, the grid missed
  // one.
  int attack_samples = 0;
  int attack_walks = 4;
  // The first `edge_starts` screened vectors (after seeds and the structured stages) each put
  // one vehicle on the boundary of S moving straight out (InitialStateSampler::EdgeSample).
  int edge_starts = 64;
  // The search minimises phi3 and so seeks out configurations where a multi-start misses the
  // best manoeuvre. Every value that would become the new worst case is therefore re-solved
  // with confirm_starts distinct starts and the upper bound (the first solution as a warm
  // start); only confirmed values drive the search. These solves do not count in `samples`.
  int confirm_starts = 32;
  // Stop at the first confirmed value below rho_min^2, or the first unresolved evaluation:
  // psi(r) is then not certified whatever the rest of the budget would find. The psi reported
  // is an upper estimate, and `refuted_early` keeps the result uncertified.
  bool stop_when_refuted = false;
  // Stop once a confirmed value's upper bound is below rho_min^2 (a proven refutation: the
  // verdict is final; psi is then an upper estimate). certify and sweep set it.
  bool stop_when_proven_refuted = false;
  // The screening multi-start (the default without the relaxation bound: the bound is run on
  // confirmations) and the confirming one (derived: confirm_starts, bound on).
  Phi3Options phi3 = ScreeningPhi3Options();
  bool Validate(std::string* error) const;

  static Phi3Options ScreeningPhi3Options() {
    Phi3Options o;
    o.prove = false;
    o.random_starts = 0;  // speed: the confirmations add them where it matters
    return o;
  }
};

struct PsiProgress {
  double r = 0.0;
  int done = 0, budget = 0, reused = 0;
  double best = 0.0;  // m^2 (infinity until a verified value exists)
  double elapsed_s = 0.0;
  std::string stage;
  int subfleet = 0;  // sub-fleet evaluations so far (the pair and cluster stages)
};
using PsiProgressCallback = std::function<void(const PsiProgress&)>;

enum class PsiStatus {
  kOk,
  kEmptyDomain,       // no vector of I(r) could be drawn
  kNoVerifiedValue,   // every phi3 evaluation failed
};
std::string ToString(PsiStatus status);

// The re-verification of a psi result's worst case by independent solvers: VerifyWorstCases.
struct PsiVerification {
  bool performed = false;
  // Every verifier solved phi3 at the final worst case and none found more than
  // (1 + tolerance) psi there.
  bool verified = false;
  int checked = 0;           // candidate configurations re-solved
  int corrected = 0;         // of which a verifier raised (our phi3 there was too low)
  double verifier_phi3 = 0;  // m^2, the verifiers' best phi3 at the final worst case
  double relative_excess = 0;  // (verifier_phi3 - psi) / psi there
  std::vector<std::string> verifiers;  // what each verifier was
  std::string message;
};

// One stage of the search: how many fleet evaluations it made and the least value it found.
struct PsiStage {
  std::string name;  // "seeds" | "pairs" | "clusters" | "attack" | "edges" | "random" | ...
  int evaluations = 0;            // fleet phi3 evaluations (counted in `samples`)
  int subfleet_evaluations = 0;   // sub-fleet ones (the pair and cluster stages)
  double best = std::numeric_limits<double>::infinity();  // m^2
  double time_s = 0.0;            // wall-clock time in the stage
};

struct PsiResult {
  PsiStatus status = PsiStatus::kNoVerifiedValue;
  std::string message;
  double r = 0.0;
  double psi = 0.0;           // m^2: the least verified phi3 found (finite when kOk)
  double psi_distance = 0.0;  // m
  bool certified = false;     // psi >= rho_min^2 (the planning problem's), nothing unresolved
  // m^2: proven psi(r) <= psi_upper_bound (the worst case's phi3 upper bound; infinity when
  // none), and refuted = psi_upper_bound < rho_min^2: no control keeps rho_min from
  // worst.zeta, so r is not a safe separation.
  double psi_upper_bound = std::numeric_limits<double>::infinity();
  bool refuted = false;
  Phi3Record worst;           // the configuration attaining psi, with its manoeuvre
  int evaluations = 0;        // fleet phi3 evaluations requested (the budget used)
  int reused = 0;             // of which found in the store (finished by an earlier run)
  int subfleet_evaluations = 0;  // sub-fleet phi3 evaluations of the pair and cluster stages
  int confirmations = 0;      // candidate worst cases re-solved with confirm_starts starts
  int corrected = 0;          // of which the wider multi-start raised by > 1e-6 relative
  int optimal = 0, local = 0, infeasible = 0, failed = 0;  // their statuses
  int partial = 0;  // of them, stopped where the search needed no more (Phi3Record::partial)
  // Failed evaluations (no feasible control found, phi3 unknown and possibly 0 (42)): psi is
  // not certified while any remain (e.g. a wind that pushes a vehicle at the edge of S out).
  int unresolved = 0;
  int restarts = 0;            // general steps (Hooke-Jeeves) / descents started
  bool refuted_early = false;  // PsiOptions::stop_when_refuted ended the search
  std::vector<std::pair<int, double>> history;  // (evaluations, best psi) at each improvement
  std::vector<PsiStage> stages;
  // The worst-case candidates: every configuration evaluated with a feasible manoeuvre (or
  // proven infeasible), once each with its best estimate of phi3, lowest first.
  std::vector<Phi3Record> candidates;
  PsiVerification verification;
  double time_s = 0.0;
};

// One phi3 evaluation of a search: at r, from zeta, started also from warm (empty: none),
// with the search's normal or its confirming (wider, bounded) multi-start.
struct Phi3Task {
  double r = 0.0;
  Eigen::VectorXd zeta, warm;
  bool confirm = false;
  // A confirmation below rho_min^2 tries to prove the refutation (a larger branch and bound);
  // off once the search holds a proven one (one suffices, and each costs seconds).
  bool refute = true;
  // m^2: the search needs phi3 only up to here (Phi3Solver::Solve's `enough`).
  double enough = std::numeric_limits<double>::infinity();
};

class PsiSearch;

// Evaluates a search's phi3 tasks elsewhere than its own thread pool (other processes: MPI
// ranks). Every task must yield the record PsiSearch::EvaluateTask gives, so that results do
// not depend on where they were computed.
class Phi3TaskRunner {
 public:
  virtual ~Phi3TaskRunner() = default;
  // Evaluates every task of search `problem` (an id the remote side knows it by); calls
  // done(i, record) on the calling thread as task i finishes, in any order.
  virtual void Run(PsiSearch& search, int problem, const std::vector<Phi3Task>& tasks,
                   const std::function<void(int, Phi3Record)>& done) = 0;
};

class PsiSearch {
 public:
  // `fleet` must outlive the search. `spec` is the problem with its disturbance bound, if
  // any (not a PlanningSpec). Throws std::invalid_argument on invalid options.
  PsiSearch(const Fleet& fleet, const TimeGrid& grid, const ProblemSpec& spec,
            const PsiOptions& options);
  ~PsiSearch();

  // psi(r). `store` (may be null: nothing is kept) is consulted before every fleet evaluation
  // and receives every finished one. `progress` is called from this thread after each batch.
  // `seeds` (configurations of I(r), e.g. worst cases found by another run) are evaluated
  // first; they count against the budget. Throws std::invalid_argument when r <= 0 or a seed
  // is not in I(r).
  PsiResult Run(double r, EvaluationStore* store, const PsiProgressCallback& progress = {},
                const std::vector<Eigen::VectorXd>& seeds = {});

  const PsiOptions& options() const { return options_; }
  const Fleet& fleet() const { return *fleet_; }
  const TimeGrid& grid() const { return grid_; }
  const ProblemSpec& spec() const { return spec_; }
  // The problem phi3 solves: spec() itself, or with a disturbance bound its PlanningSpec
  // (rho_min + 2e, S shrunk by e); certified means psi >= its rho_min^2.
  const PlanningSpec& planning() const { return planning_; }
  // (17)'s separation in phi3 for I(r): r, or r + 2e with a disturbance bound.
  double PlanningSeparation(double r) const {
    return r + (planning_.problem().safety.r - spec_.safety.r);
  }
  int threads() const { return threads_; }

  // Hands every batch's fleet evaluations to `runner` (not owned; null: this process's
  // threads). The pair stage's small two-vehicle problems always run on this process.
  void SetTaskRunner(Phi3TaskRunner* runner, int problem = 0) {
    runner_ = runner;
    problem_ = problem;
  }
  Phi3TaskRunner* task_runner() const { return runner_; }
  int task_problem() const { return problem_; }
  // One evaluation with the solvers of thread slot `thread` (0 <= thread < threads()); slots
  // may be used concurrently, one caller each.
  Phi3Record EvaluateTask(const Phi3Task& task, int thread);

  // The cluster stage's sub-fleets: for 3 .. kMaxClusterSize vehicles (as the fleet has them),
  // one member list per distinct multiset of models, in vehicle order; the fastest kinds
  // first and at most kMaxClustersPerSize of each size.
  static constexpr int kMaxClusterSize = 6;
  static constexpr int kMaxClustersPerSize = 4;
  const std::vector<std::vector<int>>& clusters() const { return clusters_; }

  // The sub-fleet of `vehicles` alone (their models, the search's grid and planning spec), for
  // the structured stages: every pair of models, and every cluster of clusters(); one
  // solver per thread slot, built on first use. `confirm`: the search's phi3 with random starts
  // too (the multi-body encounters the structured starts can miss), for the points a stage
  // moves to; else its screening phi3.
  Phi3Solver& SubfleetSolver(const std::vector<int>& vehicles, int thread, bool confirm);

 private:
  const Fleet* fleet_;
  TimeGrid grid_;
  ProblemSpec spec_;
  PlanningSpec planning_;
  PsiOptions options_;
  int threads_;
  std::shared_ptr<Phi3Descriptions> descriptions_;  // (45), shared by every thread's solvers
  std::vector<std::unique_ptr<Phi3Solver>> solvers_;          // one per thread
  std::vector<std::unique_ptr<Phi3Solver>> confirm_solvers_;  // one per thread
  std::vector<std::unique_ptr<Phi3Solver>> settled_solvers_;  // the same, no refutation proof
  struct Subfleet {
    std::vector<const VehicleModel*> models;
    std::unique_ptr<Fleet> fleet;
    std::shared_ptr<Phi3Descriptions> descriptions;
    Phi3Options options, confirm;
    std::vector<std::unique_ptr<Phi3Solver>> solvers, confirm_solvers;  // one per thread
  };
  std::vector<std::unique_ptr<Subfleet>> subfleets_;
  std::vector<std::vector<int>> clusters_;
  Phi3TaskRunner* runner_ = nullptr;
  int problem_ = 0;
};

// The confirming multi-start for a search's phi3 options: confirm_starts distinct starts,
// adaptive from 8 on, then 16 random starts unless the relaxation bound proves the value;
// the relaxation only below rho_min^2 (m), where a value would refute r.
Phi3Options ConfirmingPhi3Options(const PsiOptions& options, double rho_min);

// What a stored evaluation means, as a text whose HashHex binds a result store to one problem:
// the config's contents (its hash), the separation in force, and every phi3 and confirmation
// setting. The seed, method and budget are not in it: they choose which points are evaluated,
// and the keys name the points. `format` changes whenever what a record means changes.
std::string StoreFingerprint(const std::string& config_hash, const ProblemSpec& spec,
                             const PsiOptions& options);

// The store key of phi3(r, zeta) started also from `warm_start` (null: none): 32 hex digits
// hashing the bits of all three.
std::string EvaluationKey(double r, const Eigen::VectorXd& zeta, const Eigen::VectorXd* warm_start);

}  // namespace fleetrhc

#endif  // FLEETRHC_SAFETY_PSI_SEARCH_H_
