// The one thread pool of the library: a batch of independent jobs shared out dynamically over
// worker threads. Results must not depend on which thread ran a job (the psi search, the MPI
// runner's ranks and the Monte-Carlo runs rely on it for determinism): `thread` only names a
// per-thread workspace slot.
#ifndef FLEETRHC_COMMON_PARALLEL_FOR_H_
#define FLEETRHC_COMMON_PARALLEL_FOR_H_

#include <functional>

namespace fleetrhc {

// Calls body(index, thread) for every index in [0, count), on min(threads, count) threads
// (thread in [0, threads): one job at a time per slot). threads <= 1 runs everything on the
// calling thread, in order. The first exception thrown by a job stops the others from starting
// new jobs and is rethrown here once every thread has stopped.
void ParallelFor(int count, int threads, const std::function<void(int index, int thread)>& body);

// The number of hardware threads (at least 1).
int HardwareThreads();

}  // namespace fleetrhc

#endif  // FLEETRHC_COMMON_PARALLEL_FOR_H_
