// Uniform samples of I(r) (25): every vehicle's state in S (its position uniform in the disk
// or ball of the terminal set, its other state entries drawn by the model: state bounds
// uniform in range, any heading), every pair of positions at least r apart. Configurations
// are drawn whole and rejected whole, so the samples are uniform over I(r) itself.
//
// With a disturbance bound, the samples are of the measured states' region InitialRegionOf
// (see InitialStateDomain).
//
// Sample i depends only on (seed, i): results do not depend on how many threads or
// processes draw them, or in which order.
#ifndef FLEETRHC_SAFETY_INITIAL_STATE_SAMPLER_H_
#define FLEETRHC_SAFETY_INITIAL_STATE_SAMPLER_H_

#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "fleetrhc/discretization/fleet.h"
#include "fleetrhc/problem/fleet_problem.h"

namespace fleetrhc {

class InitialStateSampler {
 public:
  // `fleet` must outlive the sampler; max_attempts bounds the rejections per sample.
  InitialStateSampler(const Fleet& fleet, const ProblemSpec& spec, double r, uint64_t seed,
                      int max_attempts = 100000);

  // Writes sample `index` of I(r). False when max_attempts configurations were all rejected:
  // I(r) is empty or nearly so (see Diagnose()).
  bool Sample(uint64_t index, Eigen::VectorXd* zeta) const;

  // Edge start `index` of `count`: a random vector of I(r) whose vehicle index mod N_v is put
  // on the boundary of S at bearing 2 pi index / count (in the first two axes), moving
  // straight out (the best of 32 drawn states there, by outward velocity at mid-range
  // inputs): where a wind or current makes S hardest to keep. The move may break the
  // separation: the caller repairs it into I(r). False when no vector of I(r) was drawn.
  bool EdgeSample(uint64_t index, uint64_t count, Eigen::VectorXd* zeta) const;

  // Fraction of configurations drawn uniformly from S^Nv that lie in I(r), estimated from
  // `draws` draws (seeded; reproducible).
  double EstimateAcceptance(int draws) const;

  // Empty when I(r) looks comfortably nonempty; otherwise a message saying why it is empty
  // (the disks of radius r/2 around the vehicles cannot fit: N_v (r/2)^d > (rho + r/2)^d)
  // or nearly so (acceptance below 1e-4), with the numbers.
  std::string Diagnose() const;

  double r() const { return region_.separation; }
  uint64_t seed() const { return seed_; }

 private:
  const Fleet* fleet_;
  InitialRegion region_;
  uint64_t seed_;
  int max_attempts_;
};

}  // namespace fleetrhc

#endif  // FLEETRHC_SAFETY_INITIAL_STATE_SAMPLER_H_
