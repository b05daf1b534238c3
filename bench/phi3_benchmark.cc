// phi3 on the paper's fleet (Sect. 5): families of configurations where the inner max is hard
// (exact head-on pairs at the speed bounds over one step of closure, at the centre of S and
// at its edge; crossing pairs; converging clusters of three and four; a vehicle on the edge
// of S moving out) and random vectors of I(r) (InitialStateSampler). Each is solved by
//   default   the default multi-start (adaptive, with the relaxation bound),
//   search    the psi search's screening (adaptive, structured starts only, the a-priori
//             bound only),
//   16        16 structured starts, all run (the old default's budget and beyond),
// against a reference: the best of 128 structured and 128 random starts, all run. Reports per
// family the median and 95th percentile time, how many results are within 1 % of the
// reference, how many are `optimal`, and whether every `optimal` holds (its value is at least
// the reference within the gap: a bound that proves too much would show here).
//
//   ./build/bench/phi3_benchmark [--count 20] [--r 25] [--ipopt 4]
//
// Not run by `make test`. --ipopt N adds the IPOPT backend on the first N of each family.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "fleetrhc/io/config.h"
#include "fleetrhc/safety/encounters.h"
#include "fleetrhc/safety/initial_state_domain.h"
#include "fleetrhc/safety/initial_state_sampler.h"
#include "fleetrhc/safety/phi3.h"
#include "fleetrhc/safety/psi_search.h"

namespace {

using namespace fleetrhc;

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5))];
}

struct Family {
  std::string name;
  std::vector<Eigen::VectorXd> zetas;
};

std::vector<Family> Families(const Config& c, double r, int count) {
  const Fleet& fleet = *c.fleet;
  const InitialStateDomain domain(fleet, c.problem, r);
  const InitialStateSampler sampler(fleet, c.problem, r, 1);
  const double closure = 2.0 * 16.0 * c.grid.step();
  const double R = c.problem.safety.terminal_set.radius;
  std::vector<Family> out = {{"random", {}}, {"head-on", {}}, {"head-on, edge", {}},
                             {"crossing", {}}, {"converging", {}}, {"edge of S", {}}};
  Eigen::VectorXd zeta;
  for (int k = 0; k < count; ++k) {
    if (sampler.Sample(static_cast<uint64_t>(k), &zeta)) out[0].zetas.push_back(zeta);
    const double phase = closure * k / std::max(1, count - 1);
    const double va = k % 2 == 0 ? 16.0 : 13.0, vb = k % 3 == 0 ? 13.0 : 16.0;
    const PairEncounter head{r + phase, M_PI, 0.0, va, vb};
    Eigen::VectorXd centre = c.problem.safety.terminal_set.center;
    if (EmbedPair(domain, 0, 1, head, centre, 0.7 * k, &zeta)) out[1].zetas.push_back(zeta);
    // At the edge: the midpoint as far out as the pair fits, A moving out, along or in.
    const double heading = (k % 3) * M_PI / 2.0;
    for (double inset = 0.5 * head.distance + 1e-6; inset < R; inset += 0.5) {
      Eigen::VectorXd at = centre;
      at(0) += R - inset;
      if (EmbedPair(domain, 0, 1, head, at, heading, &zeta)) {
        out[2].zetas.push_back(zeta);
        break;
      }
    }
    const PairEncounter cross{r + phase, M_PI / 2.0 + 0.3 * (k % 3 - 1), 0.0, va, vb};
    if (EmbedPair(domain, 0, 1, cross, centre, 0.3 * k, &zeta)) out[3].zetas.push_back(zeta);
    std::vector<int> members = {0, 1, 2};
    if (k % 2 == 1) members.push_back(3);
    if (ConvergingCluster(domain, members, r + 0.1 * phase, (k % 4) / 3.0, 0.15 * (k % 3 - 1),
                          centre, 0.4 * k, &zeta)) {
      out[4].zetas.push_back(zeta);
    }
    if (sampler.EdgeSample(static_cast<uint64_t>(k), static_cast<uint64_t>(count), &zeta) &&
        domain.Repair(&zeta)) {
      out[5].zetas.push_back(zeta);
    }
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  int count = 20, ipopt = 0;
  double r = 25.0;
  for (int a = 1; a + 1 < argc; a += 2) {
    if (!std::strcmp(argv[a], "--count")) count = std::atoi(argv[a + 1]);
    if (!std::strcmp(argv[a], "--r")) r = std::atof(argv[a + 1]);
    if (!std::strcmp(argv[a], "--ipopt")) ipopt = std::atoi(argv[a + 1]);
  }
  const Config config = LoadConfig(FLEETRHC_SOURCE_DIR "/examples/paper_drones.yaml");
  ProblemSpec spec = config.problem;
  spec.safety.r = r;
  const Fleet& fleet = *config.fleet;
  struct Solver {
    std::string name;
    Phi3Options options;
  };
  const Phi3Options search = PsiOptions::ScreeningPhi3Options();
  Phi3Options sixteen;
  sixteen.local_solves = 16;
  sixteen.adaptive = false;
  sixteen.prove = false;
  std::vector<Solver> solvers = {{"default", Phi3Options{}}, {"search", search}, {"16", sixteen}};
  if (ipopt > 0) {
    Phi3Options o;
    o.backend = Phi3Backend::kIpopt;
    solvers.push_back({"ipopt", o});
  }
  Phi3Options structured, random;
  structured.local_solves = random.local_solves = 128;
  structured.adaptive = random.adaptive = false;
  structured.prove = random.prove = false;
  random.starts = Phi3Starts::kRandom;
  Phi3Solver reference_structured(fleet, config.grid, spec, structured);
  Phi3Solver reference_random(fleet, config.grid, spec, random);
  std::printf("phi3 benchmark: the paper's fleet, r = %g m, %d configurations per family; "
              "reference: the best of 128 structured and 128 random starts\n\n", r, count);
  std::printf("%-14s %-8s %4s  %10s %10s  %12s  %8s  %s\n", "family", "solver", "n", "median ms",
              "p95 ms", "within 1 %", "optimal", "optimal holds");
  std::map<std::string, std::vector<double>> all_times;
  for (const Family& family : Families(config, r, count)) {
    std::vector<double> reference;
    for (const Eigen::VectorXd& zeta : family.zetas) {
      reference.push_back(std::max(reference_structured.Solve(zeta, r).phi3,
                                   reference_random.Solve(zeta, r).phi3));
    }
    for (const Solver& s : solvers) {
      Phi3Solver solver(fleet, config.grid, spec, s.options);
      const size_t n = s.name == "ipopt" ? std::min(family.zetas.size(), static_cast<size_t>(ipopt))
                                         : family.zetas.size();
      std::vector<double> times;
      int within = 0, optimal = 0, holds = 0;
      for (size_t z = 0; z < n; ++z) {
        const auto t0 = std::chrono::steady_clock::now();
        const Phi3Result res = solver.Solve(family.zetas[z], r);
        times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        const double ref = std::max(reference[z], res.phi3);
        within += res.phi3 >= 0.99 * ref;
        if (res.status == Phi3Status::kOptimal) {
          ++optimal;
          holds += res.phi3 >= ref * (1.0 - s.options.optimality_gap - 1e-9);
        }
      }
      all_times[s.name].insert(all_times[s.name].end(), times.begin(), times.end());
      std::printf("%-14s %-8s %4zu  %10.2f %10.2f  %8d/%-3zu  %8d  %d/%d\n", family.name.c_str(),
                  s.name.c_str(), n, 1e3 * Quantile(times, 0.5), 1e3 * Quantile(times, 0.95),
                  within, n, optimal, holds, optimal);
      std::fflush(stdout);
    }
  }
  std::printf("\nall families:\n");
  for (const Solver& s : solvers) {
    std::printf("  %-8s median %8.2f ms, p95 %8.2f ms over %zu configurations\n", s.name.c_str(),
                1e3 * Quantile(all_times[s.name], 0.5), 1e3 * Quantile(all_times[s.name], 0.95),
                all_times[s.name].size());
  }
  return 0;
}
