// The one text hash of the library: 64-bit FNV-1a as 16 lowercase hex digits. It names a
// config's contents and a result store's problem; it is a fingerprint, not a cryptographic
// digest.
#ifndef FLEETRHC_COMMON_HASH_H_
#define FLEETRHC_COMMON_HASH_H_

#include <cstdint>
#include <string>

namespace fleetrhc {

inline std::string HashHex(const std::string& text) {
  uint64_t hash = 14695981039346656037ull;  // FNV-1a offset basis
  for (unsigned char c : text) {
    hash ^= c;
    hash *= 1099511628211ull;  // FNV prime
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out(16, '0');
  for (int i = 15; i >= 0; --i, hash >>= 4) out[static_cast<size_t>(i)] = kHex[hash & 0xf];
  return out;
}

}  // namespace fleetrhc

#endif  // FLEETRHC_COMMON_HASH_H_
