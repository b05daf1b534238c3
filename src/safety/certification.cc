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
  if (attack_samples < -1) return fail("attack_samples: expected >= 0 (or -1: automatic)");
  if (attack_walks < 1) return fail("attack_walks: expected >= 1");
  return true;
}

namespace {

// Adds an attack's work to `at` (the same r): its stages (named "attack ..." where the
// attack's search named them otherwise), its counts and candidates and, where it went lower,
// its worst case and verification. `at` stays certified only if the attack is too.
void MergeAttack(const PsiResult& attack, PsiResult* at) {
  for (PsiStage stage : attack.stages) {
    if (stage.evaluations == 0 && stage.subfleet_evaluations == 0) continue;
    if (stage.name != "attack") stage.name = "attack " + stage.name;
    at->stages.push_back(stage);
  }
  at->evaluations += attack.evaluations;
  at->reused += attack.reused;
  at->subfleet_evaluations += attack.subfleet_evaluations;
  at->confirmations += attack.confirmations;
  at->corrected += attack.corrected;
  at->optimal += attack.optimal;
  at->local += attack.local;
  at->partial += attack.partial;
  at->infeasible += attack.infeasible;
  at->failed += attack.failed;
  at->unresolved += attack.unresolved;
  at->restarts += attack.restarts;
  at->refuted_early = at->refuted_early || attack.refuted_early;
  at->time_s += attack.time_s;
  at->candidates.insert(at->candidates.end(), attack.candidates.begin(), attack.candidates.end());
  std::stable_sort(at->candidates.begin(), at->candidates.end(),
                   [](const Phi3Record& a, const Phi3Record& b) { return a.value < b.value; });
  if (attack.status != PsiStatus::kOk) {
    at->certified = false;
    return;
  }
  if (attack.psi < at->psi || at->status != PsiStatus::kOk) {
    at->status = attack.status;
    at->psi = attack.psi;
    at->psi_distance = attack.psi_distance;
    at->worst = attack.worst;
    at->verification = attack.verification;
  }
  if (attack.psi_upper_bound < at->psi_upper_bound) at->psi_upper_bound = attack.psi_upper_bound;
  at->refuted = at->refuted || attack.refuted;
  at->certified = at->certified && attack.certified;
}

}  // namespace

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
      << "), so there is no certified end to bisect from; only r_max was evaluated (psi is "
         "not monotone in r, so this does not rule out a smaller r)";
    if (high.worst.status == Phi3Status::kInfeasible) {
      // The terminal conditions cannot be met from there: a larger r does not make them easier.
      m << ". Its worst case has no feasible control (phi3 = 0, (42)): from there no control "
           "keeps every vehicle in S and every pair r apart at Delta (a vehicle on S's edge "
           "that cannot turn back within Delta, or a pair that cannot open its distance to r "
           "again); a larger r only makes the second harder. Check Delta, S and the vehicles' "
           "limits, or try another --r-max";
    } else {
      m << "; try a larger --r-max";
    }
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
  // Bisection between lo (not certified) and hi (certified); false when an r fails.
  auto bisect = [&]() {
    while (hi.r - lo.r > options.resolution * (1.0 + 1e-9)) {
      // The midpoint on the resolution's grid from r_min, so that r* is a round number.
      const double steps = std::floor((hi.r - lo.r) / options.resolution / 2.0 + 0.5);
      double middle = lo.r + std::max(1.0, steps) * options.resolution;
      if (!(middle > lo.r && middle < hi.r)) middle = 0.5 * (lo.r + hi.r);
      if (!(middle > lo.r && middle < hi.r)) break;  // adjacent doubles: nothing between
      const PsiResult mid = evaluate(middle);
      if (!usable(mid)) {
        out.message = "psi(" + std::to_string(mid.r) + ") could not be computed: " + mid.message;
        return false;
      }
      if (mid.certified) {
        hi = mid;
      } else {
        lo = mid;
      }
    }
    return true;
  };
  if (low.certified) {
    hi = low;
  } else {
    lo = low;
    have_lo = true;
    if (!bisect()) return out;
  }
  // The attack on r*, then on each r* that replaces a refuted one.
  const int attack_samples = options.AttackSamples(search.options().samples);
  while (attack_samples > 0 && !search.clusters().empty()) {
    auto entry = std::find_if(out.evaluated.begin(), out.evaluated.end(),
                              [&](const PsiResult& e) { return e.r == hi.r; });
    if (entry == out.evaluated.end()) break;  // not reached: hi is always an evaluated r
    PsiOptions attack_options = search.options();
    attack_options.pair_evaluations = 0;
    attack_options.cluster_evaluations = 0;
    attack_options.edge_starts = 0;
    attack_options.attack_samples = attack_samples;
    attack_options.attack_walks = options.attack_walks;
    // The fleet evaluations: the walks' ends, one per walk and kind of cluster.
    attack_options.samples = options.attack_walks * static_cast<int>(search.clusters().size());
    PsiSearch attacker(search.fleet(), search.grid(), search.spec(), attack_options);
    attacker.SetTaskRunner(search.task_runner(), search.task_problem());
    PsiResult attack = attacker.Run(hi.r, store, progress);
    if (options.verify && attack.status == PsiStatus::kOk && !attack.refuted) {
      VerifyWorstCases(search.fleet(), search.grid(), search.spec(), verifiers,
                       options.max_checks, options.tolerance, &attack);
    }
    MergeAttack(attack, &*entry);
    out.attacks.push_back(std::move(attack));
    if (on_evaluated) on_evaluated(*entry);
    hi = *entry;
    if (hi.certified) break;
    // r* fell: the bracket is now (that r, the next certified r above it).
    lo = hi;
    have_lo = true;
    const PsiResult* next = nullptr;
    for (const PsiResult& e : out.evaluated) {
      if (usable(e) && e.certified && e.r > lo.r && (next == nullptr || e.r < next->r)) next = &e;
    }
    if (next == nullptr) {
      std::ostringstream m;
      m << "the attack refutes r = " << lo.r << " m (psi = " << lo.psi_distance
        << " m < rho_min = " << rho << " m), and no larger r evaluated is certified: raise "
        << "--r-max";
      out.message = m.str();
      return out;
    }
    hi = *next;
    if (!bisect()) return out;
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
  if (!out.attacks.empty()) {
    const PsiResult& last = out.attacks.back();
    m << "; the attack on r* found " << (last.status == PsiStatus::kOk
                                             ? std::to_string(last.psi_distance) + " m"
                                             : std::string("nothing"));
    if (out.attacks.size() > 1) m << " (" << out.attacks.size() - 1 << " earlier r* refuted by it)";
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
