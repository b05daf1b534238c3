#include "fleetrhc/safety/mpi_task_runner.h"

#include <mpi.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <deque>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "fleetrhc/common/parallel_for.h"

namespace fleetrhc {

namespace {
// The MPI calls go to the profiling-interface names (PMPI_*): IPOPT's sequential MUMPS in the
// same process defines stub MPI_Comm_rank and friends (always rank 0), and those can win the
// symbol lookup over OpenMPI's; only OpenMPI defines PMPI_*.
enum Tag { kHello = 1, kTask = 2, kResult = 3, kStop = 4 };

// Messages are arrays of doubles (ids and counts are exact in a double up to 2^53).
void Append(std::vector<double>* out, const Eigen::VectorXd& v) {
  out->push_back(static_cast<double>(v.size()));
  out->insert(out->end(), v.data(), v.data() + v.size());
}
Eigen::VectorXd Take(const std::vector<double>& in, size_t* at) {
  const auto n = static_cast<Eigen::Index>(in.at((*at)++));
  if (n < 0 || *at + static_cast<size_t>(n) > in.size()) throw std::runtime_error("mpi: bad message");
  Eigen::VectorXd v = Eigen::Map<const Eigen::VectorXd>(in.data() + *at, n);
  *at += static_cast<size_t>(n);
  return v;
}

std::vector<double> EncodeTask(long id, int problem, const Phi3Task& t) {
  std::vector<double> m = {static_cast<double>(id), static_cast<double>(problem), t.r,
                           t.confirm ? (t.refute ? 1.0 : 2.0) : 0.0, t.enough};
  Append(&m, t.zeta);
  Append(&m, t.warm);
  return m;
}

std::vector<double> EncodeRecord(long id, const Phi3Record& r) {
  std::vector<double> m = {static_cast<double>(id), r.r, r.value,
                           static_cast<double>(static_cast<int>(r.status)), r.min_distance_grid,
                           r.min_distance_continuous, r.time_s, r.upper_bound};
  Append(&m, r.zeta);
  Append(&m, r.controls);
  Append(&m, r.zeta_gradient);
  return m;
}

Phi3Record DecodeRecord(const std::vector<double>& m, long* id) {
  Phi3Record r;
  size_t at = 8;
  if (m.size() < at) throw std::runtime_error("mpi: short result message");
  *id = static_cast<long>(m[0]);
  r.r = m[1];
  r.value = m[2];
  r.status = static_cast<Phi3Status>(static_cast<int>(m[3]));
  r.min_distance_grid = m[4];
  r.min_distance_continuous = m[5];
  r.time_s = m[6];
  r.upper_bound = m[7];  // a proof of refutation must survive the trip (infinity: none)
  r.zeta = Take(m, &at);
  r.controls = Take(m, &at);
  r.zeta_gradient = Take(m, &at);
  return r;
}

void Send(const std::vector<double>& m, int to, int tag) {
  PMPI_Send(m.data(), static_cast<int>(m.size()), MPI_DOUBLE, to, tag, MPI_COMM_WORLD);
}

// Receives the pending message whose probe status is `status`.
std::vector<double> Receive(const MPI_Status& status) {
  int count = 0;
  PMPI_Get_count(&status, MPI_DOUBLE, &count);
  std::vector<double> m(static_cast<size_t>(count));
  PMPI_Recv(m.data(), count, MPI_DOUBLE, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD,
           MPI_STATUS_IGNORE);
  return m;
}

void Pause() { std::this_thread::sleep_for(std::chrono::microseconds(50)); }
}  // namespace

MpiWorld InitMpiIfLaunched(int* argc, char*** argv) {
  MpiWorld world;
  const bool launched = std::getenv("OMPI_COMM_WORLD_SIZE") != nullptr ||
                        std::getenv("PMI_SIZE") != nullptr ||
                        std::getenv("PMIX_RANK") != nullptr;
  if (!launched) return world;
  int provided = 0;
  PMPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
  PMPI_Comm_rank(MPI_COMM_WORLD, &world.rank);
  PMPI_Comm_size(MPI_COMM_WORLD, &world.size);
  world.active = true;
  return world;
}

void FinalizeMpi(const MpiWorld& world) {
  if (world.active) PMPI_Finalize();
}

void AbortMpi(int code) {
  PMPI_Abort(MPI_COMM_WORLD, code);
  std::exit(code);
}

MpiTaskRunner::MpiTaskRunner() {
  PMPI_Comm_size(MPI_COMM_WORLD, &size_);
  slots_.assign(size_, 0);
  tasks_per_rank_.assign(size_, 0);
  for (int w = 1; w < size_; ++w) {
    double threads = 0.0;
    PMPI_Recv(&threads, 1, MPI_DOUBLE, w, kHello, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    slots_[w] = std::max(1, static_cast<int>(threads));
  }
}

MpiTaskRunner::~MpiTaskRunner() { Stop(); }

void MpiTaskRunner::Stop() {
  if (stopped_) return;
  stopped_ = true;
  for (int w = 1; w < size_; ++w) PMPI_Send(nullptr, 0, MPI_DOUBLE, w, kStop, MPI_COMM_WORLD);
}

void MpiTaskRunner::Run(PsiSearch& search, int problem, const std::vector<Phi3Task>& tasks,
                        const std::function<void(int, Phi3Record)>& done) {
  const int n = static_cast<int>(tasks.size());
  std::atomic<int> next{0};
  // Rank 0's own threads take tasks from the same counter; their records are handed to this
  // thread, which alone calls done() (and so the store) and MPI.
  std::mutex mutex;
  std::vector<std::pair<int, Phi3Record>> finished;
  std::exception_ptr failure;
  auto work = [&](int thread) {
    try {
      for (int t = next++; t < n; t = next++) {
        Phi3Record record = search.EvaluateTask(tasks[t], thread);
        std::lock_guard<std::mutex> lock(mutex);
        finished.emplace_back(t, std::move(record));
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex);
      if (!failure) failure = std::current_exception();
      next = n;
    }
  };
  // The library's pool, one long job per thread slot, beside this thread's dispatch loop.
  std::thread pool([&] {
    ParallelFor(search.threads(), search.threads(), [&](int, int thread) { work(thread); });
  });

  std::vector<int> outstanding(size_, 0);
  int completed = 0, in_flight = 0;
  while (completed < n) {
    bool progress = false;
    for (int w = 1; w < size_; ++w) {
      while (outstanding[w] < slots_[w]) {
        const int t = next++;
        if (t >= n) break;
        Send(EncodeTask(t, problem, tasks[t]), w, kTask);
        ++outstanding[w];
        ++in_flight;
        progress = true;
      }
    }
    int flag = 0;
    MPI_Status status;
    PMPI_Iprobe(MPI_ANY_SOURCE, kResult, MPI_COMM_WORLD, &flag, &status);
    if (flag) {
      long id = 0;
      Phi3Record record = DecodeRecord(Receive(status), &id);
      --outstanding[status.MPI_SOURCE];
      --in_flight;
      ++tasks_per_rank_[status.MPI_SOURCE];
      done(static_cast<int>(id), std::move(record));
      ++completed;
      progress = true;
    }
    std::vector<std::pair<int, Phi3Record>> local;
    {
      std::lock_guard<std::mutex> lock(mutex);
      local.swap(finished);
      if (failure && in_flight == 0) break;
    }
    for (auto& [t, record] : local) {
      ++tasks_per_rank_[0];
      done(t, std::move(record));
      ++completed;
      progress = true;
    }
    if (!progress) Pause();
  }
  pool.join();
  if (failure) std::rethrow_exception(failure);
}

void ServePhi3Tasks(const std::function<PsiSearch&(int problem)>& search, int threads) {
  threads = std::max(1, threads);
  const double hello = threads;
  PMPI_Send(&hello, 1, MPI_DOUBLE, 0, kHello, MPI_COMM_WORLD);
  struct Item {
    long id;
    PsiSearch* search;
    Phi3Task task;
  };
  std::mutex mutex;
  std::condition_variable ready;
  std::deque<Item> queue;
  std::vector<std::vector<double>> results;
  bool stopping = false;
  int busy = 0;
  auto work = [&](int thread) {
    for (;;) {
      Item item;
      {
        std::unique_lock<std::mutex> lock(mutex);
        ready.wait(lock, [&] { return stopping || !queue.empty(); });
        if (queue.empty()) return;
        item = std::move(queue.front());
        queue.pop_front();
        ++busy;
      }
      std::vector<double> message;
      try {
        message = EncodeRecord(item.id, item.search->EvaluateTask(item.task, thread));
      } catch (const std::exception&) {
        AbortMpi(1);  // rank 0 would wait for this task for ever
      }
      std::lock_guard<std::mutex> lock(mutex);
      results.push_back(std::move(message));
      --busy;
    }
  };
  std::thread pool([&] {
    ParallelFor(threads, threads, [&](int, int thread) { work(thread); });
  });
  bool stop = false;
  for (;;) {
    bool progress = false;
    int flag = 0;
    MPI_Status status;
    PMPI_Iprobe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &status);
    if (flag) {
      const std::vector<double> m = Receive(status);
      progress = true;
      if (status.MPI_TAG == kStop) {
        stop = true;
      } else if (status.MPI_TAG == kTask) {
        Item item;
        item.id = static_cast<long>(m.at(0));
        item.search = &search(static_cast<int>(m.at(1)));  // on this thread: may build it
        item.task.r = m.at(2);
        item.task.confirm = m.at(3) != 0.0;
        item.task.refute = m.at(3) != 2.0;
        item.task.enough = m.at(4);
        size_t at = 5;
        item.task.zeta = Take(m, &at);
        item.task.warm = Take(m, &at);
        std::lock_guard<std::mutex> lock(mutex);
        queue.push_back(std::move(item));
        ready.notify_one();
      }
    }
    std::vector<std::vector<double>> outgoing;
    bool idle = false;
    {
      std::lock_guard<std::mutex> lock(mutex);
      outgoing.swap(results);
      idle = queue.empty() && busy == 0;
    }
    for (const auto& m : outgoing) Send(m, 0, kResult);
    if (!outgoing.empty()) progress = true;
    if (stop && idle && outgoing.empty()) break;
    if (!progress) Pause();
  }
  {
    std::lock_guard<std::mutex> lock(mutex);
    stopping = true;
  }
  ready.notify_all();
  pool.join();
}

}  // namespace fleetrhc
