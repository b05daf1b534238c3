// phi3 evaluations of psi searches spread over MPI ranks (built when OpenMPI is present).
//
// Every rank builds the same searches from the same inputs. Rank 0 runs them with an
// MpiTaskRunner: each batch is handed out dynamically, task by task, to its own threads and
// to every other rank's threads (ServePhi3Tasks), and the records come back to rank 0, which
// alone touches the result store. An evaluation is a pure function of its task, so results
// are identical whatever the number of ranks and threads. A rank that dies loses only the
// tasks it held: the finished ones are in rank 0's store, and a rerun resumes from it.
#ifndef FLEETRHC_SAFETY_MPI_TASK_RUNNER_H_
#define FLEETRHC_SAFETY_MPI_TASK_RUNNER_H_

#include <functional>
#include <vector>

#include "fleetrhc/safety/psi_search.h"

namespace fleetrhc {

// MPI_Init_thread (MPI_THREAD_FUNNELED: only the main thread calls MPI) when the process was
// started by mpirun, else nothing; the rank and size of MPI_COMM_WORLD (0 and 1 without
// MPI). Finalize at exit.
struct MpiWorld {
  int rank = 0, size = 1;
  bool active = false;
};
MpiWorld InitMpiIfLaunched(int* argc, char*** argv);
void FinalizeMpi(const MpiWorld& world);
// Aborts every rank (a failure on one must not leave the others waiting).
[[noreturn]] void AbortMpi(int code);

// Rank 0's runner. Sends every worker the stop message on destruction (also when rank 0
// fails), so that no rank is left waiting.
class MpiTaskRunner : public Phi3TaskRunner {
 public:
  MpiTaskRunner();
  ~MpiTaskRunner() override;
  void Run(PsiSearch& search, int problem, const std::vector<Phi3Task>& tasks,
           const std::function<void(int, Phi3Record)>& done) override;
  // Tasks evaluated by each rank so far (index: rank).
  const std::vector<long>& tasks_per_rank() const { return tasks_per_rank_; }

 private:
  void Stop();
  int size_ = 1;
  std::vector<int> slots_;  // per rank: its threads, announced at start
  std::vector<long> tasks_per_rank_;
  bool stopped_ = false;
};

// A worker rank: evaluates the tasks rank 0 sends, with search(problem)'s solvers on all of
// its threads, until rank 0's stop message.
void ServePhi3Tasks(const std::function<PsiSearch&(int problem)>& search, int threads);

}  // namespace fleetrhc

#endif  // FLEETRHC_SAFETY_MPI_TASK_RUNNER_H_
