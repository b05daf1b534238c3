// Shared by the libFuzzer targets: each feeds arbitrary bytes to one reader of user input and
// accepts exactly two outcomes, a value or InputError (exit 2 in the CLI). Any other exception
// escapes to libFuzzer and is reported as a crash, as are sanitizer findings, leaks and hangs.
#ifndef FLEETRHC_FUZZ_FUZZ_UTIL_H_
#define FLEETRHC_FUZZ_FUZZ_UTIL_H_

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

namespace fleetrhc::fuzz {

inline std::string Text(const uint8_t* data, size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

// A file of this process's own under the temporary directory holding `bytes` (for readers
// that take a path); rewritten on every input.
inline std::string InputFile(const std::string& name, const std::string& bytes) {
  static const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("fleetrhc_fuzz_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / name).string();
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
  return path;
}

}  // namespace fleetrhc::fuzz

#endif  // FLEETRHC_FUZZ_FUZZ_UTIL_H_
