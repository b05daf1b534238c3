// The hot loops allocate nothing once their buffers exist: a rollout with sensitivities, and
// the evaluation of every separation function with its gradient. Counted by replacing the
// global operator new in this test executable.
#include <atomic>
#include <cstdlib>
#include <new>

#include <gtest/gtest.h>

#include "fleetrhc/models/builtin_models.h"
#include "fleetrhc/optimization/polak_he.h"
#include "fleetrhc/problem/fleet_problem.h"
#include "fleetrhc/safety/phi3_problem.h"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

// Sanitizers replace operator new themselves; the count is only taken in plain builds.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define FLEETRHC_COUNT_ALLOCATIONS 0
#else
#define FLEETRHC_COUNT_ALLOCATIONS 1
void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#endif

namespace fleetrhc {
namespace {

TEST(AllocationTest, RolloutAndSeparationGradientsDoNotAllocate) {
  if (!FLEETRHC_COUNT_ALLOCATIONS) GTEST_SKIP() << "allocations are not counted under sanitizers";
  std::vector<std::shared_ptr<const VehicleModel>> models = {
      std::make_shared<UnicycleModel>(), std::make_shared<UnicycleModel>(),
      std::make_shared<KinematicBicycleModel>(), std::make_shared<DoubleIntegrator2dModel>()};
  const Fleet fleet(models);
  const TimeGrid grid(7.0, 35, 7.0);
  RolloutOptions options;
  options.initial_state_sensitivities = true;
  const long at_start = g_allocations.load();
  FleetTrajectory trajectory(fleet, grid, options);
  ASSERT_GT(g_allocations.load(), at_start);  // the counter sees the workspace's buffers
  Eigen::VectorXd zeta = Eigen::VectorXd::Zero(fleet.total_state_dim());
  zeta << 0, 0, 14, 0.1, 30, 5, 15, 2.0, -20, 10, 0.3, 3, 5, -40, 1, 2;
  Eigen::VectorXd u = Eigen::VectorXd::Constant(fleet.total_control_dim(35), 0.1);
  const FunctionList pieces = MakeSeparationPieces(4, 35, SeparationKind::kContinuous);
  const FunctionList grid_pieces = MakeSeparationPieces(4, 35, SeparationKind::kGrid);
  Partials partials;
  Eigen::VectorXd grad(u.size());

  trajectory.Compute(zeta, u);  // warm up
  const long before = g_allocations.load();
  double sum = 0.0;
  for (int rep = 0; rep < 3; ++rep) {
    u *= -1.0;
    trajectory.Compute(zeta, u);
    for (const FunctionList* list : {&pieces, &grid_pieces}) {
      for (const auto& f : *list) sum += EvaluateWithGradient(*f, trajectory, &partials, grad);
    }
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_TRUE(std::isfinite(sum));
}

// Polak-He allocates its workspace once per solve: a solve of 40 iterations makes exactly as
// many allocations as one of 5 (none per iteration).
TEST(AllocationTest, PolakHeAllocatesNothingPerIteration) {
  if (!FLEETRHC_COUNT_ALLOCATIONS) GTEST_SKIP() << "allocations are not counted under sanitizers";
  const Fleet fleet(std::vector<std::shared_ptr<const VehicleModel>>(
      4, std::make_shared<UnicycleModel>()));
  const TimeGrid grid(7.0, 35, 7.0);
  ProblemSpec spec;
  spec.safety.terminal_set.center = Eigen::Vector2d::Zero();
  Phi3Problem problem(fleet, grid, spec);
  Eigen::VectorXd zeta(16);
  zeta << 0, 11.5, 16, -M_PI / 2, 0, -11.5, 16, M_PI / 2, -60, 10, 14, 0, 60, -10, 14, M_PI;
  problem.SetInitialState(zeta);
  Eigen::VectorXd u0 = Eigen::VectorXd::Zero(problem.NumVariables());
  for (int i = 1; i < u0.size(); i += 2) u0(i) = 0.5;
  auto count = [&](int iterations) {
    PolakHeOptions options;
    options.max_iterations = iterations;
    const long before = g_allocations.load();
    const MinimaxResult r = SolvePolakHe(problem, u0, options);
    EXPECT_EQ(r.status, SolverStatus::kIterationLimit);  // still iterating: a fair comparison
    EXPECT_EQ(r.iterations, iterations);
    return g_allocations.load() - before;
  };
  count(5);  // warm up lazily grown buffers (e.g. Partials)
  EXPECT_EQ(count(5), count(40));
}

}  // namespace
}  // namespace fleetrhc
