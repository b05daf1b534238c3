// Re-verification of a psi result by independent solvers. The search minimises a multi-start
// value over zeta and so is drawn to configurations where the multi-start missed the best
// manoeuvre: before a worst case is reported it is re-solved, lowest candidates first, by
// verifiers of increasing cost (a wider Polak-He multi-start, then IPOPT's: another backend),
// each also trying to prove an upper bound (phi3_bound.h). Values only rise: where a verifier
// finds more, its value replaces ours and the next candidate is checked, until one holds.
#ifndef FLEETRHC_SAFETY_PSI_VERIFICATION_H_
#define FLEETRHC_SAFETY_PSI_VERIFICATION_H_

#include <string>
#include <vector>

#include "fleetrhc/safety/psi_search.h"

namespace fleetrhc {

struct Phi3Verifier {
  std::string name;  // e.g. "polak-he, 64 distinct starts"
  Phi3Options options;
};

// The ladder for a search's phi3 options: Polak-He from 64 seeded random starts (a start
// family independent of the structured one the search used, so that a configuration where
// the structured starts miss the best manoeuvre is caught), then the IPOPT backend (another
// local solver) from 4 structured starts; both with the relaxation bound.
std::vector<Phi3Verifier> DefaultVerifiers(const PsiOptions& options);

// Re-solves the worst-case candidates of `result`, lowest first, with each verifier in turn
// until one holds: no verifier finds more than (1 + tolerance) times our phi3 there. Where a
// verifier finds more, its value (and manoeuvre) replaces ours and the next candidate is
// checked; psi, the worst case, its upper bound and `certified` / `refuted` are updated. At
// most max_checks candidates; result->verification says whether one held. `spec` is the
// search's spec() (a disturbance bound makes phi3 the robust one, as in PsiSearch).
void VerifyWorstCases(const Fleet& fleet, const TimeGrid& grid, const ProblemSpec& spec,
                      const std::vector<Phi3Verifier>& verifiers, int max_checks,
                      double tolerance, PsiResult* result);

}  // namespace fleetrhc

#endif  // FLEETRHC_SAFETY_PSI_VERIFICATION_H_
