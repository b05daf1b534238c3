// Certification of a separation: the smallest r in a range with psi(r) >= rho_min^2
// (Proposition 3.2), with what stands behind it, and the challenge of a certificate by a
// configuration of one's own.
//
// What a certificate is: r* is certified by its own psi, an upper estimate of the true
// minimum over I(r*) that survived the search's stages and the verifiers; it is not a proof
// that no configuration of I(r*) is worse. What is proven: r_below's refutation, when its
// worst case carries an upper bound below rho_min^2 (no control keeps rho_min from it), and
// any challenge's verdict either way (a feasible control keeping rho_min proves a configuration
// does not refute; a bound below rho_min^2 proves it does).
//
// r* is attacked (CertifyOptions::attack_samples) before it is reported: an r* that the
// attack refutes is not reported.
//
// psi is not monotone in r at the scale of one step of closure (the crossing of a worst-case
// pair moves across grid points), so bisection can step over a certified r below a refuted
// one. Every r evaluated is listed with its verdict, and each r's search is seeded with the
// worst cases of every larger r evaluated before (they lie in I(r): I(r) grows as r shrinks).
#ifndef FLEETRHC_SAFETY_CERTIFICATION_H_
#define FLEETRHC_SAFETY_CERTIFICATION_H_

#include <algorithm>
#include <functional>
#include <string>
#include <vector>

#include "fleetrhc/safety/psi_search.h"
#include "fleetrhc/safety/psi_verification.h"

namespace fleetrhc {

enum class Verdict {
  kCertified,     // psi(r) >= rho_min^2, verified, nothing unresolved
  kRefuted,       // proven: a configuration of I(r) has phi3 <= upper bound < rho_min^2
  kNotCertified,  // psi(r) < rho_min^2 found, or unresolved evaluations: not proven either way
  kError,         // psi(r) could not be computed
};
std::string ToString(Verdict verdict);  // "certified" | "refuted" | "not certified" | "error"
Verdict VerdictOf(const PsiResult& result);

struct CertifyOptions {
  double r_min = 0.0, r_max = 0.0;  // m, the range searched (0 < r_min <= r_max)
  double resolution = 0.25;         // m, bisection stops when the bracket is this narrow
  bool verify = true;               // re-verify each r's worst case (VerifyWorstCases)
  int max_checks = 64;              // candidates re-verified per r at most
  double tolerance = 1e-3;          // relative: a verifier finding more raises our value
  // The attack on r*: once the bisection has its r*, a second search tries to refute it
  // (PsiOptions::attack_samples: random converging clusters and confirmed walks, none of the
  // bracket's seeds), verified like the rest. Where it refutes r*, r* is not certified and
  // the bisection goes on above it, and the new r* is attacked in turn. 0: no attack; -1:
  // automatic, the search's samples / 5 within [min(samples, 200), 1000] (1000 for the paper's
  // protocol of 5000).
  int attack_samples = -1;
  int attack_walks = 4;
  int AttackSamples(int search_samples) const {
    return attack_samples >= 0
               ? attack_samples
               : std::clamp(search_samples / 5, std::min(search_samples, 200), 1000);
  }
  bool Validate(std::string* error) const;
};

// Seeds for the search at each r (see PsiSearch::Run); they must lie in I(r).
using SeedsForR = std::function<std::vector<Eigen::VectorXd>(double r)>;

struct CertifyResult {
  bool found = false;     // some r in [r_min, r_max] is certified
  std::string message;
  double r_star = 0.0;    // m, the smallest certified r found
  double r_below = 0.0;   // m, the largest uncertified r below r_star (0: r_star = r_min)
  bool below_refuted = false;  // r_below's refutation is proven
  PsiResult at_r_star, below_r_star;
  std::vector<PsiResult> evaluated;  // in the order computed, each verified when options say so
  // Each attack as it was run (also merged into its r's entry of `evaluated`: its stages, its
  // evaluations and, where it went lower, its worst case).
  std::vector<PsiResult> attacks;
  std::vector<std::string> monotonicity_violations;
};

// `verifiers` (may be empty: DefaultVerifiers(search.options())).
// `on_evaluated` (may be empty) is called with each r's verified result as it is finished.
CertifyResult CertifySeparation(PsiSearch& search, const CertifyOptions& options,
                                EvaluationStore* store, const PsiProgressCallback& progress = {},
                                const SeedsForR& seeds_for = {},
                                const std::vector<Phi3Verifier>& verifiers = {},
                                const std::function<void(const PsiResult&)>& on_evaluated = {});

// Does a configuration refute separation r? phi3(r, zeta) by a thorough multi-start (64
// structured starts, all run, then 64 random ones unless a bound proves the value) with the
// relaxation bound, in the search's (planning) problem.
struct ChallengeResult {
  Phi3Result phi3;
  double threshold = 0.0;  // m^2: rho_min^2 of the planning problem
  // "holds": a verified control keeps phi3 >= threshold (the configuration does not refute r);
  // "refuted": the upper bound is below the threshold (proven);
  // "undecided": the best value is below the threshold but no bound proves it.
  std::string verdict;
  std::string message;
};
ChallengeResult Challenge(const Fleet& fleet, const TimeGrid& grid, const ProblemSpec& spec,
                          double r, const Eigen::VectorXd& zeta, const Phi3Options& options);

}  // namespace fleetrhc

#endif  // FLEETRHC_SAFETY_CERTIFICATION_H_
