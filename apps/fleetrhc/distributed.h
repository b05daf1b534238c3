// The CLI under mpirun: rank 0 runs the command and hands phi3 evaluations to every rank;
// the other ranks build the same searches and serve them (fleetrhc/safety/mpi_task_runner.h).
// Without MPI (or outside mpirun) there is one rank and nothing changes.
#ifndef FLEETRHC_APPS_FLEETRHC_DISTRIBUTED_H_
#define FLEETRHC_APPS_FLEETRHC_DISTRIBUTED_H_

#include <functional>
#include <memory>

#include "fleetrhc/safety/psi_search.h"

namespace fleetrhc::cli {

struct Ranks {
  int rank = 0, size = 1;
  bool worker() const { return rank > 0; }
};

// Starts MPI when launched by mpirun (and built with it); call once from main.
Ranks StartRanks(int* argc, char*** argv);
void StopRanks();
const Ranks& GetRanks();
// A failure on one rank ends all of them (no rank may wait for ever); returns only without MPI.
void AbortRanks(int code);

// Rank 0 of several: the runner that spreads evaluations over the ranks (it stops the
// workers when destroyed). Otherwise null.
std::unique_ptr<Phi3TaskRunner> MakeTaskRunner();
// A worker rank: serves search(problem)'s evaluations until rank 0 is done.
void ServeTasks(const std::function<PsiSearch&(int problem)>& search, int threads);

}  // namespace fleetrhc::cli

#endif  // FLEETRHC_APPS_FLEETRHC_DISTRIBUTED_H_
