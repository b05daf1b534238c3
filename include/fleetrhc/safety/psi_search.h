// psi(r) (43): the minimum of phi3(r, zeta) over zeta in I(r) (25), by a global search over
// initial configurations, and the smallest separation r it certifies (Proposition 3.2:
// psi(r) >= rho_min^2 keeps the fleet collision-free for ever).
//
// psi is estimated from the phi3 values at the vectors of I(r) the search evaluates, so it
// is an upper estimate of the true minimum over I(r) (a search can miss the worst case), and
// each phi3 is the best of a multi-start (a lower estimate of the true max over controls).
// This is the paper's protocol; every value entering psi is a verified phi3 (Phi3Result).
//
// Determinism: the search is a sequence of batches whose contents depend only on the options
// and on earlier results, never on the thread count; the threads only share out a batch.
// Every evaluation goes through an EvaluationStore first, so a restarted run replays the
// finished ones and ends identically.
#ifndef FLEETRHC_SAFETY_PSI_SEARCH_H_
#define FLEETRHC_SAFETY_PSI_SEARCH_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "fleetrhc/safety/evaluation_store.h"
#include "fleetrhc/safety/phi3.h"

namespace fleetrhc {

enum class PsiMethod {
  kDescent,      // screening, then descents along -d phi3/d zeta (the default: stronger)
  kHookeJeeves,  // the paper's: coordinate polls with a random general step
};
std::string ToString(PsiMethod method);  // "descent" | "hooke-jeeves"
bool FromString(const std::string& name, PsiMethod* method);

struct PsiOptions {
  PsiMethod method = PsiMethod::kDescent;
  int samples = 5000;  // phi3 evaluations per r: the vectors of I(r) the search evaluates
  uint64_t seed = 1;   // of the random vectors of I(r)
  int threads = 0;     // 0: every hardware thread
  // Start each phi3 also from the controls of the point the move leaves (one more local
  // solve): neighbouring configurations have neighbouring optimal manoeuvres.
  bool warm_start = true;
  // Hooke-Jeeves: from a random vector of I(r) (the general step), poll +-step*scale along
  // every coordinate; move to the best improving probe (or the combination of the improving
  // coordinate moves), then try the pattern move; halve the step when nothing improves, and
  // take a new general step once it falls below min_step.
  double min_step = 1.0 / 32.0;
  // Descent: spend screen_fraction of the budget on random vectors of I(r) (half of them
  // with their closest pair moved to exactly r apart), then run `descents` descents at a
  // time from the best screened points, along the scaled negative gradient of phi3 with a
  // backtracking step kept inside I(r); a descent ends when its step falls below min_step.
  double screen_fraction = 0.4;
  int descents = 8;
  int sampler_attempts = 100000;  // rejections allowed per random vector of I(r)
  // The search minimises phi3 and so seeks out configurations where a multi-start misses the
  // best manoeuvre. Every value that would become the new worst case is therefore first
  // re-solved with confirm_starts distinct starts (and the first solution as a warm start);
  // only confirmed values enter psi. These solves do not count against `samples`.
  int confirm_starts = 128;
  // The first `edge_starts` screened vectors (after any seeds) each put one vehicle on the
  // boundary of S moving straight out (InitialStateSampler::EdgeSample, repaired into I(r)):
  // the configurations a wind or current pushes out of S, which random vectors seldom hit.
  int edge_starts = 0;
  // Stop at the first confirmed value below rho_min^2, or the first unresolved evaluation:
  // psi(r) is then not certified whatever the rest of the budget would find, which is all a
  // bisection needs. The psi reported is an upper estimate, and `refuted_early` keeps the
  // result uncertified even if verification raises that value.
  bool stop_when_refuted = false;
  Phi3Options phi3;
  bool Validate(std::string* error) const;
};

struct PsiProgress {
  double r = 0.0;
  int done = 0, budget = 0, reused = 0;
  double best = 0.0;  // m^2 (infinity until a verified value exists)
  double elapsed_s = 0.0;
};
using PsiProgressCallback = std::function<void(const PsiProgress&)>;

enum class PsiStatus {
  kOk,
  kEmptyDomain,       // no vector of I(r) could be drawn
  kNoVerifiedValue,   // every phi3 evaluation failed
};
std::string ToString(PsiStatus status);

// The re-verification of a psi result's worst case by an independent solver (IPOPT's
// multi-start): see VerifyWorstCases.
struct PsiVerification {
  bool performed = false;
  // Every verifier solved phi3 at the final worst case and none found more than
  // (1 + tolerance) psi there.
  bool verified = false;
  int checked = 0;           // candidate configurations re-solved
  int corrected = 0;         // of which the verifier raised (our phi3 there was too low)
  double verifier_phi3 = 0;  // m^2, the verifiers' best phi3 at the final worst case
  double relative_excess = 0;  // (verifier_phi3 - psi) / psi there
  std::string message;
};

struct PsiResult {
  PsiStatus status = PsiStatus::kNoVerifiedValue;
  std::string message;
  double r = 0.0;
  double psi = 0.0;           // m^2: the smallest verified phi3 found (finite when kOk)
  double psi_distance = 0.0;  // m
  bool certified = false;     // psi >= rho_min^2
  Phi3Record worst;           // the configuration attaining psi, with its manoeuvre
  int evaluations = 0;        // phi3 evaluations requested (the budget used)
  int reused = 0;             // of which found in the store (finished by an earlier run)
  int confirmations = 0;      // candidate worst cases re-solved with confirm_starts starts
  int corrected = 0;          // of which the wider multi-start raised by > 1e-6 relative
  int optimal = 0, infeasible = 0, failed = 0;  // their statuses
  // Failed evaluations whose best feasible value (0 when no feasible control was found) is
  // below rho_min^2: phi3 is unknown there and may be 0 (42), so psi is not certified while
  // any remain (e.g. a wind that pushes a vehicle at the edge of S out of it).
  int unresolved = 0;
  int restarts = 0;           // general steps (Hooke-Jeeves) / descents started
  bool refuted_early = false;  // PsiOptions::stop_when_refuted ended the search
  std::vector<std::pair<int, double>> history;  // (evaluations, best psi) at each improvement
  // The worst-case candidates: every configuration evaluated with a feasible manoeuvre (or
  // proven infeasible), once each with its best estimate of phi3, lowest first.
  std::vector<Phi3Record> candidates;
  PsiVerification verification;
  double time_s = 0.0;
};

// Re-solves the worst-case candidates of `result`, lowest first, with each of `verifiers` in
// turn (e.g. Polak-He from every candidate manoeuvre, then the IPOPT backend's multi-start)
// until one holds: no verifier finds more than (1 + tolerance) times our phi3 there. Where a
// verifier finds more, its value (and manoeuvre) replaces ours and the next candidate is
// checked; psi, the worst case and `certified` are updated (values only rise). At most
// max_checks candidates; verification.verified says whether one held. `spec` is the search's
// spec() (a disturbance bound makes phi3 the robust one, as in PsiSearch).
void VerifyWorstCases(const Fleet& fleet, const TimeGrid& grid, const ProblemSpec& spec,
                      const std::vector<Phi3Options>& verifiers, int max_checks,
                      double tolerance, PsiResult* result);

// One phi3 evaluation of a search: at r, from zeta, started also from warm (empty: none),
// with the search's normal or its confirming (wider) multi-start.
struct Phi3Task {
  double r = 0.0;
  Eigen::VectorXd zeta, warm;
  bool confirm = false;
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

  // psi(r). `store` (may be null: nothing is kept) is consulted before every evaluation and
  // receives every finished one. `progress` is called from this thread after each batch.
  // `seeds` (configurations of I(r), e.g. worst cases found by another run) are the search's
  // first starting points, before the random vectors; they count against the budget.
  // Throws std::invalid_argument when r <= 0 or a seed is not in I(r).
  PsiResult Run(double r, EvaluationStore* store, const PsiProgressCallback& progress = {},
                const std::vector<Eigen::VectorXd>& seeds = {});

  const PsiOptions& options() const { return options_; }
  const ProblemSpec& spec() const { return spec_; }
  // The problem phi3 solves: spec() itself, or with a disturbance bound its PlanningSpec
  // (rho_min + 2e, S shrunk by e); certified means psi >= its rho_min^2.
  const ProblemSpec& planning_spec() const { return planning_spec_; }
  // (17)'s separation in phi3 for I(r): r, or r + 2e with a disturbance bound.
  double PlanningSeparation(double r) const {
    return r + (planning_spec_.safety.r - spec_.safety.r);
  }
  int threads() const { return threads_; }

  // Hands every batch's evaluations to `runner` (not owned; null: this process's threads).
  void SetTaskRunner(Phi3TaskRunner* runner, int problem = 0) {
    runner_ = runner;
    problem_ = problem;
  }
  // One evaluation with the solvers of thread slot `thread` (0 <= thread < threads()); slots
  // may be used concurrently, one caller each.
  Phi3Record EvaluateTask(const Phi3Task& task, int thread);

 private:
  class Engine;
  const Fleet* fleet_;
  TimeGrid grid_;
  ProblemSpec spec_;
  ProblemSpec planning_spec_;
  PsiOptions options_;
  int threads_;
  std::vector<std::unique_ptr<Phi3Solver>> solvers_;          // one per thread
  std::vector<std::unique_ptr<Phi3Solver>> confirm_solvers_;  // one per thread
  Phi3TaskRunner* runner_ = nullptr;
  int problem_ = 0;
};

// The store key of phi3(r, zeta) started also from `warm_start` (null: none): 32 hex digits
// hashing the bits of all three.
std::string EvaluationKey(double r, const Eigen::VectorXd& zeta, const Eigen::VectorXd* warm_start);

// The smallest r in [r_min, r_max] with psi(r) >= rho_min^2, to `resolution`, by bisection.
// Bisection assumes psi non-decreasing in r (I(r) shrinks as r grows, while the terminal
// separation (17) tightens); every psi computed is kept, and pairs that contradict the
// assumption are reported. r* itself is certified by its own psi, whatever the assumption.
struct CertifyResult {
  bool found = false;       // some r in [r_min, r_max] is certified
  std::string message;
  double r_star = 0.0;      // m, the smallest certified r found
  double r_below = 0.0;     // m, the largest uncertified r below r_star (0: r_star = r_min)
  PsiResult at_r_star, below_r_star;
  std::vector<PsiResult> evaluated;  // in the order computed
  std::vector<std::string> monotonicity_violations;
};
// Seeds for the search at each r (see PsiSearch::Run); they must lie in I(r).
using SeedsForR = std::function<std::vector<Eigen::VectorXd>(double r)>;
CertifyResult CertifySeparation(PsiSearch& search, double r_min, double r_max, double resolution,
                                EvaluationStore* store, const PsiProgressCallback& progress = {},
                                const SeedsForR& seeds_for = {});

}  // namespace fleetrhc

#endif  // FLEETRHC_SAFETY_PSI_SEARCH_H_
