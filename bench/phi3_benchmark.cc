// phi3 on the paper's fleet (Sect. 5, r = 23 m): a fixed set of random zeta in I(23) plus the
// head-on pair of Fig. 2, solved by both backends. Reports the median and 95th percentile
// time per local solve and per full multi-start phi3, with the objective values.
//
//   ./build/bench/phi3_benchmark [--count 100] [--ipopt-count 20] [--seed 1]
//
// Not run by `make test`. IPOPT is ~60x slower, so by default it runs on the first 20 zeta
// (the same ones) only.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "fleetrhc/io/config.h"
#include "fleetrhc/safety/initial_state_sampler.h"
#include "fleetrhc/safety/phi3.h"

namespace {

using fleetrhc::Config;

struct Stats {
  double median, p95;
};
Stats Summarize(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  auto at = [&](double q) { return v[std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5))]; };
  return {at(0.5), at(0.95)};
}

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  int count = 100, ipopt_count = 20;
  unsigned long long seed = 1;
  for (int a = 1; a + 1 < argc; a += 2) {
    if (!std::strcmp(argv[a], "--count")) count = std::atoi(argv[a + 1]);
    if (!std::strcmp(argv[a], "--ipopt-count")) ipopt_count = std::atoi(argv[a + 1]);
    if (!std::strcmp(argv[a], "--seed")) seed = std::strtoull(argv[a + 1], nullptr, 10);
  }
  const Config config = fleetrhc::LoadConfig(FLEETRHC_SOURCE_DIR "/examples/paper_drones.yaml");
  const double r = 23.0;
  const fleetrhc::InitialStateSampler sampler(*config.fleet, config.problem, r, seed);
  std::vector<Eigen::VectorXd> zetas;
  Eigen::VectorXd head_on(16);  // Fig. 2: two drones 23 m apart facing each other
  head_on << 0, 11.5, 16, -M_PI / 2, 0, -11.5, 16, M_PI / 2, -60, 10, 14, 0, 60, -10, 14, M_PI;
  zetas.push_back(head_on);
  for (int i = 0; i < count; ++i) {
    Eigen::VectorXd zeta;
    if (!sampler.Sample(i, &zeta)) {
      std::fprintf(stderr, "%s\n", sampler.Diagnose().c_str());
      return 1;
    }
    zetas.push_back(zeta);
  }

  std::vector<std::vector<double>> all_values;
  std::printf("phi3 benchmark: paper fleet, r = %g m, %zu zeta (head-on pair + %d random in I(r))\n",
              r, zetas.size(), count);
  for (fleetrhc::Phi3Backend backend :
       {fleetrhc::Phi3Backend::kPolakHe, fleetrhc::Phi3Backend::kIpopt}) {
    fleetrhc::Phi3Options options;
    options.backend = backend;
    fleetrhc::Phi3Solver solver(*config.fleet, config.grid, config.problem, options);
    const size_t n = backend == fleetrhc::Phi3Backend::kIpopt
                         ? std::min(zetas.size(), static_cast<size_t>(ipopt_count + 1))
                         : zetas.size();
    std::vector<double> full, local, values, iterations;
    int verified = 0, optimal = 0;
    for (size_t z = 0; z < n; ++z) {
      const auto t0 = std::chrono::steady_clock::now();
      const fleetrhc::Phi3Result result = solver.Solve(zetas[z], r);
      full.push_back(Seconds(t0));
      for (const auto& s : result.starts) {
        local.push_back(s.time_s);
        iterations.push_back(s.iterations);
      }
      values.push_back(result.phi3);
      verified += result.verified;
      optimal += result.status == fleetrhc::Phi3Status::kOptimal;
    }
    const Stats f = Summarize(full), l = Summarize(local), it = Summarize(iterations);
    double sum = 0.0;
    for (double v : values) sum += v;
    std::printf("%-9s zeta %3zu | local solve: median %8.2f ms, p95 %8.2f ms, median %4.0f "
                "iterations | full phi3: median %8.2f ms, p95 %8.2f ms | verified %d/%zu | "
                "optimal %d/%zu | head-on phi3 %.6f m^2, mean phi3 %.4f m^2\n",
                fleetrhc::ToString(backend).c_str(), n, 1e3 * l.median, 1e3 * l.p95, it.median,
                1e3 * f.median, 1e3 * f.p95, verified, n, optimal, n, values[0], sum / n);
    std::fflush(stdout);
    all_values.push_back(values);
  }
  // Objective comparison on the zeta both backends solved.
  const std::vector<double>& ph = all_values[0];
  const std::vector<double>& ip = all_values[1];
  int better = 0, equal = 0, worse = 0;
  double sum_ph = 0.0, sum_ip = 0.0;
  for (size_t z = 0; z < ip.size(); ++z) {
    sum_ph += ph[z];
    sum_ip += ip[z];
    const double tol = 1e-3 * std::max(1.0, std::abs(ip[z]));
    if (ph[z] > ip[z] + tol) {
      ++better;
    } else if (ph[z] >= ip[z] - tol) {
      ++equal;
    } else {
      ++worse;
      std::printf("  zeta %zu: polak-he %.6f < ipopt %.6f m^2\n", z, ph[z], ip[z]);
    }
  }
  std::printf("shared %zu zeta: polak-he phi3 higher on %d, equal (1e-3 rel) on %d, lower on %d; "
              "mean %.4f vs %.4f m^2\n",
              ip.size(), better, equal, worse, sum_ph / ip.size(), sum_ip / ip.size());
  return 0;
}
