// SplitMix64's finaliser, shared by the safety and rhc layers' seeding and hashing: decorrelates
// nearby integers (seed, index pairs; the bits of doubles) into well-spread 64-bit values.
#ifndef FLEETRHC_SRC_SAFETY_SPLIT_MIX_H_
#define FLEETRHC_SRC_SAFETY_SPLIT_MIX_H_

#include <cstdint>

namespace fleetrhc::internal {

inline uint64_t SplitMix64(uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

}  // namespace fleetrhc::internal

#endif  // FLEETRHC_SRC_SAFETY_SPLIT_MIX_H_
