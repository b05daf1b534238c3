#include "fleetrhc/safety/psi_verification.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>

namespace fleetrhc {

std::vector<Phi3Verifier> DefaultVerifiers(const PsiOptions& options) {
  Phi3Options wide = options.phi3;
  wide.starts = Phi3Starts::kRandom;
  wide.local_solves = 64;
  wide.adaptive = false;
  wide.prove = true;
  Phi3Options ipopt = options.phi3;
  ipopt.backend = Phi3Backend::kIpopt;
  ipopt.local_solves = 4;
  ipopt.random_starts = 0;
  ipopt.adaptive = false;
  ipopt.prove = true;
  return {{"polak-he, 64 random starts (independent of the structured ones), with the "
           "relaxation bound",
           wide},
          {"ipopt, 4 distinct starts, with the relaxation bound", ipopt}};
}

void VerifyWorstCases(const Fleet& fleet, const TimeGrid& grid, const ProblemSpec& spec,
                      const std::vector<Phi3Verifier>& verifiers, int max_checks,
                      double tolerance, PsiResult* result) {
  PsiVerification& v = result->verification;
  v = PsiVerification{};
  for (const Phi3Verifier& verifier : verifiers) v.verifiers.push_back(verifier.name);
  if (result->status != PsiStatus::kOk || result->candidates.empty() || verifiers.empty()) {
    v.message = "nothing to verify";
    return;
  }
  // phi3's problem, as in PsiSearch: the robust one under a disturbance bound.
  const PlanningSpec planning(spec, grid.sample_time());
  const ProblemSpec& planned = planning.problem();
  const double rho = planned.safety.rho_min;
  // A refutation an upper bound already proves (phi3 <= bound < rho_min^2 at a candidate)
  // stands whatever the verifiers find: they only raise values, and not above a proven bound.
  // Re-solving the least value (often a configuration with no feasible control found, which
  // every verifier then fails to find at length) cannot change the verdict.
  const auto proving = std::min_element(
      result->candidates.begin(), result->candidates.end(),
      [](const Phi3Record& a, const Phi3Record& b) { return a.upper_bound < b.upper_bound; });
  if (proving->upper_bound < rho * rho) {
    // The search's worst case (its least usable value) and psi stay as it found them.
    result->psi_upper_bound = proving->upper_bound;
    result->refuted = true;
    result->certified = false;
    std::ostringstream m;
    m << "not needed: psi(r) <= " << result->psi_upper_bound
      << " m^2 < rho_min^2 is proven by an upper bound; the search's worst case ("
      << result->psi << " m^2) is not re-solved";
    v.message = m.str();
    return;
  }
  v.performed = true;
  const double phi3_r = result->r + (planned.safety.r - spec.safety.r);
  std::vector<std::unique_ptr<Phi3Solver>> solvers;
  auto descriptions = std::make_shared<Phi3Descriptions>(fleet, grid, planned);
  for (const Phi3Verifier& verifier : verifiers) {
    Phi3Options options = verifier.options;
    options.refutation_threshold = rho * rho;
    solvers.push_back(std::make_unique<Phi3Solver>(fleet, grid, planning, options, descriptions));
  }
  const size_t nv = solvers.size();
  std::vector<Phi3Record>& list = result->candidates;
  // next[c]: the first verifier candidate c has yet to face. A verifier that raises a value
  // supplies its own; those before it found no more than the old (smaller) value. solved[c]
  // counts the verifiers that returned a feasible phi3 there (a failed verifier vouches for
  // nothing).
  std::vector<size_t> next(list.size(), 0), solved(list.size(), 0);
  std::vector<double> verifier_value(list.size(), 0.0), excess_at(list.size(), 0.0);
  auto lowest = [&] {
    return static_cast<size_t>(std::min_element(list.begin(), list.end(),
                                                [](const Phi3Record& a, const Phi3Record& b) {
                                                  return a.value < b.value;
                                                }) -
                               list.begin());
  };
  size_t at = lowest();
  while (next[at] < nv && v.checked < max_checks) {
    Phi3Record& record = list[at];
    ++v.checked;
    while (next[at] < nv) {
      const Phi3Result check = solvers[next[at]++]->Solve(record.zeta, phi3_r);
      record.upper_bound = std::min(record.upper_bound, check.upper_bound);
      if (check.status != Phi3Status::kOptimal && check.status != Phi3Status::kLocal) continue;
      ++solved[at];
      const double excess = (check.phi3 - record.value) / std::max(record.value, 1e-12);
      verifier_value[at] = std::max(verifier_value[at], check.phi3);
      excess_at[at] = std::max(excess_at[at], excess);
      if (excess > tolerance) {
        ++v.corrected;
        const double bound = record.upper_bound;
        record.value = check.phi3;
        record.status = check.status;
        record.controls = check.controls;
        record.min_distance_grid = check.min_distance_grid;
        record.min_distance_continuous = check.min_distance_continuous;
        record.zeta_gradient = check.zeta_gradient;
        record.upper_bound = bound;
        record.partial = false;
        excess_at[at] = 0.0;
        solved[at] = 1;  // the raising verifier's own value; those after it still to come
        break;
      }
      // Proven optimal: no verifier can find more.
      if (record.value >= record.upper_bound / (1.0 + tolerance)) {
        if (record.status == Phi3Status::kLocal) record.status = Phi3Status::kOptimal;
        solved[at] += nv - next[at];
        next[at] = nv;
      }
    }
    at = lowest();
  }
  v.verified = next[at] >= nv && solved[at] == nv;
  v.verifier_phi3 = verifier_value[at];
  v.relative_excess = excess_at[at];
  result->worst = list[at];
  result->psi = list[at].value;
  result->psi_distance = std::sqrt(std::max(0.0, list[at].value));
  result->psi_upper_bound = std::numeric_limits<double>::infinity();
  for (const Phi3Record& c : list) {
    result->psi_upper_bound = std::min(result->psi_upper_bound, c.upper_bound);
  }
  result->refuted = result->psi_upper_bound < rho * rho;
  result->certified = result->psi >= rho * rho && result->unresolved == 0 &&
                      !result->refuted_early && !result->refuted;
  std::ostringstream m;
  m << v.checked << " worst-case candidates re-solved by " << nv << " verifiers, " << v.corrected
    << " raised; ";
  if (v.verified) {
    m << "the worst case holds (every verifier within " << tolerance << " relative)";
  } else {
    m << "not verified within " << max_checks << " candidates: psi is a lower estimate";
  }
  if (result->refuted) m << "; psi(r) <= " << result->psi_upper_bound << " m^2 is proven";
  v.message = m.str();
  std::stable_sort(list.begin(), list.end(),
                   [](const Phi3Record& a, const Phi3Record& b) { return a.value < b.value; });
}

}  // namespace fleetrhc
