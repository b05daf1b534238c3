// The Polak-He direction subproblem, min_h max_i (c_i + <G_i, h>) + (delta/2)|h|^2 on a box,
// solved by our SimplexQp and, for comparison, by IPOPT (the only Debian-packaged NLP/QP
// solver we link) through the same min-max interface. Sizes like the phi3 subproblems of the
// paper's fleet: n = 280 controls, p epsilon-active pieces.
//
//   ./build/bench/qp_benchmark --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <random>

#include <benchmark/benchmark.h>

#include "fleetrhc/io/config.h"
#include "fleetrhc/optimization/ipopt_backend.h"
#include "fleetrhc/optimization/simplex_qp.h"
#include "fleetrhc/safety/phi3_problem.h"

namespace {

struct Instance {
  Eigen::MatrixXd G;
  Eigen::VectorXd c, lower, upper;
};

// The first Polak-He subproblem of phi3 for the paper's fleet at the head-on zeta of Fig. 2
// (all drones turning hard left): the epsilon-active pieces (1000 m^2 for the separations,
// 0.1 for the constraints, the solver's defaults) with their offsets and gradients.
Instance Phi3Instance() {
  const fleetrhc::Config config =
      fleetrhc::LoadConfig(FLEETRHC_SOURCE_DIR "/examples/paper_drones.yaml");
  fleetrhc::Phi3Problem problem(*config.fleet, config.grid, config.problem);
  Eigen::VectorXd zeta(16);
  zeta << 0, 11.5, 16, -M_PI / 2, 0, -11.5, 16, M_PI / 2, -60, 10, 14, 0, 60, -10, 14, M_PI;
  problem.SetInitialState(zeta);
  const int n = problem.NumVariables();
  Eigen::VectorXd u = Eigen::VectorXd::Zero(n);
  for (int i = 1; i < n; i += 2) u(i) = 30.0 * M_PI / 180.0;
  Eigen::VectorXd f(problem.NumObjectives()), g(problem.NumConstraints()), grad(n);
  problem.Evaluate(u, true, &f, &g);
  const double psi0 = f.maxCoeff(), psi_plus = std::max(0.0, g.maxCoeff());
  std::vector<Eigen::VectorXd> columns;
  std::vector<double> offsets;
  for (int j = 0; j < f.size(); ++j) {
    if (f(j) < psi0 - 1000.0) continue;
    problem.ObjectiveGradient(j, grad);
    columns.push_back(grad);
    offsets.push_back(f(j) - psi0 - 10.0 * psi_plus);
  }
  for (int k = 0; k < g.size(); ++k) {
    if (g(k) < psi_plus - 0.1) continue;
    problem.ConstraintGradient(k, grad);
    columns.push_back(grad);
    offsets.push_back(g(k) - psi_plus);
  }
  Instance in;
  in.G.resize(n, static_cast<int>(columns.size()));
  in.c.resize(static_cast<int>(columns.size()));
  for (size_t i = 0; i < columns.size(); ++i) {
    in.G.col(static_cast<int>(i)) = columns[i];
    in.c(static_cast<int>(i)) = offsets[i];
  }
  problem.Bounds(&in.lower, &in.upper);
  in.lower -= u;
  in.upper -= u;
  return in;
}

Instance MakeInstance(int n, int p, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  Instance in;
  in.G.resize(n, p);
  for (int i = 0; i < in.G.size(); ++i) in.G.data()[i] = 50.0 * normal(rng);
  in.c.resize(p);
  for (int i = 0; i < p; ++i) in.c(i) = i == 0 ? 0.0 : -std::abs(200.0 * normal(rng));
  in.lower = Eigen::VectorXd::Constant(n, -0.5);
  in.upper = Eigen::VectorXd::Constant(n, 0.5);
  return in;
}

// The subproblem as a min-max problem over h: pieces f_i(h) = c_i + <G_i, h> + |h|^2 / 2.
class SubproblemAsMinimax : public fleetrhc::MinimaxProblem {
 public:
  explicit SubproblemAsMinimax(const Instance& in) : in_(in) {}
  int NumVariables() const override { return static_cast<int>(in_.G.rows()); }
  int NumObjectives() const override { return static_cast<int>(in_.G.cols()); }
  int NumConstraints() const override { return 0; }
  void Bounds(Eigen::VectorXd* lower, Eigen::VectorXd* upper) const override {
    *lower = in_.lower;
    *upper = in_.upper;
  }
  bool Evaluate(const Eigen::VectorXd& h, bool with_gradients, Eigen::VectorXd* f,
                Eigen::VectorXd*) override {
    if (with_gradients) h_ = h;  // gradients refer to the last Evaluate(x, true)
    *f = in_.c + in_.G.transpose() * h;
    f->array() += 0.5 * h.squaredNorm();
    return true;
  }
  void ObjectiveGradient(int j, Eigen::Ref<Eigen::VectorXd> grad) override {
    grad = in_.G.col(j) + h_;
  }
  void ConstraintGradient(int, Eigen::Ref<Eigen::VectorXd>) override {}

 private:
  const Instance& in_;
  Eigen::VectorXd h_;
};

// Arg 0: the phi3 subproblem; otherwise a random dense instance with that many pieces (a
// hard case: dense gradients and a box clipping almost every component).
Instance InstanceFor(int64_t arg) {
  return arg == 0 ? Phi3Instance() : MakeInstance(280, static_cast<int>(arg), 7);
}

void BM_SimplexQp(benchmark::State& state) {
  const Instance in = InstanceFor(state.range(0));
  const int n = static_cast<int>(in.G.rows());
  fleetrhc::SimplexQp qp(n, static_cast<int>(in.G.cols()));
  Eigen::VectorXd h(n), mu(in.G.cols());
  double theta = 0.0;
  for (auto _ : state) {
    const auto r = qp.Solve(in.G, in.c, static_cast<int>(in.G.cols()), 1.0, in.lower, in.upper,
                            false, h, mu);
    theta = r.primal;
    benchmark::DoNotOptimize(h.data());
  }
  state.SetLabel("pieces=" + std::to_string(in.G.cols()) + " theta=" + std::to_string(theta));
}
BENCHMARK(BM_SimplexQp)->Arg(0)->Arg(10)->Arg(30)->Unit(benchmark::kMicrosecond);

void BM_IpoptQp(benchmark::State& state) {
  const Instance in = InstanceFor(state.range(0));
  SubproblemAsMinimax problem(in);
  // The reported theta comes from one solve outside the timed loop.
  const double theta = fleetrhc::SolveWithIpopt(problem, Eigen::VectorXd::Zero(in.G.rows())).objective;
  for (auto _ : state) {
    const auto r = fleetrhc::SolveWithIpopt(problem, Eigen::VectorXd::Zero(in.G.rows()));
    if (r.status != fleetrhc::SolverStatus::kConverged) {
      state.SkipWithError(("IPOPT: " + r.message).c_str());
      break;
    }
    benchmark::DoNotOptimize(r.objective);
  }
  state.SetLabel("pieces=" + std::to_string(in.G.cols()) + " theta=" + std::to_string(theta));
}
BENCHMARK(BM_IpoptQp)->Arg(0)->Arg(10)->Arg(30)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
