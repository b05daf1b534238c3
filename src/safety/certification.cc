#include "fleetrhc/safety/certification.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "fleetrhc/safety/initial_state_domain.h"

namespace fleetrhc {

std::string ToString(Verdict verdict) {
  switch (verdict) {
    case Verdict::kCertified: return "certified";
    case Verdict::kRefuted: return "refuted";
    case Verdict::kNotCertified: return "not certified";
    case Verdict::kError: return "error";
  }
  return "error";
}

Verdict VerdictOf(const PsiResult& result) {
  if (result.status != PsiStatus::kOk) return Verdict::kError;
  if (result.refuted) return Verdict::kRefuted;
  return result.certified ? Verdict::kCertified : Verdict::kNotCertified;
}

bool CertifyOptions::Validate(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error != nullptr) *error = m;
    return false;
  };
  if (!(r_min > 0.0) || !std::isfinite(r_min)) return fail("r_min: expected a distance > 0 m");
  if (!(r_max >= r_min) || !std::isfinite(r_max)) return fail("r_max: expected >= r_min");
  if (!(resolution > 0.0) || !std::isfinite(resolution)) {
    return fail("resolution: expected a distance > 0 m");
  }
  if (max_checks < 1) return fail("max_checks: expected >= 1");
  if (!(tolerance >= 0.0)) return fail("tolerance: expected >= 0");
  return true;
}

CertifyResult CertifySeparation(PsiSearch& search, const CertifyOptions& options,
                                EvaluationStore* store, const PsiProgressCallback& progress,
                                const SeedsForR& seeds_for,
                                const std::vector<Phi3Verifier>& verifiers_in,
                                const std::function<void(const PsiResult&)>& on_evaluated) {
  std::string error;
  if (!options.Validate(&error)) throw std::invalid_argument("certify: " + error);
  const std::vector<Phi3Verifier> verifiers =
      verifiers_in.empty() ? DefaultVerifiers(search.options()) : verifiers_in;
  CertifyResult out;
  const double rho = search.planning().problem().safety.rho_min;
  // psi(r), seeded with the given seeds and with the worst cases of the larger r already
  // evaluated (in I(r) since I(r) grows as r shrinks), then verified unless refuted.
  auto evaluate = [&](double r) -> const PsiResult& {
    std::vector<Eigen::VectorXd> seeds = seeds_for ? seeds_for(r) : std::vector<Eigen::VectorXd>{};
    InitialStateDomain domain(search.fleet(), search.spec(), r);
    for (const PsiResult& done : out.evaluated) {
      if (done.status != PsiStatus::kOk || !(done.r > r)) continue;
      if (domain.Contains(done.worst.zeta) &&
          std::none_of(seeds.begin(), seeds.end(),
                       [&](const Eigen::VectorXd& s) { return s == done.worst.zeta; })) {
        seeds.push_back(done.worst.zeta);
      }
    }
    PsiResult result = search.Run(r, store, progress, seeds);
    if (options.verify && result.status == PsiStatus::kOk && !result.refuted) {
      VerifyWorstCases(search.fleet(), search.grid(), search.spec(), verifiers,
                       options.max_checks, options.tolerance, &result);
    }
    out.evaluated.push_back(std::move(result));
    if (on_evaluated) on_evaluated(out.evaluated.back());
    return out.evaluated.back();
  };
  auto usable = [](const PsiResult& p) { return p.status == PsiStatus::kOk; };
  const PsiResult high = evaluate(options.r_max);
  if (!usable(high)) {
    out.message = "psi(" + std::to_string(options.r_max) + ") could not be computed: " +
                  high.message;
    return out;
  }
  if (!high.certified) {
    std::ostringstream m;
    m << "psi(r_max = " << options.r_max << " m) = " << high.psi_distance << " m is not certified ("
      << (high.refuted ? "refuted: proven below rho_min"
                       : (high.unresolved > 0 ? "unresolved evaluations" : "below rho_min = "))
      << (high.refuted || high.unresolved > 0 ? "" : std::to_string(rho) + " m")
      << "): no r <= r_max is certified; raise --r-max";
    out.message = m.str();
    return out;
  }
  PsiResult hi = high, lo;
  bool have_lo = false;
  const PsiResult low = evaluate(options.r_min);
  if (!usable(low)) {
    out.message = "psi(" + std::to_string(options.r_min) + ") could not be computed: " +
                  low.message;
    return out;
  }
  if (low.certified) {
    hi = low;
  } else {
    lo = low;
    have_lo = true;
    while (hi.r - lo.r > options.resolution * (1.0 + 1e-9)) {
      // The midpoint on the resolution's grid from r_min, so that r* is a round number.
      const double steps = std::floor((hi.r - lo.r) / options.resolution / 2.0 + 0.5);
      double middle = lo.r + std::max(1.0, steps) * options.resolution;
      if (!(middle > lo.r && middle < hi.r)) middle = 0.5 * (lo.r + hi.r);
      if (!(middle > lo.r && middle < hi.r)) break;  // adjacent doubles: nothing between
      const PsiResult mid = evaluate(middle);
      if (!usable(mid)) {
        out.message = "psi(" + std::to_string(mid.r) + ") could not be computed: " + mid.message;
        return out;
      }
      if (mid.certified) {
        hi = mid;
      } else {
        lo = mid;
      }
    }
  }
  out.found = true;
  out.r_star = hi.r;
  out.at_r_star = hi;
  if (have_lo) {
    out.r_below = lo.r;
    out.below_r_star = lo;
    out.below_refuted = lo.refuted;
  }
  // Evaluated r certified below a larger uncertified one (or the reverse order of values).
  for (const PsiResult& a : out.evaluated) {
    for (const PsiResult& b : out.evaluated) {
      if (!(a.r < b.r) || !usable(a) || !usable(b)) continue;
      std::ostringstream m;
      if (a.certified && !b.certified) {
        m << "r = " << a.r << " m is certified but r = " << b.r << " m is "
          << ToString(VerdictOf(b));
        out.monotonicity_violations.push_back(m.str());
      } else if (!a.refuted_early && a.psi > b.psi) {
        m << "psi(" << a.r << " m) = " << a.psi << " m^2 > psi(" << b.r << " m) = " << b.psi
          << " m^2";
        out.monotonicity_violations.push_back(m.str());
      }
    }
  }
  std::ostringstream m;
  m << "smallest certified r = " << out.r_star << " m (psi = " << hi.psi_distance
    << " m >= rho_min = " << rho << " m"
    << (search.spec().safety.disturbance.active() ? ", the robust problem's" : "") << ")";
  if (have_lo) {
    m << "; r = " << lo.r << " m is " << ToString(VerdictOf(lo));
    if (lo.refuted) m << " (proven: phi3 <= " << std::sqrt(lo.psi_upper_bound) << " m)";
  }
  out.message = m.str();
  return out;
}

ChallengeResult Challenge(const Fleet& fleet, const TimeGrid& grid, const ProblemSpec& spec,
                          double r, const Eigen::VectorXd& zeta, const Phi3Options& options) {
  ChallengeResult out;
  const PlanningSpec planning(spec, grid.sample_time());
  const ProblemSpec& planned = planning.problem();
  const double phi3_r = r + (planned.safety.r - spec.safety.r);
  Phi3Options thorough = options;
  thorough.local_solves = std::max(64, options.local_solves);
  thorough.random_starts = std::max(64, options.random_starts);
  thorough.adaptive = false;
  thorough.prove = true;
  thorough.refutation_threshold = planned.safety.rho_min * planned.safety.rho_min;
  Phi3Solver solver(fleet, grid, planning, thorough);
  out.phi3 = solver.Solve(zeta, phi3_r);
  out.threshold = planned.safety.rho_min * planned.safety.rho_min;
  const Phi3Result& p = out.phi3;
  std::ostringstream m;
  if ((p.status == Phi3Status::kOptimal || p.status == Phi3Status::kLocal) &&
      p.phi3 >= out.threshold) {
    out.verdict = "holds";
    m << "a verified control keeps " << std::sqrt(p.phi3) << " m >= rho_min = "
      << planned.safety.rho_min << " m: this configuration does not refute r = " << r << " m";
  } else if (p.upper_bound < out.threshold) {
    out.verdict = "refuted";
    m << "no control keeps rho_min = " << planned.safety.rho_min << " m: phi3 <= "
      << p.upper_bound << " m^2 (" << std::sqrt(std::max(0.0, p.upper_bound))
      << " m), proven by the " << p.bound.method << " bound: r = " << r << " m is refuted";
  } else {
    out.verdict = "undecided";
    m << "the best control found keeps "
      << (p.status == Phi3Status::kOptimal || p.status == Phi3Status::kLocal
              ? std::to_string(std::sqrt(p.phi3)) + " m"
              : std::string("nothing (") + ToString(p.status) + ")")
      << " < rho_min = " << planned.safety.rho_min
      << " m, but no upper bound proves that no control does better";
  }
  out.message = m.str();
  return out;
}

}  // namespace fleetrhc
