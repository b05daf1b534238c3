#include "distributed.h"

#include <stdexcept>

#ifdef FLEETRHC_HAVE_MPI
#include "fleetrhc/safety/mpi_task_runner.h"
#endif

namespace fleetrhc::cli {

namespace {
Ranks ranks;
#ifdef FLEETRHC_HAVE_MPI
MpiWorld world;
#endif
}  // namespace

Ranks StartRanks(int* argc, char*** argv) {
#ifdef FLEETRHC_HAVE_MPI
  world = InitMpiIfLaunched(argc, argv);
  ranks.rank = world.rank;
  ranks.size = world.size;
#else
  (void)argc;
  (void)argv;
#endif
  return ranks;
}

void StopRanks() {
#ifdef FLEETRHC_HAVE_MPI
  FinalizeMpi(world);
#endif
}

const Ranks& GetRanks() { return ranks; }

void AbortRanks(int code) {
#ifdef FLEETRHC_HAVE_MPI
  if (world.active && world.size > 1) AbortMpi(code);
#endif
  (void)code;
}

std::unique_ptr<Phi3TaskRunner> MakeTaskRunner() {
#ifdef FLEETRHC_HAVE_MPI
  if (ranks.size > 1 && ranks.rank == 0) return std::make_unique<MpiTaskRunner>();
#endif
  return nullptr;
}

void ServeTasks(const std::function<PsiSearch&(int problem)>& search, int threads) {
#ifdef FLEETRHC_HAVE_MPI
  ServePhi3Tasks(search, threads);
#else
  (void)search;
  (void)threads;
  throw std::logic_error("ServeTasks without MPI");
#endif
}

}  // namespace fleetrhc::cli
